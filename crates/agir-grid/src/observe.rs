//! The egocentric observation, exactly as MiniGrid's `gen_obs` encodes it.

use crate::grid::{Pos, DIR_TO_VEC};
use crate::object::Object;
use crate::world::GridWorld;

/// The widest egocentric view accepted. MiniGrid sets no limit, but a view of side `V` is `V^2`
/// cells and `3 V^2` bytes, allocated per environment: a state file asking for a view of a
/// billion cells must be an error, not an out-of-memory abort.
pub const MAX_VIEW_SIZE: usize = 255;

/// Scratch space of one observation: the view's objects and visibility mask, reused between
/// steps so that observing never allocates.
#[derive(Clone, Debug, Default)]
pub struct ViewScratch {
    cells: Vec<Object>,
    mask: Vec<bool>,
}

impl GridWorld {
    /// Writes the `V x V x 3` egocentric image (indexed `[vx][vy][channel]`, MiniGrid's
    /// `obs["image"]`) into `out`, which must hold `3 V^2` bytes.
    ///
    /// View cell `(vx, vy)` shows world cell `agent + dir * (V-1-vy) + right * (vx - V/2)`; cells
    /// outside the grid are grey walls; unless walls are see-through, visibility spreads from the
    /// agent as MiniGrid's `process_vis` does; the agent's own cell shows what it carries.
    pub fn observe_into(&self, scratch: &mut ViewScratch, out: &mut [u8]) {
        let v = self.view_size;
        let n = v * v;
        scratch.cells.resize(n, Object::EMPTY);
        scratch.mask.resize(n, false);
        let (dx, dy) = DIR_TO_VEC[self.agent_dir as usize & 3];
        let (rx, ry) = (-dy, dx);
        let half = (v / 2) as i32;
        let cells = &mut scratch.cells;
        // Index of view cell (i, j) = i * v + j, the [x][y] layout of the output.
        for i in 0..v {
            let side = i as i32 - half;
            for j in 0..v {
                let ahead = (v - 1 - j) as i32;
                let p = Pos::new(
                    self.agent_pos.x + dx * ahead + rx * side,
                    self.agent_pos.y + dy * ahead + ry * side,
                );
                cells[i * v + j] = self.grid.get(p).copied().unwrap_or(Object::WALL);
            }
        }
        let mask = &mut scratch.mask;
        if self.see_through_walls {
            mask.fill(true);
        } else {
            process_vis(cells, mask, v);
        }
        let agent = (v / 2) * v + (v - 1);
        cells[agent] = self.carrying.unwrap_or(Object::EMPTY);
        for k in 0..n {
            let e = if mask[k] {
                cells[k].encode()
            } else {
                [0, 0, 0]
            };
            out[k * 3..k * 3 + 3].copy_from_slice(&e);
        }
    }
}

/// MiniGrid's `Grid.process_vis`, on a `v x v` view indexed `[i * v + j]`.
fn process_vis(cells: &[Object], mask: &mut [bool], v: usize) {
    mask.fill(false);
    mask[(v / 2) * v + (v - 1)] = true;
    let opaque = |i: usize, j: usize| !cells[i * v + j].see_behind();
    for j in (0..v).rev() {
        for i in 0..v - 1 {
            if !mask[i * v + j] || opaque(i, j) {
                continue;
            }
            mask[(i + 1) * v + j] = true;
            if j > 0 {
                mask[(i + 1) * v + j - 1] = true;
                mask[i * v + j - 1] = true;
            }
        }
        for i in (1..v).rev() {
            if !mask[i * v + j] || opaque(i, j) {
                continue;
            }
            mask[(i - 1) * v + j] = true;
            if j > 0 {
                mask[(i - 1) * v + j - 1] = true;
                mask[i * v + j - 1] = true;
            }
        }
    }
}
