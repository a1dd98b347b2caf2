//! World objects and their encodings, as MiniGrid's `core/world_object.py` and `constants.py`.

/// The type of a cell, with MiniGrid's `OBJECT_TO_IDX` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// Not visible (observations only).
    Unseen = 0,
    /// An empty cell (`None` in MiniGrid).
    Empty = 1,
    /// A wall: blocks movement and sight.
    Wall = 2,
    /// A coloured floor tile: can be walked on.
    Floor = 3,
    /// A door: open, closed or locked.
    Door = 4,
    /// A key: opens the locked door of its colour.
    Key = 5,
    /// A ball.
    Ball = 6,
    /// A box, possibly hiding an object revealed by toggling it.
    Box = 7,
    /// The goal: stepping on it ends the episode with a reward.
    Goal = 8,
    /// Lava: stepping on it ends the episode without reward.
    Lava = 9,
    /// The agent (full-grid encodings only).
    Agent = 10,
}

impl Kind {
    /// The kind of a MiniGrid object index.
    pub fn from_index(i: u8) -> Option<Kind> {
        use Kind::*;
        Some(match i {
            0 => Unseen,
            1 => Empty,
            2 => Wall,
            3 => Floor,
            4 => Door,
            5 => Key,
            6 => Ball,
            7 => Box,
            8 => Goal,
            9 => Lava,
            10 => Agent,
            _ => return None,
        })
    }

    /// MiniGrid's name of the kind.
    pub fn name(self) -> &'static str {
        use Kind::*;
        match self {
            Unseen => "unseen",
            Empty => "empty",
            Wall => "wall",
            Floor => "floor",
            Door => "door",
            Key => "key",
            Ball => "ball",
            Box => "box",
            Goal => "goal",
            Lava => "lava",
            Agent => "agent",
        }
    }
}

/// A colour, with MiniGrid's `COLOR_TO_IDX` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Color {
    /// red (0)
    Red = 0,
    /// green (1)
    Green = 1,
    /// blue (2)
    Blue = 2,
    /// purple (3)
    Purple = 3,
    /// yellow (4)
    Yellow = 4,
    /// grey (5)
    Grey = 5,
}

/// MiniGrid's `COLOR_NAMES`: the colours in alphabetical order of their names, which is the order
/// generators sample from (not the index order).
pub const COLOR_NAMES: [Color; 6] = [
    Color::Blue,
    Color::Green,
    Color::Grey,
    Color::Purple,
    Color::Red,
    Color::Yellow,
];

impl Color {
    /// The colour of a MiniGrid colour index.
    pub fn from_index(i: u8) -> Option<Color> {
        use Color::*;
        Some(match i {
            0 => Red,
            1 => Green,
            2 => Blue,
            3 => Purple,
            4 => Yellow,
            5 => Grey,
            _ => return None,
        })
    }

    /// The colour of a MiniGrid colour name.
    pub fn from_name(name: &str) -> Option<Color> {
        COLOR_NAMES.iter().copied().find(|c| c.name() == name)
    }

    /// MiniGrid's name of the colour.
    pub fn name(self) -> &'static str {
        use Color::*;
        match self {
            Red => "red",
            Green => "green",
            Blue => "blue",
            Purple => "purple",
            Yellow => "yellow",
            Grey => "grey",
        }
    }

    /// MiniGrid's RGB of the colour.
    pub fn rgb(self) -> [u8; 3] {
        use Color::*;
        match self {
            Red => [255, 0, 0],
            Green => [0, 255, 0],
            Blue => [0, 0, 255],
            Purple => [112, 39, 195],
            Yellow => [255, 255, 0],
            Grey => [100, 100, 100],
        }
    }
}

/// A door's state, with MiniGrid's `STATE_TO_IDX` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum DoorState {
    /// Open: can be walked through and seen through.
    Open = 0,
    /// Closed: toggling opens it.
    Closed = 1,
    /// Locked: toggling with a key of its colour unlocks and opens it.
    Locked = 2,
}

/// The object hidden in a box (one level deep, as every MiniGrid environment uses it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Contents {
    /// Its kind.
    pub kind: Kind,
    /// Its colour.
    pub color: Color,
    /// Its state (doors only).
    pub state: DoorState,
}

/// The content of one grid cell: [`Object::EMPTY`] or a world object.
///
/// Besides what MiniGrid's encoding shows, an object carries the hidden state a port needs: what a
/// box contains and whether it is the episode's target (KeyCorridor and ObstructedMaze succeed on
/// picking up that very object).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Object {
    /// Its kind ([`Kind::Empty`] for an empty cell).
    pub kind: Kind,
    /// Its colour.
    pub color: Color,
    /// Its state: doors only, [`DoorState::Open`] otherwise.
    pub state: DoorState,
    /// The object a box hides, revealed when the box is toggled.
    pub contains: Option<Contents>,
    /// Whether this is the object to pick up to succeed.
    pub target: bool,
}

impl Object {
    /// An empty cell.
    pub const EMPTY: Object = Object::new(Kind::Empty, Color::Red);
    /// A grey wall.
    pub const WALL: Object = Object::new(Kind::Wall, Color::Grey);
    /// The green goal.
    pub const GOAL: Object = Object::new(Kind::Goal, Color::Green);
    /// Red lava.
    pub const LAVA: Object = Object::new(Kind::Lava, Color::Red);

    /// An object of a kind and colour, with no hidden state.
    pub const fn new(kind: Kind, color: Color) -> Object {
        Object {
            kind,
            color,
            state: DoorState::Open,
            contains: None,
            target: false,
        }
    }

    /// A door in the given state.
    pub const fn door(color: Color, state: DoorState) -> Object {
        Object {
            kind: Kind::Door,
            color,
            state,
            contains: None,
            target: false,
        }
    }

    /// A box hiding `contains` (or nothing).
    pub const fn boxed(color: Color, contains: Option<Contents>) -> Object {
        Object {
            kind: Kind::Box,
            color,
            state: DoorState::Open,
            contains,
            target: false,
        }
    }

    /// Whether the cell is empty.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.kind == Kind::Empty
    }

    /// MiniGrid's `(object_idx, color_idx, state)`; an empty cell is `(1, 0, 0)`.
    #[inline]
    pub fn encode(&self) -> [u8; 3] {
        match self.kind {
            Kind::Empty => [1, 0, 0],
            Kind::Door => [4, self.color as u8, self.state as u8],
            k => [k as u8, self.color as u8, 0],
        }
    }

    /// The object of an encoding (without hidden state), or why the encoding is not one of a
    /// grid cell.
    pub fn decode(e: [u8; 3]) -> Result<Object, DecodeError> {
        let kind = Kind::from_index(e[0]).ok_or(DecodeError::Kind(e[0]))?;
        let color = Color::from_index(e[1]).ok_or(DecodeError::Color(e[1]))?;
        Ok(match kind {
            Kind::Empty => Object::EMPTY,
            Kind::Unseen | Kind::Agent => return Err(DecodeError::NotInGrid(e[0], kind.name())),
            Kind::Door => {
                let state = match e[2] {
                    0 => DoorState::Open,
                    1 => DoorState::Closed,
                    2 => DoorState::Locked,
                    s => return Err(DecodeError::DoorState(s)),
                };
                Object::door(color, state)
            }
            k => Object::new(k, color),
        })
    }

    /// The agent can stand on it.
    #[inline]
    pub fn can_overlap(&self) -> bool {
        match self.kind {
            Kind::Empty | Kind::Floor | Kind::Goal | Kind::Lava => true,
            Kind::Door => self.state == DoorState::Open,
            _ => false,
        }
    }

    /// The agent can pick it up.
    #[inline]
    pub fn can_pickup(&self) -> bool {
        matches!(self.kind, Kind::Key | Kind::Ball | Kind::Box)
    }

    /// Sight passes through it.
    #[inline]
    pub fn see_behind(&self) -> bool {
        match self.kind {
            Kind::Wall => false,
            Kind::Door => self.state == DoorState::Open,
            _ => true,
        }
    }

    /// The object as box contents (its own contents and target mark are dropped).
    pub fn as_contents(&self) -> Contents {
        Contents {
            kind: self.kind,
            color: self.color,
            state: self.state,
        }
    }
}

impl From<Contents> for Object {
    fn from(c: Contents) -> Object {
        Object {
            kind: c.kind,
            color: c.color,
            state: c.state,
            contains: None,
            target: false,
        }
    }
}

/// Why three bytes are not the encoding of a grid cell's object ([`Object::decode`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The first byte names no object kind.
    #[error("unknown object index {0}")]
    Kind(u8),
    /// The second byte names no colour.
    #[error("unknown colour index {0}")]
    Color(u8),
    /// A kind that only a view shows (`unseen`, `agent`).
    #[error("object index {0} ({1}) cannot stand in a grid cell")]
    NotInGrid(u8, &'static str),
    /// A door's third byte is not open (0), closed (1) or locked (2).
    #[error("unknown door state {0}")]
    DoorState(u8),
}
