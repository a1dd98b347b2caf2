#!/usr/bin/env python3
"""TextWorld's own winning policy along random walks, for agir-text's policy tracker.

For each game JSON given (tw-make's, or agir-text's generator's), plays --walks random walks of
--steps actions through TextWorld 1.7.0's logic alone (`GameProgression`: no Inform 7 game, no
compilation) and writes one JSON line per walk:

  {"game": NAME, "walk": K, "policy0": [...], "steps": [{"command": C, "policy": [...] | null}]}

With --walkthrough, walk 0 follows the game's walkthrough instead. `policy` is TextWorld's `policy_commands` after the action (`null` once the game is over or
cannot be won); NAME is the file name without `.json` / `.game.json`. Each action is a random valid action whose command no other valid action
shares (the command then names one action, as the parser sees it); the walk stops when the game
is done. `cargo test --workspace --test policy_oracle` replays the shipped lines.

  .venv-textworld/bin/python scripts/textworld_policy_oracle.py --walks 20 --steps 40 \\
      --seed 0 GAME.json... > walks.jsonl
"""

import argparse
import json
import os
import random
import sys

from textworld import Game
from textworld.generator.game import GameProgression
from textworld.generator.inform7 import Inform7Game


def walks(path, n, steps, rng, walkthrough=False):
    game = Game.load(path)
    name = os.path.basename(path).removesuffix(".json").removesuffix(".game")
    inform7 = Inform7Game(game)
    out = []
    for k in range(n):
        gp = GameProgression(game)
        first = gp.winning_policy
        line = {"game": name, "walk": k,
                "policy0": None if first is None else inform7.gen_commands_from_actions(first),
                "steps": []}
        walk = list(game.metadata.get("walkthrough", [])) if walkthrough and k == 0 else None
        for i in range(len(walk) if walk is not None else steps):
            if gp.done:
                break
            actions = gp.valid_actions
            commands = inform7.gen_commands_from_actions(actions)
            unique = sorted(c for c in set(commands) if commands.count(c) == 1)
            if walk is not None:
                if walk[i] not in unique:
                    break
                c = walk[i]
            elif not unique:
                break
            else:
                c = rng.choice(unique)
            gp.update(actions[commands.index(c)])
            p = gp.winning_policy
            line["steps"].append({"command": c,
                                  "policy": None if p is None else inform7.gen_commands_from_actions(p)})
        out.append(line)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--walks", type=int, default=20)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--walkthrough", action="store_true", help="walk 0 follows the game's walkthrough")
    ap.add_argument("games", nargs="+")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    failed = 0
    for g in a.games:
        try:
            lines = walks(g, a.walks, a.steps, rng, a.walkthrough)
        except Exception as e:  # a game TextWorld cannot load: say which, go on with the others
            print(f"{g}: {type(e).__name__}: {e}", file=sys.stderr)
            failed += 1
            continue
        for line in lines:
            print(json.dumps(line))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
