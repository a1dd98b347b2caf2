"""Steps per second of the real TextWorld on a game: random commands from the 46 verb-object
actions (verbs close drop eat examine open take x the game's object names, then the four moves),
100-step episodes, with feedback, description, inventory and admissible commands every step.
With --policy, the intermediate reward too (TextWorld then tracks the winning policy). Prints
one JSON object. Used by bench-text-vs-textworld.sh."""
import argparse
import json
import random
import time

import textworld

VERBS = ["close", "drop", "eat", "examine", "open", "take"]
MOVES = ["go north", "go south", "go east", "go west"]


def commands(game_json):
    with open(game_json) as f:
        game = json.load(f)
    names = [info["name"] for _, info in game["infos"]
             if info.get("name") and info["type"] not in ("r", "P", "I")]
    return [f"{v} {o}" for v in VERBS for o in names] + MOVES


def main():
    p = argparse.ArgumentParser()
    p.add_argument("z8")
    p.add_argument("game_json")
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--policy", action="store_true",
                   help="also request the intermediate reward (TextWorld then tracks the quests' "
                        "winning policy, as agir always does)")
    args = p.parse_args()
    cmds = commands(args.game_json)
    infos = textworld.EnvInfos(description=True, inventory=True, admissible_commands=True,
                               intermediate_reward=args.policy)
    env = textworld.start(args.z8, request_infos=infos)
    rng = random.Random(0)
    env.reset()
    steps, t, episodes = 0, 0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < args.seconds:
        _, _, done = env.step(rng.choice(cmds))
        steps += 1
        t += 1
        if done or t >= 100:
            env.reset()
            t = 0
            episodes += 1
    elapsed = time.perf_counter() - start
    print(json.dumps({"steps_per_sec": steps / elapsed, "steps": steps,
                      "episodes": episodes, "commands": len(cmds)}))


if __name__ == "__main__":
    main()
