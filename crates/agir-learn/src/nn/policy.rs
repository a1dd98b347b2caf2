//! The RIDE / TorchBeast MiniGrid actor-critic (Raileanu & Rocktaschel 2020, appendix A;
//! thesis 3.5.2.1): the egocentric `7 x 7 x 3` view through three `[conv 3x3, stride 2,
//! padding 1, 32 channels, ELU]` layers, two fully connected layers of `width` (ReLU), an LSTM
//! of `width`, and linear policy (logits) and value heads.
//!
//! Differences from the papers, all for CPU speed and all configurable: `width` defaults to 128
//! (the papers: 1024), and the LSTM has one layer (RIDE's code stacks two).
//!
//! Why 128: on the 2-core development machine (shared, load ~6), IMPALA with DoWhaM on
//! MultiRoom-N7-S4 (T = 100, B = 32, one actor thread of 32 environments) ran at 3240 frames/s
//! with width 128, 1255 with 256 and 97 with 1024; one learner forward + backward on 32 x 100
//! steps took 0.47-0.94 s at 128, 0.96-1.5 s at 256 and 13-16 s at 1024
//! (`examples/impala_network_timing.rs`). The RIDE budgets are 5-30 M frames, so the paper's
//! width would take days per run here; 128 keeps a 5 M-frame run under an hour while leaving
//! the core four times wider than the 32 conv features it summarises.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::nn::{
    grid_batch, GridView, LstmCell, LstmState, MinigridConv, MinigridConvConfig, RecurrentConfig,
};

/// The shape of a [`PolicyNet`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetworkConfig {
    /// Width of the fully connected layers and of the LSTM (papers: 1024; CPU default 128).
    pub width: usize,
    /// Whether the core is an LSTM (true, the papers) or the FC output alone.
    pub lstm: bool,
    /// Factor on the integer view encodings before the convolutions: 1, the raw integers, as
    /// RIDE's `MinigridPolicyNet` (its `/ 255` is commented out) and the DoWhaM fork read them,
    /// which their coefficients were tuned with; 0.1 maps MiniGrid's object indices into [0, 1].
    pub input_scale: f32,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        NetworkConfig {
            width: 128,
            lstm: true,
            input_scale: 1.0,
        }
    }
}

impl NetworkConfig {
    /// Checks the values, saying which is wrong.
    pub fn validate(&self) -> Result<(), crate::config::ConfigError> {
        use crate::config::ConfigError;
        if self.width == 0 {
            return Err(ConfigError::new(
                "network.width must be > 0 (papers: 1024, CPU default 128)",
            ));
        }
        if !(self.input_scale.is_finite() && self.input_scale > 0.0) {
            return Err(ConfigError::new(format!(
                "network.input_scale must be > 0 (1: the raw encodings, as RIDE), got {}",
                self.input_scale
            )));
        }
        if self.width > crate::config::MAX_WIDTH {
            return Err(ConfigError::new(format!(
                "network.width = {} needs about {:.0} GiB for the network (the limit is {}; \
                 papers: 1024)",
                self.width,
                crate::config::width_gib(self.width),
                crate::config::MAX_WIDTH
            )));
        }
        Ok(())
    }

    /// A freshly initialised network for `grid` views and `actions` actions.
    pub fn init(&self, grid: GridView, actions: usize, device: &Device) -> PolicyNet {
        let conv = MinigridConvConfig {
            view: grid.view,
            channels: grid.channels,
            ..MinigridConvConfig::default()
        };
        let w = self.width;
        PolicyNet {
            conv: conv.init(device),
            fc1: LinearConfig::new(conv.output_dim(), w).init(device),
            fc2: LinearConfig::new(w, w).init(device),
            core: self
                .lstm
                .then(|| RecurrentConfig::new(w, w).init_lstm(device)),
            policy: LinearConfig::new(w, actions).init(device),
            baseline: LinearConfig::new(w, 1).init(device),
            view: grid.view,
            channels: grid.channels,
            actions,
            width: w,
            input_scale: self.input_scale,
        }
    }
}

/// What the network says about a batch of steps.
#[derive(Clone, Debug)]
pub struct PolicyOutput<const D: usize> {
    /// Action logits, `[..., actions]`.
    pub logits: Tensor<D>,
    /// State values, `[...]` (one dimension fewer than the logits, as `D - 1` is not
    /// expressible; stored as `[..., 1]`).
    pub values: Tensor<D>,
}

/// The actor-critic network.
#[derive(Module, Debug)]
pub struct PolicyNet {
    conv: MinigridConv,
    fc1: Linear,
    fc2: Linear,
    core: Option<LstmCell>,
    policy: Linear,
    baseline: Linear,
    view: usize,
    channels: usize,
    actions: usize,
    width: usize,
    input_scale: f32,
}

/// The recurrent state of a batch: an LSTM state, or nothing for a feed-forward core.
pub type CoreState = Option<LstmState>;

impl PolicyNet {
    /// The number of actions.
    pub fn actions(&self) -> usize {
        self.actions
    }

    /// The views it reads.
    pub fn grid(&self) -> GridView {
        GridView {
            view: self.view,
            channels: self.channels,
        }
    }

    /// Whether the core is recurrent.
    pub fn is_recurrent(&self) -> bool {
        self.core.is_some()
    }

    /// Size of the recurrent state per row (0 without an LSTM).
    pub fn state_size(&self) -> usize {
        if self.core.is_some() {
            self.width
        } else {
            0
        }
    }

    /// The zero state of `batch` rows on `device`.
    pub fn zero_state(&self, batch: usize, device: &Device) -> CoreState {
        self.core
            .as_ref()
            .map(|_| LstmState::zeros(batch, self.width, device))
    }

    fn torso(&self, obs: &[u8], n: usize, device: &Device) -> Tensor<2> {
        let x = self.conv.forward(grid_batch(
            obs,
            n,
            1,
            self.view,
            self.channels,
            self.input_scale,
            device,
        ));
        let x = relu(self.fc1.forward(x));
        relu(self.fc2.forward(x))
    }

    /// One step for `n` environments (actors): views `[n, V, V, 3]`, the state, and which rows
    /// start an episode (`reset[i]`: zero that row's state first). Logits `[n, A]`, values
    /// `[n, 1]` and the next state.
    pub fn step(
        &self,
        obs: &[u8],
        n: usize,
        state: CoreState,
        reset: &[bool],
        device: &Device,
    ) -> (PolicyOutput<2>, CoreState) {
        let x = self.torso(obs, n, device);
        let (h, state) = match (&self.core, state) {
            (Some(cell), Some(s)) => {
                let r: Vec<f32> = reset.iter().map(|&r| f32::from(u8::from(r))).collect();
                let s = s.reset(Tensor::from_data(TensorData::new(r, [n]), device));
                let s = cell.forward(x, s);
                (s.h.clone(), Some(s))
            }
            _ => (x, None),
        };
        (
            PolicyOutput {
                logits: self.policy.forward(h.clone()),
                values: self.baseline.forward(h),
            },
            state,
        )
    }

    /// An unroll for the learner: views of `b` environments over `t` steps, env-major
    /// (`[b, t, V, V, 3]`), the state at each environment's first step, and `reset` `[b, t]`
    /// (row-major; 1 where an episode starts at that step). Logits `[b, t, A]`, values
    /// `[b, t, 1]`.
    pub fn unroll(
        &self,
        obs: &[u8],
        b: usize,
        t: usize,
        state: CoreState,
        reset: &[bool],
        device: &Device,
    ) -> PolicyOutput<3> {
        let x = self.torso(obs, b * t, device);
        let x: Tensor<3> = x.reshape([b, t, self.width]);
        let h = match (&self.core, state) {
            (Some(cell), Some(s)) => {
                let r: Vec<f32> = reset.iter().map(|&r| f32::from(u8::from(r))).collect();
                let mask = Tensor::<2>::from_data(TensorData::new(r, [b, t]), device);
                cell.forward_sequence(x, s, Some(mask)).0
            }
            _ => x,
        };
        PolicyOutput {
            logits: self.policy.forward(h.clone()),
            values: self.baseline.forward(h),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{cpu, seeded, to_vec};

    #[test]
    fn unroll_matches_stepping_with_resets() {
        let net = seeded(5, |d| {
            NetworkConfig {
                width: 16,
                lstm: true,
                ..NetworkConfig::default()
            }
            .init(GridView::MINIGRID, 7, d)
        });
        let dev = cpu(false);
        let net = net.valid();
        let (b, t) = (2, 3);
        let obs: Vec<u8> = (0..b * t * 147).map(|i| (i % 9) as u8).collect();
        // Env 1 starts an episode at its step 1.
        let reset = [true, false, false, true, true, false];
        let out = net.unroll(&obs, b, t, net.zero_state(b, &dev), &reset, &dev);
        let unrolled = to_vec(out.logits);
        let mut state = net.zero_state(b, &dev);
        for s in 0..t {
            let mut step_obs = Vec::new();
            for e in 0..b {
                step_obs.extend_from_slice(&obs[(e * t + s) * 147..][..147]);
            }
            let r: Vec<bool> = (0..b).map(|e| reset[e * t + s]).collect();
            let (o, next) = net.step(&step_obs, b, state, &r, &dev);
            state = next;
            let l = to_vec(o.logits);
            for e in 0..b {
                for a in 0..7 {
                    let u = unrolled[(e * t + s) * 7 + a];
                    assert!((u - l[e * 7 + a]).abs() < 1e-5, "env {e} step {s}");
                }
            }
        }
    }

    #[test]
    fn the_network_reads_the_views_its_space_has() {
        use agir_core::{DType, ObservationSpace};
        let four = ObservationSpace::new(vec![5, 5, 4], DType::U8);
        let grid = GridView::of_space(&four, "IMPALA").unwrap();
        assert_eq!((grid.view, grid.channels, grid.len()), (5, 4, 100));
        let net = seeded(2, |d| NetworkConfig::default().init(grid, 3, d)).valid();
        assert_eq!(net.grid(), grid);
        let dev = cpu(false);
        let a: Vec<u8> = (0..100).map(|i| (i % 5) as u8).collect();
        let mut b = a.clone();
        b[3] = 4; // the fourth channel of cell (0, 0)
        let logits = |obs: &[u8]| {
            to_vec(
                net.step(obs, 1, net.zero_state(1, &dev), &[true], &dev)
                    .0
                    .logits,
            )
        };
        assert_eq!(logits(&a).len(), 3);
        assert_ne!(logits(&a), logits(&b), "every channel reaches the output");
        // Spaces it cannot read say what it reads.
        let fetch =
            ObservationSpace::with_parts(DType::U8, &[("image", &[7, 7, 4]), ("mission", &[10])]);
        let err = GridView::of_space(&fetch, "IMPALA")
            .unwrap_err()
            .to_string();
        assert!(err.contains("IMPALA reads square grid views"), "{err}");
        let text = ObservationSpace::new(vec![3, 64], DType::U32);
        assert!(GridView::of_space(&text, "PPO").is_err());
    }
}
