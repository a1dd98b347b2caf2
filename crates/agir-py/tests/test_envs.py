"""agir's Python package: Gymnasium registration, MiniGrid's spaces and wrappers, the
conformance traces through the Python API, seeding, feedback, and errors."""

import gzip
import importlib.util
import json
import os
import warnings

# render_mode="human" opens no window during the tests.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import agir
from agir import _agir

IDS = agir.environment_ids()
GRID_IDS = [i for i, family, _, _ in _agir.registered() if family == "grid"]


def test_every_id_is_registered_under_the_agir_namespace():
    assert len(IDS) > 40
    for env_id in IDS:
        assert f"agir/{env_id}" in gym.registry
    assert "agir/MiniGrid-DoorKey-8x8-v0" in gym.registry
    assert "agir/ForbiddenRooms-v0" in gym.registry


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id):
    env = gym.make(f"agir/{env_id}").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker's warnings are failures too
        check_env(env, skip_render_check=True)
    # The full check renders in every mode, "human" included, which needs pygame.
    if env.metadata["render_modes"][0] == "rgb_array" and importlib.util.find_spec("pygame"):
        rendered = gym.make(f"agir/{env_id}", render_mode="rgb_array").unwrapped
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(rendered)


def test_minigrid_observation_and_action_spaces():
    minigrid = pytest.importorskip("minigrid")  # noqa: F841
    ours = gym.make("agir/MiniGrid-DoorKey-8x8-v0")
    theirs = gym.make("MiniGrid-DoorKey-8x8-v0")
    for key in ("image", "direction"):
        assert ours.observation_space[key] == theirs.observation_space[key]
    assert isinstance(ours.observation_space["mission"], gym.spaces.Text)
    assert ours.action_space == theirs.action_space
    obs, _ = ours.reset(seed=3)
    assert obs["image"].dtype == np.uint8 and obs["image"].shape == (7, 7, 3)
    assert obs["mission"] == "use the key to open the door and then get to the goal"
    assert ours.observation_space.contains(obs)
    small = gym.make("agir/MiniGrid-Empty-8x8-v0", view_size=5)
    assert small.observation_space["image"].shape == (5, 5, 3)


def test_minigrid_wrappers_work_unchanged():
    wrappers = pytest.importorskip("minigrid.wrappers")
    for wrap, shape in [
        (wrappers.ImgObsWrapper, (7, 7, 3)),
        (wrappers.FlatObsWrapper, (7 * 7 * 3 + 28 * 96,)),
        (wrappers.RGBImgPartialObsWrapper, (56, 56, 3)),
        (wrappers.RGBImgObsWrapper, (64, 64, 3)),
        (wrappers.FullyObsWrapper, (8, 8, 3)),
        (wrappers.OneHotPartialObsWrapper, (7, 7, 20)),
    ]:
        env = wrap(gym.make("agir/MiniGrid-DoorKey-8x8-v0"))
        obs, _ = env.reset(seed=0)
        for action in [0, 2, 2, 1, 2, 3, 5]:
            obs, *_ = env.step(action)
            assert env.observation_space.contains(obs), wrap.__name__
        image = obs if not isinstance(obs, dict) else obs["image"]
        assert image.shape == shape, wrap.__name__
    # FullyObsWrapper: the whole grid with the agent at its cell (type 10, its direction).
    env = wrappers.FullyObsWrapper(gym.make("agir/MiniGrid-DoorKey-8x8-v0"))
    obs, _ = env.reset(seed=0)
    x, y = env.unwrapped.agent_pos
    assert tuple(obs["image"][x, y]) == (10, 0, env.unwrapped.agent_dir)
    assert (obs["image"][0, :, 0] == 2).all(), "the left wall"
    # RGBImgPartialObsWrapper draws what the agent sees: the agent red at the bottom centre.
    env = wrappers.RGBImgPartialObsWrapper(gym.make("agir/MiniGrid-Empty-8x8-v0"), tile_size=8)
    obs, _ = env.reset(seed=0)
    r, g, b = obs["image"][6 * 8 + 3, 3 * 8 + 4]
    assert r > 150 and g < 100 and b < 100


def _traces():
    return _agir.conformance_traces()


@pytest.mark.parametrize("name", [n for n, _ in _traces()])
def test_conformance_traces_replay_through_the_python_api(name):
    data = dict(_traces())[name]
    trace = json.loads(gzip.decompress(data))
    for e, episode in enumerate(trace["episodes"]):
        env = agir.MiniGridEnv.from_trace(data, e)
        obs, _ = env.reset(seed=0)
        initial = episode["initial"]
        assert obs["image"].tolist() == initial["image"], f"episode {e}: reset image"
        assert obs["mission"] == initial["mission"]
        for t, step in enumerate(episode["steps"]):
            obs, reward, terminated, truncated, info = env.step(step["action"])
            where = f"episode {e} step {t}"
            assert obs["image"].tolist() == step["image"], where
            assert obs["direction"] == step["direction"], where
            assert reward == step["reward"], where
            assert (terminated, truncated) == (step["terminated"], step["truncated"]), where
            assert list(env.unwrapped.agent_pos) == step["agent_pos"], where
            w, h = env.unwrapped.width, env.unwrapped.height
            assert env.unwrapped.grid.encode().tolist() == step["grid"], where
            assert (w, h) == (initial["width"], initial["height"])


def test_seeding_reproduces_trajectories_and_matches_copy_zero_of_a_vector():
    def rollout(env, seed, steps=300):
        obs, _ = env.reset(seed=seed)
        images = [obs["image"].copy()]
        rng = np.random.default_rng(0)
        for _ in range(steps):
            obs, reward, terminated, truncated, _ = env.step(int(rng.integers(7)))
            images.append(obs["image"].copy())
            if terminated or truncated:
                obs, _ = env.reset()
                images.append(obs["image"].copy())
        return np.stack(images)

    env = gym.make("agir/MiniGrid-MultiRoom-N4-S5-v0")
    first = rollout(env, 11)
    again, other = rollout(env, 11), rollout(env, 12)
    assert again.shape == first.shape and (again == first).all()
    assert other.shape != first.shape or not (other == first).all()
    # reset(seed=S) starts the level a 1-copy vector seeded with S starts.
    vec = agir.AgirVectorEnv("MiniGrid-MultiRoom-N4-S5-v0", num_envs=1)
    vobs, _ = vec.reset(seed=11)
    assert (vobs["image"][0] == first[0]).all()


def test_the_action_feedback_is_in_info():
    env = gym.make("agir/ForbiddenRooms-v0")
    obs, info = env.reset(seed=0)
    mask = info["action_mask"]
    assert mask.dtype == bool and mask.shape == (15,) and mask.sum() == 3
    wrong = int(np.flatnonzero(~mask)[0])
    after, reward, terminated, truncated, info = env.step(wrong)
    assert info["rejected"] and not info["effective"]
    assert (after[-1] == obs[-1]).all(), "a rejected action leaves the state unchanged"
    right = int(np.flatnonzero(mask)[0])  # a turn: always effective
    _, _, _, _, info = env.step(right)
    assert not info["rejected"] and info["effective"]
    grid = gym.make("agir/MiniGrid-Empty-5x5-v0")
    grid.reset(seed=0)
    _, _, _, _, info = grid.step(3)  # pickup facing nothing changes nothing
    assert info == {"rejected": False, "effective": False}


def test_fetch_attr_observations_and_the_hindsight_sentence():
    env = gym.make("agir/MiniGrid-FetchAttr-10x10-N10-v0")
    vocabulary = agir.FetchAttrEnv.vocabulary
    assert len(vocabulary) == 27
    found = False
    for seed in range(200):
        obs, _ = env.reset(seed=seed)
        assert obs["image"].shape == (7, 7, 4)
        words = [vocabulary[t] for t in obs["mission_tokens"]]
        assert all(w in words for w in obs["mission"].split()), (words, obs["mission"])
        rng = np.random.default_rng(seed)
        for _ in range(40):
            obs, reward, terminated, truncated, info = env.step(int(rng.integers(4)))
            if terminated and reward == 0.0:
                assert info["hindsight_mission"], info
                found = True
            if terminated or truncated:
                break
        if found:
            break
    assert found, "no wrong pickup in 200 random episodes"


def test_text_games_in_the_manner_of_textworld_gym():
    env = gym.make("agir/TextWorld-v0", game_seed=3)
    obs, info = env.reset(seed=0)
    assert isinstance(obs, str) and obs
    commands = env.unwrapped.commands
    assert env.action_space.n == len(commands)
    # TextWorld's admissible commands (look and inventory included); the mask is over the
    # action list, the verb-object commands.
    admissible = info["admissible_commands"]
    assert "look" in admissible and "inventory" in admissible
    masked = {commands[i] for i in np.flatnonzero(info["action_mask"])}
    assert masked and masked == set(admissible) & set(commands)
    obs, reward, terminated, truncated, info = env.step(sorted(masked)[0])
    assert isinstance(obs, str) and "score" in info and "won" in info
    assert info["lost"] is False
    with pytest.raises(ValueError, match="not one of the game"):
        env.step("dance wildly")


def test_frames_are_agir_renders():
    env = gym.make("agir/MiniGrid-DoorKey-8x8-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (8 * 32, 8 * 32, 3) and frame.dtype == np.uint8
    assert (frame == env.unwrapped.get_frame(highlight=True, tile_size=32)).all()
    pov = env.unwrapped.get_frame(tile_size=10, agent_pov=True)
    assert pov.shape == (70, 70, 3)
    # Gymnasium's render-mode wrappers see the class's metadata.
    frames = gym.make("agir/MiniGrid-Empty-5x5-v0", render_mode="rgb_array_list")
    frames.reset(seed=0)
    frames.step(2)
    assert len(frames.render()) == 2
    fetch = gym.make("agir/MiniGrid-FetchAttr-10x10-N10-v0", render_mode="rgb_array")
    fetch.reset(seed=0)
    assert fetch.render().shape == (12 * 32, 12 * 32, 3)


def _read_png(path):
    """An 8-bit RGB PNG as a (height, width, 3) array (zlib and the five row filters)."""
    import struct
    import zlib

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert (depth, colour) == (8, 2), "8-bit RGB"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = 3 * width
    rows = np.zeros((height, stride), dtype=np.int64)
    for y in range(height):
        f, line = raw[y * (stride + 1)], np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1)
        up = rows[y - 1] if y else np.zeros(stride, dtype=np.int64)
        out = line.astype(np.int64)
        if f == 2:
            out = (out + up) % 256
        elif f in (1, 3, 4):
            for x in range(stride):
                a = out[x - 3] if x >= 3 else 0
                b, c = up[x], (up[x - 3] if x >= 3 else 0)
                if f == 1:
                    pred = a
                elif f == 3:
                    pred = (a + b) // 2
                else:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                out[x] = (out[x] + pred) % 256
        rows[y] = out
    return rows.astype(np.uint8).reshape(height, width, 3)


def test_rgb_frames_are_the_frames_agir_render_writes(tmp_path):
    binary = os.environ.get("AGIR_BIN")
    if not binary or not os.path.exists(binary):
        pytest.skip("no agir binary: set AGIR_BIN to target/<profile>/agir")
    import subprocess

    for env_id, seed in [("MiniGrid-DoorKey-8x8-v0", 3), ("MiniGrid-KeyCorridorS3R3-v0", 1)]:
        png = tmp_path / f"{env_id}.png"
        subprocess.run(
            [binary, "render", env_id, "--seed", str(seed), "--out", str(png), "--tile", "8"],
            check=True,
            capture_output=True,
        )
        env = gym.make(f"agir/{env_id}", render_mode="rgb_array", tile_size=8)
        env.reset(seed=seed)
        assert (env.render() == _read_png(png)).all(), env_id


def test_bad_input_raises_clear_python_errors():
    with pytest.raises(ValueError, match="MiniGrid-DoorKey-8x8-v0"):
        agir.make("MiniGrid-DoorKey-8x9-v0")
    with pytest.raises(gym.error.Error):
        gym.make("agir/MiniGrid-DoorKey-8x9-v0")
    with pytest.raises(ValueError, match="reward_less"):
        agir.make("MiniGrid-Empty-5x5-v0", reward_less=True)
    # Sizes that would not fit in memory are refused, not allocated.
    with pytest.raises(ValueError, match="frames"):
        agir.make("ForbiddenRooms-v0", frames=10**12)
    with pytest.raises(ValueError, match="tokens"):
        agir.make("TextWorld-v0", tokens=10**12)
    with pytest.raises(ValueError, match="tile_size"):
        agir.make("ForbiddenRooms-v0", size=255).get_frame(tile_size=256)
    with pytest.raises(ValueError, match="tile_size"):
        agir.make("MiniGrid-Empty-5x5-v0").get_frame(tile_size=-1)
    with pytest.raises(ValueError, match="finite"):
        agir.make("ForbiddenRooms-v0", max_steps=float("nan"))
    assert agir.make("ForbiddenRooms-v0", zones=np.int64(2)).action_space.n == 6
    env = agir.make("MiniGrid-Empty-5x5-v0")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="outside the action space"):
        env.step(7)
    with pytest.raises(ValueError, match="outside the action space"):
        env.step(-1)
    with pytest.raises(ValueError, match="outside the action space"):
        env.step(2**70)
    with pytest.raises(TypeError, match="integer"):
        env.step(1.5)
    with pytest.raises(TypeError, match="integer"):
        env.step(np.array([1, 2]))
    env.step(np.int64(1))  # numpy integers are integers
    while True:
        _, _, terminated, truncated, _ = env.step(0)
        if terminated or truncated:
            break
    with pytest.raises(RuntimeError, match="ended"):
        env.step(0)
    with pytest.raises(gym.error.Error, match="Seed"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match="2\\*\\*64"):
        env.reset(seed=2**64)


def test_a_cooking_game_plays_to_the_meal():
    """tw-cooking's games (First TextWorld Problems) through the same env: the recipe's
    walkthrough, with the cooking commands among the template actions, wins with the full
    score; eating an ingredient instead loses."""
    import json
    from pathlib import Path

    game = (
        Path(__file__).resolve().parents[2]
        / "agir-text/conformance/textworld-cooking/cook2-1.game.json"
    )
    walkthrough = json.loads(game.read_text())["metadata"]["walkthrough"]
    env = gym.make("agir/TextWorld-v0", game=str(game), actions="templates")
    obs, info = env.reset(seed=0)
    commands = env.unwrapped.commands
    assert "prepare meal" in commands and any(c.startswith("cook ") for c in commands)
    for command in walkthrough:
        assert command in info["admissible_commands"], command
        obs, reward, terminated, truncated, info = env.step(command)
    assert terminated and info["won"] and info["score"] == info["max_score"] == 8
    assert "You eat the meal" in obs
    env.reset(seed=0)
    for command in walkthrough[:7]:  # ... take yellow bell pepper from fridge
        obs, reward, terminated, truncated, info = env.step(command)
    obs, reward, terminated, truncated, info = env.step("eat red potato")
    assert obs == "You should cook the red potato first." and not terminated
    obs, reward, terminated, truncated, info = env.step("eat yellow bell pepper")
    assert terminated and info["lost"] and not info["won"], obs
