//! Networks on burn's `flex` CPU backend: the MiniGrid convolutional encoders (DQN's and the
//! RIDE/TorchBeast torso), the actor-critic of IMPALA and PPO ([`PolicyNet`]), MLP and dueling
//! heads, and the helpers that turn environment observations into tensors.

mod attention;
mod encoder;
pub mod fused;
mod heads;
pub mod init;
mod minigrid;
mod policy;
mod recurrent;

pub use attention::{AttentionPooling, AttentionPoolingConfig};
/// Word embeddings: burn's lookup table (`[vocab, dim]`, `N(0, 1)` initialised), token ids
/// `[B, T]` to `[B, T, dim]`.
pub use burn::nn::{Embedding, EmbeddingConfig};
pub use encoder::{GridEncoder, GridEncoderConfig};
pub use heads::{DuelingHead, Mlp, MlpConfig, QHead};
pub use minigrid::{MinigridConv, MinigridConvConfig};
pub use policy::{CoreState, NetworkConfig, PolicyNet, PolicyOutput};
pub use recurrent::{
    reset_rows, GruCell, LstmCell, LstmState, RecurrentConfig, SequenceEncoder,
    SequenceEncoderConfig,
};

use burn::tensor::{Device, Tensor, TensorData};

/// The CPU device, with autodiff when `train` (learners) or without (actors, target networks).
pub fn cpu(train: bool) -> Device {
    let d = Device::flex();
    if train {
        d.autodiff()
    } else {
        d
    }
}

/// DQN's scale of MiniGrid's integer encodings (object index up to 10) into [0, 1].
pub const GRID_SCALE: f32 = 1.0 / 10.0;

/// The scale of the intrinsic rewards' embedding networks (RIDE's `MinigridStateEmbeddingNet`
/// and its RND nets divide the integer encodings by 255, which their betas were tuned with).
pub const EMBEDDING_SCALE: f32 = 1.0 / 255.0;

/// The image an image-reading network takes: a square `view x view` grid of `channels` u8
/// codes per cell (`[x][y][channel]`; MiniGrid's egocentric view is 7 x 7 x 3), read off the
/// observation space by [`GridView::of_space`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridView {
    /// Side of the view.
    pub view: usize,
    /// Codes per cell.
    pub channels: usize,
}

impl GridView {
    /// MiniGrid's egocentric view: 7 x 7 cells of (type, colour, state).
    pub const MINIGRID: GridView = GridView {
        view: 7,
        channels: 3,
    };

    /// The view of `space`, an observation of one u8 part `[V, V, C]`; `who` (an algorithm's
    /// name) says in the error which reader could not take another space.
    pub fn of_space(
        space: &agir_core::ObservationSpace,
        who: &str,
    ) -> Result<GridView, crate::TrainError> {
        match space.parts.as_slice() {
            [p] if p.dtype == agir_core::DType::U8 => match p.shape.as_slice() {
                &[v, w, channels] if v == w && v > 0 && channels > 0 => {
                    Ok(GridView { view: v, channels })
                }
                _ => Err(crate::TrainError::Env(format!(
                    "{who} reads square grid views (u8 [V, V, C]), got {space}"
                ))),
            },
            _ => Err(crate::TrainError::Env(format!(
                "{who} reads square grid views (u8 [V, V, C]) of one part, got {space}"
            ))),
        }
    }

    /// Bytes of one view.
    pub fn len(&self) -> usize {
        self.view * self.view * self.channels
    }

    /// Whether a view has no byte.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Converts a batch of stacked grid observations `[B, k, V, V, C]` (u8, `[x][y][channel]` as
/// MiniGrid encodes them, `C` = 3 there) into a `[B, C k, V, V]` float tensor: frame-major
/// channels, each value times `scale`. The floats are written once, straight into the buffer
/// the tensor owns.
pub fn grid_batch(
    obs: &[u8],
    batch: usize,
    frames: usize,
    view: usize,
    channels: usize,
    scale: f32,
    device: &Device,
) -> Tensor<4> {
    let cell = view * view;
    let frame = cell * channels;
    debug_assert_eq!(obs.len(), batch * frames * frame);
    let mut values = vec![0.0f32; obs.len()];
    for b in 0..batch {
        for f in 0..frames {
            let src = &obs[(b * frames + f) * frame..][..frame];
            let dst = &mut values[(b * frames + f) * frame..][..frame];
            // [x][y][c] -> [c][x][y]
            for (i, px) in src.chunks_exact(channels).enumerate() {
                for (c, &v) in px.iter().enumerate() {
                    dst[c * cell + i] = f32::from(v) * scale;
                }
            }
        }
    }
    let data = TensorData::new(values, [batch, frames * channels, view, view]);
    Tensor::from_data(data, device)
}

/// The values of a float tensor, as a vector.
pub fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().unwrap_or_default()
}

/// Serialises seeded initialisations: burn's `flex` backend draws every random tensor from one
/// process-wide generator, so two threads seeding and initialising at once would interleave
/// their draws. Seeds the backend with `seed` and runs `init` while holding a process-wide lock,
/// so the same seed always gives the same parameters whatever else runs.
///
/// burn initialises parameters lazily, at their first use: `init` must return them
/// initialised, so wrap what it builds in [`materialised`] (or the draws would happen later,
/// outside the lock, interleaved with other threads').
pub fn seeded<T>(seed: u64, init: impl FnOnce(&Device) -> T) -> T {
    let _guard = SEEDED
        .lock()
        .unwrap_or_else(|e: std::sync::PoisonError<_>| e.into_inner());
    let device = cpu(true);
    device.seed(seed);
    init(&device)
}

/// The process-wide lock of the backend's random generator (see [`seeded`]).
pub static SEEDED: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `module` with every parameter initialised now (burn defers a parameter's random draw to
/// its first use).
pub fn materialised<M: burn::module::Module>(module: M) -> M {
    struct Touch;
    impl burn::module::ModuleVisitor for Touch {
        fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
            let _ = param.val();
        }
        fn visit_int<const D: usize>(
            &mut self,
            param: &burn::module::Param<Tensor<D, burn::tensor::Int>>,
        ) {
            let _ = param.val();
        }
    }
    module.visit(&mut Touch);
    module
}

/// Dropout with its own random stream: the mask is drawn from `rng` (inverted scaling, each
/// unit kept with probability `1 - p`), so training is the same whatever else the process runs
/// at the same time (burn's dropout draws from the backend's one global stream). No `rng`:
/// evaluation, the identity.
pub fn seeded_dropout(x: Tensor<2>, p: f64, rng: Option<&mut rand_pcg::Pcg64Mcg>) -> Tensor<2> {
    use rand::Rng;
    let Some(rng) = rng.filter(|_| p > 0.0) else {
        return x;
    };
    let [r, c] = x.dims();
    let keep = 1.0 - p;
    let scale = (1.0 / keep) as f32;
    let mask: Vec<f32> = (0..r * c)
        .map(|_| {
            if rng.random::<f64>() < keep {
                scale
            } else {
                0.0
            }
        })
        .collect();
    let device = x.device();
    x * Tensor::<2>::from_data(TensorData::new(mask, [r, c]), &device)
}
