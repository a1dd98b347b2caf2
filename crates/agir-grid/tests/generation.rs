//! Property tests of the layout generators, on many seeds per registered environment.
//!
//! What MiniGrid 3.2.0's generators guarantee (`shared/reference/minigrid-semantics.md`, sections
//! 5-7) is checked on seeds `0..SEEDS` of every id in [`ENVS`]: determinism, sizes and limits,
//! the structure of each family's layouts, and solvability, both by an abstract reachability
//! search (doors, keys, keys in boxes) and by playing each level to success with the world's own
//! dynamics (a scripted player that walks, opens doors and boxes, moves blocking balls and swaps
//! keys).

use std::collections::{HashMap, HashSet, VecDeque};
use std::sync::{Arc, Mutex, OnceLock};

use agir_core::Env;
use agir_grid::envs::{make, ENVS};
use agir_grid::grid::DIR_TO_VEC;
use agir_grid::object::COLOR_NAMES;
use agir_grid::{Color, DoorState, GridAction, GridWorld, Kind, Object, Pos, Success};

/// Seeds checked per environment.
const SEEDS: u64 = 300;

// ---------------------------------------------------------------------------------------------
// The table of registered environments (section 7 of the semantics file).

#[derive(Clone, Copy, Debug, PartialEq)]
enum Family {
    Empty {
        random: bool,
    },
    DoorKey,
    LavaGap,
    MultiRoom {
        rooms: usize,
        max_size: i32,
    },
    KeyCorridor {
        s: i32,
        r: i32,
    },
    OneDoor {
        key_in_box: bool,
        blocked: bool,
    },
    Quarters {
        agent_room: (i32, i32),
        key_in_box: bool,
        blocked: bool,
        quarters: usize,
        v1: bool,
    },
}

struct Spec {
    id: &'static str,
    w: usize,
    h: usize,
    max_steps: u32,
    family: Family,
}

const fn spec(id: &'static str, w: usize, h: usize, max_steps: u32, family: Family) -> Spec {
    Spec {
        id,
        w,
        h,
        max_steps,
        family,
    }
}

const fn mr(rooms: usize, max_size: i32) -> Family {
    Family::MultiRoom { rooms, max_size }
}

const fn kc(s: i32, r: i32) -> Family {
    Family::KeyCorridor { s, r }
}

const fn q(
    agent_room: (i32, i32),
    key_in_box: bool,
    blocked: bool,
    quarters: usize,
    v1: bool,
) -> Family {
    Family::Quarters {
        agent_room,
        key_in_box,
        blocked,
        quarters,
        v1,
    }
}

const FIXED: Family = Family::Empty { random: false };
const RANDOM: Family = Family::Empty { random: true };

static SPECS: &[Spec] = &[
    spec("MiniGrid-Empty-5x5-v0", 5, 5, 100, FIXED),
    spec("MiniGrid-Empty-Random-5x5-v0", 5, 5, 100, RANDOM),
    spec("MiniGrid-Empty-6x6-v0", 6, 6, 144, FIXED),
    spec("MiniGrid-Empty-Random-6x6-v0", 6, 6, 144, RANDOM),
    spec("MiniGrid-Empty-8x8-v0", 8, 8, 256, FIXED),
    spec("MiniGrid-Empty-Random-8x8-v0", 8, 8, 256, RANDOM),
    spec("MiniGrid-Empty-16x16-v0", 16, 16, 1024, FIXED),
    spec("MiniGrid-Empty-Random-16x16-v0", 16, 16, 1024, RANDOM),
    spec("MiniGrid-DoorKey-5x5-v0", 5, 5, 250, Family::DoorKey),
    spec("MiniGrid-DoorKey-6x6-v0", 6, 6, 360, Family::DoorKey),
    spec("MiniGrid-DoorKey-8x8-v0", 8, 8, 640, Family::DoorKey),
    spec("MiniGrid-DoorKey-16x16-v0", 16, 16, 2560, Family::DoorKey),
    spec("MiniGrid-LavaGapS5-v0", 5, 5, 100, Family::LavaGap),
    spec("MiniGrid-LavaGapS6-v0", 6, 6, 144, Family::LavaGap),
    spec("MiniGrid-LavaGapS7-v0", 7, 7, 196, Family::LavaGap),
    spec("MiniGrid-MultiRoom-N2-S4-v0", 25, 25, 40, mr(2, 4)),
    spec("MiniGrid-MultiRoom-N4-S5-v0", 25, 25, 120, mr(6, 5)),
    spec("MiniGrid-MultiRoom-N4-S5-v1", 25, 25, 80, mr(4, 5)),
    spec("MiniGrid-MultiRoom-N6-v0", 25, 25, 120, mr(6, 10)),
    spec("MiniGrid-MultiRoom-N4-S6-v0", 25, 25, 80, mr(4, 6)),
    spec("MiniGrid-MultiRoom-N7-S4-v0", 25, 25, 140, mr(7, 4)),
    spec("MiniGrid-MultiRoom-N12-S10-v0", 25, 25, 240, mr(12, 10)),
    spec("MiniGrid-KeyCorridorS3R1-v0", 7, 3, 270, kc(3, 1)),
    spec("MiniGrid-KeyCorridorS3R2-v0", 7, 5, 270, kc(3, 2)),
    spec("MiniGrid-KeyCorridorS3R3-v0", 7, 7, 270, kc(3, 3)),
    spec("MiniGrid-KeyCorridorS4R3-v0", 10, 10, 480, kc(4, 3)),
    spec("MiniGrid-KeyCorridorS5R3-v0", 13, 13, 750, kc(5, 3)),
    spec("MiniGrid-KeyCorridorS6R3-v0", 16, 16, 1080, kc(6, 3)),
    spec(
        "MiniGrid-ObstructedMaze-1Dl-v0",
        11,
        6,
        288,
        Family::OneDoor {
            key_in_box: false,
            blocked: false,
        },
    ),
    spec(
        "MiniGrid-ObstructedMaze-1Dlh-v0",
        11,
        6,
        288,
        Family::OneDoor {
            key_in_box: true,
            blocked: false,
        },
    ),
    spec(
        "MiniGrid-ObstructedMaze-1Dlhb-v0",
        11,
        6,
        288,
        Family::OneDoor {
            key_in_box: true,
            blocked: true,
        },
    ),
    spec(
        "MiniGrid-ObstructedMaze-2Dl-v0",
        16,
        16,
        576,
        q((2, 1), false, false, 1, false),
    ),
    spec(
        "MiniGrid-ObstructedMaze-2Dlh-v0",
        16,
        16,
        576,
        q((2, 1), true, false, 1, false),
    ),
    spec(
        "MiniGrid-ObstructedMaze-2Dlhb-v0",
        16,
        16,
        576,
        q((2, 1), true, true, 1, false),
    ),
    spec(
        "MiniGrid-ObstructedMaze-2Dlhb-v1",
        16,
        16,
        576,
        q((2, 1), true, true, 1, true),
    ),
    spec(
        "MiniGrid-ObstructedMaze-1Q-v0",
        16,
        16,
        720,
        q((1, 1), true, true, 1, false),
    ),
    spec(
        "MiniGrid-ObstructedMaze-1Q-v1",
        16,
        16,
        720,
        q((1, 1), true, true, 1, true),
    ),
    spec(
        "MiniGrid-ObstructedMaze-2Q-v0",
        16,
        16,
        1584,
        q((2, 1), true, true, 2, false),
    ),
    spec(
        "MiniGrid-ObstructedMaze-2Q-v1",
        16,
        16,
        1584,
        q((2, 1), true, true, 2, true),
    ),
    spec(
        "MiniGrid-ObstructedMaze-Full-v0",
        16,
        16,
        3600,
        q((1, 1), true, true, 4, false),
    ),
    spec(
        "MiniGrid-ObstructedMaze-Full-v1",
        16,
        16,
        3600,
        q((1, 1), true, true, 4, true),
    ),
];

fn spec_of(id: &str) -> &'static Spec {
    SPECS
        .iter()
        .find(|s| s.id == id)
        .unwrap_or_else(|| panic!("{id} is not in the test table"))
}

fn mission_of(family: Family) -> Option<&'static str> {
    match family {
        Family::Empty { .. } => Some("get to the green goal square"),
        Family::DoorKey => Some("use the key to open the door and then get to the goal"),
        Family::LavaGap => Some("avoid the lava and get to the green goal square"),
        Family::MultiRoom { .. } => Some("traverse the rooms to get to the goal"),
        Family::KeyCorridor { .. } => None, // depends on the ball's colour
        Family::OneDoor { .. } | Family::Quarters { .. } => Some("pick up the blue ball"),
    }
}

// ---------------------------------------------------------------------------------------------
// Samples: the worlds of seeds 0..SEEDS of an id, generated once per test binary.

type Sample = Arc<Vec<GridWorld>>;
/// One lazily generated sample per id, shared by the tests of the binary.
type SampleCache = Mutex<HashMap<&'static str, Arc<OnceLock<Sample>>>>;

fn sample(id: &'static str) -> Sample {
    static CACHE: OnceLock<SampleCache> = OnceLock::new();
    let cell = {
        let mut map = CACHE
            .get_or_init(Default::default)
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        map.entry(id).or_default().clone()
    };
    cell.get_or_init(|| {
        let mut env = make(id).unwrap_or_else(|e| panic!("make({id}) failed: {e}"));
        let worlds = (0..SEEDS)
            .map(|seed| {
                env.generate(seed)
                    .unwrap_or_else(|e| panic!("{id} seed {seed}: generation failed: {e}"));
                env.world().clone()
            })
            .collect();
        Arc::new(worlds)
    })
    .clone()
}

// ---------------------------------------------------------------------------------------------
// Grid helpers.

fn at(w: &GridWorld, x: i32, y: i32) -> Object {
    *w.grid
        .get(Pos::new(x, y))
        .unwrap_or_else(|| panic!("({x}, {y}) lies outside the grid"))
}

fn cells(w: &GridWorld) -> impl Iterator<Item = (Pos, Object)> + '_ {
    let width = w.grid.width();
    w.grid
        .cells()
        .iter()
        .enumerate()
        .map(move |(i, o)| (Pos::new((i % width) as i32, (i / width) as i32), *o))
}

fn find(w: &GridWorld, pred: impl Fn(&Object) -> bool) -> Vec<(Pos, Object)> {
    cells(w).filter(|(_, o)| pred(o)).collect()
}

fn of_kind(w: &GridWorld, kind: Kind) -> Vec<(Pos, Object)> {
    find(w, |o| o.kind == kind)
}

fn add(p: Pos, d: usize) -> Pos {
    let (dx, dy) = DIR_TO_VEC[d];
    Pos::new(p.x + dx, p.y + dy)
}

fn neighbours(p: Pos) -> [Pos; 4] {
    [add(p, 0), add(p, 1), add(p, 2), add(p, 3)]
}

fn idx(w: &GridWorld, p: Pos) -> usize {
    p.y as usize * w.grid.width() + p.x as usize
}

/// The colour of the key an object is or holds (a loose key, or a box with a key inside).
fn key_color(o: &Object) -> Option<Color> {
    match o.kind {
        Kind::Key => Some(o.color),
        Kind::Box => o.contains.filter(|c| c.kind == Kind::Key).map(|c| c.color),
        _ => None,
    }
}

fn describe(w: &GridWorld) -> String {
    let mut s = String::new();
    for y in 0..w.grid.height() as i32 {
        for x in 0..w.grid.width() as i32 {
            let o = at(w, x, y);
            let c = if Pos::new(x, y) == w.agent_pos {
                ['>', 'v', '<', '^'][w.agent_dir as usize & 3]
            } else {
                match o.kind {
                    Kind::Empty => '.',
                    Kind::Wall => '#',
                    Kind::Door => match o.state {
                        DoorState::Open => '_',
                        DoorState::Closed => 'D',
                        DoorState::Locked => 'L',
                    },
                    Kind::Key => 'K',
                    Kind::Ball if o.target => 'T',
                    Kind::Ball => 'o',
                    Kind::Box => 'B',
                    Kind::Goal => 'G',
                    Kind::Lava => '~',
                    Kind::Floor => ',',
                    _ => '?',
                }
            };
            s.push(c);
        }
        s.push('\n');
    }
    s
}

// ---------------------------------------------------------------------------------------------
// Abstract solver: reachability where closed doors are passable, locked doors are passable once a
// key of their colour (loose or in a box) has been reached, and movable objects (keys, balls,
// boxes) do not block since they can be picked up and dropped elsewhere. Lava and walls block.

fn passable(o: &Object, keys: &HashSet<Color>) -> bool {
    match o.kind {
        Kind::Empty | Kind::Floor | Kind::Goal => true,
        Kind::Door => o.state != DoorState::Locked || keys.contains(&o.color),
        Kind::Key | Kind::Ball | Kind::Box => true,
        _ => false,
    }
}

fn flood(w: &GridWorld, keys: &HashSet<Color>) -> Vec<bool> {
    let mut seen = vec![false; w.grid.cells().len()];
    let mut queue = VecDeque::new();
    seen[idx(w, w.agent_pos)] = true;
    queue.push_back(w.agent_pos);
    while let Some(p) = queue.pop_front() {
        for n in neighbours(p) {
            if let Some(o) = w.grid.get(n) {
                if !seen[idx(w, n)] && passable(o, keys) {
                    seen[idx(w, n)] = true;
                    queue.push_back(n);
                }
            }
        }
    }
    seen
}

struct Solution {
    reached: Vec<bool>,
    /// The key colours obtained.
    #[allow(dead_code)]
    keys: HashSet<Color>,
}

fn solve(w: &GridWorld) -> Solution {
    let mut keys = HashSet::new();
    loop {
        let reached = flood(w, &keys);
        let found: HashSet<Color> = cells(w)
            .filter(|(p, _)| reached[idx(w, *p)])
            .filter_map(|(_, o)| key_color(&o))
            .collect();
        if found.is_subset(&keys) {
            return Solution { reached, keys };
        }
        keys.extend(found);
    }
}

fn solvable(w: &GridWorld) -> bool {
    let s = solve(w);
    cells(w).any(|(p, o)| {
        s.reached[idx(w, p)]
            && match w.success {
                Success::ReachGoal => o.kind == Kind::Goal,
                Success::PickupTarget => o.target,
            }
    })
}

// ---------------------------------------------------------------------------------------------
// A scripted player on the real dynamics: walks along shortest paths (toggling closed doors and
// locked doors it has the key of), opens boxes, moves balls that block doors, fetches keys.

struct Player<'a> {
    w: GridWorld,
    id: &'a str,
    seed: u64,
    steps: u32,
    won: bool,
}

impl Player<'_> {
    fn err(&self, msg: String) -> String {
        format!(
            "{} seed {}: player: {msg} (after {} steps)\n{}",
            self.id,
            self.seed,
            self.steps,
            describe(&self.w)
        )
    }

    fn act(&mut self, a: GridAction) -> Result<agir_core::Step, String> {
        if self.won {
            return Err(self.err("acting after the episode was won".into()));
        }
        let st = self.w.step(a);
        self.steps += 1;
        if st.terminated {
            if st.reward > 0.0 {
                self.won = true;
            } else {
                return Err(self.err(format!("{a:?} terminated the episode without reward")));
            }
        }
        Ok(st)
    }

    fn walkable(&self, o: &Object) -> bool {
        match o.kind {
            Kind::Empty | Kind::Floor | Kind::Goal => true,
            Kind::Door => match o.state {
                DoorState::Open | DoorState::Closed => true,
                DoorState::Locked => self
                    .w
                    .carrying
                    .is_some_and(|c| c.kind == Kind::Key && c.color == o.color),
            },
            _ => false,
        }
    }

    /// Breadth-first distances and parents over walkable cells from the agent.
    fn bfs(&self) -> (Vec<Option<u32>>, Vec<Option<Pos>>) {
        self.bfs_with(Pos::NONE, Pos::NONE)
    }

    /// `bfs` with the cell `blocked` taken as an obstacle.
    fn bfs_without(&self, blocked: Pos) -> (Vec<Option<u32>>, Vec<Option<Pos>>) {
        self.bfs_with(blocked, Pos::NONE)
    }

    /// `bfs` with `blocked` taken as an obstacle and `cleared` as free.
    fn bfs_with(&self, blocked: Pos, cleared: Pos) -> (Vec<Option<u32>>, Vec<Option<Pos>>) {
        let n = self.w.grid.cells().len();
        let mut dist = vec![None; n];
        let mut parent = vec![None; n];
        let mut queue = VecDeque::new();
        dist[idx(&self.w, self.w.agent_pos)] = Some(0);
        queue.push_back(self.w.agent_pos);
        while let Some(p) = queue.pop_front() {
            let d = dist[idx(&self.w, p)].unwrap();
            for nb in neighbours(p) {
                if let Some(o) = self.w.grid.get(nb) {
                    let i = idx(&self.w, nb);
                    if dist[i].is_none() && (self.walkable(o) || nb == cleared) && nb != blocked {
                        dist[i] = Some(d + 1);
                        parent[i] = Some(p);
                        // The goal is a destination, not a corridor: stepping on it ends the
                        // episode.
                        if o.kind != Kind::Goal {
                            queue.push_back(nb);
                        }
                    }
                }
            }
        }
        (dist, parent)
    }

    fn face(&mut self, target: Pos) -> Result<(), String> {
        let p = self.w.agent_pos;
        let d = (0..4)
            .find(|&d| add(p, d) == target)
            .ok_or_else(|| self.err(format!("{target:?} is not next to the agent")))?
            as u8;
        match (d + 4 - self.w.agent_dir) % 4 {
            0 => {}
            1 => {
                self.act(GridAction::Right)?;
            }
            2 => {
                self.act(GridAction::Right)?;
                self.act(GridAction::Right)?;
            }
            _ => {
                self.act(GridAction::Left)?;
            }
        }
        Ok(())
    }

    fn walk_to(&mut self, dest: Pos) -> Result<(), String> {
        let (dist, parent) = self.bfs();
        if dist[idx(&self.w, dest)].is_none() {
            return Err(self.err(format!("{dest:?} is not reachable")));
        }
        let mut path = vec![dest];
        let mut p = dest;
        while let Some(q) = parent[idx(&self.w, p)] {
            path.push(q);
            p = q;
        }
        path.pop(); // the agent's cell
        path.reverse();
        for next in path {
            self.face(next)?;
            let front = at(&self.w, next.x, next.y);
            if front.kind == Kind::Door && front.state != DoorState::Open {
                self.act(GridAction::Toggle)?;
                let now = at(&self.w, next.x, next.y);
                if now.state != DoorState::Open {
                    return Err(self.err(format!("toggling {front:?} at {next:?} gave {now:?}")));
                }
            }
            self.act(GridAction::Forward)?;
            if self.w.agent_pos != next {
                return Err(self.err(format!("forward did not move onto {next:?}")));
            }
            if self.won {
                return Ok(());
            }
        }
        Ok(())
    }

    /// Goes next to `cell` (from the nearest reachable neighbour) and faces it.
    fn approach(&mut self, cell: Pos) -> Result<(), String> {
        let (dist, _) = self.bfs();
        let stand = neighbours(cell)
            .into_iter()
            .filter(|n| self.w.grid.contains(*n))
            .filter_map(|n| dist[idx(&self.w, n)].map(|d| (d, n)))
            .filter(|(_, n)| {
                let o = at(&self.w, n.x, n.y);
                o.kind != Kind::Goal && o.state != DoorState::Locked
            })
            .min_by_key(|(d, _)| *d)
            .map(|(_, n)| n)
            .ok_or_else(|| self.err(format!("no reachable cell next to {cell:?}")))?;
        self.walk_to(stand)?;
        self.face(cell)
    }

    fn next_to_door(&self, p: Pos) -> bool {
        neighbours(p)
            .into_iter()
            .any(|n| self.w.grid.get(n).is_some_and(|o| o.kind == Kind::Door))
    }

    /// Drops what the agent carries onto an empty cell other than `avoid`, preferring cells that
    /// are not next to a door (so that nothing dropped blocks a doorway).
    fn drop_somewhere(&mut self, avoid: Pos) -> Result<(), String> {
        let (dist, _) = self.bfs();
        let reachable = dist.iter().filter(|d| d.is_some()).count();
        let mut standing: Vec<(u32, Pos)> = cells(&self.w)
            .filter_map(|(p, o)| {
                let d = dist[idx(&self.w, p)]?;
                (o.kind != Kind::Goal && o.state != DoorState::Locked).then_some((d, p))
            })
            .collect();
        standing.sort_by_key(|&(d, p)| (d, p.y, p.x));
        // 2: next to nothing but empty cells and walls; 1: not next to a door; 0: anywhere.
        for strictness in [2, 1, 0] {
            for &(_, s) in &standing {
                for e in neighbours(s) {
                    let clear = neighbours(e).into_iter().all(|n| {
                        n == s
                            || self
                                .w
                                .grid
                                .get(n)
                                .is_none_or(|o| matches!(o.kind, Kind::Empty | Kind::Wall))
                    });
                    let ok = e != avoid
                        && self.w.grid.is_empty_at(e)
                        && (strictness < 1 || !self.next_to_door(e))
                        && (strictness < 2 || clear)
                        && (strictness < 1 || {
                            // Dropping there must not cut the walkable area in two.
                            let (d, _) = self.bfs_without(e);
                            d.iter().filter(|d| d.is_some()).count() + 1 == reachable
                        });
                    if ok {
                        self.walk_to(s)?;
                        self.face(e)?;
                        self.act(GridAction::Drop)?;
                        if self.w.carrying.is_some() {
                            return Err(self.err(format!("drop onto {e:?} failed")));
                        }
                        return Ok(());
                    }
                }
            }
        }
        Err(self.err("nowhere to drop the carried object".into()))
    }

    /// Picks up the object at `cell`, first dropping whatever the agent carries.
    fn pick(&mut self, cell: Pos) -> Result<(), String> {
        if self.w.carrying.is_some() {
            self.drop_somewhere(cell)?;
        }
        self.approach(cell)?;
        let before = at(&self.w, cell.x, cell.y);
        self.act(GridAction::Pickup)?;
        if self.w.carrying != Some(before) {
            return Err(self.err(format!("pickup of {before:?} at {cell:?} failed")));
        }
        Ok(())
    }

    /// Whether a reachable cell next to `p` can be stood on without unlocking anything.
    fn reachable_next_to(&self, dist: &[Option<u32>], p: Pos) -> bool {
        neighbours(p).into_iter().any(|n| {
            self.w
                .grid
                .get(n)
                .is_some_and(|o| o.state != DoorState::Locked)
                && dist[idx(&self.w, n)].is_some()
        })
    }

    /// Plays until success; returns the number of steps.
    fn play(mut self) -> Result<u32, String> {
        for _ in 0..300 {
            let (dist, _) = self.bfs();
            let objects: Vec<(Pos, Object)> = cells(&self.w).collect();
            let locked = |o: &Object| o.kind == Kind::Door && o.state == DoorState::Locked;
            // (a) First open any reachable locked door with the carried key (doors stay open), so
            // that below no reachable cell lies behind a locked door.
            if let Some(&(d, _)) = objects
                .iter()
                .find(|(p, o)| locked(o) && dist[idx(&self.w, *p)].is_some())
            {
                self.walk_to(d)?;
                continue;
            }
            match self.w.success {
                Success::ReachGoal => {
                    if let Some(&(g, _)) = objects
                        .iter()
                        .find(|(p, o)| o.kind == Kind::Goal && dist[idx(&self.w, *p)].is_some())
                    {
                        self.walk_to(g)?;
                        return if self.won {
                            Ok(self.steps)
                        } else {
                            Err(self.err("reached the goal without winning".into()))
                        };
                    }
                }
                Success::PickupTarget => {
                    if let Some(&(t, _)) = objects
                        .iter()
                        .find(|(p, o)| o.target && self.reachable_next_to(&dist, *p))
                    {
                        self.pick(t)?;
                        return if self.won {
                            Ok(self.steps)
                        } else {
                            Err(self.err("picked the target up without winning".into()))
                        };
                    }
                }
            }
            // (b) Open a reachable box.
            if let Some(&(b, _)) = objects
                .iter()
                .find(|(p, o)| o.kind == Kind::Box && self.reachable_next_to(&dist, *p))
            {
                self.approach(b)?;
                self.act(GridAction::Toggle)?;
                continue;
            }
            // (c) Move a ball that stands next to a door.
            if let Some(&(b, _)) = objects.iter().find(|(p, o)| {
                o.kind == Kind::Ball
                    && !o.target
                    && self.next_to_door(*p)
                    && self.reachable_next_to(&dist, *p)
            }) {
                self.pick(b)?;
                self.drop_somewhere(b)?;
                continue;
            }
            // (d) Fetch a key whose locked door can then be reached.
            let carried = self
                .w
                .carrying
                .filter(|c| c.kind == Kind::Key)
                .map(|c| c.color);
            if let Some(&(k, _)) = objects.iter().find(|(p, o)| {
                o.kind == Kind::Key
                    && Some(o.color) != carried
                    && self.reachable_next_to(&dist, *p)
                    && objects.iter().any(|(dp, d)| {
                        locked(d) && d.color == o.color && self.reachable_next_to(&dist, *dp)
                    })
            }) {
                self.pick(k)?;
                continue;
            }
            // (e) Unless the carried key still has a locked door to open, fetch any key of a
            // still locked door (the key may itself stand in the way to that door).
            let useful =
                carried.is_some_and(|c| objects.iter().any(|(_, d)| locked(d) && d.color == c));
            if !useful {
                if let Some(&(k, _)) = objects.iter().find(|(p, o)| {
                    o.kind == Kind::Key
                        && self.reachable_next_to(&dist, *p)
                        && objects.iter().any(|(_, d)| locked(d) && d.color == o.color)
                }) {
                    self.pick(k)?;
                    continue;
                }
            }
            // (f) Move an object that stands in the way (picking it up opens new cells).
            let reachable = dist.iter().filter(|d| d.is_some()).count();
            if let Some(&(b, _)) = objects.iter().find(|(p, o)| {
                matches!(o.kind, Kind::Key | Kind::Ball | Kind::Box)
                    && !o.target
                    && self.reachable_next_to(&dist, *p)
                    && self
                        .bfs_with(Pos::NONE, *p)
                        .0
                        .iter()
                        .filter(|d| d.is_some())
                        .count()
                        > reachable + 1
            }) {
                self.pick(b)?;
                self.drop_somewhere(b)?;
                continue;
            }
            return Err(self.err("stuck: nothing useful to do".into()));
        }
        Err(self.err("too many phases".into()))
    }
}

fn play(id: &str, seed: u64, w: &GridWorld) -> Result<u32, String> {
    Player {
        w: w.clone(),
        id,
        seed,
        steps: 0,
        won: false,
    }
    .play()
}

// ---------------------------------------------------------------------------------------------
// Tests common to every environment.

#[test]
fn the_test_table_covers_exactly_the_registry() {
    // The thesis' own levels (Playground, BallPit, ColorMaze) have their own tests in
    // tests/exploration_envs.rs; this table covers MiniGrid's.
    let registered: HashSet<&str> = ENVS
        .iter()
        .filter(|e| !e.description.starts_with("agir/thesis:"))
        .map(|e| e.id)
        .collect();
    let tabled: HashSet<&str> = SPECS.iter().map(|s| s.id).collect();
    let ids: HashSet<&str> = ENVS.iter().map(|e| e.id).collect();
    assert_eq!(ids.len(), ENVS.len(), "duplicate ids in ENVS");
    assert_eq!(tabled.len(), SPECS.len(), "duplicate ids in the test table");
    let missing: Vec<_> = registered.difference(&tabled).collect();
    let extra: Vec<_> = tabled.difference(&registered).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "registered but not tested: {missing:?}; tested but not registered: {extra:?}"
    );
}

fn same_world(a: &GridWorld, b: &GridWorld) -> Result<(), String> {
    let checks: [(&str, bool); 10] = [
        ("grid", a.grid == b.grid),
        ("agent_pos", a.agent_pos == b.agent_pos),
        ("agent_dir", a.agent_dir == b.agent_dir),
        ("carrying", a.carrying == b.carrying),
        ("step_count", a.step_count == b.step_count),
        ("max_steps", a.max_steps == b.max_steps),
        (
            "see_through_walls",
            a.see_through_walls == b.see_through_walls,
        ),
        ("view_size", a.view_size == b.view_size),
        ("mission", a.mission == b.mission),
        ("success", a.success == b.success),
    ];
    let diff: Vec<&str> = checks.iter().filter(|c| !c.1).map(|c| c.0).collect();
    if diff.is_empty() {
        Ok(())
    } else {
        Err(format!("differ in {diff:?}"))
    }
}

#[test]
fn generation_is_deterministic_and_independent_of_history() {
    for spec in SPECS {
        let id = spec.id;
        let worlds = sample(id);
        // A fresh environment, seeds in another order (high seeds first, each seed after a
        // different predecessor): the level of a seed does not depend on earlier resets.
        let mut env = make(id).unwrap();
        for seed in (0..SEEDS).rev().step_by(7) {
            env.generate(seed).unwrap();
            if let Err(e) = same_world(env.world(), &worlds[seed as usize]) {
                panic!(
                    "{id} seed {seed}: regenerating after other seeds gives another world: {e}\n{}\nvs\n{}",
                    describe(env.world()),
                    describe(&worlds[seed as usize])
                );
            }
        }
        // Env::reset generates the same level and writes its observation.
        let mut obs = vec![0u8; env.observation_space().len()];
        let mut obs2 = vec![0u8; obs.len()];
        for seed in [0, 1, 17, SEEDS - 1] {
            Env::reset(&mut env, seed, &mut obs);
            if let Err(e) = same_world(env.world(), &worlds[seed as usize]) {
                panic!("{id} seed {seed}: Env::reset differs from generate: {e}");
            }
            env.observe(&mut obs2);
            assert_eq!(
                obs, obs2,
                "{id} seed {seed}: reset's observation is not observe()'s"
            );
            assert!(
                obs.iter().any(|&b| b != 0),
                "{id} seed {seed}: reset wrote no observation"
            );
        }
        // Far seeds work too.
        for seed in [u64::MAX, u64::MAX / 3, 1 << 40] {
            let mut a = make(id).unwrap();
            let mut b = make(id).unwrap();
            a.generate(seed).unwrap();
            b.generate(seed).unwrap();
            if let Err(e) = same_world(a.world(), b.world()) {
                panic!("{id} seed {seed}: two environments give different worlds: {e}");
            }
        }
    }
}

#[test]
fn different_seeds_give_different_layouts() {
    for spec in SPECS {
        let id = spec.id;
        let worlds = sample(id);
        let key = |w: &GridWorld| (w.grid.cells().to_vec(), w.agent_pos, w.agent_dir);
        let distinct: HashSet<_> = worlds.iter().map(key).collect();
        if spec.family == FIXED {
            assert_eq!(
                distinct.len(),
                1,
                "{id}: a fixed-start Empty room is always the same"
            );
            continue;
        }
        let changes = worlds
            .windows(2)
            .filter(|p| key(&p[0]) != key(&p[1]))
            .count();
        assert!(
            changes * 2 >= worlds.len(),
            "{id}: only {changes} of {} consecutive seeds change the layout ({} distinct)",
            worlds.len() - 1,
            distinct.len()
        );
        let min_distinct = match spec.family {
            // The gap: x in [2, W-3], y in [1, H-2].
            Family::LavaGap => ((spec.w - 4) * (spec.w - 2)).min(20),
            _ => 20,
        };
        assert!(
            distinct.len() >= min_distinct,
            "{id}: only {} distinct layouts over {SEEDS} seeds",
            distinct.len()
        );
    }
}

#[test]
fn sizes_limits_missions_and_start_match_the_table() {
    for spec in SPECS {
        let id = spec.id;
        for (seed, w) in sample(id).iter().enumerate() {
            let ctx = format!("{id} seed {seed}");
            assert_eq!(
                (w.grid.width(), w.grid.height()),
                (spec.w, spec.h),
                "{ctx}: grid size"
            );
            assert_eq!(w.max_steps, spec.max_steps, "{ctx}: max_steps");
            assert_eq!(
                w.see_through_walls,
                matches!(spec.family, Family::Empty { .. }),
                "{ctx}: see_through_walls is true exactly for Empty"
            );
            if let Some(m) = mission_of(spec.family) {
                assert_eq!(w.mission, m, "{ctx}: mission");
            }
            let pickup = matches!(
                spec.family,
                Family::KeyCorridor { .. } | Family::OneDoor { .. } | Family::Quarters { .. }
            );
            assert_eq!(
                w.success,
                if pickup {
                    Success::PickupTarget
                } else {
                    Success::ReachGoal
                },
                "{ctx}: success condition"
            );
            assert_eq!(w.step_count, 0, "{ctx}: step_count");
            assert_eq!(w.carrying, None, "{ctx}: carrying");
            assert_eq!(w.view_size, 7, "{ctx}: view size");
            assert!(w.agent_dir < 4, "{ctx}: agent_dir {}", w.agent_dir);
            let start = w
                .grid
                .get(w.agent_pos)
                .unwrap_or_else(|| panic!("{ctx}: agent {:?} outside the grid", w.agent_pos));
            assert!(
                start.is_empty(),
                "{ctx}: the agent starts on {start:?} at {:?}",
                w.agent_pos
            );
            assert!(
                start.can_overlap(),
                "{ctx}: the start cell cannot be stood on"
            );
            let goals = of_kind(w, Kind::Goal).len();
            let targets = find(w, |o| o.target);
            if pickup {
                assert_eq!(goals, 0, "{ctx}: a pickup level has no goal");
                assert_eq!(targets.len(), 1, "{ctx}: exactly one target object");
                let t = targets[0].1;
                assert_eq!(t.kind, Kind::Ball, "{ctx}: the target is a ball");
                assert_eq!(
                    find(w, |o| o.kind == Kind::Ball && o.color == t.color).len(),
                    1,
                    "{ctx}: the target is the only {} ball",
                    t.color.name()
                );
            } else {
                assert_eq!(goals, 1, "{ctx}: exactly one goal");
                assert!(
                    targets.is_empty(),
                    "{ctx}: no target object in a goal level"
                );
            }
            // Boxes hold keys only in ObstructedMaze; no door is ever generated open.
            for (p, o) in cells(w) {
                if o.kind == Kind::Door {
                    assert_ne!(
                        o.state,
                        DoorState::Open,
                        "{ctx}: door at {p:?} generated open"
                    );
                }
                if o.kind != Kind::Box {
                    assert!(o.contains.is_none(), "{ctx}: {o:?} at {p:?} has contents");
                }
            }
            // Every level but MultiRoom's is closed by an outer wall ring.
            if !matches!(spec.family, Family::MultiRoom { .. }) {
                let (wd, ht) = (spec.w as i32, spec.h as i32);
                for (p, o) in cells(w) {
                    if p.x == 0 || p.y == 0 || p.x == wd - 1 || p.y == ht - 1 {
                        assert_eq!(o.kind, Kind::Wall, "{ctx}: border cell {p:?} is {o:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn every_level_is_solvable_in_the_abstract() {
    for spec in SPECS {
        let id = spec.id;
        let v0_blocked = matches!(
            spec.family,
            Family::Quarters {
                blocked: true,
                v1: false,
                ..
            }
        );
        for (seed, w) in sample(id).iter().enumerate() {
            if v0_blocked && lost_key(w) {
                continue; // v0 can lose a key (tested in v0_loses_keys_and_v1_never_does)
            }
            assert!(
                solvable(w),
                "{id} seed {seed}: the goal/target is not reachable\n{}",
                describe(w)
            );
        }
    }
}

#[test]
fn every_solvable_level_is_won_by_playing_it() {
    let mut report = Vec::new();
    for spec in SPECS {
        let id = spec.id;
        let mut longest = 0;
        for (seed, w) in sample(id).iter().enumerate() {
            if !solvable(w) {
                continue;
            }
            let steps = play(id, seed as u64, w).unwrap_or_else(|e| panic!("{e}"));
            assert!(
                steps <= w.max_steps,
                "{id} seed {seed}: the scripted player needed {steps} > max_steps {} steps",
                w.max_steps
            );
            longest = longest.max(steps);
        }
        report.push(format!("{id}: longest scripted win {longest} steps"));
    }
    eprintln!("{}", report.join("\n"));
}

// ---------------------------------------------------------------------------------------------
// Empty, DoorKey, LavaGap.

#[test]
fn empty_rooms() {
    for spec in SPECS {
        let Family::Empty { random } = spec.family else {
            continue;
        };
        let id = spec.id;
        let s = spec.w as i32;
        let mut dirs = HashSet::new();
        let mut starts = HashSet::new();
        for (seed, w) in sample(id).iter().enumerate() {
            let ctx = format!("{id} seed {seed}");
            for (p, o) in cells(w) {
                let border = p.x == 0 || p.y == 0 || p.x == s - 1 || p.y == s - 1;
                let expected = if border {
                    Kind::Wall
                } else if p == Pos::new(s - 2, s - 2) {
                    Kind::Goal
                } else {
                    Kind::Empty
                };
                assert_eq!(o.kind, expected, "{ctx}: cell {p:?}");
            }
            if random {
                assert!(
                    (1..=s - 2).contains(&w.agent_pos.x) && (1..=s - 2).contains(&w.agent_pos.y),
                    "{ctx}: start {:?} is not an inner cell",
                    w.agent_pos
                );
                assert_ne!(
                    w.agent_pos,
                    Pos::new(s - 2, s - 2),
                    "{ctx}: starts on the goal"
                );
            } else {
                assert_eq!(
                    (w.agent_pos, w.agent_dir),
                    (Pos::new(1, 1), 0),
                    "{ctx}: fixed start"
                );
            }
            dirs.insert(w.agent_dir);
            starts.insert(w.agent_pos);
        }
        if random {
            assert_eq!(dirs.len(), 4, "{id}: not every start direction was drawn");
            let free = ((s - 2) * (s - 2) - 1) as usize;
            if s <= 8 {
                assert_eq!(starts.len(), free, "{id}: not every free cell was a start");
            } else {
                assert!(
                    starts.len() >= 100,
                    "{id}: only {} start cells",
                    starts.len()
                );
            }
        }
    }
}

#[test]
fn doorkey_layouts() {
    for spec in SPECS {
        if spec.family != Family::DoorKey {
            continue;
        }
        let id = spec.id;
        let s = spec.w as i32;
        let mut splits = HashSet::new();
        let mut door_rows = HashSet::new();
        let mut dirs = HashSet::new();
        for (seed, w) in sample(id).iter().enumerate() {
            let ctx = format!("{id} seed {seed}");
            assert_eq!(
                at(w, s - 2, s - 2).kind,
                Kind::Goal,
                "{ctx}: goal at (W-2, H-2)"
            );
            let doors = of_kind(w, Kind::Door);
            assert_eq!(doors.len(), 1, "{ctx}: exactly one door\n{}", describe(w));
            let (door, d) = doors[0];
            assert_eq!(
                (d.color, d.state),
                (Color::Yellow, DoorState::Locked),
                "{ctx}: the door is yellow and locked"
            );
            let split = door.x;
            assert!(
                (2..=s - 3).contains(&split),
                "{ctx}: wall column {split} outside [2, W-3]"
            );
            assert!(
                (1..=s - 3).contains(&door.y),
                "{ctx}: door row {} outside [1, H-3]",
                door.y
            );
            for y in 0..s {
                if y != door.y {
                    assert_eq!(
                        at(w, split, y).kind,
                        Kind::Wall,
                        "{ctx}: the wall column {split} is open at y={y}"
                    );
                }
            }
            let keys = of_kind(w, Kind::Key);
            assert_eq!(keys.len(), 1, "{ctx}: exactly one key");
            assert_eq!(keys[0].1.color, Color::Yellow, "{ctx}: the key is yellow");
            assert!(keys[0].0.x < split, "{ctx}: the key is right of the wall");
            assert!(
                w.agent_pos.x < split,
                "{ctx}: the agent starts right of the wall"
            );
            // Nothing else: walls, one door, one key, one goal.
            let others = find(w, |o| {
                !matches!(
                    o.kind,
                    Kind::Empty | Kind::Wall | Kind::Door | Kind::Key | Kind::Goal
                )
            });
            assert!(others.is_empty(), "{ctx}: unexpected objects {others:?}");
            // Without the key the goal is out of reach.
            let no_key = flood(w, &HashSet::new());
            assert!(
                !no_key[idx(w, Pos::new(s - 2, s - 2))],
                "{ctx}: the goal is reachable without the key"
            );
            assert!(
                no_key[idx(w, keys[0].0)],
                "{ctx}: the key is not reachable from the start"
            );
            splits.insert(split);
            door_rows.insert(door.y);
            dirs.insert(w.agent_dir);
        }
        assert_eq!(
            splits.len(),
            (s - 4) as usize,
            "{id}: wall columns drawn {splits:?}, expected all of [2, {}]",
            s - 3
        );
        assert_eq!(
            door_rows.len(),
            (s - 3) as usize,
            "{id}: door rows drawn {door_rows:?}, expected all of [1, {}]",
            s - 3
        );
        assert_eq!(dirs.len(), 4, "{id}: start directions drawn {dirs:?}");
    }
}

#[test]
fn lavagap_layouts() {
    for spec in SPECS {
        if spec.family != Family::LavaGap {
            continue;
        }
        let id = spec.id;
        let s = spec.w as i32;
        let mut gaps = HashSet::new();
        for (seed, w) in sample(id).iter().enumerate() {
            let ctx = format!("{id} seed {seed}");
            assert_eq!(
                (w.agent_pos, w.agent_dir),
                (Pos::new(1, 1), 0),
                "{ctx}: start"
            );
            assert_eq!(at(w, s - 2, s - 2).kind, Kind::Goal, "{ctx}: goal");
            let lava = of_kind(w, Kind::Lava);
            assert_eq!(
                lava.len(),
                (s - 3) as usize,
                "{ctx}: a lava column of H-2 cells with one gap\n{}",
                describe(w)
            );
            let x = lava[0].0.x;
            assert!(
                lava.iter().all(|(p, _)| p.x == x),
                "{ctx}: lava in several columns"
            );
            assert!((2..=s - 3).contains(&x), "{ctx}: lava column {x}");
            let gap: Vec<i32> = (1..=s - 2)
                .filter(|&y| at(w, x, y).kind != Kind::Lava)
                .collect();
            assert_eq!(gap.len(), 1, "{ctx}: exactly one gap");
            assert_eq!(
                at(w, x, gap[0]).kind,
                Kind::Empty,
                "{ctx}: the gap is empty"
            );
            let others = find(w, |o| {
                !matches!(o.kind, Kind::Empty | Kind::Wall | Kind::Lava | Kind::Goal)
            });
            assert!(others.is_empty(), "{ctx}: unexpected objects {others:?}");
            gaps.insert((x, gap[0]));
        }
        assert_eq!(
            gaps.len(),
            ((s - 4) * (s - 2)) as usize,
            "{id}: not every gap position was drawn: {gaps:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// MultiRoom.

/// The rooms of a MultiRoom level, recovered by walking from the agent through the doors: the
/// interior cells of each room (row-major) and the door leading into each room after the first.
struct Chain {
    rooms: Vec<Vec<Pos>>,
    doors: Vec<(Pos, Object)>,
}

fn interior(w: &GridWorld, start: Pos) -> Vec<Pos> {
    let mut seen = HashSet::from([start]);
    let mut queue = VecDeque::from([start]);
    while let Some(p) = queue.pop_front() {
        for n in neighbours(p) {
            if let Some(o) = w.grid.get(n) {
                if !matches!(o.kind, Kind::Wall | Kind::Door) && seen.insert(n) {
                    queue.push_back(n);
                }
            }
        }
    }
    let mut v: Vec<Pos> = seen.into_iter().collect();
    v.sort_by_key(|p| (p.y, p.x));
    v
}

fn chain(w: &GridWorld, ctx: &str) -> Chain {
    let mut rooms = vec![interior(w, w.agent_pos)];
    let mut doors: Vec<(Pos, Object)> = Vec::new();
    loop {
        let room = rooms.last().unwrap();
        let mut exits: Vec<(Pos, Object)> = Vec::new();
        for &p in room {
            for n in neighbours(p) {
                if let Some(o) = w.grid.get(n) {
                    if o.kind == Kind::Door
                        && !exits.iter().any(|e| e.0 == n)
                        && doors.last().is_none_or(|d| d.0 != n)
                    {
                        exits.push((n, *o));
                    }
                }
            }
        }
        match exits.len() {
            0 => return Chain { rooms, doors },
            1 => {
                let (door, o) = exits[0];
                // The next room is on the other side of the door.
                let inside = neighbours(door)
                    .into_iter()
                    .find(|n| {
                        w.grid.get(*n).is_some_and(|c| c.kind != Kind::Wall) && !room.contains(n)
                    })
                    .unwrap_or_else(|| panic!("{ctx}: door {door:?} leads nowhere"));
                doors.push((door, o));
                rooms.push(interior(w, inside));
                assert!(rooms.len() <= 20, "{ctx}: the chain loops");
            }
            _ => panic!(
                "{ctx}: room {} has {} exit doors {exits:?}\n{}",
                rooms.len() - 1,
                exits.len(),
                describe(w)
            ),
        }
    }
}

#[test]
fn multiroom_layouts() {
    for spec in SPECS {
        let Family::MultiRoom { rooms: n, max_size } = spec.family else {
            continue;
        };
        let id = spec.id;
        let mut last_column_used = false;
        let (mut smallest, mut largest) = (i32::MAX, 0);
        for (seed, w) in sample(id).iter().enumerate() {
            let ctx = format!("{id} seed {seed}");
            let doors = of_kind(w, Kind::Door);
            assert_eq!(doors.len(), n - 1, "{ctx}: {n} rooms need {} doors", n - 1);
            for (p, d) in &doors {
                assert_eq!(
                    d.state,
                    DoorState::Closed,
                    "{ctx}: door at {p:?} is not closed"
                );
            }
            let items = find(w, |o| {
                matches!(
                    o.kind,
                    Kind::Key | Kind::Ball | Kind::Box | Kind::Lava | Kind::Floor
                )
            });
            assert!(items.is_empty(), "{ctx}: unexpected objects {items:?}");
            let c = chain(w, &ctx);
            assert_eq!(
                c.rooms.len(),
                n,
                "{ctx}: walking the doors from the agent visits {} rooms\n{}",
                c.rooms.len(),
                describe(w)
            );
            assert_eq!(c.doors.len(), n - 1, "{ctx}: the chain misses doors");
            for pair in c.doors.windows(2) {
                assert_ne!(
                    pair[0].1.color, pair[1].1.color,
                    "{ctx}: consecutive doors {:?} and {:?} share a colour",
                    pair[0].0, pair[1].0
                );
            }
            let goal = of_kind(w, Kind::Goal)[0].0;
            assert!(
                c.rooms[n - 1].contains(&goal),
                "{ctx}: the goal {goal:?} is not in the last room"
            );
            for (r, cells_of) in c.rooms.iter().enumerate() {
                let xs = cells_of.iter().map(|p| p.x);
                let ys = cells_of.iter().map(|p| p.y);
                let (x0, x1) = (xs.clone().min().unwrap(), xs.max().unwrap());
                let (y0, y1) = (ys.clone().min().unwrap(), ys.max().unwrap());
                let (iw, ih) = (x1 - x0 + 1, y1 - y0 + 1);
                smallest = smallest.min(iw).min(ih);
                largest = largest.max(iw).max(ih);
                assert_eq!(
                    (iw * ih) as usize,
                    cells_of.len(),
                    "{ctx}: room {r} is not a rectangle\n{}",
                    describe(w)
                );
                assert!(
                    (2..=max_size - 2).contains(&iw) && (2..=max_size - 2).contains(&ih),
                    "{ctx}: room {r} has a {iw} x {ih} interior, outside 2..={}",
                    max_size - 2
                );
                // Walls all around (the room is closed but for its doors).
                for x in x0 - 1..=x1 + 1 {
                    for y in [y0 - 1, y1 + 1] {
                        let k = at(w, x, y).kind;
                        assert!(
                            matches!(k, Kind::Wall | Kind::Door),
                            "{ctx}: room {r} wall cell ({x}, {y}) is {k:?}"
                        );
                    }
                }
                for y in y0 - 1..=y1 + 1 {
                    for x in [x0 - 1, x1 + 1] {
                        let k = at(w, x, y).kind;
                        assert!(
                            matches!(k, Kind::Wall | Kind::Door),
                            "{ctx}: room {r} wall cell ({x}, {y}) is {k:?}"
                        );
                    }
                }
            }
            // MiniGrid's bounds are asymmetric: a room may touch the last column but never the
            // last row (`topY + sizeY >= height` is rejected).
            let (wd, ht) = (spec.w as i32, spec.h as i32);
            for x in 0..wd {
                assert_eq!(
                    at(w, x, ht - 1).kind,
                    Kind::Empty,
                    "{ctx}: a room reaches the last row at x={x}"
                );
            }
            last_column_used |= (0..ht).any(|y| at(w, wd - 1, y).kind == Kind::Wall);
        }
        assert_eq!(
            (smallest, largest),
            (2, max_size - 2),
            "{id}: room interiors range over {smallest}..={largest}, expected 2..={}",
            max_size - 2
        );
        if n >= 6 {
            assert!(
                last_column_used,
                "{id}: no room ever touches the last column (x bound should be `>`)"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// KeyCorridor.

#[test]
fn keycorridor_layouts() {
    for spec in SPECS {
        let Family::KeyCorridor { s, r } = spec.family else {
            continue;
        };
        let id = spec.id;
        let step = s - 1;
        let mut rows_seen = HashSet::new();
        let mut offsets = HashSet::new();
        let mut facing_door = 0;
        for (seed, w) in sample(id).iter().enumerate() {
            let ctx = format!("{id} seed {seed}");
            let interior_x = |col: i32, x: i32| x > col * step && x < (col + 1) * step;
            let interior_y = |row: i32, y: i32| y > row * step && y < (row + 1) * step;
            // The locked door: on the left wall of a room of the right column.
            let locked = find(w, |o| o.kind == Kind::Door && o.state == DoorState::Locked);
            assert_eq!(
                locked.len(),
                1,
                "{ctx}: exactly one locked door\n{}",
                describe(w)
            );
            let (door, d) = locked[0];
            assert_eq!(
                door.x,
                2 * step,
                "{ctx}: the locked door is not on a left wall"
            );
            assert_ne!(door.y % step, 0, "{ctx}: the locked door is at a corner");
            let row = door.y / step;
            rows_seen.insert(row);
            offsets.insert(door.y % step);
            // Its key in the left column.
            let keys = of_kind(w, Kind::Key);
            assert_eq!(keys.len(), 1, "{ctx}: exactly one key");
            let (key, k) = keys[0];
            assert_eq!(k.color, d.color, "{ctx}: the key does not match the door");
            assert!(
                interior_x(0, key.x) && key.y % step != 0,
                "{ctx}: the key at {key:?} is not inside a left-column room"
            );
            // The target: the only ball, inside the locked room.
            let balls = of_kind(w, Kind::Ball);
            assert_eq!(balls.len(), 1, "{ctx}: exactly one ball");
            let (ball, b) = balls[0];
            assert!(b.target, "{ctx}: the ball is not the target");
            assert!(
                interior_x(2, ball.x) && interior_y(row, ball.y),
                "{ctx}: the ball at {ball:?} is not in the locked room (2, {row})"
            );
            assert_eq!(
                w.mission,
                format!("pick up the {} ball", b.color.name()),
                "{ctx}: mission"
            );
            let others = find(w, |o| matches!(o.kind, Kind::Box | Kind::Goal | Kind::Lava));
            assert!(others.is_empty(), "{ctx}: unexpected objects {others:?}");
            // The locked room has no other door.
            for x in 2 * step..=3 * step {
                for y in [row * step, (row + 1) * step] {
                    assert_eq!(
                        at(w, x, y).kind,
                        Kind::Wall,
                        "{ctx}: the locked room's wall ({x}, {y}) is open"
                    );
                }
            }
            for y in row * step..=(row + 1) * step {
                if y != door.y {
                    assert_eq!(
                        at(w, 2 * step, y).kind,
                        Kind::Wall,
                        "{ctx}: second opening in the locked room's left wall at y={y}"
                    );
                }
            }
            // The other doors are closed, unlocked.
            for (p, o) in of_kind(w, Kind::Door) {
                if p != door {
                    assert_eq!(o.state, DoorState::Closed, "{ctx}: door at {p:?}");
                }
            }
            // The middle column is one corridor.
            for j in 1..r {
                for x in s..=2 * s - 3 {
                    assert_eq!(
                        at(w, x, j * step).kind,
                        Kind::Empty,
                        "{ctx}: the corridor wall at ({x}, {}) was not removed",
                        j * step
                    );
                }
            }
            // The agent: in the middle column's middle room, not facing an object (a door can
            // be in front only when connect_all put it there, after place_agent: closed).
            let mid = r / 2;
            assert!(
                (step..=2 * step).contains(&w.agent_pos.x)
                    && (mid * step..=(mid + 1) * step).contains(&w.agent_pos.y),
                "{ctx}: the agent {:?} is not in room (1, {mid})",
                w.agent_pos
            );
            let front = w.grid.get(w.front_pos()).copied().unwrap_or(Object::WALL);
            assert!(
                matches!(front.kind, Kind::Empty | Kind::Wall)
                    || (front.kind == Kind::Door && front.state == DoorState::Closed),
                "{ctx}: the agent starts facing {front:?}"
            );
            facing_door += usize::from(front.kind == Kind::Door);
            // Key reachable without crossing the locked door, target only behind it.
            let no_key = flood(w, &HashSet::new());
            assert!(
                no_key[idx(w, key)],
                "{ctx}: the key is not reachable\n{}",
                describe(w)
            );
            assert!(
                !no_key[idx(w, ball)],
                "{ctx}: the ball is reachable without the key"
            );
            let with_key = flood(w, &HashSet::from([d.color]));
            assert!(
                with_key[idx(w, ball)],
                "{ctx}: the ball is not reachable with the key"
            );
            // connect_all: every room is reachable.
            for j in 0..r {
                for i in 0..3 {
                    let some = cells(w).any(|(p, _)| {
                        interior_x(i, p.x) && interior_y(j, p.y) && with_key[idx(w, p)]
                    });
                    assert!(
                        some,
                        "{ctx}: room ({i}, {j}) is not connected\n{}",
                        describe(w)
                    );
                }
            }
        }
        assert_eq!(
            rows_seen.len(),
            r as usize,
            "{id}: the locked room's row takes only {rows_seen:?}"
        );
        assert_eq!(
            offsets.len(),
            (s - 2) as usize,
            "{id}: the locked door's place on its wall takes only {offsets:?}"
        );
        eprintln!("{id}: the agent starts facing a door on {facing_door}/{SEEDS} seeds");
    }
}

// ---------------------------------------------------------------------------------------------
// ObstructedMaze.

const OM_STEP: i32 = 5; // room size 6, shared walls

fn om_room_of(p: Pos) -> Option<(i32, i32)> {
    (p.x % OM_STEP != 0 && p.y % OM_STEP != 0).then_some((p.x / OM_STEP, p.y / OM_STEP))
}

/// The doors on wall `k` (0 right, 1 down, 2 left, 3 up) of room (i, j), its corners excluded.
fn om_doors_on(w: &GridWorld, (i, j): (i32, i32), k: usize) -> Vec<(Pos, Object)> {
    let (x0, y0) = (i * OM_STEP, j * OM_STEP);
    (1..OM_STEP)
        .map(|t| match k {
            0 => Pos::new(x0 + OM_STEP, y0 + t),
            1 => Pos::new(x0 + t, y0 + OM_STEP),
            2 => Pos::new(x0, y0 + t),
            _ => Pos::new(x0 + t, y0),
        })
        .filter_map(|p| w.grid.get(p).map(|o| (p, *o)))
        .filter(|(_, o)| o.kind == Kind::Door)
        .collect()
}

fn locked_doors(w: &GridWorld) -> Vec<(Pos, Object)> {
    find(w, |o| o.kind == Kind::Door && o.state == DoorState::Locked)
}

/// The key colours (loose and in boxes) anywhere in the grid.
fn key_colors(w: &GridWorld) -> Vec<Color> {
    cells(w).filter_map(|(_, o)| key_color(&o)).collect()
}

/// Fewer keys than locked doors: a blocking ball overwrote a key or its box (v0).
fn overwritten_key(w: &GridWorld) -> bool {
    key_colors(w).len() < locked_doors(w).len()
}

/// Some locked door has no key of its colour anywhere (the semantics file's "lost a key").
fn lost_key(w: &GridWorld) -> bool {
    let keys = key_colors(w);
    locked_doors(w)
        .iter()
        .any(|(_, d)| !keys.contains(&d.color))
}

fn check_agent_start(w: &GridWorld, room: (i32, i32), ctx: &str) {
    assert_eq!(
        om_room_of(w.agent_pos),
        Some(room),
        "{ctx}: the agent {:?} is not inside room {room:?}",
        w.agent_pos
    );
    let front = w.grid.get(w.front_pos()).copied().unwrap_or(Object::WALL);
    assert!(
        matches!(front.kind, Kind::Empty | Kind::Wall),
        "{ctx}: the agent starts facing {front:?}"
    );
}

fn check_keys_and_boxes(w: &GridWorld, key_in_box: bool, ctx: &str) {
    for (p, o) in cells(w) {
        match o.kind {
            Kind::Key => assert!(!key_in_box, "{ctx}: loose key at {p:?} in a 'h' level"),
            Kind::Box => {
                assert!(key_in_box, "{ctx}: box at {p:?} in a level without boxes");
                assert_eq!(o.color, Color::Grey, "{ctx}: box at {p:?} is not grey");
                assert!(
                    o.contains.is_some_and(|c| c.kind == Kind::Key),
                    "{ctx}: box at {p:?} holds {:?}, not a key",
                    o.contains
                );
            }
            _ => {}
        }
    }
}

#[test]
fn obstructed_maze_one_door_layouts() {
    for spec in SPECS {
        let Family::OneDoor {
            key_in_box,
            blocked,
        } = spec.family
        else {
            continue;
        };
        let id = spec.id;
        let mut colors = HashSet::new();
        for (seed, w) in sample(id).iter().enumerate() {
            let ctx = format!("{id} seed {seed}");
            let doors = of_kind(w, Kind::Door);
            assert_eq!(doors.len(), 1, "{ctx}: exactly one door\n{}", describe(w));
            let (door, d) = doors[0];
            assert_eq!(d.state, DoorState::Locked, "{ctx}: the door is not locked");
            assert!(
                door.x == OM_STEP && (1..OM_STEP).contains(&door.y),
                "{ctx}: the door {door:?} is not on the rooms' shared wall"
            );
            colors.insert(d.color);
            check_keys_and_boxes(w, key_in_box, &ctx);
            let keys: Vec<(Pos, Color)> = cells(w)
                .filter_map(|(p, o)| key_color(&o).map(|c| (p, c)))
                .collect();
            assert_eq!(keys.len(), 1, "{ctx}: exactly one key");
            assert_eq!(keys[0].1, d.color, "{ctx}: the key does not match the door");
            assert_eq!(
                om_room_of(keys[0].0),
                Some((0, 0)),
                "{ctx}: the key is not in the agent's room"
            );
            let balls = of_kind(w, Kind::Ball);
            let green: Vec<_> = balls.iter().filter(|(_, o)| !o.target).collect();
            if blocked {
                assert_eq!(green.len(), 1, "{ctx}: exactly one blocking ball");
                assert_eq!(
                    (green[0].0, green[0].1.color),
                    (Pos::new(door.x - 1, door.y), Color::Green),
                    "{ctx}: the blocking ball is not green in front of the door"
                );
            } else {
                assert!(green.is_empty(), "{ctx}: unexpected balls {green:?}");
            }
            let target = find(w, |o| o.target)[0];
            assert_eq!(
                (target.1.kind, target.1.color),
                (Kind::Ball, Color::Blue),
                "{ctx}: the target is not the blue ball"
            );
            assert_eq!(
                om_room_of(target.0),
                Some((1, 0)),
                "{ctx}: the ball is not in the far room"
            );
            check_agent_start(w, (0, 0), &ctx);
            let no_key = flood(w, &HashSet::new());
            assert!(
                !no_key[idx(w, target.0)],
                "{ctx}: the ball is reachable without the key"
            );
        }
        assert_eq!(colors.len(), 6, "{id}: door colours drawn {colors:?}");
    }
}

#[test]
fn obstructed_maze_quarter_layouts() {
    let sides = [(2, 1), (1, 2), (0, 1), (1, 0)];
    let corners = [(2, 0), (2, 2), (0, 2), (0, 0)];
    for spec in SPECS {
        let Family::Quarters {
            agent_room,
            key_in_box,
            blocked,
            quarters,
            v1,
        } = spec.family
        else {
            continue;
        };
        let id = spec.id;
        let mut ball_rooms = HashSet::new();
        for (seed, w) in sample(id).iter().enumerate() {
            let ctx = format!("{id} seed {seed}");
            // Door colours: recover door_colors (a permutation) from the doors.
            let mut dc: HashMap<usize, Color> = HashMap::new();
            let mut note = |i: usize, c: Color, what: &str| {
                if let Some(&old) = dc.get(&i) {
                    assert_eq!(old, c, "{ctx}: {what} should have colour dc[{i}] = {old:?}");
                } else {
                    dc.insert(i, c);
                }
            };
            let one = |room: (i32, i32), k: usize| {
                let d = om_doors_on(w, room, k);
                assert_eq!(
                    d.len(),
                    1,
                    "{ctx}: room {room:?} wall {k} has {} doors\n{}",
                    d.len(),
                    describe(w)
                );
                d[0]
            };
            let mut side_locked: Vec<Vec<(Pos, Object, usize)>> = Vec::new();
            for (i, &side) in sides.iter().enumerate().take(quarters) {
                let (_, centre) = one((1, 1), i);
                assert_eq!(
                    centre.state,
                    DoorState::Closed,
                    "{ctx}: centre door {i} is not closed and unlocked"
                );
                note(i, centre.color, "centre door");
                let mut locked = Vec::new();
                for (k, ci) in [((i + 3) % 4, (i + 5) % 6), ((i + 1) % 4, (i + 1) % 6)] {
                    let (p, d) = one(side, k);
                    assert_eq!(
                        d.state,
                        DoorState::Locked,
                        "{ctx}: side {side:?} wall {k} door is not locked"
                    );
                    note(ci, d.color, &format!("side {side:?} wall {k} door"));
                    locked.push((p, d, k));
                }
                side_locked.push(locked);
            }
            let distinct: HashSet<Color> = dc.values().copied().collect();
            assert_eq!(
                distinct.len(),
                dc.len(),
                "{ctx}: door colours {dc:?} are not a permutation"
            );
            let expected_indices: HashSet<usize> = match quarters {
                1 => [0, 1, 5].into(),
                2 => [0, 1, 2, 5].into(),
                _ => (0..6).collect(),
            };
            assert_eq!(
                dc.keys().copied().collect::<HashSet<_>>(),
                expected_indices,
                "{ctx}: colour indices"
            );
            let all_doors = of_kind(w, Kind::Door);
            assert_eq!(
                all_doors.len(),
                3 * quarters,
                "{ctx}: {} doors for {quarters} quarters",
                all_doors.len()
            );
            if quarters == 4 {
                // Colours dc[1] and dc[2] are each on two locked doors.
                for c in [dc[&1], dc[&2]] {
                    let n = locked_doors(w).iter().filter(|(_, d)| d.color == c).count();
                    assert_eq!(n, 2, "{ctx}: {c:?} is on {n} locked doors, not 2");
                }
            }
            // Blocking balls and keys, per side room.
            check_keys_and_boxes(w, key_in_box, &ctx);
            let green = find(w, |o| o.kind == Kind::Ball && !o.target);
            let n_locked = 2 * quarters;
            assert_eq!(
                green.len(),
                if blocked { n_locked } else { 0 },
                "{ctx}: blocking balls"
            );
            for (q, locked) in side_locked.iter().enumerate() {
                let side = sides[q];
                let mut want: Vec<Color> = Vec::new();
                for &(p, d, k) in locked {
                    want.push(d.color);
                    if blocked {
                        let inside = add(p, (k + 2) % 4);
                        let b = at(w, inside.x, inside.y);
                        assert_eq!(
                            (b.kind, b.color),
                            (Kind::Ball, Color::Green),
                            "{ctx}: no green ball in front of the locked door at {p:?}"
                        );
                    }
                }
                let mut have: Vec<Color> = cells(w)
                    .filter(|(p, _)| om_room_of(*p) == Some(side))
                    .filter_map(|(_, o)| key_color(&o))
                    .collect();
                want.sort_by_key(|c| *c as u8);
                have.sort_by_key(|c| *c as u8);
                if v1 || !blocked {
                    assert_eq!(
                        have, want,
                        "{ctx}: the keys in side room {side:?} do not match its locked doors"
                    );
                } else {
                    assert!(
                        have.iter().all(|c| want.contains(c)) && have.len() <= want.len(),
                        "{ctx}: side room {side:?} holds keys {have:?} for doors {want:?}"
                    );
                }
            }
            let outside: Vec<_> = cells(w)
                .filter(|(p, o)| {
                    key_color(o).is_some()
                        && !om_room_of(*p).is_some_and(|r| sides[..quarters].contains(&r))
                })
                .collect();
            assert!(
                outside.is_empty(),
                "{ctx}: keys outside side rooms {outside:?}"
            );
            // The target: the blue ball in a corner room.
            let target = find(w, |o| o.target)[0];
            assert_eq!(
                (target.1.kind, target.1.color),
                (Kind::Ball, Color::Blue),
                "{ctx}: the target is not the blue ball"
            );
            let room = om_room_of(target.0)
                .unwrap_or_else(|| panic!("{ctx}: the target {:?} is on a wall", target.0));
            assert!(
                corners[..quarters].contains(&room),
                "{ctx}: the ball is in room {room:?}, not in {:?}",
                &corners[..quarters]
            );
            ball_rooms.insert(room);
            check_agent_start(w, agent_room, &ctx);
        }
        assert_eq!(
            ball_rooms.len(),
            quarters,
            "{id}: the ball was only in {ball_rooms:?}"
        );
    }
}

#[test]
fn obstructed_maze_door_colours_are_a_random_permutation() {
    // Over seeds, every colour shows up as dc[0] (the centre's right door) of Full.
    let id = "MiniGrid-ObstructedMaze-Full-v1";
    let mut first = HashSet::new();
    for w in sample(id).iter() {
        first.insert(om_doors_on(w, (1, 1), 0)[0].1.color);
    }
    assert_eq!(
        first.len(),
        COLOR_NAMES.len(),
        "{id}: dc[0] only took {first:?}"
    );
}

#[test]
fn v0_loses_keys_and_v1_never_does() {
    let mut report = Vec::new();
    for name in ["2Dlhb", "1Q", "2Q", "Full"] {
        let id0 = ENVS
            .iter()
            .find(|e| e.id == format!("MiniGrid-ObstructedMaze-{name}-v0"))
            .unwrap()
            .id;
        let id1 = ENVS
            .iter()
            .find(|e| e.id == format!("MiniGrid-ObstructedMaze-{name}-v1"))
            .unwrap()
            .id;
        let (s0, s1) = (sample(id0), sample(id1));
        let quarters = match spec_of(id0).family {
            Family::Quarters { quarters, .. } => quarters,
            _ => unreachable!(),
        };
        let (mut lost, mut identical) = (0, 0);
        for seed in 0..SEEDS as usize {
            let (w0, w1) = (&s0[seed], &s1[seed]);
            assert!(
                !overwritten_key(w1) && !lost_key(w1),
                "{id1} seed {seed}: v1 lost a key\n{}",
                describe(w1)
            );
            assert!(solvable(w1), "{id1} seed {seed}: not solvable");
            let same = same_world(w0, w1).is_ok();
            assert_eq!(
                same,
                !overwritten_key(w0),
                "{name} seed {seed}: v0 and v1 should differ exactly when v0 overwrote a key \
                 (same: {same})\nv0:\n{}v1:\n{}",
                describe(w0),
                describe(w1)
            );
            identical += usize::from(same);
            if lost_key(w0) {
                lost += 1;
                if quarters == 1 {
                    // The only key that can be overwritten opens the way to the ball.
                    assert!(
                        !solvable(w0),
                        "{id0} seed {seed}: lost its key yet is solvable"
                    );
                }
            } else {
                assert!(
                    solvable(w0),
                    "{id0} seed {seed}: has its keys but is not solvable"
                );
            }
        }
        let rate = lost as f64 / SEEDS as f64;
        report.push(format!(
            "{name}: v0 lost a key on {lost}/{SEEDS} seeds, identical to v1 on {identical}/{SEEDS}"
        ));
        assert!(
            (0.03..=0.20).contains(&rate),
            "{id0}: lost a key on {lost}/{SEEDS} seeds, expected 3%-20% (MiniGrid: 24/300 or 46/300)"
        );
    }
    eprintln!("{}", report.join("\n"));
}
