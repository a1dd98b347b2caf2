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
