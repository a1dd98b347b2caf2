//! The environments of thesis ch. 3 (DoWhaM): Playground, BallPit, ColorMaze, and the rewardless
//! option of every environment, checked on many seeds.

use std::collections::{HashMap, HashSet, VecDeque};

use agir_core::{Env, Step};
use agir_grid::envs::color_maze::{BALL_ROOM, BOX_ROOM, COLORED_ROOMS, FIRST_COLORED_ROOM};
use agir_grid::envs::playground::{OBJECTS, PLAYGROUND_START};
use agir_grid::envs::{make, Rewardless, ENVS};
use agir_grid::grid::DIR_TO_VEC;
use agir_grid::{Color, DoorState, GridAction, GridEnv, GridWorld, Kind, Object, Pos};

const SEEDS: u64 = 200;

// ---------------------------------------------------------------------------------------------
// Helpers: grid scans, reachability, a scripted player on the real dynamics.

fn cells(w: &GridWorld) -> impl Iterator<Item = (Pos, Object)> + '_ {
    let width = w.grid.width();
    w.grid
        .cells()
        .iter()
        .enumerate()
        .map(move |(i, &o)| (Pos::new((i % width) as i32, (i / width) as i32), o))
}

fn find(w: &GridWorld, f: impl Fn(&Object) -> bool) -> Vec<Pos> {
    cells(w).filter(|(_, o)| f(o)).map(|(p, _)| p).collect()
}

fn neighbours(p: Pos) -> impl Iterator<Item = Pos> {
    DIR_TO_VEC
        .iter()
        .map(move |&(dx, dy)| Pos::new(p.x + dx, p.y + dy))
}

/// The cells reachable from the agent through cells `pass` accepts.
fn reachable(w: &GridWorld, pass: impl Fn(Pos, &Object) -> bool) -> HashSet<Pos> {
    let mut seen = HashSet::from([w.agent_pos]);
    let mut queue = VecDeque::from([w.agent_pos]);
    while let Some(p) = queue.pop_front() {
        for n in neighbours(p) {
            if let Some(o) = w.grid.get(n) {
                if !seen.contains(&n) && pass(n, o) {
                    seen.insert(n);
                    queue.push_back(n);
                }
            }
        }
    }
    seen
}

/// Walkable cells and doors in any state; objects are obstacles.
fn through_doors(_: Pos, o: &Object) -> bool {
    o.can_overlap() || o.kind == Kind::Door
}

/// What the player steps: a plain or a rewardless environment.
trait Playable {
    fn world(&self) -> &GridWorld;
    fn act(&mut self, a: GridAction) -> Step;
}

impl Playable for GridEnv {
    fn world(&self) -> &GridWorld {
        GridEnv::world(self)
    }
    fn act(&mut self, a: GridAction) -> Step {
        let mut obs = [0u8; 147];
        self.step_action(a, &mut obs)
    }
}

impl Playable for Rewardless {
    fn world(&self) -> &GridWorld {
        Rewardless::world(self)
    }
    fn act(&mut self, a: GridAction) -> Step {
        let mut obs = [0u8; 147];
        self.step_action(a, &mut obs)
    }
}

/// Plays scripted moves, recording every step.
struct Player<'a, E: Playable> {
    env: &'a mut E,
    steps: Vec<Step>,
}

impl<'a, E: Playable> Player<'a, E> {
    fn new(env: &'a mut E) -> Self {
        Player {
            env,
            steps: Vec::new(),
        }
    }

    fn w(&self) -> &GridWorld {
        self.env.world()
    }

    fn act(&mut self, a: GridAction) -> Step {
        let s = self.env.act(a);
        self.steps.push(s);
        s
    }

    /// Cells the player may walk through: free cells (not the goal or lava unless it is the
    /// destination), closed doors, locked doors it has the key of.
    fn passable(&self, p: Pos, dest: Pos) -> bool {
        let Some(o) = self.w().grid.get(p) else {
            return false;
        };
        match o.kind {
            Kind::Goal | Kind::Lava => p == dest,
            Kind::Door => match o.state {
                DoorState::Locked => self
                    .w()
                    .carrying
                    .is_some_and(|k| k.kind == Kind::Key && k.color == o.color),
                _ => true,
            },
            _ => o.can_overlap(),
        }
    }

    /// A shortest path (excluding the start) to any cell of `dests`.
    fn path_to(&self, dests: &[Pos]) -> Option<Vec<Pos>> {
        let start = self.w().agent_pos;
        let mut prev: HashMap<Pos, Pos> = HashMap::new();
        let mut queue = VecDeque::from([start]);
        let mut seen = HashSet::from([start]);
        while let Some(p) = queue.pop_front() {
            if dests.contains(&p) {
                let mut path = vec![p];
                let mut c = p;
                while let Some(&q) = prev.get(&c) {
                    if q == start {
                        break;
                    }
                    path.push(q);
                    c = q;
                }
                path.reverse();
                return Some(if p == start { vec![] } else { path });
            }
            for n in neighbours(p) {
                let dest = *dests.iter().find(|&&d| d == n).unwrap_or(&Pos::NONE);
                if !seen.contains(&n) && self.passable(n, dest) {
                    seen.insert(n);
                    prev.insert(n, p);
                    queue.push_back(n);
                }
            }
        }
        None
    }

    fn face(&mut self, t: Pos) {
        let a = self.w().agent_pos;
        let d = DIR_TO_VEC
            .iter()
            .position(|&v| v == (t.x - a.x, t.y - a.y))
            .expect("facing a neighbour") as u8;
        while self.w().agent_dir != d {
            let turn = if (d + 4 - self.w().agent_dir) % 4 == 1 {
                GridAction::Right
            } else {
                GridAction::Left
            };
            self.act(turn);
        }
    }

    /// Walks to one of `dests`, opening the doors on the way; the last step's result.
    fn walk(&mut self, dests: &[Pos]) -> Option<Step> {
        let path = self.path_to(dests)?;
        let mut last = None;
        for p in path {
            self.face(p);
            let o = *self.w().grid.get(p).unwrap();
            if o.kind == Kind::Door && o.state != DoorState::Open {
                self.act(GridAction::Toggle);
            }
            last = Some(self.act(GridAction::Forward));
            assert_eq!(self.w().agent_pos, p, "the planned move happened");
        }
        last
    }

    /// Walks next to `t` and faces it.
    fn reach(&mut self, t: Pos) -> bool {
        let dests: Vec<Pos> = neighbours(t).collect();
        if self.walk(&dests).is_none() && !dests.contains(&self.w().agent_pos) {
            return false;
        }
        self.face(t);
        true
    }
}

/// A random walk biased towards interactions.
struct Lcg(u64);

impl Lcg {
    fn action(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let r = (self.0 >> 33) as u32;
        if r & 1 == 0 {
            (r >> 1) % 7
        } else {
            2 + (r >> 1) % 4
        }
    }
}

fn generated(id: &str, seed: u64) -> GridWorld {
    let mut env = make(id).unwrap();
    env.generate(seed).unwrap();
    env.world().clone()
}

// ---------------------------------------------------------------------------------------------
// Playground.

const PLAYGROUND: &str = "MiniGrid-Playground-v0";

#[test]
fn playground_objects_are_fixed_and_their_colours_vary() {
    let mut colors: HashMap<Pos, HashSet<Color>> = HashMap::new();
    let mut dirs = HashSet::new();
    let mut layouts = HashSet::new();
    let mut env = make(PLAYGROUND).unwrap();
    for seed in 0..SEEDS {
        env.generate(seed).unwrap();
        let w = env.world();
        assert_eq!((w.grid.width(), w.grid.height()), (14, 14));
        assert_eq!(w.max_steps, 200);
        assert_eq!(w.agent_pos, PLAYGROUND_START);
        assert_eq!(w.agent_pos, Pos::new(7, 7));
        dirs.insert(w.agent_dir);
        let objects: Vec<(Pos, Kind)> = cells(w)
            .filter(|(p, o)| {
                let border = p.x == 0 || p.y == 0 || p.x == 13 || p.y == 13;
                if border {
                    assert_eq!(*o, Object::WALL, "outer wall at {p:?}");
                }
                !border && !o.is_empty()
            })
            .map(|(p, o)| {
                colors.entry(p).or_default().insert(o.color);
                assert!(
                    o.contains.is_none() && !o.target,
                    "plain objects, empty boxes"
                );
                (p, o.kind)
            })
            .collect();
        assert_eq!(objects.len(), 12);
        layouts.insert(objects);
    }
    assert_eq!(layouts.len(), 1, "objects at the same places every episode");
    let layout = layouts.into_iter().next().unwrap();
    for (kind, pos) in OBJECTS {
        assert!(layout.contains(&(pos, kind)), "{kind:?} at {pos:?}");
        // In a corner of the inner area: within 2 cells of two walls.
        assert!(pos.x.min(13 - pos.x) <= 3 && pos.y.min(13 - pos.y) <= 3);
    }
    for k in [Kind::Key, Kind::Ball, Kind::Box] {
        assert_eq!(layout.iter().filter(|(_, kk)| *kk == k).count(), 4);
    }
    for (p, c) in &colors {
        assert!(c.len() >= 3, "colours at {p:?} vary: {c:?}");
    }
    assert_eq!(dirs.len(), 4, "random start direction");
    // Every object can be reached (next to a free reachable cell) without moving another.
    let w = env.world();
    let free = reachable(w, |_, o| o.can_overlap());
    for (_, pos) in OBJECTS {
        assert!(
            neighbours(pos).any(|n| free.contains(&n)),
            "{pos:?} reachable"
        );
    }
}

#[test]
fn playground_is_rewardless_and_truncated_at_200() {
    let mut env = make(PLAYGROUND).unwrap();
    let mut obs = [0u8; 147];
    let mut rng = Lcg(7);
    let mut effective_pickups = 0;
    for seed in 0..20 {
        env.reset(seed, &mut obs);
        for t in 1..=200u32 {
            let a = rng.action();
            let st = env.step(&a, &mut obs).unwrap();
            effective_pickups += usize::from(a == 3 && st.feedback.effective);
            assert_eq!(st.reward, 0.0);
            assert!(!st.terminated);
            assert_eq!(st.truncated, t == 200, "step {t}");
        }
    }
    assert!(
        effective_pickups > 0,
        "the random policy interacted with objects"
    );
}

// ---------------------------------------------------------------------------------------------
// BallPit.

const BALLPIT: [(&str, Option<usize>); 4] = [
    ("MiniGrid-BallPit-N4-S6-None-v0", Some(0)),
    ("MiniGrid-BallPit-N4-S6-Small-v0", Some(1)),
    ("MiniGrid-BallPit-N4-S6-More-v0", Some(3)),
    ("MiniGrid-BallPit-N4-S6-Max-v0", None),
];

/// The room interiors in chain order: connected components of non-wall, non-door cells, found
/// from the agent's room through the doors.
fn rooms(w: &GridWorld) -> Vec<HashSet<Pos>> {
    let inside = |o: &Object| !matches!(o.kind, Kind::Wall | Kind::Door);
    let mut rooms: Vec<HashSet<Pos>> = Vec::new();
    let mut frontier = vec![w.agent_pos];
    let mut doors_seen = HashSet::new();
    while let Some(seed) = frontier.pop() {
        if rooms.iter().any(|r| r.contains(&seed)) {
            continue;
        }
        let mut room = HashSet::from([seed]);
        let mut queue = VecDeque::from([seed]);
        while let Some(p) = queue.pop_front() {
            for n in neighbours(p) {
                let Some(o) = w.grid.get(n) else { continue };
                if inside(o) && room.insert(n) {
                    queue.push_back(n);
                } else if o.kind == Kind::Door && doors_seen.insert(n) {
                    // The cell on the other side of the door.
                    frontier.push(Pos::new(2 * n.x - p.x, 2 * n.y - p.y));
                }
            }
        }
        rooms.push(room);
    }
    rooms
}

fn is_distractor(o: &Object) -> bool {
    matches!(o.kind, Kind::Key | Kind::Ball | Kind::Box)
}

/// Whether an object could still go on `p` under BallPit's rule.
fn could_take(w: &GridWorld, p: Pos) -> bool {
    if p == w.agent_pos || !w.grid.is_empty_at(p) {
        return false;
    }
    if neighbours(p).any(|n| w.grid.get(n).is_some_and(|o| o.kind == Kind::Door)) {
        return false;
    }
    let reached = reachable(w, |c, o| c != p && through_doors(c, o));
    find(w, |o| matches!(o.kind, Kind::Door | Kind::Goal))
        .iter()
        .all(|d| reached.contains(d))
}

#[test]
fn ballpit_distractors_per_room_never_block_the_way() {
    let mut envs: Vec<GridEnv> = BALLPIT.iter().map(|(id, _)| make(id).unwrap()).collect();
    let mut base = make("MiniGrid-MultiRoom-N4-S6-v0").unwrap();
    let mut totals = [0usize; 4];
    let mut full_rooms = 0;
    for seed in 0..SEEDS {
        base.generate(seed).unwrap();
        let b = base.world().clone();
        let mut counts_of: Vec<Vec<usize>> = Vec::new();
        for (v, ((id, n), env)) in BALLPIT.iter().zip(&mut envs).enumerate() {
            env.generate(seed).unwrap();
            let w = env.world();
            // The MultiRoom level underneath, unchanged.
            assert_eq!(w.agent_pos, b.agent_pos, "{id} seed {seed}");
            assert_eq!(w.agent_dir, b.agent_dir);
            assert_eq!(
                (w.max_steps, &w.mission, w.success),
                (80, &b.mission, b.success)
            );
            for ((p, o), ob) in cells(w).zip(b.grid.cells()) {
                if is_distractor(&o) {
                    assert!(
                        ob.is_empty(),
                        "{id} seed {seed}: object on a used cell {p:?}"
                    );
                    assert!(o.contains.is_none() && !o.target);
                    assert!(p != w.agent_pos);
                    assert!(
                        !neighbours(p).any(|q| w.grid.get(q).is_some_and(|c| c.kind == Kind::Door)),
                        "{id} seed {seed}: object next to a door at {p:?}"
                    );
                } else {
                    assert_eq!(o, *ob, "{id} seed {seed} at {p:?}");
                }
            }
            // Objects as obstacles, doors passable: every door and the goal reachable.
            let reached = reachable(w, through_doors);
            for d in find(w, |o| matches!(o.kind, Kind::Door | Kind::Goal)) {
                assert!(reached.contains(&d), "{id} seed {seed}: {d:?} cut off");
            }
            let rs = rooms(w);
            assert_eq!(rs.len(), 4, "{id} seed {seed}: 4 rooms");
            let counts: Vec<usize> = rs
                .iter()
                .map(|r| {
                    r.iter()
                        .filter(|p| w.grid.get(**p).is_some_and(is_distractor))
                        .count()
                })
                .collect();
            for (room, &c) in rs.iter().zip(&counts) {
                let full = !room.iter().any(|&p| could_take(w, p));
                match n {
                    Some(n) => assert!(
                        c == *n || (c < *n && full),
                        "{id} seed {seed}: {c} objects in a room that is not full"
                    ),
                    None => {
                        assert!(full, "{id} seed {seed}: Max left room space");
                        full_rooms += 1;
                    }
                }
            }
            totals[v] += counts.iter().sum::<usize>();
            counts_of.push(counts);
        }
        // Same layout, more objects room by room (Max is a maximal filling, drawn at random, so
        // it is only sure to beat Small; it beats More on average, below).
        let (small, more, max) = (&counts_of[1], &counts_of[2], &counts_of[3]);
        for (r, ((&s, &m), &x)) in small.iter().zip(more).zip(max).enumerate() {
            assert!(s <= m && s <= x, "seed {seed} room {r}: {s} {m} {x}");
        }
    }
    let per_room = |v: usize| totals[v] as f64 / (4 * SEEDS) as f64;
    assert_eq!(totals[0], 0);
    assert!(per_room(1) > 0.99, "Small: {}", per_room(1));
    assert!(per_room(2) > 2.5, "More: {}", per_room(2));
    assert!(per_room(3) > per_room(2) + 1.0, "Max: {}", per_room(3));
    eprintln!(
        "objects per room: Small {:.2}, More {:.2}, Max {:.2}",
        per_room(1),
        per_room(2),
        per_room(3)
    );
    assert_eq!(full_rooms, 4 * SEEDS as usize);
}

#[test]
fn ballpit_is_solved_without_touching_an_object() {
    for (id, _) in BALLPIT {
        let mut env = make(id).unwrap();
        for seed in 0..50 {
            env.generate(seed).unwrap();
            let before = env.world().clone();
            let goal = find(&before, |o| o.kind == Kind::Goal)[0];
            let mut p = Player::new(&mut env);
            let last = p.walk(&[goal]).expect("a path to the goal");
            assert!(last.terminated && last.reward > 0.0, "{id} seed {seed}");
            assert!(p.steps.iter().all(|s| !s.feedback.rejected));
            assert!(
                p.steps.len() <= 80,
                "{id} seed {seed}: {} steps",
                p.steps.len()
            );
            let w = env.world();
            for (q, o) in cells(&before).filter(|(_, o)| is_distractor(o)) {
                assert_eq!(*w.grid.get(q).unwrap(), o, "objects untouched");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// ColorMaze.

const COLOR_MAZE: &str = "MiniGrid-ColorMaze-v0";

fn room_interior(col: usize) -> impl Iterator<Item = Pos> {
    let x0 = col as i32 * 5;
    (1..5).flat_map(move |y| (1..5).map(move |x| Pos::new(x0 + x, y)))
}

#[test]
fn color_maze_layout() {
    let mut palettes = HashSet::new();
    let mut per_room: Vec<HashSet<Color>> = vec![HashSet::new(); COLORED_ROOMS];
    let mut door_colors = HashSet::new();
    let mut box_with_key_first = HashSet::new();
    for seed in 0..SEEDS {
        let w = generated(COLOR_MAZE, seed);
        assert_eq!((w.grid.width(), w.grid.height()), (36, 6));
        assert_eq!(w.max_steps, 576);
        assert_eq!(w.mission, "pick up the blue ball");
        // The agent in the first coloured room.
        assert_eq!(w.agent_pos.x / 5, FIRST_COLORED_ROOM as i32);
        assert!(w.agent_pos.x % 5 != 0, "inside the room's walls");
        // Coloured rooms: every interior cell a floor tile of the room's colour.
        let mut palette = Vec::new();
        for (k, seen) in per_room.iter_mut().enumerate() {
            let cs: HashSet<(Kind, Color)> = room_interior(FIRST_COLORED_ROOM + k)
                .map(|p| {
                    let o = w.grid.get(p).unwrap();
                    (o.kind, o.color)
                })
                .collect();
            assert_eq!(cs.len(), 1, "seed {seed}: one floor per room: {cs:?}");
            let (kind, color) = cs.into_iter().next().unwrap();
            assert_eq!(kind, Kind::Floor);
            seen.insert(color);
            palette.push(color);
        }
        assert_eq!(
            palette.iter().collect::<HashSet<_>>().len(),
            COLORED_ROOMS,
            "distinct colours"
        );
        palettes.insert(palette);
        // The distractor room, the box room and the ball room have no floor tiles.
        for col in [0, BOX_ROOM, BALL_ROOM] {
            assert!(room_interior(col).all(|p| w.grid.get(p).unwrap().kind != Kind::Floor));
        }
        assert!(
            room_interior(0).all(|p| w.grid.is_empty_at(p)),
            "the distractor is empty"
        );
        // Openings (no doors) between rooms 0..5, one locked door between 5 and 6.
        for col in 1..=BOX_ROOM {
            let x = col as i32 * 5;
            let gaps: Vec<i32> = (1..5)
                .filter(|&y| w.grid.is_empty_at(Pos::new(x, y)))
                .collect();
            assert_eq!(gaps.len(), 1, "seed {seed}: one opening in wall x = {x}");
            assert!((0..6).all(|y| w.grid.get(Pos::new(x, y)).unwrap().kind != Kind::Door));
        }
        let doors = find(&w, |o| o.kind == Kind::Door);
        assert_eq!(doors.len(), 1, "seed {seed}: exactly one door");
        let door = doors[0];
        let d = *w.grid.get(door).unwrap();
        assert_eq!(d.state, DoorState::Locked);
        assert_eq!(
            door.x,
            BALL_ROOM as i32 * 5,
            "between the box room and the ball room"
        );
        door_colors.insert(d.color);
        // Two grey boxes in the box room, exactly one hiding the door's key; no other keys.
        let boxes: Vec<(Pos, Object)> = cells(&w).filter(|(_, o)| o.kind == Kind::Box).collect();
        assert_eq!(boxes.len(), 2);
        let opening = Pos::new(
            BOX_ROOM as i32 * 5,
            (1..5)
                .find(|&y| w.grid.is_empty_at(Pos::new(BOX_ROOM as i32 * 5, y)))
                .unwrap(),
        );
        assert!(boxes.iter().all(|(p, o)| o.color == Color::Grey
            && p.x / 5 == BOX_ROOM as i32
            && p.x % 5 != 0
            && !neighbours(*p).any(|n| n == door || n == opening)));
        let keyed: Vec<_> = boxes.iter().filter(|(_, o)| o.contains.is_some()).collect();
        assert_eq!(keyed.len(), 1, "seed {seed}: one box hides the key");
        let c = keyed[0].1.contains.unwrap();
        assert_eq!((c.kind, c.color), (Kind::Key, d.color));
        let empty_box = boxes.iter().find(|b| b.1.contains.is_none()).unwrap().0;
        box_with_key_first.insert((keyed[0].0.x, keyed[0].0.y) < (empty_box.x, empty_box.y));
        assert!(find(&w, |o| o.kind == Kind::Key).is_empty());
        // The target: the only ball, blue, behind the locked door.
        let balls: Vec<(Pos, Object)> = cells(&w).filter(|(_, o)| o.kind == Kind::Ball).collect();
        assert_eq!(balls.len(), 1);
        let (bp, b) = balls[0];
        assert!(b.target && b.color == Color::Blue && bp.x / 5 == BALL_ROOM as i32);
        let locked_out = reachable(&w, |_, o| {
            o.can_overlap() || (o.kind == Kind::Door && o.state != DoorState::Locked)
        });
        assert!(
            !neighbours(bp).any(|n| locked_out.contains(&n)),
            "ball behind the lock"
        );
        assert!(
            neighbours(door).any(|n| locked_out.contains(&n)),
            "the door is reachable"
        );
        let box_room: Vec<Pos> = room_interior(BOX_ROOM)
            .filter(|p| w.grid.is_empty_at(*p))
            .collect();
        assert!(
            box_room.iter().all(|p| locked_out.contains(p)),
            "seed {seed}: no pocket behind the boxes"
        );
        for (p, _) in &boxes {
            assert!(
                neighbours(*p).any(|n| locked_out.contains(&n)),
                "the boxes are reachable"
            );
        }
        assert!(
            room_interior(0).all(|p| locked_out.contains(&p)),
            "the distractor room is open"
        );
    }
    assert!(palettes.len() > 50, "colours vary across seeds");
    assert!(
        per_room.iter().all(|c| c.len() == 6),
        "every colour in every room"
    );
    assert!(door_colors.len() > 3);
    assert_eq!(box_with_key_first.len(), 2, "either box hides the key");
}

#[test]
fn color_maze_is_solved_by_a_scripted_player() {
    let mut env = make(COLOR_MAZE).unwrap();
    let mut lengths = Vec::new();
    for seed in 0..SEEDS {
        env.generate(seed).unwrap();
        let mut boxes = find(env.world(), |o| o.kind == Kind::Box);
        let mut p = Player::new(&mut env);
        // Open the boxes until the key shows up; take it.
        let mut key_at = Pos::NONE;
        while p.w().carrying.is_none() {
            let b = boxes.pop().expect("a box hides the key");
            assert!(p.reach(b), "seed {seed}: box {b:?} reachable");
            let st = p.act(GridAction::Toggle);
            assert!(st.feedback.effective);
            if p.w().grid.get(b).unwrap().kind == Kind::Key {
                p.act(GridAction::Pickup);
                key_at = b;
            }
        }
        let door = find(p.w(), |o| o.kind == Kind::Door)[0];
        assert!(p.reach(door));
        p.act(GridAction::Toggle);
        assert_eq!(p.w().grid.get(door).unwrap().state, DoorState::Open);
        // Hands must be free for the ball: put the key back where it was found.
        let ball = find(p.w(), |o| o.target)[0];
        assert!(p.reach(key_at));
        p.act(GridAction::Drop);
        assert!(p.reach(ball), "seed {seed}: ball reachable");
        let st = p.act(GridAction::Pickup);
        assert!(st.terminated && st.reward > 0.0, "seed {seed}: success");
        assert!(p.steps[..p.steps.len() - 1]
            .iter()
            .all(|s| !s.terminated && s.reward == 0.0));
        lengths.push(p.steps.len());
    }
    let longest = *lengths.iter().max().unwrap();
    assert!(
        longest < 576 / 4,
        "scripted episodes are far below the limit: {longest}"
    );
}

// ---------------------------------------------------------------------------------------------
// The rewardless option.

#[test]
fn rewardless_goal_gives_nothing_and_does_not_terminate() {
    let goal = Pos::new(3, 3);
    let mut plain = make("MiniGrid-Empty-5x5-v0").unwrap();
    plain.reset(0, &mut [0u8; 147]);
    let won = Player::new(&mut plain).walk(&[goal]).unwrap();
    assert!(won.terminated && won.reward > 0.9);

    let mut env = make("MiniGrid-Empty-5x5-v0").unwrap().rewardless();
    env.reset(0, &mut [0u8; 147]);
    let mut p = Player::new(&mut env);
    let last = p.walk(&[goal]).unwrap();
    assert_eq!(p.w().agent_pos, goal);
    assert_eq!((last.reward, last.terminated), (0.0, false));
    // The episode goes on: off the goal and back, then it is truncated at max_steps (100).
    assert!(p.walk(&[Pos::new(2, 3)]).is_some());
    let back = p.walk(&[goal]).unwrap();
    assert_eq!((back.reward, back.terminated), (0.0, false));
    while !p.act(GridAction::Done).truncated {}
    assert_eq!(p.steps.len(), 100);
    assert!(p.steps.iter().all(|s| s.reward == 0.0 && !s.terminated));
    assert!(p.steps[..99].iter().all(|s| !s.truncated));
}

/// KeyCorridor played to the target's pickup: fetch the key, unlock the door, put the key back,
/// pick up the target; the last step's result.
fn solve_key_corridor<E: Playable>(p: &mut Player<'_, E>) -> Step {
    let key = find(p.w(), |o| o.kind == Kind::Key)[0];
    assert!(p.reach(key));
    p.act(GridAction::Pickup);
    let door = find(p.w(), |o| {
        o.kind == Kind::Door && o.state == DoorState::Locked
    })[0];
    assert!(p.reach(door));
    p.act(GridAction::Toggle);
    // Hands must be free for the ball: put the key back where it was found.
    assert!(p.reach(key));
    p.act(GridAction::Drop);
    let ball = find(p.w(), |o| o.target)[0];
    assert!(p.reach(ball));
    p.act(GridAction::Pickup)
}

#[test]
fn rewardless_target_pickup_gives_nothing_and_does_not_terminate() {
    let mut plain = make("MiniGrid-KeyCorridorS4R3-v0").unwrap();
    let mut free = make("MiniGrid-KeyCorridorS4R3-v0").unwrap().rewardless();
    for seed in 0..20 {
        plain.reset(seed, &mut [0u8; 147]);
        free.reset(seed, &mut [0u8; 147]);
        let won = solve_key_corridor(&mut Player::new(&mut plain));
        assert!(won.terminated && won.reward > 0.0, "seed {seed}");
        let got = solve_key_corridor(&mut Player::new(&mut free));
        assert!(
            free.world().carrying.is_some_and(|c| c.target),
            "seed {seed}"
        );
        assert_eq!((got.reward, got.terminated), (0.0, false), "seed {seed}");
        // Picking up again while carrying it (MiniGrid would re-award) still gives nothing.
        let again = free.step_action(GridAction::Pickup, &mut [0u8; 147]);
        assert_eq!((again.reward, again.terminated), (0.0, false));
        // The episode still ends by truncation.
        let mut truncated = false;
        for _ in 0..free.world().max_steps {
            let st = free.step_action(GridAction::Done, &mut [0u8; 147]);
            assert_eq!((st.reward, st.terminated), (0.0, false));
            if st.truncated {
                truncated = true;
                break;
            }
        }
        assert!(truncated);
    }
}

#[test]
fn rewardless_lava_still_terminates() {
    let mut env = make("MiniGrid-LavaGapS5-v0").unwrap().rewardless();
    for seed in 0..10 {
        env.reset(seed, &mut [0u8; 147]);
        let lava = find(env.world(), |o| o.kind == Kind::Lava)[0];
        let mut p = Player::new(&mut env);
        let last = p.walk(&[lava]).unwrap();
        assert_eq!((last.reward, last.terminated), (0.0, true), "seed {seed}");
    }
}

#[test]
fn rewardless_matches_every_environment_but_for_reward_and_success() {
    let mut rng = Lcg(3);
    let (mut successes, mut lava) = (0, 0);
    for info in ENVS {
        let mut plain = GridEnv::new((info.level)().unwrap()).unwrap();
        let mut free = GridEnv::new((info.level)().unwrap()).unwrap().rewardless();
        let (mut o1, mut o2) = ([0u8; 147], [0u8; 147]);
        for seed in 0..2 {
            plain.reset(seed, &mut o1);
            free.reset(seed, &mut o2);
            assert_eq!(o1, o2);
            for _ in 0..400 {
                let a = rng.action();
                let s1 = plain.step(&a, &mut o1).unwrap();
                let s2 = free.step(&a, &mut o2).unwrap();
                assert_eq!(o1, o2, "{}: same observations", info.id);
                assert_eq!(s1.feedback, s2.feedback);
                assert_eq!(s1.truncated, s2.truncated);
                assert_eq!(s2.reward, 0.0, "{}", info.id);
                let on_lava = plain
                    .world()
                    .grid
                    .get(plain.world().agent_pos)
                    .is_some_and(|c| c.kind == Kind::Lava);
                if s1.terminated {
                    if on_lava && a == 2 {
                        lava += 1;
                        assert!(s2.terminated);
                    } else {
                        successes += 1;
                        assert!(s1.reward > 0.0 && !s2.terminated, "{}", info.id);
                    }
                } else {
                    assert!(!s2.terminated);
                }
                if s1.done() {
                    break;
                }
            }
        }
    }
    assert!(
        successes > 0 && lava > 0,
        "both kinds of termination exercised"
    );
}

// ---------------------------------------------------------------------------------------------
// Every new id: registered, deterministic, independent of earlier resets.

const NEW_IDS: [&str; 6] = [
    PLAYGROUND,
    BALLPIT[0].0,
    BALLPIT[1].0,
    BALLPIT[2].0,
    BALLPIT[3].0,
    COLOR_MAZE,
];

fn same(a: &GridWorld, b: &GridWorld) -> bool {
    a.grid == b.grid
        && (a.agent_pos, a.agent_dir, a.carrying) == (b.agent_pos, b.agent_dir, b.carrying)
        && (a.max_steps, a.step_count, &a.mission, a.success)
            == (b.max_steps, b.step_count, &b.mission, b.success)
}

#[test]
fn new_levels_are_registered_and_deterministic() {
    for id in NEW_IDS {
        let info = ENVS.iter().find(|e| e.id == id).expect("registered");
        assert!(info.description.starts_with("agir/thesis"), "{id}");
        let mut fresh = make(id).unwrap();
        let worlds: Vec<GridWorld> = (0..40)
            .map(|seed| {
                fresh.generate(seed).unwrap();
                fresh.world().clone()
            })
            .collect();
        let mut env = make(id).unwrap();
        let mut obs = [0u8; 147];
        for seed in (0..40).rev() {
            env.reset(seed, &mut obs);
            assert!(
                same(env.world(), &worlds[seed as usize]),
                "{id} seed {seed}"
            );
            assert_eq!(env.world().step_count, 0);
        }
        let distinct: HashSet<Vec<u8>> = worlds
            .iter()
            .map(|w| w.grid.cells().iter().flat_map(|c| c.encode()).collect())
            .collect();
        assert!(distinct.len() > 30, "{id}: levels vary with the seed");
    }
}
