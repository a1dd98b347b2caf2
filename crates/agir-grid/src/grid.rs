//! The grid of cells, stored row-major (`cells[y * width + x]`), as MiniGrid's `Grid`.

use crate::object::Object;

/// A cell position: `x` is the column, `y` the row, y growing downwards.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Pos {
    /// Column.
    pub x: i32,
    /// Row.
    pub y: i32,
}

impl Pos {
    /// The position `(x, y)`.
    pub const fn new(x: i32, y: i32) -> Pos {
        Pos { x, y }
    }

    /// MiniGrid's placeholder for "no position yet".
    pub const NONE: Pos = Pos { x: -1, y: -1 };
}

/// Unit vectors of the four directions: 0 right (+x), 1 down (+y), 2 left (-x), 3 up (-y).
pub const DIR_TO_VEC: [(i32, i32); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// A `width x height` grid of objects.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Grid {
    width: usize,
    height: usize,
    cells: Vec<Object>,
}

impl Grid {
    /// An empty grid.
    pub fn new(width: usize, height: usize) -> Grid {
        Grid {
            width,
            height,
            cells: vec![Object::EMPTY; width * height],
        }
    }

    /// Empties the grid and gives it a new size, reusing its storage.
    pub fn reset(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.cells.clear();
        self.cells.resize(width * height, Object::EMPTY);
    }

    /// Columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Whether `p` lies inside the grid.
    #[inline]
    pub fn contains(&self, p: Pos) -> bool {
        p.x >= 0 && p.y >= 0 && (p.x as usize) < self.width && (p.y as usize) < self.height
    }

    /// The object at `p`, or `None` outside the grid.
    #[inline]
    pub fn get(&self, p: Pos) -> Option<&Object> {
        if self.contains(p) {
            Some(&self.cells[p.y as usize * self.width + p.x as usize])
        } else {
            None
        }
    }

    /// The object at `p`, mutably, or `None` outside the grid.
    #[inline]
    pub fn get_mut(&mut self, p: Pos) -> Option<&mut Object> {
        if self.contains(p) {
            Some(&mut self.cells[p.y as usize * self.width + p.x as usize])
        } else {
            None
        }
    }

    /// Puts `obj` at `p`; positions outside the grid are ignored.
    #[inline]
    pub fn set(&mut self, p: Pos, obj: Object) {
        if let Some(c) = self.get_mut(p) {
            *c = obj;
        }
    }

    /// Whether the cell at `p` is empty (`false` outside the grid).
    #[inline]
    pub fn is_empty_at(&self, p: Pos) -> bool {
        self.get(p).is_some_and(Object::is_empty)
    }

    /// A horizontal line of `obj` from `(x, y)`, `length` cells long.
    pub fn horz_wall(&mut self, x: i32, y: i32, length: i32, obj: Object) {
        for i in 0..length {
            self.set(Pos::new(x + i, y), obj);
        }
    }

    /// A vertical line of `obj` from `(x, y)`, `length` cells long.
    pub fn vert_wall(&mut self, x: i32, y: i32, length: i32, obj: Object) {
        for j in 0..length {
            self.set(Pos::new(x, y + j), obj);
        }
    }

    /// The walls of the `w x h` rectangle whose top-left corner is `(x, y)`.
    pub fn wall_rect(&mut self, x: i32, y: i32, w: i32, h: i32) {
        self.horz_wall(x, y, w, Object::WALL);
        self.horz_wall(x, y + h - 1, w, Object::WALL);
        self.vert_wall(x, y, h, Object::WALL);
        self.vert_wall(x + w - 1, y, h, Object::WALL);
    }

    /// The cells, row-major.
    pub fn cells(&self) -> &[Object] {
        &self.cells
    }

    /// Writes MiniGrid's `grid.encode()` (shape `[width][height][3]`, indexed `[x][y][channel]`,
    /// without the agent) into `out`.
    pub fn encode_into(&self, out: &mut [u8]) {
        for x in 0..self.width {
            for y in 0..self.height {
                let e = self.cells[y * self.width + x].encode();
                let i = (x * self.height + y) * 3;
                out[i..i + 3].copy_from_slice(&e);
            }
        }
    }
}
