//! Pictures of grid worlds: PNG frames, animated GIFs, terminal drawings.
//!
//! - [`render_world`] draws the full grid as an RGB [`Frame`] that looks like MiniGrid's
//!   `render_mode="rgb_array"` picture (same palette, same shapes, the agent's view lightened);
//! - [`write_png`] and [`write_gif`] save frames (atomically: a temporary file in the same
//!   directory, renamed over the target);
//! - [`terminal_lines`] and [`terminal_lines_coloured`] draw the grid as text.
//!
//! Shapes are drawn by a small rasterizer: every pixel of a tile averages
//! `SUPERSAMPLE x SUPERSAMPLE` point-in-shape tests, which anti-aliases the edges.

use std::collections::HashMap;
use std::ffi::OsString;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::grid::{Pos, DIR_TO_VEC};
use crate::object::{Color, DoorState, Kind, Object};
use crate::observe::ViewScratch;
use crate::world::GridWorld;

/// Sub-pixels per pixel side used to anti-alias shapes.
const SUPERSAMPLE: usize = 3;
/// The grey of grid lines and walls.
const GREY: [u8; 3] = [100, 100, 100];
/// Black.
const BLACK: [u8; 3] = [0, 0, 0];
/// The agent's red.
const AGENT_RED: [u8; 3] = [255, 0, 0];
/// Lava's orange.
const LAVA_ORANGE: [u8; 3] = [255, 128, 0];
/// Thickness of the grid lines drawn along the top and left edges of every tile, in tiles.
const GRID_LINE: f32 = 0.031;
/// How far highlighted (visible) cells are blended towards white.
const HIGHLIGHT: f32 = 0.30;

/// An RGB image, 8 bits per channel, row-major: pixel `(x, y)` is `rgb[3 * (y * width + x)..][..3]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Frame {
    /// Columns of pixels.
    pub width: usize,
    /// Rows of pixels.
    pub height: usize,
    /// `3 * width * height` bytes: red, green, blue of each pixel, row after row.
    pub rgb: Vec<u8>,
}

impl Frame {
    /// A black `width x height` frame.
    pub fn new(width: usize, height: usize) -> Frame {
        Frame {
            width,
            height,
            rgb: vec![0; 3 * width * height],
        }
    }

    /// The colour of pixel `(x, y)`; panics outside the frame.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside the frame"
        );
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

// ---------------------------------------------------------------------------------------------
// Rasterizer

/// A shape in tile coordinates: `(0, 0)` is the tile's top-left corner, `(1, 1)` its bottom-right.
#[derive(Clone, Copy, Debug)]
enum Shape {
    /// The axis-aligned rectangle `x0 <= x <= x1, y0 <= y <= y1`.
    Rect { x0: f32, x1: f32, y0: f32, y1: f32 },
    /// The disc of centre `(cx, cy)` and radius `r`.
    Circle { cx: f32, cy: f32, r: f32 },
    /// The points within `r` of the segment from `a` to `b`.
    Line {
        a: (f32, f32),
        b: (f32, f32),
        r: f32,
    },
    /// The triangle of the three vertices.
    Triangle([(f32, f32); 3]),
}

impl Shape {
    const fn rect(x0: f32, x1: f32, y0: f32, y1: f32) -> Shape {
        Shape::Rect { x0, x1, y0, y1 }
    }

    const fn circle(cx: f32, cy: f32, r: f32) -> Shape {
        Shape::Circle { cx, cy, r }
    }

    /// Whether the point `(x, y)` lies in the shape.
    fn contains(&self, x: f32, y: f32) -> bool {
        match *self {
            Shape::Rect { x0, x1, y0, y1 } => x >= x0 && x <= x1 && y >= y0 && y <= y1,
            Shape::Circle { cx, cy, r } => (x - cx).powi(2) + (y - cy).powi(2) <= r * r,
            Shape::Line { a, b, r } => {
                let (vx, vy) = (b.0 - a.0, b.1 - a.1);
                let len2 = vx * vx + vy * vy;
                let t = if len2 > 0.0 {
                    (((x - a.0) * vx + (y - a.1) * vy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (px, py) = (a.0 + t * vx, a.1 + t * vy);
                (x - px).powi(2) + (y - py).powi(2) <= r * r
            }
            Shape::Triangle([p, q, s]) => {
                // Same side of all three edges (either orientation).
                let cross = |u: (f32, f32), v: (f32, f32)| {
                    (v.0 - u.0) * (y - u.1) - (v.1 - u.1) * (x - u.0)
                };
                let (d1, d2, d3) = (cross(p, q), cross(q, s), cross(s, p));
                let neg = d1 < 0.0 || d2 < 0.0 || d3 < 0.0;
                let pos = d1 > 0.0 || d2 > 0.0 || d3 > 0.0;
                !(neg && pos)
            }
        }
    }

    /// A bounding box `(x0, x1, y0, y1)` of the shape.
    fn bounds(&self) -> (f32, f32, f32, f32) {
        match *self {
            Shape::Rect { x0, x1, y0, y1 } => (x0, x1, y0, y1),
            Shape::Circle { cx, cy, r } => (cx - r, cx + r, cy - r, cy + r),
            Shape::Line { a, b, r } => (
                a.0.min(b.0) - r,
                a.0.max(b.0) + r,
                a.1.min(b.1) - r,
                a.1.max(b.1) + r,
            ),
            Shape::Triangle(v) => {
                let xs = v.map(|p| p.0);
                let ys = v.map(|p| p.1);
                (
                    xs.iter().copied().fold(f32::INFINITY, f32::min),
                    xs.iter().copied().fold(f32::NEG_INFINITY, f32::max),
                    ys.iter().copied().fold(f32::INFINITY, f32::min),
                    ys.iter().copied().fold(f32::NEG_INFINITY, f32::max),
                )
            }
        }
    }
}

/// One tile being painted, at `SUPERSAMPLE` times its pixel resolution.
struct TileCanvas {
    /// Sub-pixels per side.
    side: usize,
    /// Sub-pixel colours, row-major.
    sub: Vec<[u8; 3]>,
}

impl TileCanvas {
    fn new(tile: usize) -> TileCanvas {
        let side = tile * SUPERSAMPLE;
        TileCanvas {
            side,
            sub: vec![BLACK; side * side],
        }
    }

    /// Paints the sub-pixels whose centres lie in `shape` with `colour`.
    fn fill(&mut self, shape: Shape, colour: [u8; 3]) {
        let n = self.side;
        if n == 0 {
            return;
        }
        let s = n as f32;
        let (x0, x1, y0, y1) = shape.bounds();
        // Sub-pixel i has its centre at (i + 0.5) / s.
        let range = |lo: f32, hi: f32| {
            let a = ((lo * s - 0.5).floor().max(0.0) as usize).min(n);
            let b = ((hi * s - 0.5).ceil().max(-1.0) + 1.0).clamp(0.0, s) as usize;
            a..b.max(a)
        };
        for j in range(y0, y1) {
            let y = (j as f32 + 0.5) / s;
            for i in range(x0, x1) {
                let x = (i as f32 + 0.5) / s;
                if shape.contains(x, y) {
                    self.sub[j * n + i] = colour;
                }
            }
        }
    }

    /// The `tile x tile` RGB pixels: each the rounded mean of its sub-pixels, then blended
    /// towards white when `highlight`.
    fn finish(&self, tile: usize, highlight: bool) -> Vec<u8> {
        let mut out = Vec::with_capacity(3 * tile * tile);
        let area = (SUPERSAMPLE * SUPERSAMPLE) as u32;
        for py in 0..tile {
            for px in 0..tile {
                let mut sum = [0u32; 3];
                for sy in 0..SUPERSAMPLE {
                    let row = (py * SUPERSAMPLE + sy) * self.side;
                    for sx in 0..SUPERSAMPLE {
                        let c = self.sub[row + px * SUPERSAMPLE + sx];
                        for k in 0..3 {
                            sum[k] += u32::from(c[k]);
                        }
                    }
                }
                for s in sum {
                    let mut v = (s + area / 2) / area;
                    if highlight {
                        v = (v as f32 + (255.0 - v as f32) * HIGHLIGHT).round() as u32;
                    }
                    out.push(v.min(255) as u8);
                }
            }
        }
        out
    }
}

/// `c` scaled by `f` (0..=1).
fn scale(c: [u8; 3], f: f32) -> [u8; 3] {
    c.map(|v| (f32::from(v) * f) as u8)
}

/// Paints an object over the tile.
fn draw_object(canvas: &mut TileCanvas, obj: &Object) {
    let c = obj.color.rgb();
    match obj.kind {
        Kind::Empty | Kind::Unseen | Kind::Agent => {}
        Kind::Wall => canvas.fill(Shape::rect(0.0, 1.0, 0.0, 1.0), c),
        Kind::Floor => canvas.fill(
            Shape::rect(GRID_LINE, 1.0, GRID_LINE, 1.0),
            c.map(|v| v / 2),
        ),
        Kind::Goal => canvas.fill(Shape::rect(0.0, 1.0, 0.0, 1.0), c),
        Kind::Lava => {
            canvas.fill(Shape::rect(0.0, 1.0, 0.0, 1.0), LAVA_ORANGE);
            // Three zigzag waves across the tile.
            for i in 0..3 {
                let top = 0.3 + 0.2 * i as f32;
                let bottom = top + 0.1;
                let xs = [0.1, 0.3, 0.5, 0.7, 0.9];
                for k in 0..4 {
                    let ya = if k % 2 == 0 { top } else { bottom };
                    let yb = if k % 2 == 0 { bottom } else { top };
                    canvas.fill(
                        Shape::Line {
                            a: (xs[k], ya),
                            b: (xs[k + 1], yb),
                            r: 0.03,
                        },
                        BLACK,
                    );
                }
            }
        }
        Kind::Door => match obj.state {
            DoorState::Open => {
                // Swung open: seen edge-on along the right side, as an outlined strip.
                canvas.fill(Shape::rect(0.88, 1.0, 0.0, 1.0), c);
                canvas.fill(Shape::rect(0.92, 0.96, 0.04, 0.96), BLACK);
            }
            DoorState::Closed => {
                canvas.fill(Shape::rect(0.0, 1.0, 0.0, 1.0), c);
                canvas.fill(Shape::rect(0.04, 0.96, 0.04, 0.96), BLACK);
                canvas.fill(Shape::rect(0.08, 0.92, 0.08, 0.92), c);
                canvas.fill(Shape::rect(0.12, 0.88, 0.12, 0.88), BLACK);
                canvas.fill(Shape::circle(0.75, 0.5, 0.08), c);
            }
            DoorState::Locked => {
                canvas.fill(Shape::rect(0.0, 1.0, 0.0, 1.0), c);
                canvas.fill(Shape::rect(0.06, 0.94, 0.06, 0.94), scale(c, 0.45));
                // The key slot.
                canvas.fill(Shape::rect(0.52, 0.75, 0.50, 0.56), c);
            }
        },
        Kind::Key => {
            // Shaft, two teeth, then the ring of the head with its hole.
            canvas.fill(Shape::rect(0.50, 0.63, 0.31, 0.88), c);
            canvas.fill(Shape::rect(0.38, 0.50, 0.59, 0.66), c);
            canvas.fill(Shape::rect(0.38, 0.50, 0.81, 0.88), c);
            canvas.fill(Shape::circle(0.56, 0.28, 0.19), c);
            canvas.fill(Shape::circle(0.56, 0.28, 0.064), BLACK);
        }
        Kind::Ball => canvas.fill(Shape::circle(0.5, 0.5, 0.31), c),
        Kind::Box => {
            canvas.fill(Shape::rect(0.12, 0.88, 0.12, 0.88), c);
            canvas.fill(Shape::rect(0.18, 0.82, 0.18, 0.82), BLACK);
            canvas.fill(Shape::rect(0.16, 0.84, 0.47, 0.53), c);
        }
    }
}

/// The agent's triangle pointing in direction `dir` (0 right, 1 down, 2 left, 3 up).
fn agent_triangle(dir: u8) -> Shape {
    let mut v = [(0.12, 0.19), (0.87, 0.50), (0.12, 0.81)];
    // A quarter turn clockwise on screen (y down) per direction step, about the centre.
    for _ in 0..(dir & 3) {
        v = v.map(|(x, y)| (0.5 - (y - 0.5), 0.5 + (x - 0.5)));
    }
    Shape::Triangle(v)
}

/// The pixels of one tile: grid lines, the object, the agent when `agent_dir` is given.
fn render_tile(obj: &Object, agent_dir: Option<u8>, highlight: bool, tile: usize) -> Vec<u8> {
    let mut canvas = TileCanvas::new(tile);
    canvas.fill(Shape::rect(0.0, GRID_LINE, 0.0, 1.0), GREY);
    canvas.fill(Shape::rect(0.0, 1.0, 0.0, GRID_LINE), GREY);
    draw_object(&mut canvas, obj);
    if let Some(dir) = agent_dir {
        canvas.fill(agent_triangle(dir), AGENT_RED);
    }
    canvas.finish(tile, highlight)
}

/// Which grid cells (row-major) the agent sees: the cells of its view square whose observation
/// is not "unseen".
fn visible_cells(world: &GridWorld) -> Vec<bool> {
    let grid = &world.grid;
    let mut seen = vec![false; grid.width() * grid.height()];
    let v = world.view_size;
    if v == 0 || !grid.contains(world.agent_pos) {
        return seen;
    }
    let mut obs = vec![0u8; 3 * v * v];
    world.observe_into(&mut ViewScratch::default(), &mut obs);
    let (dx, dy) = DIR_TO_VEC[world.agent_dir as usize & 3];
    let (rx, ry) = (-dy, dx);
    let half = (v / 2) as i32;
    for vx in 0..v {
        for vy in 0..v {
            let k = 3 * (vx * v + vy);
            if obs[k..k + 3] == [0, 0, 0] {
                continue;
            }
            let ahead = (v - 1 - vy) as i32;
            let side = vx as i32 - half;
            let p = Pos::new(
                world.agent_pos.x + dx * ahead + rx * side,
                world.agent_pos.y + dy * ahead + ry * side,
            );
            if grid.contains(p) {
                seen[p.y as usize * grid.width() + p.x as usize] = true;
            }
        }
    }
    seen
}

/// A picture of the whole grid, `tile x tile` pixels per cell, in MiniGrid's style.
///
/// Black background with thin grey grid lines; walls filled grey; floors at half their colour;
/// doors open (an outlined strip on the right edge), closed (a framed panel with a handle) or
/// locked (a dark panel with a key slot); keys, balls (discs), boxes (outlined squares with a
/// bar), the green goal, orange lava with three black waves, and the agent as a red triangle
/// pointing in its direction. With `highlight_view`, the cells the agent currently sees (its
/// egocentric view, with walls hiding what is behind them unless `see_through_walls`) are
/// blended 30% towards white. What the agent carries is not drawn.
///
/// The frame is `tile * grid.width()` by `tile * grid.height()` pixels.
pub fn render_world(world: &GridWorld, tile: usize, highlight_view: bool) -> Frame {
    let (w, h) = (world.grid.width(), world.grid.height());
    let seen = if highlight_view {
        visible_cells(world)
    } else {
        vec![false; w * h]
    };
    render_cells(world, tile, &seen)
}

/// A picture of what the agent sees, as MiniGrid's `get_frame(agent_pov=True)` draws it: the
/// `V x V` view with the agent at the bottom centre facing up, the cells it cannot see left
/// black and the ones it sees highlighted. `tile` pixels per cell; the frame is `V * tile`
/// pixels square.
pub fn render_pov(world: &GridWorld, tile: usize) -> Frame {
    let v = world.view_size;
    let mut obs = vec![0u8; v * v * 3];
    world.observe_into(&mut ViewScratch::default(), &mut obs);
    let mut view = GridWorld::new(v, v);
    let mut seen = vec![false; v * v];
    for x in 0..v {
        for y in 0..v {
            let i = 3 * (x * v + y);
            let code = [obs[i], obs[i + 1], obs[i + 2]];
            // Type 0 is `unseen`: MiniGrid leaves those cells empty and unlit.
            if code[0] != 0 {
                seen[y * v + x] = true;
                if let Ok(obj) = Object::decode(code) {
                    view.grid.set(Pos::new(x as i32, y as i32), obj);
                }
            }
        }
    }
    view.agent_pos = Pos::new((v / 2) as i32, (v - 1) as i32);
    view.agent_dir = 3;
    render_cells(&view, tile, &seen)
}

/// Draws `world` with the cells where `seen` (row-major, `y * width + x`) is true highlighted.
fn render_cells(world: &GridWorld, tile: usize, seen: &[bool]) -> Frame {
    let grid = &world.grid;
    let (w, h) = (grid.width(), grid.height());
    let mut frame = Frame::new(w * tile, h * tile);
    // Tiles repeat a lot (walls, empty cells): draw each distinct one once.
    let mut cache: HashMap<([u8; 3], Option<u8>, bool), Vec<u8>> = HashMap::new();
    for y in 0..h {
        for x in 0..w {
            let p = Pos::new(x as i32, y as i32);
            let obj = grid.get(p).copied().unwrap_or(Object::EMPTY);
            let agent = (p == world.agent_pos).then_some(world.agent_dir & 3);
            let lit = seen[y * w + x];
            let pixels = cache
                .entry((obj.encode(), agent, lit))
                .or_insert_with(|| render_tile(&obj, agent, lit, tile));
            for row in 0..tile {
                let dst = 3 * ((y * tile + row) * frame.width + x * tile);
                frame.rgb[dst..dst + 3 * tile]
                    .copy_from_slice(&pixels[3 * row * tile..3 * (row + 1) * tile]);
            }
        }
    }
    frame
}

/// A FetchAttr object's colour at its shade: very light and light blended towards white,
/// neutral as the colour, dark and very dark darkened.
fn shaded(colour: [u8; 3], shade: u8) -> [u8; 3] {
    let towards_white = |f: f32| colour.map(|v| (f32::from(v) + (255.0 - f32::from(v)) * f) as u8);
    match shade {
        0 => towards_white(0.55),
        1 => towards_white(0.28),
        2 => colour,
        3 => scale(colour, 0.62),
        _ => scale(colour, 0.36),
    }
}

/// Paints a FetchAttr key or ball over the tile: its size is the glyph's size (tiny 45 % of
/// the full glyph ... giant 100 %), its shade the colour's brightness.
fn draw_fetch_object(canvas: &mut TileCanvas, o: &crate::envs::fetch_attr::FetchObject) {
    use crate::envs::fetch_attr::FetchKind;
    let rgb = Color::from_index(o.colour).map_or(GREY, Color::rgb);
    let c = shaded(rgb, o.shade);
    let k = [0.45, 0.6, 0.74, 0.87, 1.0][(o.size as usize).min(4)];
    let at = |v: f32| 0.5 + (v - 0.5) * k;
    let rect = |x0: f32, x1: f32, y0: f32, y1: f32| Shape::rect(at(x0), at(x1), at(y0), at(y1));
    let circle = |cx: f32, cy: f32, r: f32| Shape::circle(at(cx), at(cy), r * k);
    match o.kind {
        FetchKind::Key => {
            canvas.fill(rect(0.50, 0.63, 0.31, 0.88), c);
            canvas.fill(rect(0.38, 0.50, 0.59, 0.66), c);
            canvas.fill(rect(0.38, 0.50, 0.81, 0.88), c);
            canvas.fill(circle(0.56, 0.28, 0.19), c);
            canvas.fill(circle(0.56, 0.28, 0.064), BLACK);
        }
        FetchKind::Ball => canvas.fill(circle(0.5, 0.5, 0.40), c),
    }
}

/// Draws a FetchAttr room as [`render_world`] draws a grid world: grey border walls, each
/// object with its size as the glyph's size and its shade as its brightness (both invisible in
/// MiniGrid's renderer), the agent as a red triangle, and its 7 x 7 view highlighted (the view
/// is see-through). `tile` pixels per cell.
pub fn render_fetch_attr(env: &crate::envs::FetchAttr, tile: usize) -> Frame {
    use crate::envs::fetch_attr::VIEW;
    let size = env.config().size;
    let mut frame = Frame::new(size * tile, size * tile);
    let objects: HashMap<Pos, crate::envs::fetch_attr::FetchObject> = env.objects().collect();
    let (agent, dir) = env.agent();
    let (dx, dy) = DIR_TO_VEC[dir as usize & 3];
    let (rx, ry) = (-dy, dx);
    let half = (VIEW / 2) as i32;
    let mut lit = vec![false; size * size];
    for i in 0..VIEW as i32 {
        for j in 0..VIEW as i32 {
            let ahead = VIEW as i32 - 1 - j;
            let p = Pos::new(
                agent.x + dx * ahead + rx * (i - half),
                agent.y + dy * ahead + ry * (i - half),
            );
            if p.x >= 0 && p.y >= 0 && (p.x as usize) < size && (p.y as usize) < size {
                lit[p.y as usize * size + p.x as usize] = true;
            }
        }
    }
    for y in 0..size {
        for x in 0..size {
            let p = Pos::new(x as i32, y as i32);
            let mut canvas = TileCanvas::new(tile);
            canvas.fill(Shape::rect(0.0, GRID_LINE, 0.0, 1.0), GREY);
            canvas.fill(Shape::rect(0.0, 1.0, 0.0, GRID_LINE), GREY);
            let wall = x == 0 || y == 0 || x == size - 1 || y == size - 1;
            if wall {
                draw_object(&mut canvas, &Object::WALL);
            } else if let Some(o) = objects.get(&p) {
                draw_fetch_object(&mut canvas, o);
            }
            if p == agent {
                canvas.fill(agent_triangle(dir), AGENT_RED);
            }
            let pixels = canvas.finish(tile, lit[y * size + x]);
            for row in 0..tile {
                let dst = 3 * ((y * tile + row) * frame.width + x * tile);
                frame.rgb[dst..dst + 3 * tile]
                    .copy_from_slice(&pixels[3 * row * tile..3 * (row + 1) * tile]);
            }
        }
    }
    frame
}

// ---------------------------------------------------------------------------------------------
// Files

/// Distinguishes the temporary files of concurrent writes from one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `path` atomically: `write` fills a temporary file in the same directory, which is
/// flushed, synced and renamed over `path`; on failure the temporary file is removed.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} has no file name", path.display()),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp_name = OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(
        ".{}.{}.tmp",
        std::process::id(),
        TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = dir.join(tmp_name);
    let result = (|| {
        let file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// An `InvalidInput` error.
fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Checks that the frame's buffer matches its size and that the size is not empty.
fn check_frame(frame: &Frame) -> io::Result<()> {
    if frame.width == 0 || frame.height == 0 {
        return Err(invalid(format!(
            "cannot encode an empty {}x{} frame",
            frame.width, frame.height
        )));
    }
    if frame.rgb.len() != 3 * frame.width * frame.height {
        return Err(invalid(format!(
            "frame of {}x{} pixels holds {} bytes instead of {}",
            frame.width,
            frame.height,
            frame.rgb.len(),
            3 * frame.width * frame.height
        )));
    }
    Ok(())
}

/// Saves `frame` as an 8-bit RGB PNG at `path`, atomically (a temporary file in the same
/// directory is renamed over `path`).
pub fn write_png(frame: &Frame, path: &Path) -> io::Result<()> {
    check_frame(frame)?;
    let (w, h) = match (u32::try_from(frame.width), u32::try_from(frame.height)) {
        (Ok(w), Ok(h)) => (w, h),
        _ => return Err(invalid("frame too large for a PNG".into())),
    };
    write_atomically(path, |out| {
        let mut encoder = png::Encoder::new(out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&frame.rgb)?;
        writer.finish()?;
        Ok(())
    })
}

/// A gif encoding error as an I/O error.
fn gif_error(e: gif::EncodingError) -> io::Error {
    match e {
        gif::EncodingError::Io(e) => e,
        other => io::Error::new(io::ErrorKind::InvalidData, other.to_string()),
    }
}

/// Saves `frames` as an animated GIF at `path` that loops forever, showing each frame for
/// `delay_cs` hundredths of a second, atomically (a temporary file in the same directory is
/// renamed over `path`).
///
/// Each frame gets its own palette: exact when it has at most 256 colours, quantised with
/// NeuQuant otherwise. The frames must be non-empty, all of the same size, at most 65535 pixels
/// on a side.
pub fn write_gif(frames: &[Frame], delay_cs: u16, path: &Path) -> io::Result<()> {
    let first = frames
        .first()
        .ok_or_else(|| invalid("cannot write a GIF without frames".into()))?;
    for (i, f) in frames.iter().enumerate() {
        check_frame(f)?;
        if (f.width, f.height) != (first.width, first.height) {
            return Err(invalid(format!(
                "frame {i} is {}x{}, frame 0 is {}x{}",
                f.width, f.height, first.width, first.height
            )));
        }
    }
    let (w, h) = match (u16::try_from(first.width), u16::try_from(first.height)) {
        (Ok(w), Ok(h)) => (w, h),
        _ => return Err(invalid("frames too large for a GIF".into())),
    };
    write_atomically(path, |out| {
        let mut encoder = gif::Encoder::new(out, w, h, &[]).map_err(gif_error)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(gif_error)?;
        for f in frames {
            let mut g = gif::Frame::from_rgb_speed(w, h, &f.rgb, 10);
            g.delay = delay_cs;
            encoder.write_frame(&g).map_err(gif_error)?;
        }
        encoder.into_inner()?.flush()
    })
}

// ---------------------------------------------------------------------------------------------
// Terminal

/// The two characters of a cell (without the agent).
fn cell_text(obj: &Object) -> [char; 2] {
    match obj.kind {
        Kind::Empty | Kind::Unseen | Kind::Agent => [' ', ' '],
        Kind::Wall => ['█', '█'],
        Kind::Floor => ['░', '░'],
        Kind::Door => match obj.state {
            DoorState::Open => ['/', ' '],
            DoorState::Closed => ['D', ' '],
            DoorState::Locked => ['L', ' '],
        },
        Kind::Key => ['K', ' '],
        Kind::Ball => ['o', ' '],
        Kind::Box => ['B', ' '],
        Kind::Goal => ['G', ' '],
        Kind::Lava => ['~', '~'],
    }
}

/// The ANSI SGR parameters of a colour (bright variants, readable on dark backgrounds).
fn ansi(color: Color) -> &'static str {
    match color {
        Color::Red => "91",
        Color::Green => "92",
        Color::Blue => "94",
        Color::Purple => "95",
        Color::Yellow => "93",
        Color::Grey => "90",
    }
}

/// The text rows of the grid, with ANSI colours when `colour`.
fn lines(world: &GridWorld, colour: bool) -> Vec<String> {
    let grid = &world.grid;
    (0..grid.height())
        .map(|y| {
            let mut line = String::new();
            for x in 0..grid.width() {
                let p = Pos::new(x as i32, y as i32);
                let obj = grid.get(p).copied().unwrap_or(Object::EMPTY);
                let mut text = cell_text(&obj);
                let mut sgr = match obj.kind {
                    Kind::Empty | Kind::Unseen | Kind::Agent => None,
                    Kind::Lava => Some("38;5;208"),
                    _ => Some(ansi(obj.color)),
                };
                if p == world.agent_pos {
                    let arrow = ['>', 'v', '<', '^'][world.agent_dir as usize & 3];
                    text = [arrow, text[0]];
                    sgr = Some("1;91");
                }
                match sgr {
                    Some(code) if colour => {
                        line.push_str("\x1b[");
                        line.push_str(code);
                        line.push('m');
                        line.extend(text);
                        line.push_str("\x1b[0m");
                    }
                    _ => line.extend(text),
                }
            }
            line
        })
        .collect()
}

/// The grid as text, one string per row, two characters per cell, without escape codes.
///
/// Legend:
///
/// | text | cell |
/// |------|------|
/// | `  ` | empty |
/// | `██` | wall |
/// | `░░` | floor |
/// | `D ` | closed door |
/// | `L ` | locked door |
/// | `/ ` | open door |
/// | `K ` | key |
/// | `o ` | ball |
/// | `B ` | box |
/// | `G ` | goal |
/// | `~~` | lava |
/// | `>`, `v`, `<`, `^` | the agent facing right, down, left, up, followed by the first character of the cell it stands on (`> ` on an empty cell, `>/` in an open door) |
///
/// Colours are not shown; see [`terminal_lines_coloured`]. What the agent carries is not shown.
pub fn terminal_lines(world: &GridWorld) -> Vec<String> {
    lines(world, false)
}

/// The grid as text with ANSI colour escapes: the drawing of [`terminal_lines`] (same legend),
/// each non-empty cell in its object's colour (16-colour bright codes; lava in 256-colour
/// orange; the agent in bold red), each coloured cell followed by a reset (`ESC[0m`).
pub fn terminal_lines_coloured(world: &GridWorld) -> Vec<String> {
    lines(world, true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use agir_core::Env;

    fn doorkey() -> GridWorld {
        let mut env = crate::envs::registry::make("MiniGrid-DoorKey-8x8-v0").unwrap();
        let mut obs = vec![0u8; 7 * 7 * 3];
        env.reset(0, &mut obs);
        env.world().clone()
    }

    fn find(world: &GridWorld, kind: Kind) -> Pos {
        let g = &world.grid;
        (0..g.height() as i32)
            .flat_map(|y| (0..g.width() as i32).map(move |x| Pos::new(x, y)))
            .find(|&p| g.get(p).unwrap().kind == kind)
            .unwrap_or_else(|| panic!("no {} in the grid", kind.name()))
    }

    fn centre(frame: &Frame, p: Pos, tile: usize) -> [u8; 3] {
        frame.pixel(
            p.x as usize * tile + tile / 2,
            p.y as usize * tile + tile / 2,
        )
    }

    #[test]
    fn the_point_of_view_shows_the_view_with_the_agent_at_the_bottom_facing_up() {
        let world = doorkey();
        let tile = 8;
        let pov = render_pov(&world, tile);
        assert_eq!((pov.width, pov.height), (7 * tile, 7 * tile));
        // The agent, drawn at the bottom centre (a seen, so highlighted, cell), is MiniGrid's
        // red triangle pointing up: red near the top of its tile's middle column, not at the
        // tile's bottom corners.
        let red = |p: [u8; 3]| p[0] > 150 && p[1] < 100 && p[2] < 100;
        let (ax, ay) = (3 * tile, 6 * tile);
        assert!(red(pov.pixel(ax + tile / 2, ay + tile / 3)));
        assert!(!red(pov.pixel(ax + 1, ay + tile - 2)));
        // Every cell the observation says is unseen is black; seen cells are lit.
        let mut obs = vec![0u8; 7 * 7 * 3];
        world.observe_into(&mut ViewScratch::default(), &mut obs);
        for x in 0..7 {
            for y in 0..7 {
                let px = pov.pixel(x * tile + tile / 2, y * tile + tile / 2);
                if obs[3 * (x * 7 + y)] == 0 {
                    assert_eq!(px, [0, 0, 0], "unseen cell ({x}, {y})");
                } else if obs[3 * (x * 7 + y)] == 1 && (x, y) != (3, 6) {
                    assert!(px.iter().all(|&c| c > 0), "seen empty cell ({x}, {y}) lit");
                }
            }
        }
    }

    /// A fresh directory for a test's files.
    fn temp_dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("agir-render-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn render_dimensions() {
        let w = doorkey();
        let f = render_world(&w, 16, true);
        assert_eq!(f.width, 8 * 16);
        assert_eq!(f.height, 8 * 16);
        assert_eq!(f.rgb.len(), 3 * f.width * f.height);
    }

    #[test]
    fn render_wall_goal_agent() {
        let w = doorkey();
        let tile = 32;
        let f = render_world(&w, tile, false);
        assert_eq!(centre(&f, Pos::new(0, 0), tile), [100, 100, 100]);
        assert_eq!(centre(&f, find(&w, Kind::Goal), tile), [0, 255, 0]);
        let a = w.agent_pos;
        let red = (0..tile)
            .flat_map(|y| (0..tile).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let c = f.pixel(a.x as usize * tile + x, a.y as usize * tile + y);
                c[0] > 200 && c[1] < 50 && c[2] < 50
            })
            .count();
        assert!(
            red > tile * tile / 8,
            "only {red} red pixels in the agent tile"
        );
        // The key's shaft is drawn in its colour.
        let key = find(&w, Kind::Key);
        let colour = w.grid.get(key).unwrap().color.rgb();
        assert_eq!(centre(&f, key, tile), colour);
    }

    #[test]
    fn agent_points_its_way() {
        let mut w = doorkey();
        let tile = 30;
        let a = w.agent_pos;
        for dir in 0..4u8 {
            w.agent_dir = dir;
            let f = render_world(&w, tile, false);
            let (dx, dy) = DIR_TO_VEC[dir as usize];
            // The tip is red, the opposite edge's middle is not.
            let at = |t: f32| {
                let x = a.x as usize * tile + (tile as f32 * (0.5 + t * dx as f32)) as usize;
                let y = a.y as usize * tile + (tile as f32 * (0.5 + t * dy as f32)) as usize;
                f.pixel(x, y)
            };
            assert_eq!(at(0.15), [255, 0, 0], "dir {dir}");
            assert_ne!(at(-0.45), [255, 0, 0], "dir {dir}");
        }
    }

    #[test]
    fn highlight_lightens_seen_cells_only() {
        let w = doorkey();
        let tile = 16;
        let plain = render_world(&w, tile, false);
        let lit = render_world(&w, tile, true);
        let front = w.front_pos();
        assert_ne!(centre(&plain, front, tile), centre(&lit, front, tile));
        let (dx, dy) = DIR_TO_VEC[w.agent_dir as usize];
        let behind = Pos::new(w.agent_pos.x - dx, w.agent_pos.y - dy);
        assert_eq!(centre(&plain, behind, tile), centre(&lit, behind, tile));
        // An empty visible cell becomes 30% white.
        let seen = visible_cells(&w);
        let g = &w.grid;
        let empty_seen = (0..g.height() as i32)
            .flat_map(|y| (0..g.width() as i32).map(move |x| Pos::new(x, y)))
            .find(|&p| {
                p != w.agent_pos
                    && g.get(p).unwrap().is_empty()
                    && seen[p.y as usize * g.width() + p.x as usize]
            });
        if let Some(p) = empty_seen {
            assert_eq!(centre(&lit, p, tile), [77, 77, 77]);
        }
    }

    #[test]
    fn shapes_of_every_object() {
        let mut w = GridWorld::new(12, 1);
        let objs = [
            Object::new(Kind::Floor, Color::Blue),
            Object::door(Color::Yellow, DoorState::Open),
            Object::door(Color::Yellow, DoorState::Closed),
            Object::door(Color::Yellow, DoorState::Locked),
            Object::new(Kind::Key, Color::Purple),
            Object::new(Kind::Ball, Color::Red),
            Object::boxed(Color::Grey, None),
            Object::LAVA,
        ];
        for (i, o) in objs.iter().enumerate() {
            w.grid.set(Pos::new(i as i32, 0), *o);
        }
        let tile = 24;
        let f = render_world(&w, tile, false);
        let c = |i: i32| centre(&f, Pos::new(i, 0), tile);
        assert_eq!(c(0), [0, 0, 127]);
        assert_eq!(c(1), [0, 0, 0]);
        assert_eq!(f.pixel(3 * tile + tile / 4, tile / 2), [114, 114, 0]);
        assert_eq!(c(5), [255, 0, 0]);
        // The box: black inside, its outline grey.
        assert_eq!(f.pixel(6 * tile + tile / 3, tile / 3), [0, 0, 0]);
        assert_eq!(f.pixel(6 * tile + 3, tile / 4), [100, 100, 100]);
        // Closed door: the handle is yellow, the panel black.
        assert_eq!(f.pixel(2 * tile + tile * 3 / 4, tile / 2), [255, 255, 0]);
        assert_eq!(f.pixel(2 * tile + tile / 4, tile / 2), [0, 0, 0]);
        // Lava is orange between the waves.
        assert_eq!(f.pixel(7 * tile + tile / 2, tile * 2 / 10), LAVA_ORANGE);
        // The key's hole is black, its ring purple.
        let purple = Color::Purple.rgb();
        assert_eq!(
            f.pixel(
                4 * tile + (0.56 * tile as f32) as usize,
                (0.28 * tile as f32) as usize
            ),
            [0, 0, 0]
        );
        assert_eq!(
            f.pixel(
                4 * tile + (0.56 * tile as f32) as usize,
                (0.15 * tile as f32) as usize
            ),
            purple
        );
    }

    #[test]
    fn png_round_trip() {
        let w = doorkey();
        let f = render_world(&w, 8, true);
        let dir = temp_dir("png");
        let path = dir.join("world.png");
        write_png(&f, &path).unwrap();
        let decoder = png::Decoder::new(File::open(&path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(
            (info.width as usize, info.height as usize),
            (f.width, f.height)
        );
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&buf[..info.buffer_size()], &f.rgb[..]);
        // Only the target is left behind, no temporary file.
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![OsString::from("world.png")]);
        // Overwriting works.
        write_png(&f, &path).unwrap();
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_frames_are_rejected() {
        let dir = temp_dir("bad");
        let bad = Frame {
            width: 2,
            height: 2,
            rgb: vec![0; 5],
        };
        assert!(write_png(&bad, &dir.join("a.png")).is_err());
        assert!(write_gif(&[], 5, &dir.join("a.gif")).is_err());
        let a = Frame::new(2, 2);
        let b = Frame::new(3, 2);
        assert!(write_gif(&[a, b], 5, &dir.join("b.gif")).is_err());
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn gif_of_three_frames() {
        let mut w = doorkey();
        let mut frames = Vec::new();
        for _ in 0..3 {
            frames.push(render_world(&w, 8, true));
            w.step(crate::world::GridAction::Left);
        }
        let dir = temp_dir("gif");
        let path = dir.join("episode.gif");
        write_gif(&frames, 20, &path).unwrap();
        let bytes = fs::read(&path).unwrap();
        assert!(bytes.starts_with(b"GIF89a"));
        assert_eq!(*bytes.last().unwrap(), 0x3B, "GIF trailer");
        // Three image descriptors follow the loop extension.
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut dec = opts.read_info(File::open(&path).unwrap()).unwrap();
        let mut n = 0;
        while let Some(fr) = dec.read_next_frame().unwrap() {
            assert_eq!(fr.delay, 20);
            assert_eq!((fr.width as usize, fr.height as usize), (64, 64));
            n += 1;
        }
        assert_eq!(n, 3);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn terminal_drawing() {
        let w = doorkey();
        let plain = terminal_lines(&w);
        assert_eq!(plain.len(), w.grid.height());
        for l in &plain {
            assert_eq!(l.chars().count(), 2 * w.grid.width());
        }
        assert_eq!(plain[0], "██".repeat(8));
        let arrow = ['>', 'v', '<', '^'][w.agent_dir as usize];
        let a = w.agent_pos;
        let row: Vec<char> = plain[a.y as usize].chars().collect();
        assert_eq!(row[2 * a.x as usize], arrow);
        let g = find(&w, Kind::Goal);
        let row: Vec<char> = plain[g.y as usize].chars().collect();
        assert_eq!(row[2 * g.x as usize], 'G');
        assert!(plain.iter().any(|l| l.contains('K')));
        assert!(plain.iter().any(|l| l.contains('L')));
        assert!(plain.iter().all(|l| !l.contains('\x1b')));

        let coloured = terminal_lines_coloured(&w);
        assert_eq!(coloured.len(), w.grid.height());
        assert!(coloured[0].contains("\x1b[90m██\x1b[0m"));
        // Stripping the escapes gives the plain drawing.
        for (c, p) in coloured.iter().zip(&plain) {
            let mut s = String::new();
            let mut chars = c.chars();
            while let Some(ch) = chars.next() {
                if ch == '\x1b' {
                    for e in chars.by_ref() {
                        if e == 'm' {
                            break;
                        }
                    }
                } else {
                    s.push(ch);
                }
            }
            assert_eq!(&s, p);
        }
    }
}
