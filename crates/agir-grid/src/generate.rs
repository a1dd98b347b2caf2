//! What layout generators share: MiniGrid's random helpers and object placement
//! (`MiniGridEnv._rand_*`, `place_obj`, `place_agent`), drawn from a seeded PCG stream.
//!
//! The random stream is not numpy's, so a seed gives other levels than in Python, but every
//! helper draws from the same distribution, rejection loops included, so the distribution of
//! levels is MiniGrid's.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use thiserror::Error;

use crate::grid::Pos;
use crate::object::{Color, Object, COLOR_NAMES};
use crate::world::GridWorld;

/// Why a level could not be generated.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum GenError {
    /// Rejection sampling found no free cell (MiniGrid's `RecursionError`).
    #[error("rejection sampling failed: {0}")]
    Rejection(&'static str),
    /// The generator's parameters cannot give a level.
    #[error("invalid level parameters: {0}")]
    Invalid(String),
}

/// The cap on placement tries where MiniGrid allows infinitely many: far above what any
/// non-degenerate level needs, it turns a hopeless level into an error instead of a hang.
pub const UNBOUNDED_TRIES: u32 = 1_000_000;

/// The random stream of layout generation, with MiniGrid's helpers.
#[derive(Clone, Debug)]
pub struct GenRng(Pcg64Mcg);

impl GenRng {
    /// A stream seeded with `seed`.
    pub fn new(seed: u64) -> GenRng {
        GenRng(Pcg64Mcg::seed_from_u64(seed))
    }

    /// Uniform integer in `[lo, hi)` (`lo` if the range is empty).
    #[inline]
    pub fn int(&mut self, lo: i32, hi: i32) -> i32 {
        if hi <= lo {
            lo
        } else {
            self.0.random_range(lo..hi)
        }
    }

    /// `int(0, 2) == 0`.
    #[inline]
    pub fn bool(&mut self) -> bool {
        self.int(0, 2) == 0
    }

    /// A uniform element of a non-empty slice.
    #[inline]
    pub fn elem<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.int(0, items.len() as i32) as usize]
    }

    /// A uniform colour from [`COLOR_NAMES`].
    #[inline]
    pub fn color(&mut self) -> Color {
        self.elem(&COLOR_NAMES)
    }

    /// A random permutation drawn as MiniGrid's `_rand_subset(items, len(items))`: one uniform
    /// element of the remaining ones at a time.
    pub fn permutation<T: Copy, const N: usize>(&mut self, mut items: [T; N]) -> [T; N] {
        // items[k..] holds the remaining elements in their original order.
        for k in 0..N {
            let i = k + self.int(0, (N - k) as i32) as usize;
            items[k..=i].rotate_right(1);
        }
        items
    }
}

/// A rectangle of cells to sample positions from: `top` is clamped to the grid, `size` may run
/// past its edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Area {
    /// Top-left corner.
    pub top: Pos,
    /// Width and height.
    pub size: (i32, i32),
}

impl Area {
    /// The whole grid of `world`.
    pub fn all(world: &GridWorld) -> Area {
        Area {
            top: Pos::new(0, 0),
            size: (world.grid.width() as i32, world.grid.height() as i32),
        }
    }
}

/// MiniGrid's `place_obj`: a uniform cell of `area` that is empty, not the agent's and not
/// rejected by `reject`, at most `max_tries` tries; puts `obj` there (unless `obj` is `None`, the
/// agent placement case) and returns the cell.
pub fn place_obj(
    world: &mut GridWorld,
    rng: &mut GenRng,
    obj: Option<Object>,
    area: Area,
    reject: &dyn Fn(&GridWorld, Pos) -> bool,
    max_tries: u32,
) -> Result<Pos, GenError> {
    let (w, h) = (world.grid.width() as i32, world.grid.height() as i32);
    let top = Pos::new(area.top.x.max(0), area.top.y.max(0));
    let (x_hi, y_hi) = ((top.x + area.size.0).min(w), (top.y + area.size.1).min(h));
    if top.x >= x_hi || top.y >= y_hi {
        return Err(GenError::Rejection(
            "the placement area lies outside the grid",
        ));
    }
    let mut tries = 0u32;
    loop {
        // MiniGrid raises only once `num_tries > max_tries`, so it makes max_tries + 1 tries.
        if tries > max_tries {
            return Err(GenError::Rejection("no free cell found in place_obj"));
        }
        tries += 1;
        let pos = Pos::new(rng.int(top.x, x_hi), rng.int(top.y, y_hi));
        if !world.grid.is_empty_at(pos) || pos == world.agent_pos || reject(world, pos) {
            continue;
        }
        if let Some(o) = obj {
            world.grid.set(pos, o);
        }
        return Ok(pos);
    }
}

/// No rejection beyond occupancy.
pub fn accept_all(_: &GridWorld, _: Pos) -> bool {
    false
}

/// MiniGrid's `place_agent`: a random free cell of `area`, then a random direction.
pub fn place_agent(
    world: &mut GridWorld,
    rng: &mut GenRng,
    area: Area,
    rand_dir: bool,
    max_tries: u32,
) -> Result<Pos, GenError> {
    world.agent_pos = Pos::NONE;
    let pos = place_obj(world, rng, None, area, &accept_all, max_tries)?;
    world.agent_pos = pos;
    if rand_dir {
        world.agent_dir = rng.int(0, 4) as u8;
    }
    Ok(pos)
}
