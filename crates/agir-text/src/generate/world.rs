//! The world: rooms on a grid joined by a random spanning tree of passages, and the things
//! (containers, supporters, keys, food, other objects) with their places and states.

use rand::Rng;
use rand_pcg::Pcg64Mcg;

use super::names;
use crate::logic::Ty;

/// Compass directions, in the order exits are described.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Dir {
    North,
    South,
    East,
    West,
}

impl Dir {
    pub(crate) const ALL: [Dir; 4] = [Dir::North, Dir::South, Dir::East, Dir::West];

    pub(crate) fn word(self) -> &'static str {
        match self {
            Dir::North => "north",
            Dir::South => "south",
            Dir::East => "east",
            Dir::West => "west",
        }
    }

    fn step(self) -> (i32, i32) {
        match self {
            Dir::North => (0, 1),
            Dir::South => (0, -1),
            Dir::East => (1, 0),
            Dir::West => (-1, 0),
        }
    }

    fn opposite(self) -> Dir {
        match self {
            Dir::North => Dir::South,
            Dir::South => Dir::North,
            Dir::East => Dir::West,
            Dir::West => Dir::East,
        }
    }
}

/// A room.
#[derive(Clone, Debug)]
pub(crate) struct Room {
    pub id: String,
    pub name: &'static str,
    pub room_type: &'static str,
    pub pos: (i32, i32),
    /// Exits: direction, room index, and the door on the way (a thing index), if any.
    pub exits: Vec<(Dir, usize, Option<usize>)>,
}

/// Where a thing is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Holder {
    Room(usize),
    Inventory,
    /// In the container with this thing index.
    In(usize),
    /// On the supporter with this thing index.
    On(usize),
    /// A door between these two rooms.
    Between(usize, usize),
}

/// Open, closed or locked (containers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Lock {
    Open,
    Closed,
    Locked,
}

/// A thing.
#[derive(Clone, Debug)]
pub(crate) struct Thing {
    pub id: String,
    pub ty: Ty,
    pub name: &'static str,
    pub room_type: &'static str,
    pub holder: Holder,
    /// For containers and doors.
    pub lock: Lock,
    /// For keys: the container or door (thing index) it opens.
    pub opens: Option<usize>,
}

/// Rooms and things.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub rooms: Vec<Room>,
    pub things: Vec<Thing>,
    pub start: usize,
}

/// The most things of each kind the word lists can name.
pub(crate) fn capacity() -> usize {
    names::CONTAINERS.len()
        + names::SUPPORTERS.len()
        + names::KEYS.len()
        + names::FOODS.len()
        + names::OBJECTS.len()
}

fn pick<T: Copy>(rng: &mut Pcg64Mcg, pool: &mut Vec<T>) -> T {
    let i = rng.random_range(0..pool.len());
    pool.remove(i)
}

fn weighted(rng: &mut Pcg64Mcg, weights: &[u32]) -> usize {
    let total: u32 = weights.iter().sum();
    let mut x = rng.random_range(0..total);
    for (i, w) in weights.iter().enumerate() {
        if x < *w {
            return i;
        }
        x -= w;
    }
    weights.len() - 1
}

/// Builds a world of `n_rooms` rooms and `n_things` things. The caller checks the counts
/// against the word lists.
pub(crate) fn build(rng: &mut Pcg64Mcg, n_rooms: usize, n_things: usize, doors: bool) -> Layout {
    // Rooms: grow a tree on the grid from (0, 0), each new room next to a random earlier one.
    let mut pool: Vec<(&'static str, &'static str)> = names::ROOMS.to_vec();
    let mut rooms: Vec<Room> = Vec::new();
    let (name, room_type) = pick(rng, &mut pool);
    rooms.push(Room {
        id: "r_0".into(),
        name,
        room_type,
        pos: (0, 0),
        exits: Vec::new(),
    });
    while rooms.len() < n_rooms {
        let from = rng.random_range(0..rooms.len());
        let free: Vec<Dir> = Dir::ALL
            .iter()
            .copied()
            .filter(|d| {
                let (dx, dy) = d.step();
                let p = (rooms[from].pos.0 + dx, rooms[from].pos.1 + dy);
                rooms.iter().all(|r| r.pos != p)
            })
            .collect();
        if free.is_empty() {
            continue;
        }
        let d = free[rng.random_range(0..free.len())];
        let (dx, dy) = d.step();
        let pos = (rooms[from].pos.0 + dx, rooms[from].pos.1 + dy);
        let (name, room_type) = pick(rng, &mut pool);
        let i = rooms.len();
        rooms.push(Room {
            id: format!("r_{i}"),
            name,
            room_type,
            pos,
            exits: vec![(d.opposite(), from, None)],
        });
        rooms[from].exits.push((d, i, None));
    }
    for r in &mut rooms {
        r.exits
            .sort_by_key(|(d, _, _)| Dir::ALL.iter().position(|x| x == d));
    }
    let start = rng.random_range(0..rooms.len());
    let mut things: Vec<Thing> = Vec::new();

    // Doors: on some passages, when asked for.
    if doors {
        let mut pool = names::DOORS.to_vec();
        for a in 0..rooms.len() {
            for e in 0..rooms[a].exits.len() {
                let (d, b, _) = rooms[a].exits[e];
                if b < a || pool.is_empty() || !rng.random_bool(0.4) {
                    continue;
                }
                let i = things.len();
                let n_d = things.iter().filter(|t| t.ty == Ty::D).count();
                things.push(Thing {
                    id: format!("d_{n_d}"),
                    ty: Ty::D,
                    name: pick(rng, &mut pool),
                    room_type: rooms[a].room_type,
                    holder: Holder::Between(a, b),
                    lock: Lock::Closed,
                    opens: None,
                });
                rooms[a].exits[e].2 = Some(i);
                let back = rooms[b]
                    .exits
                    .iter()
                    .position(|x| x.0 == d.opposite() && x.1 == a)
                    .expect("passages are stored both ways");
                rooms[b].exits[back].2 = Some(i);
            }
        }
    }
    let n_doors = things.len();

    // Kinds of things: containers, supporters, keys, food, objects.
    let mut pools: [Vec<&'static str>; 5] = [
        names::CONTAINERS.to_vec(),
        names::SUPPORTERS.to_vec(),
        names::KEYS.to_vec(),
        names::FOODS.to_vec(),
        names::OBJECTS.to_vec(),
    ];
    let kinds = [Ty::C, Ty::S, Ty::K, Ty::F, Ty::O];
    let mut counts = [0usize; 5];
    for _ in 0..n_things {
        let mut w = [3u32, 2, 2, 1, 3];
        // A key needs a container or door without one.
        if counts[2] >= counts[0] + n_doors {
            w[2] = 0;
        }
        for (i, p) in pools.iter().enumerate() {
            if p.is_empty() {
                w[i] = 0;
            }
        }
        let kind = weighted(rng, &w);
        counts[kind] += 1;
        let ty = kinds[kind];
        let name = pick(rng, &mut pools[kind]);
        let prefix = ty.name();
        let id = format!("{prefix}_{}", counts[kind] - 1);
        things.push(Thing {
            id,
            ty,
            name,
            room_type: "",
            holder: Holder::Inventory,
            lock: Lock::Closed,
            opens: None,
        });
    }
    // Keys match distinct containers or doors; a lock with a key may be locked.
    let mut free_l: Vec<usize> = (0..things.len())
        .filter(|&i| matches!(things[i].ty, Ty::C | Ty::D))
        .collect();
    for i in 0..things.len() {
        if things[i].ty == Ty::K {
            let c = pick(rng, &mut free_l);
            things[i].opens = Some(c);
            things[c].lock = if rng.random_bool(0.65) {
                Lock::Locked
            } else {
                Lock::Closed
            };
        }
    }
    for c in free_l {
        let p_open = if things[c].ty == Ty::D { 0.5 } else { 0.3 };
        things[c].lock = if rng.random_bool(p_open) {
            Lock::Open
        } else {
            Lock::Closed
        };
    }
    // Fixed things go in rooms.
    for t in things.iter_mut() {
        if matches!(t.ty, Ty::C | Ty::S) {
            let r = rng.random_range(0..rooms.len());
            t.holder = Holder::Room(r);
        }
    }
    // Portable things: keys first, each into a place that can be reached from the start
    // (a locked container or door counts once its key is placed), so no key is shut away
    // behind its own lock and everything ends up reachable.
    let mut order: Vec<usize> = (0..things.len())
        .filter(|&i| things[i].ty.is_portable())
        .collect();
    order.sort_by_key(|&i| things[i].ty != Ty::K);
    let mut unlockable: Vec<bool> = things.iter().map(|t| t.lock != Lock::Locked).collect();
    for &i in &order {
        let rooms_ok = reachable_rooms(&rooms, &things, &unlockable, start);
        let mut places: Vec<(Holder, u32)> = vec![(Holder::Inventory, 1)];
        for (r, ok) in rooms_ok.iter().enumerate() {
            if *ok {
                places.push((Holder::Room(r), 3));
            }
        }
        for (j, t) in things.iter().enumerate() {
            let Holder::Room(r) = t.holder else { continue };
            if !rooms_ok[r] {
                continue;
            }
            match t.ty {
                Ty::S => places.push((Holder::On(j), 2)),
                Ty::C if unlockable[j] && things[i].opens != Some(j) => {
                    places.push((Holder::In(j), 3))
                }
                _ => {}
            }
        }
        let w: Vec<u32> = places.iter().map(|p| p.1).collect();
        let h = places[weighted(rng, &w)].0;
        things[i].holder = h;
        if let Some(c) = things[i].opens {
            unlockable[c] = true;
        }
    }
    // Room types: a fixed thing takes its room's; a portable one its holder's.
    for i in 0..things.len() {
        let mut h = things[i].holder;
        let rt = loop {
            match h {
                Holder::Room(r) => break rooms[r].room_type,
                Holder::Inventory => break rooms[start].room_type,
                Holder::In(j) | Holder::On(j) => h = things[j].holder,
                Holder::Between(a, _) => break rooms[a].room_type,
            }
        };
        things[i].room_type = rt;
    }
    Layout {
        rooms,
        things,
        start,
    }
}

/// Rooms reachable from `start` through passages whose door, if any, is not locked or can be
/// unlocked (`unlockable`).
fn reachable_rooms(
    rooms: &[Room],
    things: &[Thing],
    unlockable: &[bool],
    start: usize,
) -> Vec<bool> {
    let mut ok = vec![false; rooms.len()];
    ok[start] = true;
    let mut stack = vec![start];
    while let Some(r) = stack.pop() {
        for &(_, to, door) in &rooms[r].exits {
            let pass = door.is_none_or(|d| unlockable[d] || things[d].lock != Lock::Locked);
            if pass && !ok[to] {
                ok[to] = true;
                stack.push(to);
            }
        }
    }
    ok
}
