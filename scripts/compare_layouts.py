#!/usr/bin/env python3
"""Compare the distribution of agir's generated levels with Farama MiniGrid 3.2.0's.

agir draws from its own random stream, so a given seed gives a different level than Python
does, but the *distribution* of levels must be the same. For each env id this script takes
the initial states of N agir levels (`agir layout ENV --seed 0 --count N`) and of N Python
levels (`env.reset(seed=s)` for s in 0..N-1), computes the same features on both, and compares
each feature's distribution:

  chi2   chi-square test of homogeneity (scipy.stats.chi2_contingency) on the category counts;
         categories whose expected count is below 5 are merged into one "other" bin (and that
         bin with the smallest kept category while it is still below 5). When merging leaves
         a single bin, Fisher's exact test on (most common value vs the rest) is used instead.
  KS     two-sample Kolmogorov-Smirnov test (scipy.stats.ks_2samp) for broad numeric features.
  fixed  a value that must be the same constant on both sides (width, max_steps, invariants
         such as "the key matches the locked door"): compared for equality.

A feature fails when p < 0.001 (strict enough for the few hundred tests of a full run) or when
a fixed feature differs. The script prints one table row per feature and a final line
`N passed, M failed`; the exit status is 1 if anything failed.

Usage (in the venv made by scripts/bench-vs-minigrid.sh, plus scipy):
  env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE .venv-bench/bin/python scripts/compare_layouts.py \
      [--count N] [--slow-count M] [--env ID ...] [--agir PATH] [--alpha A]
--slow-count caps the Python sample of MiniGrid-MultiRoom-N12-S10-v0 (~150-250 ms per reset
in Python); agir still gives N levels for it.
"""
import argparse
import json
import os
import subprocess
import sys
import time
import warnings
from collections import Counter, deque

import numpy as np

try:
    from scipy import stats
except ImportError:  # pragma: no cover
    sys.exit("scipy is needed: .venv-bench/bin/pip install scipy")

warnings.filterwarnings("ignore")

import gymnasium as gym  # noqa: E402
import minigrid  # noqa: E402,F401  (registers the MiniGrid-* ids)

warnings.filterwarnings("ignore")  # again: gymnasium's logger resets the DeprecationWarning filter
gym.logger.min_level = gym.logger.ERROR  # the "v0 is out of date" notices of ObstructedMaze

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

DEFAULT_ENVS = [
    "MiniGrid-Empty-Random-6x6-v0",
    "MiniGrid-DoorKey-8x8-v0",
    "MiniGrid-LavaGapS7-v0",
    "MiniGrid-MultiRoom-N4-S6-v0",
    "MiniGrid-MultiRoom-N7-S4-v0",
    "MiniGrid-MultiRoom-N6-v0",
    "MiniGrid-MultiRoom-N12-S10-v0",
    "MiniGrid-KeyCorridorS3R3-v0",
    "MiniGrid-KeyCorridorS4R3-v0",
    "MiniGrid-ObstructedMaze-1Dlhb-v0",
    "MiniGrid-ObstructedMaze-2Dlhb-v0",
    "MiniGrid-ObstructedMaze-2Dlhb-v1",
    "MiniGrid-ObstructedMaze-Full-v0",
    "MiniGrid-ObstructedMaze-Full-v1",
]
SLOW_ENVS = {"MiniGrid-MultiRoom-N12-S10-v0"}
# MultiRoom sizes that minigrid does not register itself: (min rooms, max rooms, max room size).
EXTRA_MULTIROOM = {"N7-S4": (7, 7, 4), "N12-S10": (12, 12, 10), "N4-S6": (4, 4, 6)}

OBJ = {"unseen": 0, "empty": 1, "wall": 2, "floor": 3, "door": 4, "key": 5, "ball": 6,
       "box": 7, "goal": 8, "lava": 9, "agent": 10}
IDX_OBJ = {v: k for k, v in OBJ.items()}
COLORS = ["red", "green", "blue", "purple", "yellow", "grey"]  # COLOR_TO_IDX order
COLOR_IDX = {c: i for i, c in enumerate(COLORS)}
DIRS = [(1, 0), (0, 1), (-1, 0), (0, -1)]
WALL, DOOR, KEY, BALL, BOX, GOAL, LAVA = 2, 4, 5, 6, 7, 8, 9


def register_extra():
    for name, (lo, hi, size) in EXTRA_MULTIROOM.items():
        env_id = f"MiniGrid-MultiRoom-{name}-v0"
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="minigrid.envs:MultiRoomEnv",
                         kwargs={"minNumRooms": lo, "maxNumRooms": hi, "maxRoomSize": size})


# ---------------------------------------------------------------------------------------------
# Normalised level: the same dict from both sides.
#   W, H, grid (np int array [W][H][3], agent not included), agent (x, y), dir, boxes
#   [(pos, contains (type, color, state) or None)], target (type, color idx, (x, y)) or None,
#   mission, max_steps, stw (see_through_walls), avs (agent_view_size), carrying
# ---------------------------------------------------------------------------------------------

def agir_levels(agir, env_id, n):
    out = subprocess.run([agir, "layout", env_id, "--seed", "0", "--count", str(n)],
                         check=True, capture_output=True, text=True).stdout
    levels = []
    for line in out.splitlines():
        if not line.strip():
            continue
        d = json.loads(line)
        succ = d.get("success") or {}
        target = None
        if succ.get("kind") == "pickup_target":
            target = (succ["type"], COLOR_IDX[succ["color"]], tuple(succ["pos"]))
        levels.append({
            "W": d["width"], "H": d["height"], "grid": np.array(d["grid"], dtype=np.int64),
            "agent": tuple(d["agent_pos"]), "dir": d["agent_dir"],
            "boxes": [(tuple(b["pos"]), tuple(b["contains"]) if b.get("contains") else None)
                      for b in d.get("boxes", [])],
            "target": target, "mission": d["mission"], "max_steps": d["max_steps"],
            "stw": bool(d["see_through_walls"]), "avs": d["agent_view_size"],
            "carrying": d.get("carrying"),
        })
    if len(levels) != n:
        raise RuntimeError(f"agir printed {len(levels)} levels for {env_id}, expected {n}")
    return levels


def python_levels(env_id, n):
    env = gym.make(env_id)
    levels = []
    for s in range(n):
        env.reset(seed=s)
        u = env.unwrapped
        boxes = []
        for j in range(u.grid.height):
            for i in range(u.grid.width):
                o = u.grid.get(i, j)
                if o is not None and o.type == "box":
                    boxes.append(((i, j), tuple(int(v) for v in o.contains.encode())
                                  if o.contains is not None else None))
        boxes.sort()
        target = None
        obj = getattr(u, "obj", None)
        if obj is not None and getattr(obj, "cur_pos", None) is not None:
            target = (obj.type, COLOR_IDX[obj.color], tuple(int(v) for v in obj.cur_pos))
        levels.append({
            "W": u.width, "H": u.height, "grid": u.grid.encode().astype(np.int64),
            "agent": tuple(int(v) for v in u.agent_pos), "dir": int(u.agent_dir),
            "boxes": boxes, "target": target, "mission": u.mission, "max_steps": u.max_steps,
            "stw": bool(u.see_through_walls), "avs": u.agent_view_size,
            "carrying": None if u.carrying is None else u.carrying.type,
        })
    env.close()
    return levels


# ---------------------------------------------------------------------------------------------
# Features. Each is (name, kind, fn) with kind in {"fixed", "cat", "num"}; fn(level) -> value
# (None = not applicable to this level, left out of the sample).
# ---------------------------------------------------------------------------------------------

def cells(L, idx):
    g = L["grid"][:, :, 0]
    return [(int(x), int(y)) for x, y in zip(*np.nonzero(g == idx))]


def obj_at(L, p):
    return tuple(int(v) for v in L["grid"][p[0], p[1]])


def front(L):
    dx, dy = DIRS[L["dir"]]
    x, y = L["agent"][0] + dx, L["agent"][1] + dy
    if 0 <= x < L["W"] and 0 <= y < L["H"]:
        return IDX_OBJ[int(L["grid"][x, y, 0])]
    return "outside"


def door_summary(L):
    st = Counter(int(L["grid"][x, y, 2]) for x, y in cells(L, DOOR))
    return f"o{st[0]} c{st[1]} l{st[2]}"


def common_features(counted=("door", "key", "ball", "box", "goal", "lava")):
    f = [
        ("width", "fixed", lambda L: L["W"]),
        ("height", "fixed", lambda L: L["H"]),
        ("max_steps", "fixed", lambda L: L["max_steps"]),
        ("see_through_walls", "fixed", lambda L: L["stw"]),
        ("agent_view_size", "fixed", lambda L: L["avs"]),
        ("carrying", "fixed", lambda L: L["carrying"]),
        ("agent cell empty", "fixed", lambda L: obj_at(L, L["agent"])[0] == OBJ["empty"]),
        ("agent dir", "cat", lambda L: L["dir"]),
    ]
    for name in counted:
        f.append((f"#{name}", "cat", lambda L, i=OBJ[name]: len(cells(L, i))))
    f.append(("door states", "cat", door_summary))
    return f


def goal_pos(L):
    g = cells(L, GOAL)
    return g[0] if len(g) == 1 else None


def bfs_dist(L, start, passable):
    W, H = L["W"], L["H"]
    dist = {start: 0}
    q = deque([start])
    while q:
        p = q.popleft()
        for dx, dy in DIRS:
            n = (p[0] + dx, p[1] + dy)
            if 0 <= n[0] < W and 0 <= n[1] < H and n not in dist and passable(n):
                dist[n] = dist[p] + 1
                q.append(n)
    return dist


# --- Empty -----------------------------------------------------------------------------------

def empty_features():
    return common_features(("goal", "lava", "door", "key", "ball", "box")) + [
        ("mission", "fixed", lambda L: L["mission"]),
        ("goal pos", "fixed", lambda L: goal_pos(L)),
        ("#wall", "fixed", lambda L: len(cells(L, WALL))),
        ("agent x", "cat", lambda L: L["agent"][0]),
        ("agent y", "cat", lambda L: L["agent"][1]),
        ("agent (x,y)", "cat", lambda L: L["agent"]),
        ("agent (x,y,dir)", "cat", lambda L: (*L["agent"], L["dir"])),
    ]


# --- DoorKey ---------------------------------------------------------------------------------

def doorkey_door(L):
    d = cells(L, DOOR)
    return d[0] if len(d) == 1 else None


def doorkey_key(L):
    k = cells(L, KEY)
    return k[0] if len(k) == 1 else None


def doorkey_wall_column(L):
    # The inner column made only of walls and the door.
    for x in range(1, L["W"] - 1):
        col = L["grid"][x, :, 0]
        if all(c in (WALL, DOOR) for c in col):
            return x
    return None


def doorkey_features():
    def rel(f):
        return lambda L: None if doorkey_door(L) is None else f(L)
    return common_features() + [
        ("mission", "fixed", lambda L: L["mission"]),
        ("goal pos", "fixed", lambda L: goal_pos(L)),
        ("door (color,state)", "fixed",
         lambda L: obj_at(L, doorkey_door(L))[1:] if doorkey_door(L) else None),
        ("key color", "fixed", lambda L: obj_at(L, doorkey_key(L))[1] if doorkey_key(L) else None),
        ("door x == wall column", "fixed", lambda L: doorkey_door(L)[0] == doorkey_wall_column(L)),
        ("wall column x", "cat", doorkey_wall_column),
        ("door row y", "cat", rel(lambda L: doorkey_door(L)[1])),
        ("(wall x, door y)", "cat", rel(lambda L: doorkey_door(L))),
        ("key x", "cat", lambda L: doorkey_key(L)[0]),
        ("key y", "cat", lambda L: doorkey_key(L)[1]),
        ("key left of wall", "fixed", lambda L: doorkey_key(L)[0] < doorkey_wall_column(L)),
        ("wall x - key x", "cat", lambda L: doorkey_wall_column(L) - doorkey_key(L)[0]),
        ("agent left of wall", "fixed", lambda L: L["agent"][0] < doorkey_wall_column(L)),
        ("agent x", "cat", lambda L: L["agent"][0]),
        ("agent y", "cat", lambda L: L["agent"][1]),
        ("wall x - agent x", "cat", lambda L: doorkey_wall_column(L) - L["agent"][0]),
        ("|agent-key|_1", "cat", lambda L: abs(L["agent"][0] - doorkey_key(L)[0])
         + abs(L["agent"][1] - doorkey_key(L)[1])),
        ("agent front cell", "cat", front),
    ]


# --- LavaGap ---------------------------------------------------------------------------------

def lavagap_gap(L):
    lava = cells(L, LAVA)
    xs = {x for x, _ in lava}
    if len(xs) != 1:
        return None
    x = xs.pop()
    gaps = [y for y in range(1, L["H"] - 1) if L["grid"][x, y, 0] != LAVA]
    return (x, gaps[0]) if len(gaps) == 1 else None


def lavagap_features():
    return common_features(("goal", "lava", "door", "key", "ball", "box")) + [
        ("mission", "fixed", lambda L: L["mission"]),
        ("goal pos", "fixed", lambda L: goal_pos(L)),
        ("agent pos", "fixed", lambda L: L["agent"]),
        ("one lava column + one gap", "fixed", lambda L: lavagap_gap(L) is not None),
        ("gap x", "cat", lambda L: lavagap_gap(L)[0]),
        ("gap y", "cat", lambda L: lavagap_gap(L)[1]),
        ("gap (x,y)", "cat", lambda L: lavagap_gap(L)),
    ]


# --- MultiRoom -------------------------------------------------------------------------------

def multiroom_chain(L):
    """Rooms (interior cell sets) and doors in chain order, starting from the agent's room."""
    if "_chain" in L:
        return L["_chain"]
    g = L["grid"][:, :, 0]
    W, H = L["W"], L["H"]

    def open_cell(p):
        return g[p] not in (WALL, DOOR)

    def nbrs(p):
        for dx, dy in DIRS:
            n = (p[0] + dx, p[1] + dy)
            if 0 <= n[0] < W and 0 <= n[1] < H:
                yield n

    def flood(s):
        seen = {s}
        q = deque([s])
        while q:
            p = q.popleft()
            for n in nbrs(p):
                if n not in seen and open_cell(n):
                    seen.add(n)
                    q.append(n)
        return seen

    rooms, doors, used = [], [], set()
    cur = flood(L["agent"])
    ok = True
    while True:
        rooms.append(cur)
        adj = {n for p in cur for n in nbrs(p) if g[n] == DOOR} - used
        if not adj:
            break
        if len(adj) > 1:
            ok = False
            break
        d = adj.pop()
        used.add(d)
        doors.append(d)
        nxt = [n for n in nbrs(d) if open_cell(n) and n not in cur]
        if len(nxt) != 1:
            ok = False
            break
        cur = flood(nxt[0])
    boxes = []
    for r in rooms:
        xs = [p[0] for p in r]
        ys = [p[1] for p in r]
        x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
        if len(r) != (x1 - x0 + 1) * (y1 - y0 + 1):
            ok = False
        boxes.append((x0 - 1, y0 - 1, x1 - x0 + 3, y1 - y0 + 3))  # top x, top y, size x, size y
    ok = ok and len(doors) == len(cells(L, DOOR))
    L["_chain"] = (ok, rooms, doors, boxes)
    return L["_chain"]


def exit_wall(box, door):
    tx, ty, sx, sy = box
    if door[0] == tx + sx - 1:
        return 0
    if door[1] == ty + sy - 1:
        return 1
    if door[0] == tx:
        return 2
    if door[1] == ty:
        return 3
    return None


def multiroom_path_len(L):
    g = L["grid"][:, :, 0]
    gp = goal_pos(L)
    d = bfs_dist(L, L["agent"], lambda p: g[p] != WALL)
    return d.get(gp, -1)


def door_colors_in_order(L):
    _, _, doors, _ = multiroom_chain(L)
    return [int(L["grid"][x, y, 1]) for x, y in doors]


def multiroom_features():
    def ch(L):
        return multiroom_chain(L)

    def wall_bbox(L, k):
        w = cells(L, WALL)
        xs = [p[0] for p in w]
        ys = [p[1] for p in w]
        return [min(xs), max(xs), min(ys), max(ys), max(xs) - min(xs) + 1,
                max(ys) - min(ys) + 1][k]

    def room(L, k):
        b = ch(L)[3]
        return b[k] if -len(b) <= k < len(b) else None

    def exits(L):
        _, _, doors, boxes = ch(L)
        return [exit_wall(boxes[k], d) for k, d in enumerate(doors)]

    def rel_in_room(p, box):
        return (p[0] - box[0], p[1] - box[1])

    return common_features(("goal", "door", "key", "ball", "box", "lava")) + [
        ("mission", "fixed", lambda L: L["mission"]),
        ("chain of rectangular rooms", "fixed", lambda L: ch(L)[0]),
        ("all doors closed, unlocked", "fixed",
         lambda L: all(L["grid"][p + (2,)] == 1 for p in cells(L, DOOR))),
        ("goal in last room", "fixed", lambda L: goal_pos(L) in ch(L)[1][-1]),
        ("#rooms (chain)", "cat", lambda L: len(ch(L)[1])),
        ("consecutive door colours differ", "fixed",
         lambda L: all(a != b for a, b in zip(door_colors_in_order(L), door_colors_in_order(L)[1:]))),
        ("#distinct door colours", "cat", lambda L: len(set(door_colors_in_order(L)))),
        ("first door colour", "cat", lambda L: (door_colors_in_order(L) or [None])[0]),
        ("last door colour", "cat", lambda L: (door_colors_in_order(L) or [None])[-1]),
        ("path length agent->goal", "num", multiroom_path_len),
        ("#wall cells", "num", lambda L: len(cells(L, WALL))),
        ("walls bbox min x", "num", lambda L: wall_bbox(L, 0)),
        ("walls bbox max x", "num", lambda L: wall_bbox(L, 1)),
        ("walls bbox min y", "num", lambda L: wall_bbox(L, 2)),
        ("walls bbox max y", "num", lambda L: wall_bbox(L, 3)),
        ("walls bbox width", "num", lambda L: wall_bbox(L, 4)),
        ("walls bbox height", "num", lambda L: wall_bbox(L, 5)),
        ("room0 top x", "num", lambda L: room(L, 0)[0]),
        ("room0 top y", "num", lambda L: room(L, 0)[1]),
        ("room0 size", "cat", lambda L: room(L, 0)[2:]),
        ("room1 size", "cat", lambda L: room(L, 1)[2:] if room(L, 1) else None),
        ("last room size", "cat", lambda L: room(L, -1)[2:]),
        ("mean room area", "num", lambda L: float(np.mean([b[2] * b[3] for b in ch(L)[3]]))),
        ("room0 exit wall", "cat",
         lambda L: exit_wall(room(L, 0), ch(L)[2][0]) if ch(L)[2] else None),
        ("room1 exit wall", "cat",
         lambda L: exit_wall(room(L, 1), ch(L)[2][1]) if len(ch(L)[2]) > 1 else None),
        ("#turns in chain", "cat", lambda L: sum(1 for a, b in zip(exits(L), exits(L)[1:]) if a != b)),
        ("room0 exit door offset", "cat", lambda L: (lambda b, d: d[1] - b[1] if exit_wall(b, d) in (0, 2)
                                                     else d[0] - b[0])(room(L, 0), ch(L)[2][0])
         if ch(L)[2] else None),
        ("agent pos in room0", "cat", lambda L: rel_in_room(L["agent"], room(L, 0))),
        ("goal pos in last room", "cat", lambda L: rel_in_room(goal_pos(L), room(L, -1))),
        ("agent x", "num", lambda L: L["agent"][0]),
        ("agent y", "num", lambda L: L["agent"][1]),
        ("goal x", "num", lambda L: goal_pos(L)[0]),
        ("goal y", "num", lambda L: goal_pos(L)[1]),
        ("agent front cell", "cat", front),
    ]


# --- RoomGrid helpers (KeyCorridor, ObstructedMaze) ------------------------------------------

def door_slot(p, step):
    """Label of the shared wall a door is on: rooms (i,j) and its right or lower neighbour."""
    x, y = p
    if x % step == 0 and y % step != 0:
        return f"({x // step - 1},{y // step})|({x // step},{y // step})"
    if y % step == 0 and x % step != 0:
        return f"({x // step},{y // step - 1})/({x // step},{y // step})"
    return "corner?"


def door_offset(p, step):
    x, y = p
    return y % step if x % step == 0 else x % step


def room_of(p, step):
    return (p[0] // step, p[1] // step)


def rel(p, step):
    return (p[0] % step, p[1] % step)


def doors_by_slot(L, step):
    return {door_slot(p, step): p for p in cells(L, DOOR)}


# --- KeyCorridor -----------------------------------------------------------------------------

def keycorridor_features(room_size, rows=3):
    step = room_size - 1
    cols = 3

    def locked(L):
        d = [p for p in cells(L, DOOR) if L["grid"][p[0], p[1], 2] == 2]
        return d[0] if len(d) == 1 else None

    def key(L):
        k = cells(L, KEY)
        return k[0] if len(k) == 1 else None

    def unlocked(L):
        return [p for p in cells(L, DOOR) if L["grid"][p[0], p[1], 2] != 2]

    slots = []
    for j in range(rows):
        for i in range(cols - 1):
            slots.append(f"({i},{j})|({i + 1},{j})")
    for i in (0, 2):
        for j in range(rows - 1):
            slots.append(f"({i},{j})/({i},{j + 1})")

    f = common_features(("door", "key", "ball", "box", "goal", "lava")) + [
        ("#locked doors", "fixed", lambda L: sum(1 for p in cells(L, DOOR)
                                                  if L["grid"][p[0], p[1], 2] == 2)),
        ("target type", "fixed", lambda L: L["target"][0] if L["target"] else None),
        ("mission names target colour", "fixed",
         lambda L: L["mission"] == f"pick up the {COLORS[L['target'][1]]} ball"),
        ("target behind locked door", "fixed",
         lambda L: room_of(L["target"][2], step) == (2, locked(L)[1] // step)),
        ("locked door on left wall", "fixed",
         lambda L: locked(L)[0] == 2 * step and locked(L)[1] % step != 0),
        ("key colour == locked door colour", "fixed",
         lambda L: obj_at(L, key(L))[1] == obj_at(L, locked(L))[1]),
        ("key in left column", "fixed", lambda L: room_of(key(L), step)[0] == 0),
        ("agent in room (1,R//2) (incl. open walls)", "fixed",
         lambda L: step < L["agent"][0] < 2 * step
         and (rows // 2) * step <= L["agent"][1] <= (rows // 2 + 1) * step),
        ("middle column open", "fixed", lambda L: all(
            L["grid"][step + dx, j * step, 0] == OBJ["empty"]
            for j in range(1, rows) for dx in range(1, step))),
        ("all rooms reachable (doors passable)", "fixed", lambda L: len(
            {room_of(p, step) for p in bfs_dist(
                L, L["agent"], lambda p: L["grid"][p[0], p[1], 0] != WALL)
             if p[0] % step and p[1] % step}) == rows * cols),
        ("locked room row", "cat", lambda L: locked(L)[1] // step),
        ("locked door offset", "cat", lambda L: locked(L)[1] % step),
        ("locked door colour", "cat", lambda L: obj_at(L, locked(L))[1]),
        ("target colour", "cat", lambda L: L["target"][1]),
        ("target colour == door colour", "cat", lambda L: L["target"][1] == obj_at(L, locked(L))[1]),
        ("target pos in room", "cat", lambda L: rel(L["target"][2], step)),
        ("key room row", "cat", lambda L: key(L)[1] // step),
        ("key room row == locked row", "cat", lambda L: key(L)[1] // step == locked(L)[1] // step),
        ("key pos in room", "cat", lambda L: rel(key(L), step)),
        ("#doors from connect_all", "cat", lambda L: len(unlocked(L))),
        ("connect_all door colours (pooled)", "pooled",
         lambda L: [int(L["grid"][p[0], p[1], 1]) for p in unlocked(L)]),
        ("connect_all door offsets (pooled)", "pooled",
         lambda L: [door_offset(p, step) for p in unlocked(L)]),
        ("agent pos in room", "cat", lambda L: rel(L["agent"], step)),
        ("agent front cell", "cat", front),
    ]
    for s in slots:
        f.append((f"door at {s}", "cat", lambda L, s=s: (
            "locked" if s in doors_by_slot(L, step) and L["grid"][
                doors_by_slot(L, step)[s] + (2,)] == 2 else s in doors_by_slot(L, step))))
    return f


# --- ObstructedMaze --------------------------------------------------------------------------

OM_STEP = 5


def om_locked_doors(L, key_room_of):
    """[(slot, pos, colour, key room)] for the locked doors."""
    out = []
    for p in cells(L, DOOR):
        if L["grid"][p[0], p[1], 2] == 2:
            slot = door_slot(p, OM_STEP)
            out.append((slot, p, int(L["grid"][p[0], p[1], 1]), key_room_of(p)))
    return sorted(out)


def om_side_room(p):
    """Key room of a locked door in the 3x3 mazes: the adjacent room that is a side room."""
    x, y = p
    if x % OM_STEP == 0:
        cands = [(x // OM_STEP - 1, y // OM_STEP), (x // OM_STEP, y // OM_STEP)]
    else:
        cands = [(x // OM_STEP, y // OM_STEP - 1), (x // OM_STEP, y // OM_STEP)]
    side = [r for r in cands if (r[0] == 1) != (r[1] == 1)]
    return side[0] if len(side) == 1 else None


def om_keys(L):
    """[(colour, pos, 'box'|'loose')] for every key, loose or in a box."""
    keys = [(int(L["grid"][p[0], p[1], 1]), p, "loose") for p in cells(L, KEY)]
    for pos, c in L["boxes"]:
        if c is not None and c[0] == KEY:
            keys.append((c[1], pos, "box"))
    return keys


def om_features(env_id):
    one_d = "1D" in env_id
    key_room_of = (lambda p: (0, 0)) if one_d else om_side_room
    agent_room = (0, 0) if one_d else ((2, 1) if "2D" in env_id else (1, 1))

    def locked(L):
        return om_locked_doors(L, key_room_of)

    def key_for(L, slot):
        """Status and position of the key of the locked door on `slot`, looked up in its key room."""
        for s, p, c, room in locked(L):
            if s != slot:
                continue
            for kc, kp, how in om_keys(L):
                if kc == c and room_of(kp, OM_STEP) == room:
                    return how, kp
            return "missing", None
        return None

    def lost(L):
        have = {kc for kc, _, _ in om_keys(L)}
        return sum(1 for _, _, c, _ in locked(L) if c not in have)

    def blocked_ok(L):
        for s, p, c, room in locked(L):
            # the blocking ball is in the key room, right in front of the door
            cands = [(p[0] + dx, p[1] + dy) for dx, dy in DIRS]
            cands = [q for q in cands if room_of(q, OM_STEP) == room and q[0] % OM_STEP and q[1] % OM_STEP]
            if len(cands) != 1 or obj_at(L, cands[0])[:2] != (BALL, COLOR_IDX["green"]):
                return False
        return True

    def colour_pattern(L):
        d = sorted((door_slot(p, OM_STEP), int(L["grid"][p[0], p[1], 1]),
                    int(L["grid"][p[0], p[1], 2])) for p in cells(L, DOOR))
        first = {}
        return tuple((s, st, first.setdefault(c, len(first))) for s, c, st in d)

    def slots(L):
        return sorted(door_slot(p, OM_STEP) for p in cells(L, DOOR))

    # door slots expected for this env (taken from minigrid's construction)
    if one_d:
        slot_list = ["(0,0)|(1,0)"]
    elif "2D" in env_id:
        slot_list = ["(1,1)|(2,1)", "(2,0)/(2,1)", "(2,1)/(2,2)"]
    else:
        slot_list = ["(0,0)|(1,0)", "(1,0)|(2,0)", "(0,1)|(1,1)", "(1,1)|(2,1)", "(0,2)|(1,2)",
                     "(1,2)|(2,2)", "(0,0)/(0,1)", "(0,1)/(0,2)", "(1,0)/(1,1)", "(1,1)/(1,2)",
                     "(2,0)/(2,1)", "(2,1)/(2,2)"]

    def door_col(L, s):
        d = doors_by_slot(L, OM_STEP)
        return int(L["grid"][d[s] + (1,)]) if s in d else None

    f = common_features(("door", "key", "ball", "box", "goal", "lava")) + [
        ("mission", "fixed", lambda L: L["mission"]),
        ("target", "fixed", lambda L: L["target"][:2] if L["target"] else None),
        ("#blue balls", "fixed", lambda L: sum(1 for p in cells(L, BALL) if L["grid"][p + (1,)] == 2)),
        ("door slots", "fixed", lambda L: tuple(slots(L)) == tuple(sorted(slot_list))),
        ("door colour pattern", "fixed", colour_pattern),
        ("blocking balls in front", "fixed", blocked_ok),
        ("boxes grey", "fixed", lambda L: all(obj_at(L, p)[1] == COLOR_IDX["grey"] for p, _ in L["boxes"])),
        ("agent room", "fixed", lambda L: room_of(L["agent"], OM_STEP) == agent_room),
        ("some key lost", "cat", lambda L: lost(L) > 0),
        ("#keys lost", "cat", lost),
        ("target room", "cat", lambda L: room_of(L["target"][2], OM_STEP)),
        ("target pos in room", "cat", lambda L: rel(L["target"][2], OM_STEP)),
        ("agent pos in room", "cat", lambda L: rel(L["agent"], OM_STEP)),
        ("agent front cell", "cat", front),
        ("#boxes", "cat", lambda L: len(L["boxes"])),
        ("first locked door colour", "cat", lambda L: locked(L)[0][2] if locked(L) else None),
    ]
    if len(slot_list) > 1:
        f.append((f"colours ({slot_list[0]}, {slot_list[1]})", "cat",
                  lambda L: (door_col(L, slot_list[0]), door_col(L, slot_list[1]))))
    for s in slot_list:
        f.append((f"door {s} colour", "cat", lambda L, s=s: door_col(L, s)))
        f.append((f"door {s} offset", "cat", lambda L, s=s: door_offset(doors_by_slot(L, OM_STEP)[s], OM_STEP)
                  if s in doors_by_slot(L, OM_STEP) else None))
    locked_slots = [s for s in slot_list if not s.startswith("(1,1)") and not s.endswith("(1,1)")]
    for s in locked_slots:
        f.append((f"key of {s}", "cat", lambda L, s=s: (key_for(L, s) or ("?",))[0]))
        f.append((f"key of {s} pos in room", "cat", lambda L, s=s: rel(key_for(L, s)[1], OM_STEP)
                  if key_for(L, s) and key_for(L, s)[1] else None))
    return f


def features_for(env_id):
    if "Empty" in env_id:
        return empty_features()
    if "DoorKey" in env_id:
        return doorkey_features()
    if "LavaGap" in env_id:
        return lavagap_features()
    if "MultiRoom" in env_id:
        return multiroom_features()
    if "KeyCorridor" in env_id:
        s = int(env_id.split("KeyCorridorS")[1].split("R")[0])
        r = int(env_id.split("R")[-1].split("-")[0])
        return keycorridor_features(s, r)
    if "ObstructedMaze" in env_id:
        return om_features(env_id)
    return common_features()


# ---------------------------------------------------------------------------------------------
# Tests and formatting
# ---------------------------------------------------------------------------------------------

def fmt_val(v):
    if isinstance(v, tuple):
        return "(" + ",".join(fmt_val(x) for x in v) + ")"
    if isinstance(v, bool):
        return "T" if v else "F"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def sort_key(v):
    return (0, v) if isinstance(v, (int, float, bool)) else (1, repr(v))


def summarize(vals, kind, width=33):
    if not vals:
        return "-"
    if kind == "num":
        a = np.asarray(vals, dtype=float)
        return f"{a.mean():.3g}±{a.std():.2g} [{fmt_val(a.min())},{fmt_val(a.max())}]"
    c = Counter(vals)
    n = len(vals)
    if len(c) == 1:
        return fmt_val(next(iter(c)))[:width]
    parts = [f"{fmt_val(v)}:{100 * k / n:.0f}" for v, k in c.most_common()]
    s = " ".join(parts)
    if len(s) > width:
        out = ""
        for p in parts:
            if len(out) + len(p) + 1 > width - 6:
                break
            out += p + " "
        s = out + f"..{len(c)}c"
    return s


def chi2_test(a, b):
    ca, cb = Counter(a), Counter(b)
    cats = sorted(set(ca) | set(cb), key=sort_key)
    na, nb = len(a), len(b)
    share = min(na, nb) / (na + nb)
    tot = {c: ca[c] + cb[c] for c in cats}
    kept = [c for c in cats if tot[c] * share >= 5]
    rare = [c for c in cats if tot[c] * share < 5]
    bins = [[ca[c], cb[c]] for c in kept]
    if rare:
        other = [sum(ca[c] for c in rare), sum(cb[c] for c in rare)]
        bins.sort(key=lambda x: x[0] + x[1])
        while sum(other) * share < 5 and bins:
            sm = bins.pop(0)
            other = [other[0] + sm[0], other[1] + sm[1]]
        bins.append(other)
    if len(bins) < 2:
        if len(cats) == 1:
            return "const", 1.0
        top = max(cats, key=lambda c: tot[c])
        _, p = stats.fisher_exact([[ca[top], na - ca[top]], [cb[top], nb - cb[top]]])
        return "fisher", float(p)
    table = np.array(bins).T
    res = stats.chi2_contingency(table, correction=len(bins) == 2)
    return f"chi2({len(bins) - 1})", float(res[1])


def compare(kind, a, b):
    """-> (test name, p-value or None, passed)"""
    if kind == "fixed":
        sa, sb = set(a), set(b)
        ok = len(sa) == 1 and sa == sb
        return "fixed", None, ok
    if not a or not b:
        return "n/a", None, not a and not b
    if kind == "num":
        if len(set(a)) == 1 and set(a) == set(b):
            return "const", 1.0, True
        p = float(stats.ks_2samp(a, b).pvalue)
        return "KS", p, None
    name, p = chi2_test(a, b)
    return name, p, None


def evaluate(fn, levels):
    out = []
    for L in levels:
        try:
            v = fn(L)
        except Exception as e:  # a feature that cannot be computed on this level
            v = f"error:{type(e).__name__}"
        out.append(v)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=1000, help="levels per env and side (default 1000)")
    ap.add_argument("--slow-count", type=int, default=500,
                    help="Python levels for the slow MultiRoom-N12-S10 (default 500)")
    ap.add_argument("--env", nargs="+", default=None, help="env ids (default: a representative list)")
    ap.add_argument("--agir", default=os.path.join(REPO, "target", "release", "agir"))
    ap.add_argument("--alpha", type=float, default=0.001, help="fail when p < alpha (default 0.001)")
    args = ap.parse_args()

    if not os.path.exists(args.agir):
        sys.exit(f"agir binary not found at {args.agir} (build it with cargo build --release)")
    register_extra()
    envs = args.env or DEFAULT_ENVS
    passed = failed = 0
    failures = []
    header = f"{'env':<22} {'feature':<34} {'agir':<34} {'minigrid':<34} {'test':<9} {'p':>8}  result"
    for env_id in envs:
        n_agir = args.count
        n_py = min(args.count, args.slow_count) if env_id in SLOW_ENVS else args.count
        t0 = time.perf_counter()
        A = agir_levels(args.agir, env_id, n_agir)
        t1 = time.perf_counter()
        P = python_levels(env_id, n_py)
        t2 = time.perf_counter()
        short = env_id.replace("MiniGrid-", "")
        print(f"\n== {env_id}: agir n={n_agir} ({t1 - t0:.1f}s), minigrid n={n_py} ({t2 - t1:.1f}s)")
        print(header)
        for name, kind, fn in features_for(env_id):
            a, b = evaluate(fn, A), evaluate(fn, P)
            if kind == "pooled":  # per-level lists, pooled over levels (chi-square is approximate)
                a = [x for v in a if isinstance(v, list) for x in v]
                b = [x for v in b if isinstance(v, list) for x in v]
                kind = "cat"
            elif kind != "fixed":
                a = [v for v in a if v is not None]
                b = [v for v in b if v is not None]
            test, p, ok = compare(kind, a, b)
            if ok is None:
                ok = p >= args.alpha
            res = "ok" if ok else "FAIL"
            if ok:
                passed += 1
            else:
                failed += 1
                failures.append(f"{short}: {name}")
            ps = "-" if p is None else (f"{p:.3g}" if p >= 1e-3 else f"{p:.1e}")
            print(f"{short:<22} {name[:34]:<34} {summarize(a, kind):<34} {summarize(b, kind):<34} "
                  f"{test:<9} {ps:>8}  {res}")
        sys.stdout.flush()
    print()
    if failures:
        print("failed features:")
        for f in failures:
            print("  " + f)
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
