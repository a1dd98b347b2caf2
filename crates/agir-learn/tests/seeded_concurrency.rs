//! Training the same seed on several threads at once (tests, `--jobs`) gives what one thread
//! gives: burn draws parameters lazily from one process-wide generator, so networks are built
//! under `seeded` and `materialised` there.

use agir_learn::higher::network::GoalNetConfig;
use agir_learn::nn::{cpu, seeded, to_vec};
use burn::module::Module;
use burn::optim::{GradientsParams, RmsPropConfig};
use burn::tensor::{Int, Tensor, TensorData};

fn once(b: usize) -> Vec<f32> {
    let cfg = GoalNetConfig::default();
    let mut net = seeded(3, |d| agir_learn::nn::materialised(cfg.init(d)));
    let dev = cpu(true);
    let mut opt = RmsPropConfig::new().init();
    for step in 0..20 {
        let v: Vec<f32> = (0..b * 16 * 49)
            .map(|i| ((i * 7919 + step) % 11) as f32)
            .collect();
        let views = Tensor::<4>::from_data(TensorData::new(v, [b, 16, 7, 7]), &dev);
        let t: Vec<i64> = (0..b * 10)
            .map(|i| {
                if i % 10 < 8 {
                    ((i * 31) % 26) as i64
                } else {
                    0
                }
            })
            .collect();
        let toks = Tensor::<2, Int>::from_data(TensorData::new(t, [b, 10]), &dev);
        let q = net.forward(views, toks, &vec![8; b]);
        let d = q - 1.0;
        let loss = agir_learn::losses::huber(d.reshape([b * 4]), 1.0).mean();
        let g = GradientsParams::from_grads(loss.backward(), &net);
        net = opt.step(1e-3, net.clone(), g);
    }
    let v: Vec<f32> = (0..b * 16 * 49).map(|i| ((i * 13) % 11) as f32).collect();
    let views = Tensor::<4>::from_data(TensorData::new(v, [b, 16, 7, 7]), &cpu(false));
    let t: Vec<i64> = (0..b * 10).map(|i| ((i * 7) % 26) as i64).collect();
    let toks = Tensor::<2, Int>::from_data(TensorData::new(t, [b, 10]), &cpu(false));
    to_vec(net.valid().forward(views, toks, &vec![10; b]))
}

#[test]
fn goal_net_training_is_the_same_on_concurrent_threads() {
    let a = once(16);
    let h: Vec<_> = (0..3).map(|_| std::thread::spawn(|| once(16))).collect();
    for t in h {
        assert_eq!(a, t.join().unwrap());
    }
}

fn lin(b: usize) -> Vec<f32> {
    use burn::nn::{Linear, LinearConfig};
    let mut net: Linear = seeded(3, |d| {
        agir_learn::nn::materialised(LinearConfig::new(64, 4).init(d))
    });
    let dev = cpu(true);
    let mut opt = RmsPropConfig::new().init();
    for step in 0..50 {
        let v: Vec<f32> = (0..b * 64)
            .map(|i| ((i * 7919 + step) % 11) as f32)
            .collect();
        let x = Tensor::<2>::from_data(TensorData::new(v, [b, 64]), &dev);
        let q = net.forward(x);
        let loss = (q.clone() * q).mean();
        let g = GradientsParams::from_grads(loss.backward(), &net);
        net = opt.step(1e-3, net.clone(), g);
    }
    to_vec(net.weight.val())
}

fn gru(b: usize) -> Vec<f32> {
    use agir_learn::nn::RecurrentConfig;
    let mut net = seeded(3, |d| {
        agir_learn::nn::materialised(RecurrentConfig::new(32, 128).init_gru(d))
    });
    let dev = cpu(true);
    let mut opt = RmsPropConfig::new().init();
    for step in 0..20 {
        let v: Vec<f32> = (0..b * 10 * 32)
            .map(|i| ((i * 7919 + step) % 11) as f32 / 10.0)
            .collect();
        let x = Tensor::<3>::from_data(TensorData::new(v, [b, 10, 32]), &dev);
        let (out, _) = net.forward_sequence(x, net.zero_state(b), None);
        let loss = (out.clone() * out).mean();
        let g = GradientsParams::from_grads(loss.backward(), &net);
        net = opt.step(1e-3, net.clone(), g);
    }
    let v: Vec<f32> = (0..b * 10 * 32)
        .map(|i| ((i * 13) % 11) as f32 / 10.0)
        .collect();
    let x = Tensor::<3>::from_data(TensorData::new(v, [b, 10, 32]), &cpu(false));
    let n = net.valid();
    let (out, _) = n.forward_sequence(x, n.zero_state(b), None);
    to_vec(out)
}

#[test]
fn linear_training_is_the_same_on_concurrent_threads() {
    let a = lin(16);
    let h: Vec<_> = (0..3).map(|_| std::thread::spawn(|| lin(16))).collect();
    for t in h {
        assert_eq!(a, t.join().unwrap());
    }
}

#[test]
fn gru_training_is_the_same_on_concurrent_threads() {
    let a = gru(16);
    let h: Vec<_> = (0..3).map(|_| std::thread::spawn(|| gru(16))).collect();
    for t in h {
        assert_eq!(a, t.join().unwrap());
    }
}

#[test]
fn dqn_agents_built_on_concurrent_threads_are_the_same() {
    use agir_learn::dqn::{DqnAgent, DqnConfig};
    fn q_values() -> Vec<f32> {
        let cfg = DqnConfig::default();
        let mut agent = DqnAgent::new(&cfg, 15, 3, 7).unwrap();
        let obs: Vec<u8> = (0..3 * 7 * 7 * 3).map(|i| (i % 7) as u8).collect();
        agent.q_values(&obs)
    }
    let want = q_values();
    let handles: Vec<_> = (0..4).map(|_| std::thread::spawn(q_values)).collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), want);
    }
}

#[test]
fn generator_training_with_dropout_is_the_same_on_concurrent_threads() {
    use agir_learn::higher::generator::{
        train_generator, views_tensor, GeneratorConfig, GeneratorTraining, Pair,
    };
    fn trained() -> Vec<f32> {
        let cfg = GeneratorConfig {
            hidden: 32,
            mlp: 32,
            dropout: 0.5,
            ..GeneratorConfig::default()
        };
        let pairs: Vec<Pair> = (0..16u32)
            .map(|k| Pair {
                view: (0..7 * 7 * 4)
                    .map(|i| ((i as u32 * 7 + k) % 6) as u8)
                    .collect(),
                sentence: vec![25, 1 + k % 4, 7 + k % 6, 13 + k % 2, 26, 0, 0, 0, 0, 0],
            })
            .collect();
        let t = GeneratorTraining {
            steps: 15,
            batch: 8,
            lr: 1e-3,
            seed: 9,
        };
        let g = train_generator(&cfg, &pairs, &t).unwrap().valid();
        let views: Vec<&[u8]> = pairs.iter().map(|p| p.view.as_slice()).collect();
        let sentences: Vec<i64> = pairs
            .iter()
            .flat_map(|p| p.sentence.iter().map(|&x| i64::from(x)))
            .collect();
        let dev = cpu(false);
        let toks = Tensor::<2, Int>::from_data(TensorData::new(sentences, [16, 10]), &dev);
        to_vec(g.loss(views_tensor(&views, 4, 7, &dev), toks, None))
    }
    let want = trained();
    let handles: Vec<_> = (0..3).map(|_| std::thread::spawn(trained)).collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), want);
    }
}
