//! HIGhER's goal-conditioned Q-network: shapes, the instruction's effect, padding, gradients in
//! every parameter, and a small task it must learn (the best action depends on the
//! instruction only).

use agir_learn::higher::network::{Fusion, GoalNet, GoalNetConfig};
use agir_learn::nn::{cpu, seeded, to_vec};
use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Int, Tensor, TensorData};

fn views(b: usize, dev: &Device) -> Tensor<4> {
    let v: Vec<f32> = (0..b * 16 * 49).map(|i| ((i * 7919) % 11) as f32).collect();
    Tensor::from_data(TensorData::new(v, [b, 16, 7, 7]), dev)
}

fn tokens(rows: &[&[i64]], len: usize, dev: &Device) -> Tensor<2, Int> {
    let mut v = Vec::new();
    for r in rows {
        let mut row = r.to_vec();
        row.resize(len, 0);
        v.extend(row);
    }
    Tensor::from_data(TensorData::new(v, [rows.len(), len]), dev)
}

#[test]
fn q_values_have_one_row_per_sample_and_depend_on_the_instruction_not_on_padding() {
    for fusion in [Fusion::Concat, Fusion::GatedAttention] {
        let dev = cpu(false);
        let cfg = GoalNetConfig {
            fusion,
            ..GoalNetConfig::default()
        };
        let net = seeded(3, |d| cfg.init(d)).valid();
        let a: &[i64] = &[25, 1, 2, 21, 15, 8, 13, 26];
        let b: &[i64] = &[25, 1, 2, 24, 19, 12, 14, 26];
        let q = net.forward(views(2, &dev), tokens(&[a, a], 10, &dev), &[8, 8]);
        assert_eq!(q.dims(), [2, 4]);
        let q = to_vec(q);
        let other = to_vec(net.forward(views(2, &dev), tokens(&[a, b], 10, &dev), &[8, 8]));
        assert_eq!(q[..4], other[..4], "{fusion:?}: row 0 unchanged");
        assert_ne!(
            q[4..],
            other[4..],
            "{fusion:?}: another instruction, other values"
        );
        // Padding after the last word changes nothing.
        let longer = to_vec(net.forward(views(2, &dev), tokens(&[a, a], 14, &dev), &[8, 8]));
        for (x, y) in q.iter().zip(&longer) {
            assert!((x - y).abs() < 1e-6, "{fusion:?}: {x} vs {y}");
        }
    }
}

struct Grads<'a> {
    grads: &'a GradientsParams,
    params: usize,
    with_grad: usize,
}

impl ModuleVisitor for Grads<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.params += 1;
        if let Some(g) = self.grads.get::<D>(param.id) {
            if to_vec(g).iter().any(|v| *v != 0.0) {
                self.with_grad += 1;
            }
        }
    }
}

#[test]
fn every_parameter_gets_a_gradient() {
    for fusion in [Fusion::Concat, Fusion::GatedAttention] {
        let dev = cpu(true);
        let cfg = GoalNetConfig {
            fusion,
            ..GoalNetConfig::default()
        };
        let net = seeded(5, |d| cfg.init(d));
        let a: &[i64] = &[25, 3, 4, 2, 9, 16, 22, 14, 26];
        let q = net.forward(views(3, &dev), tokens(&[a, a, a], 10, &dev), &[9, 9, 9]);
        let loss = q.powf_scalar(2.0).sum();
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        let mut v = Grads {
            grads: &grads,
            params: 0,
            with_grad: 0,
        };
        net.visit(&mut v);
        assert!(v.params >= 20);
        assert_eq!(v.with_grad, v.params, "{fusion:?}: every parameter moves");
    }
}

#[test]
fn it_learns_which_action_each_instruction_asks_for() {
    // The same views, two instructions: action 0 pays under the first, action 3 under the
    // second. Regression on Q towards 1 for the asked action, 0 for the others.
    let dev = cpu(true);
    let mut net: GoalNet = seeded(11, |d| GoalNetConfig::default().init(d));
    let mut optim = AdamConfig::new().init();
    let a: &[i64] = &[25, 1, 2, 7, 13, 26];
    let b: &[i64] = &[25, 1, 2, 9, 14, 26];
    let toks = || tokens(&[a, b, a, b], 10, &dev);
    let target = Tensor::<2>::from_data(
        TensorData::new(
            vec![
                1.0f32, 0., 0., 0., 0., 0., 0., 1., 1., 0., 0., 0., 0., 0., 0., 1.,
            ],
            [4, 4],
        ),
        &dev,
    );
    for _ in 0..150 {
        let q = net.forward(views(4, &dev), toks(), &[6; 4]);
        let loss = (q - target.clone()).powf_scalar(2.0).mean();
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        net = optim.step(1e-3, net, grads);
    }
    let q = to_vec(net.valid().forward(
        views(4, &cpu(false)),
        tokens(&[a, b, a, b], 10, &cpu(false)),
        &[6; 4],
    ));
    let best = |row: &[f32]| {
        row.iter()
            .enumerate()
            .max_by(|x, y| x.1.total_cmp(y.1))
            .map(|(i, _)| i)
            .unwrap()
    };
    assert_eq!(best(&q[0..4]), 0, "{q:?}");
    assert_eq!(best(&q[4..8]), 3, "{q:?}");
}

/// Views where a scripted agent faces an object of a FetchAttr room, each with the sentence
/// of that object (label 1) and of another object of the same room (label 0).
fn facing_pairs(count: usize, seed: u64) -> Vec<(Vec<u8>, Vec<i64>, usize, f32)> {
    use agir_core::Env;
    use agir_grid::envs::fetch_attr::{AttributeOrder, Mission};
    use agir_grid::envs::{FetchAttr, FetchAttrConfig};
    use rand::{Rng, SeedableRng};
    // AGIR_DIAG_ROOM=small: the two-object 4 x 4 room of `higher_train`'s diagnostic.
    let cfg = match std::env::var("AGIR_DIAG_ROOM").as_deref() {
        Ok("small") => FetchAttrConfig {
            size: 6,
            objects: 2,
            max_steps: 20,
            ..FetchAttrConfig::default()
        },
        _ => FetchAttrConfig::default(),
    };
    let mut env = FetchAttr::new(cfg).unwrap();
    let image = env.observation_space().part("image").cloned().unwrap();
    let mut obs = vec![0u8; env.observation_space().len()];
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut episode = 0;
    while out.len() < count {
        env.reset(seed * 1_000_000 + episode, &mut obs);
        episode += 1;
        let objects: Vec<_> = env.objects().collect();
        let (cell, object) = objects[rng.random_range(0..objects.len())];
        let Some(plan) = env.plan_to_face(cell) else {
            continue;
        };
        if plan
            .iter()
            .any(|a| env.step(a, &mut obs).map(|s| s.done()).unwrap_or(true))
        {
            continue;
        }
        let others: Vec<_> = objects.iter().filter(|(_, o)| *o != object).collect();
        if others.is_empty() {
            continue;
        }
        let other = others[rng.random_range(0..others.len())].1;
        let mut view = Vec::with_capacity(4 * image.len());
        for _ in 0..4 {
            view.extend_from_slice(image.of(&obs));
        }
        for (o, label) in [(object, 1.0), (other, 0.0)] {
            let order = [[0, 1, 2], [2, 0, 1], [1, 2, 0]][rng.random_range(0..3)];
            let m = Mission::describe(o, rng.random_range(0..5), AttributeOrder::Shuffled, order);
            let len = m.tokens.iter().filter(|&&t| t != 0).count();
            out.push((
                view.clone(),
                m.tokens.iter().map(|&t| i64::from(t)).collect(),
                len,
                label,
            ));
        }
    }
    out
}

/// A diagnostic of the instruction path (`cargo test --workspace --test higher_network
/// grounding -- --ignored --nocapture`): regression of Q(pickup) on whether the instruction
/// names the object faced. Prints the held-out accuracy as training goes.
#[test]
#[ignore]
fn grounding_diagnostic_q_of_pickup_says_whether_the_faced_object_is_named() {
    let steps: usize = std::env::var("AGIR_DIAG_STEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000);
    let dev = cpu(true);
    let train = facing_pairs(4000, 1);
    let test = facing_pairs(500, 2);
    let mut net: GoalNet = seeded(11, |d| GoalNetConfig::default().init(d));
    // AGIR_DIAG_NET: a trained network's `q.safetensors` to measure instead of a fresh one.
    if let Ok(path) = std::env::var("AGIR_DIAG_NET") {
        agir_learn::checkpoint::load_module(&mut net, std::path::Path::new(&path)).unwrap();
    }
    // AGIR_DIAG_OPTIM: `adam` (default) or `rmsprop` (HIGhER's: alpha 0.99, eps 1e-8, each
    // gradient element clamped to [-1, 1]); AGIR_DIAG_LR: the learning rate (1e-3).
    let lr: f64 = std::env::var("AGIR_DIAG_LR")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1e-3);
    let mut optim: burn::optim::ModuleOptimizer =
        if std::env::var("AGIR_DIAG_OPTIM").as_deref() == Ok("rmsprop") {
            burn::optim::RmsPropConfig::new()
                .with_alpha(0.99)
                .with_momentum(0.0)
                .with_epsilon(1e-8)
                .with_grad_clipping(Some(
                    burn::optim::grad_clipping::GradientClippingConfig::Value(1.0),
                ))
                .init()
        } else {
            AdamConfig::new().init()
        };
    let batch = |rows: &[&(Vec<u8>, Vec<i64>, usize, f32)], dev: &Device| {
        let views: Vec<f32> = rows
            .iter()
            .flat_map(|r| {
                // [V, V, 16] -> [16, V, V]
                let v = &r.0;
                (0..16).flat_map(move |c| {
                    (0..49).map(move |i| f32::from(v[(c / 4) * 196 + i * 4 + c % 4]))
                })
            })
            .collect();
        let toks: Vec<i64> = rows.iter().flat_map(|r| r.1.clone()).collect();
        let lens: Vec<usize> = rows.iter().map(|r| r.2).collect();
        let labels: Vec<f32> = rows.iter().map(|r| r.3).collect();
        let n = rows.len();
        (
            Tensor::<4>::from_data(TensorData::new(views, [n, 16, 7, 7]), dev),
            Tensor::<2, Int>::from_data(TensorData::new(toks, [n, 10]), dev),
            lens,
            Tensor::<1>::from_data(TensorData::new(labels, [n]), dev),
        )
    };
    use rand::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
    for step in 0..=steps {
        if step % 250 == 0 {
            let rows: Vec<_> = test.iter().collect();
            let (v, t, l, y) = batch(&rows, &cpu(false));
            let q = to_vec(net.valid().forward(v, t, &l).narrow(1, 3, 1));
            let y = to_vec(y);
            let acc = q
                .iter()
                .zip(&y)
                .filter(|(q, y)| (**q > 0.5) == (**y > 0.5))
                .count() as f64
                / y.len() as f64;
            // Pairs are (named, other) on the same view: does the named one score higher?
            let pairwise =
                q.chunks_exact(2).filter(|p| p[0] > p[1]).count() as f64 / (q.len() / 2) as f64;
            println!("step {step}: held-out accuracy {acc:.3}, named above other {pairwise:.3}");
        }
        let rows: Vec<_> = (0..64)
            .map(|_| &train[rng.random_range(0..train.len())])
            .collect();
        let (v, t, l, y) = batch(&rows, &dev);
        let q = net.forward(v, t, &l).narrow(1, 3, 1).reshape([64]);
        let loss = (q - y).powf_scalar(2.0).mean();
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        net = optim.step(lr, net, grads);
    }
}
