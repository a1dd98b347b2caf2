use crate::{ActionSpace, Env, ObservationSpace, SpaceError, Step};

/// The observation is the last `k` observations of the inner environment, oldest first: shape
/// `[k, ...inner shape]`. At reset the first observation fills every slot (Gymnasium's
/// `FrameStackObservation` with `padding_type="reset"`).
#[derive(Clone, Debug)]
pub struct FrameStack<E: Env> {
    inner: E,
    k: usize,
    frame: usize,
    stack: Vec<E::Obs>,
}

/// The most frames a stack holds (the thesis stacks 3 or 4).
pub const MAX_FRAMES: usize = 256;

impl<E: Env> FrameStack<E> {
    /// Stacks the last `k >= 1` observations of `inner`.
    pub fn new(inner: E, k: usize) -> Result<Self, SpaceError> {
        if k == 0 || k > MAX_FRAMES {
            return Err(SpaceError::Invalid(format!(
                "a frame stack needs from 1 to {MAX_FRAMES} frames, got {k}"
            )));
        }
        let frame = inner.observation_space().len();
        Ok(FrameStack {
            inner,
            k,
            frame,
            stack: vec![E::Obs::default(); k * frame],
        })
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// The number of stacked frames.
    pub fn frames(&self) -> usize {
        self.k
    }
}

impl<E: Env> Env for FrameStack<E> {
    type Obs = E::Obs;
    type Action = E::Action;

    fn action_space(&self) -> ActionSpace {
        self.inner.action_space()
    }

    fn observation_space(&self) -> ObservationSpace {
        let inner = self.inner.observation_space();
        let mut shape = Vec::with_capacity(inner.shape.len() + 1);
        shape.push(self.k);
        shape.extend_from_slice(&inner.shape);
        let mut stacked = ObservationSpace::new(shape, inner.dtype);
        if let [part] = inner.parts.as_slice() {
            // One part stacks as itself: its name, type and categories stay.
            stacked.parts[0].name.clone_from(&part.name);
            stacked.parts[0].categories = part.categories;
        }
        stacked
    }

    fn reset(&mut self, seed: u64, obs: &mut [E::Obs]) {
        let f = self.frame;
        let last = (self.k - 1) * f;
        self.inner.reset(seed, &mut self.stack[last..]);
        for i in 0..self.k - 1 {
            self.stack.copy_within(last.., i * f);
        }
        obs.copy_from_slice(&self.stack);
    }

    fn check_action(&self, action: &E::Action) -> Result<(), SpaceError> {
        self.inner.check_action(action)
    }

    fn step(&mut self, action: &E::Action, obs: &mut [E::Obs]) -> Result<Step, SpaceError> {
        self.inner.check_action(action)?;
        let f = self.frame;
        self.stack.copy_within(f.., 0);
        let last = (self.k - 1) * f;
        let step = self.inner.step(action, &mut self.stack[last..])?;
        obs.copy_from_slice(&self.stack);
        Ok(step)
    }

    fn action_mask(&self, mask: &mut [bool]) -> bool {
        self.inner.action_mask(mask)
    }
}
