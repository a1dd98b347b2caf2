#!/usr/bin/env python3
"""Records TextWorld 1.7.0 conformance traces for agir-text (the format of
crates/agir-text/conformance/textworld/).

For each seed S it runs `tw-make ARGS --seed S` (ARGS from --tw-make, by default
`custom --world-size 3 --nb-objects 7 --quest-length 4`: the thesis' games; any tw-make command
line works, e.g. `tw-simple --rewards dense --goal detailed` or `custom --world-size 8
--nb-objects 20 --quest-length 10 --nb-parallel-quests 2`), plays --steps steps (59) after the
reset with the real TextWorld (Inform 7 game run by jericho) and writes, with P the --prefix (g):

  PS.game.json       tw-make's game JSON (KB.text_grammars_path made package-relative)
  PS.meta.json       seed, command, objective, walkthrough, verbs, entities, templates, the
                     46-action space, possible_admissible_commands and the probe commands
  PS.trace.jsonl     reset + the steps, every info TextWorld gives
  PS.probes.json.gz  (unless --no-probes) for every pre-step state, the outcome of each probe command (run on a copy
                     of the environment: VM state and logic state, nothing applied)
  message_catalog.json  feedback templates aggregated by command pattern, over all seeds given

The commands mix the walkthrough (the current policy), random admissible commands, inadmissible
commands of the 46-action space and inadmissible two-object commands; a look-ahead keeps the agent
from winning before the last step or making the quest unfinishable, and makes it win on the last
step (with `--end lose`, lose on it where a command loses: games with fail events).

Run it through scripts/record-textworld-traces.sh, which makes the virtual environment.
"""

import argparse
import gzip
import json
import os
import random
import re
import shlex
import shutil
import subprocess
import sys
from collections import Counter, defaultdict

import textworld
from textworld import EnvInfos

DEFAULT_TW_MAKE = "custom --world-size 3 --nb-objects 7 --quest-length 4"
VERBS_46 = ["close", "drop", "eat", "examine", "open", "take"]
DIRECTIONS = ["go north", "go south", "go east", "go west"]
TWO_ARG = ("insert ", "lock ", "unlock ", "put ")

INFOS = EnvInfos(
    description=True, inventory=True, facts=True, last_action=True, admissible_commands=True,
    policy_commands=True, intermediate_reward=True, moves=True, score=True, max_score=True,
    won=True, lost=True, objective=True, verbs=True, entities=True, command_templates=True,
    extras=["walkthrough"],
)

STATUS = re.compile(r"-= .* =-(-?\d+)/(\d+)\s*$")


def status(raw):
    """(score, turns) from the status line jericho appends to the raw output."""
    m = STATUS.search(raw or "")
    return [int(m.group(1)), int(m.group(2))] if m else None


def clean(raw):
    """TextWorld's clean feedback: the raw output up to the last prompt, stripped."""
    i = raw.rfind("\n>")
    return (raw[:i] if i >= 0 else raw).strip()


def action_str(a):
    """A logic action as the traces write it: `take/c(P, r_2, c_0, o_0, I)`."""
    return None if a is None else "{}({})".format(a.name, ", ".join(v.name for v in a.variables))


def fact_str(f):
    return "{}({})".format(f.name, ", ".join(v.name for v in f.arguments))


def line_of(step, command, kind, gs, raw, prev_score):
    last = action_str(gs.get("_last_action"))
    return {
        "step": step,
        "command": command,
        "kind": kind,
        "feedback": clean(raw),
        "feedback_raw": raw,
        "i7_status_score_turns": status(raw),
        "score": gs["score"],
        "reward": gs["score"] - prev_score,
        "intermediate_reward": gs.get("intermediate_reward", 0),
        "done": bool(gs["won"] or gs["lost"]),
        "won": bool(gs["won"]),
        "lost": bool(gs["lost"]),
        "moves": gs["moves"],
        "last_action": last,
        "admissible_commands": list(gs["admissible_commands"]),
        "policy_commands": list(gs["policy_commands"]),
        "inventory": (gs["inventory"] or "").strip(),
        "description": (gs["description"] or "").strip(),
        "facts": sorted(fact_str(f) for f in gs["_facts"]),
    }


def layers(env):
    """The wrapper stack, outermost first, down to the jericho environment."""
    out = [env]
    while hasattr(out[-1], "_wrapped_env") and out[-1]._wrapped_env is not None:
        out.append(out[-1]._wrapped_env)
    return out


def snapshot(env):
    """Everything a step changes: the Z-machine state (jericho save) and each wrapper's fields."""
    saved = []
    for layer in layers(env):
        d = {}
        for k, v in layer.__dict__.items():
            if k in ("_wrapped_env", "_jericho", "_game", "_inform7", "request_infos"):
                continue
            # A step replaces `state` objects rather than changing them: keeping references is
            # enough. The game progression is changed in place: copy it.
            if k == "_game_progression" and v is not None:
                v = v.copy()
            elif isinstance(v, list):
                v = list(v)
            d[k] = v
        saved.append((layer, d))
    return env.unwrapped._jericho.get_state(), saved


def restore(env, snap):
    vm, saved = snap
    env.unwrapped._jericho.set_state(vm)
    for layer, d in saved:
        for k, v in d.items():
            if k == "_game_progression" and v is not None:
                v = v.copy()
            elif isinstance(v, list):
                v = list(v)
            setattr(layer, k, v)


def step_copy(env, command):
    """Steps `command` and puts the environment back as it was: (game state, raw output)."""
    snap = snapshot(env)
    gs, _, _ = env.step(command)
    restore(env, snap)
    return None, gs, gs["feedback"]


def record(seed, out_dir, catalog, forced=None, tw_make=DEFAULT_TW_MAKE, steps=59, prefix="g", end="win",
           probes=True):
    """Records seed `seed` into `out_dir`. With `forced` (the lines of a recorded trace), its
    commands are replayed instead of chosen, to check this recorder against a recording."""
    name = f"{prefix}{seed}"
    z8 = os.path.join(out_dir, name + ".z8")
    cmd = f"tw-make {tw_make} --seed {seed}"
    subprocess.run(shlex.split(cmd) + ["--output", z8, "-f", "--silent"], check=True)
    game_json = os.path.join(out_dir, name + ".json")
    with open(game_json) as f:
        data = json.load(f)
    data["KB"]["text_grammars_path"] = "textworld/textgen/logic/text_grammars"  # scrub the machine path
    with open(os.path.join(out_dir, name + ".game.json"), "w") as f:
        json.dump(data, f)
    game = textworld.Game.load(game_json)

    action_space_46 = [f"{v} {o}" for v in VERBS_46 for o in game.objects_names] + DIRECTIONS
    probe_commands = sorted(set(game.possible_commands))
    two_arg = [c for c in probe_commands if c.startswith(TWO_ARG) or " from " in c]
    meta = {
        "seed": seed,
        "tw_make": cmd,
        "textworld_version": textworld.__version__,
        "objective": game.objective,
        "max_score": game.max_score,
        "walkthrough": game.metadata.get("walkthrough", []),
        "verbs": game.verbs,
        "entities": game.objects_names + game.directions_names,
        "objects_names_and_types": game.objects_names_and_types,
        "command_templates": game.command_templates,
        "action_space_46": action_space_46,
        "possible_admissible_commands": game.possible_admissible_commands,
        "possible_commands_count": len(game.possible_commands),
        "probe_commands": probe_commands,
    }
    with open(os.path.join(out_dir, name + ".meta.json"), "w") as f:
        json.dump(meta, f, indent=1)

    rng = random.Random(seed)
    env = textworld.start(z8, request_infos=INFOS)
    gs = env.reset()
    raw = gs["feedback"]
    lines = [line_of(0, None, "reset", gs, raw, 0)]
    score = gs["score"]
    strings, string_ids, states = [], {}, []

    def sid(s):
        if s not in string_ids:
            string_ids[s] = len(strings)
            strings.append(s)
        return string_ids[s]

    for step in range(1, steps + 1):
        # Probes from the state before this step.
        rows = []
        for c in (probe_commands if probes else []):
            _, pgs, praw = step_copy(env, c)
            fb = clean(praw)
            before, after = status(raw), status(praw)
            delta = (after[0] - before[0]) if (before and after) else 0
            acted = pgs.get("moves", 0) > gs.get("moves", 0)
            la = action_str(pgs.get("_last_action")) if acted else None
            rows.append([sid(fb), delta, int(bool(pgs["won"])), la])
            catalog_add(catalog, c, fb, game)
        states.append(rows)

        # The command of this step.
        left = steps - step  # steps after this one
        adm = list(gs["admissible_commands"])
        policy = list(gs["policy_commands"])

        def acceptable(c):
            _, ngs, _ = step_copy(env, c)
            if step == steps:
                return bool(ngs["lost"] if end == "lose" else ngs["won"])
            if ngs["won"] or ngs["lost"]:
                return False
            p = ngs["policy_commands"]
            return 0 < len(p) <= left

        # TextWorld's policy can be empty before the end (tw-cooking with --drop): then a
        # random admissible command stands in for the walkthrough's next one.
        fallback = policy[0] if policy else rng.choice(adm)
        choice = None
        if forced is not None:
            choice = (forced[step]["kind"], forced[step]["command"])
        elif end == "lose" and step == steps:
            losing = [c for c in adm if acceptable(c)]
            choice = ("losing", losing[0]) if losing else ("walkthrough", fallback)
        elif len(policy) > left:
            choice = ("walkthrough", fallback)
        else:
            kinds = ["inadmissible_46"] * 9 + ["admissible"] * 7 + ["inadmissible_2arg"] * 2 + ["walkthrough"] * 2
            for _ in range(50):
                kind = rng.choice(kinds)
                if kind == "walkthrough":
                    pool = policy[:1]
                elif kind == "admissible":
                    pool = adm
                elif kind == "inadmissible_46":
                    pool = [c for c in action_space_46 if c not in adm]
                else:
                    pool = [c for c in two_arg if c not in adm]
                if not pool:
                    continue
                c = rng.choice(pool)
                if acceptable(c):
                    choice = (kind, c)
                    break
            if choice is None:
                choice = ("walkthrough", fallback)
        kind, command = choice
        gs, _, _ = env.step(command)
        raw = gs["feedback"]
        lines.append(line_of(step, command, kind, gs, raw, score))
        score = gs["score"]

    with open(os.path.join(out_dir, name + ".trace.jsonl"), "w") as f:
        for l in lines:
            f.write(json.dumps(l) + "\n")
    probe_data = {
        "probe_commands": probe_commands,
        "row_format": ["feedback_string_id", "score_delta", "won", "logic_action_or_null"],
        "strings": strings,
        "states": states,
    }
    if probes:
        with gzip.open(os.path.join(out_dir, name + ".probes.json.gz"), "wt") as f:
            json.dump(probe_data, f)
    os.remove(game_json)  # kept as gS.game.json
    print(f"{name}: {len(lines)} lines, {len(states)} probe states, won={lines[-1]['won']}", file=sys.stderr)


def catalog_add(catalog, command, feedback, game):
    """Aggregates feedback by command pattern, with names replaced by {1}, {2}, {x}."""
    types = dict(game.objects_names_and_types)
    names = sorted(types, key=len, reverse=True)
    pattern, args = command, []
    for n in names:
        if n in pattern:
            pattern = pattern.replace(n, "{" + types[n] + "}")
            args.append(n)
    text = feedback
    if "Your score has just gone up" in text:
        text = text[: text.index("\n\n")] + " <+ score/end text>"
    if text.startswith("-= "):
        text = "<room description (look)>"
    for i, n in enumerate(sorted(args, key=command.index)):
        text = re.sub(r"\b" + re.escape(n) + r"\b", "{" + str(i + 1) + "}", text)
    for n in names:
        text = re.sub(r"\b" + re.escape(n) + r"\b", "{x}", text)
    catalog[pattern][text] += 1


def compare(old, new):
    """Prints the fields where a re-recording differs from a recording."""
    diffs = Counter()
    with open(old + ".trace.jsonl") as f:
        a = [json.loads(l) for l in f]
    with open(new + ".trace.jsonl") as f:
        b = [json.loads(l) for l in f]
    for x, y in zip(a, b):
        for k in x:
            if x[k] != y.get(k):
                if diffs[k] == 0:
                    print(f"  trace {k} differs at step {x['step']}: {x[k]!r:.200} vs {y.get(k)!r:.200}")
                diffs[k] += 1
    with gzip.open(old + ".probes.json.gz", "rt") as f:
        pa = json.load(f)
    with gzip.open(new + ".probes.json.gz", "rt") as f:
        pb = json.load(f)
    for i, (ra, rb) in enumerate(zip(pa["states"], pb["states"])):
        for c, x, y in zip(pa["probe_commands"], ra, rb):
            x = [pa["strings"][x[0]]] + x[1:]
            y = [pb["strings"][y[0]]] + y[1:]
            if x != y:
                if diffs["probes"] == 0:
                    print(f"  probe {i} {c}: {x!r:.200} vs {y!r:.200}")
                diffs["probes"] += 1
    for k in ("meta",):
        with open(old + ".meta.json") as f:
            ma = json.load(f)
        with open(new + ".meta.json") as f:
            mb = json.load(f)
        for key in ma:
            if json.dumps(ma[key]) != json.dumps(mb.get(key)):
                print(f"  meta {key} differs")
                diffs["meta"] += 1
    print(f"{os.path.basename(new)}: differences {dict(diffs) or 'none'}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--check", help="folder of recorded traces: replay their commands and compare")
    ap.add_argument("--tw-make", default=DEFAULT_TW_MAKE,
                    help="tw-make's arguments before --seed (default: %(default)s)")
    ap.add_argument("--steps", type=int, default=59, help="steps after the reset (default 59)")
    ap.add_argument("--prefix", default="g", help="the games' file names: PREFIX + seed (default g)")
    ap.add_argument("--end", choices=["win", "lose"], default="win",
                    help="how the last step ends the game: win, or lose where a command loses")
    ap.add_argument("--no-probes", action="store_true",
                    help="no probes (a trace only: far quicker on games with many objects)")
    ap.add_argument("seeds", nargs="+", type=int)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    catalog = defaultdict(Counter)
    for s in a.seeds:
        forced = None
        if a.check:
            with open(os.path.join(a.check, f"{a.prefix}{s}.trace.jsonl")) as f:
                forced = [json.loads(l) for l in f]
        record(s, a.out, catalog, forced, a.tw_make, a.steps, a.prefix, a.end, not a.no_probes)
        if a.check:
            compare(os.path.join(a.check, f"{a.prefix}{s}"), os.path.join(a.out, f"{a.prefix}{s}"))
    with open(os.path.join(a.out, "message_catalog.json"), "w") as f:
        json.dump({k: dict(v.most_common()) for k, v in sorted(catalog.items())}, f, indent=1)


if __name__ == "__main__":
    main()
