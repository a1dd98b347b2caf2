"""The native vector environment: Gymnasium's make_vec, next-step auto-reset, seeding
independent of threads, the batch arrays, and errors."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import agir

ID = "MiniGrid-DoorKey-5x5-v0"


def test_make_vec_returns_the_native_vector():
    envs = gym.make_vec(f"agir/{ID}", num_envs=16, vectorization_mode="vector_entry_point")
    assert isinstance(envs, agir.AgirVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = envs.reset(seed=0)
    assert obs["image"].shape == (16, 7, 7, 3) and obs["image"].dtype == np.uint8
    assert obs["direction"].shape == (16,)
    assert len(obs["mission"]) == 16 and isinstance(obs["mission"][0], str)
    assert envs.observation_space.contains(obs)
    obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert envs.observation_space.contains(obs)
    assert rewards.dtype == np.float64 and terminated.dtype == bool
    assert info["rejected"].shape == (16,) and info["_rejected"].all()


def _run(threads, seed=3, steps=400, n=8):
    envs = agir.AgirVectorEnv(ID, num_envs=n, threads=threads)
    obs, _ = envs.reset(seed=seed)
    rng = np.random.default_rng(0)
    out = [obs["image"]]
    for _ in range(steps):
        obs, r, te, tr, _ = envs.step(rng.integers(0, 7, n))
        out.append(obs["image"])
        out.append(r)
    return out


def test_trajectories_do_not_depend_on_threads_and_batches_are_not_overwritten():
    one, two = _run(1), _run(2)
    assert all((a == b).all() for a, b in zip(one, two))
    assert not all((a == b).all() for a, b in zip(one, _run(1, seed=4)))
    # Each step returned a new array: the first batch is still the reset's.
    envs = agir.AgirVectorEnv(ID, num_envs=2)
    first, _ = envs.reset(seed=3)
    kept = first["image"].copy()
    envs.step(np.array([2, 2]))
    assert (first["image"] == kept).all()


def test_next_step_autoreset_matches_a_single_environment():
    """Copy 0 of a vector plays the episodes a single environment seeded alike plays."""
    envs = agir.AgirVectorEnv(ID, num_envs=3, threads=2)
    single = agir.make(ID)
    vobs, _ = envs.reset(seed=5)
    sobs, _ = single.reset(seed=5)
    rng = np.random.default_rng(1)
    ended = 0
    pending = False
    for _ in range(3000):
        actions = rng.integers(0, 7, 3)
        vobs, r, te, tr, info = envs.step(actions)
        if pending:
            # The step after an end: a fresh episode, reward 0, no flags.
            sobs, _ = single.reset()
            assert r[0] == 0.0 and not te[0] and not tr[0]
            pending = False
        else:
            sobs, sr, ste, str_, sinfo = single.step(int(actions[0]))
            assert r[0] == sr and te[0] == ste and tr[0] == str_
            assert info["effective"][0] == sinfo["effective"]
            if ste or str_:
                pending, ended = True, ended + 1
        assert (vobs["image"][0] == sobs["image"]).all()
        assert vobs["direction"][0] == sobs["direction"]
    assert ended >= 3


def test_feedback_and_masks_are_batched():
    envs = gym.make_vec(
        "agir/ForbiddenRooms-v0", num_envs=4, vectorization_mode="vector_entry_point"
    )
    obs, info = envs.reset(seed=0)
    assert obs.shape == (4, 3, 7, 7, 3)
    mask = info["action_mask"]
    assert mask.shape == (4, 15) and (mask.sum(axis=1) == 3).all()
    wrong = np.array([np.flatnonzero(~m)[0] for m in mask])
    _, _, _, _, info = envs.step(wrong)
    assert info["rejected"].all() and not info["effective"].any()


def test_fetch_attr_vectors():
    envs = gym.make_vec(
        "agir/MiniGrid-FetchAttr-10x10-N10-v0", num_envs=4, vectorization_mode="vector_entry_point"
    )
    obs, _ = envs.reset(seed=0)
    assert obs["image"].shape == (4, 7, 7, 4) and obs["mission_tokens"].shape == (4, 10)
    assert envs.observation_space.contains(obs)


def test_the_step_that_only_resets_a_copy_has_no_feedback_and_any_integer_array_is_taken():
    envs = agir.AgirVectorEnv(ID, num_envs=4)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    checked = False
    ended = np.zeros(4, dtype=bool)
    for _ in range(2000):
        # Strided and unsigned arrays are integers too.
        actions = rng.integers(0, 7, 8).astype(np.uint8)[::2]
        _, _, te, tr, info = envs.step(actions)
        assert (info["_rejected"] == ~ended).all() and (info["_effective"] == ~ended).all()
        checked |= bool(ended.any())
        ended = te | tr
    assert checked, "no episode ended in 2000 steps"


def test_bad_input_raises_clear_python_errors():
    with pytest.raises(ValueError, match="num_envs"):
        agir.AgirVectorEnv(ID, num_envs=0)
    with pytest.raises(ValueError, match="text games"):
        agir.AgirVectorEnv("TextWorld-v0", num_envs=2)
    envs = agir.AgirVectorEnv(ID, num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.array([0, 0]))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        envs.step(np.array([0, 0, 0]))
    with pytest.raises(ValueError, match="environment 1"):
        envs.step(np.array([0, 9]))
    with pytest.raises(ValueError, match="environment 0"):
        envs.step(np.array([2**63 + 1, 0], dtype=np.uint64))
    with pytest.raises(ValueError, match="MiB"):
        agir.AgirVectorEnv("ForbiddenRooms-v0", num_envs=65536, frames=256)
    with pytest.raises(TypeError, match="integers"):
        envs.step(np.array([0.5, 1.0]))
    with pytest.raises(ValueError, match="one seed"):
        envs.reset(seed=[1, 2])
