//! Times the RIDE/TorchBeast MiniGrid actor-critic on the CPU at several widths: one learner
//! step's forward + backward over a batch of B = 32 unrolls of T = 100 steps (101 observations
//! each, the LSTM unrolled over them), and one batched actor inference for 32 environments.
//!
//! `cargo run --release -p agir-learn --example impala_network_timing [width...]`

use agir_learn::impala::NetworkConfig;
use agir_learn::nn::{cpu, seeded, to_vec, GridView};
use burn::module::Module;
use burn::optim::GradientsParams;
use std::time::Instant;

fn main() {
    let widths: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let widths = if widths.is_empty() {
        vec![64, 128, 256, 512, 1024]
    } else {
        widths
    };
    let (b, t) = (32usize, 100usize);
    let obs: Vec<u8> = (0..b * (t + 1) * 147).map(|i| (i * 7 % 11) as u8).collect();
    let reset = vec![false; b * (t + 1)];
    println!(
        "| width | parameters | learner fwd+bwd B=32 x T=100 (ms) | actor step, 32 envs (ms) |"
    );
    println!("|---|---|---|---|");
    for w in widths {
        let cfg = NetworkConfig {
            width: w,
            lstm: true,
            ..NetworkConfig::default()
        };
        let net = seeded(1, |d| cfg.init(GridView::MINIGRID, 7, d));
        let params = net.num_params();
        let train = cpu(true);
        let mut learner_ms = Vec::new();
        for _ in 0..4 {
            let start = Instant::now();
            let out = net.unroll(&obs, b, t + 1, net.zero_state(b, &train), &reset, &train);
            let loss = out.logits.sum() + out.values.sum();
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            std::hint::black_box(grads);
            learner_ms.push(start.elapsed().as_secs_f64() * 1e3);
        }
        let actor = net.valid();
        let infer = cpu(false);
        let step_obs = &obs[..32 * 147];
        let resets = vec![false; 32];
        let mut state = actor.zero_state(32, &infer);
        let start = Instant::now();
        let steps = 50;
        for _ in 0..steps {
            let (o, s) = actor.step(step_obs, 32, state, &resets, &infer);
            state = s;
            std::hint::black_box(to_vec(o.logits));
        }
        let actor_ms = start.elapsed().as_secs_f64() * 1e3 / f64::from(steps);
        // The first learner pass warms the allocator up; report the best of the rest.
        let best = learner_ms[1..]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        println!("| {w} | {params} | {best:.0} | {actor_ms:.2} |");
    }
}
