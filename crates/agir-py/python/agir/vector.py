"""A native ``gymnasium.vector.VectorEnv``: N copies stepped in Rust, one call per step.

``gymnasium.make_vec("agir/ID", num_envs=N, vectorization_mode="vector_entry_point")``
returns an :class:`AgirVectorEnv`. The copies step on ``threads`` Rust threads with the GIL
released; each step's observations are written by the environments into the array returned
(a new one each step, so a batch kept by the caller is never overwritten). Auto-reset is
Gymnasium 1.x's default, next-step: the step after an episode ends ignores that copy's action
and returns the first observation of its next episode with reward 0.

Seeding: ``reset(seed=S)`` seeds copy ``i``'s episode ``e`` with ``agir.episode_seed(S, i, e)``
(copy 0's first episode is level ``S``, as ``agir.make(...).reset(seed=S)``); trajectories do
not depend on ``threads``.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from agir import _agir
from agir.envs import make, params_json


class AgirVectorEnv(VectorEnv):
    """``num_envs`` copies of the agir environment ``env_id``; ``threads`` (default: the
    machine's cores, at most ``num_envs``) Rust threads step them."""

    def __init__(
        self,
        env_id: str,
        num_envs: int = 1,
        threads: int | None = None,
        render_mode: str | None = None,
        **params: Any,
    ):
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if threads is None:
            cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
            threads = max(1, min(int(num_envs), cores or 1))
        elif isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
            raise ValueError(f"threads must be a positive integer, got {threads!r}")
        self._vec = _agir.VecEnv(env_id, params_json(params), int(num_envs), int(threads))
        # One copy made in Python gives the single spaces (and renders copy 0's frames).
        self._single = make(env_id, render_mode="rgb_array" if render_mode else None, **params)
        self.env_id = self._vec.id
        self.family = self._vec.family
        self.num_envs = int(num_envs)
        self.threads = int(threads)
        self.render_mode = render_mode
        self.metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
        self.single_observation_space = self._single.observation_space
        self.single_action_space = self._single.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._obs_shape = tuple(self._vec.obs_shape)
        self._base: int | None = None
        self._resets = 0
        # Copies whose episode ended on the last step: the next step only resets them.
        self._ended = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        if isinstance(seed, (list, tuple)):
            raise ValueError(
                "agir's vector environments take one seed (copy i's episodes are derived "
                "from it with agir.episode_seed); give an int"
            )
        if seed is None:
            if self._base is None:
                self._base, self._resets = int(np.random.default_rng().integers(0, 2**63)), 0
                seed = self._base
            else:
                # Another run of episodes derived from the last seed given.
                self._resets += 1
                seed = _agir.episode_seed(self._base, 2**32, self._resets)
        elif not 0 <= seed < 2**64:
            raise ValueError(f"seed must be from 0 to 2**64 - 1, got {seed}")
        else:
            self._base, self._resets = int(seed), 0
        super().reset(seed=int(seed))
        out = self._vec.reset(int(seed))
        self._ended = np.zeros(self.num_envs, dtype=bool)
        obs, _rew, _term, _trunc, info = self._unpack(out, with_feedback=False)
        return obs, info

    def step(self, actions):
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,):
            raise ValueError(
                f"actions must have shape ({self.num_envs},): one integer per copy, "
                f"got shape {actions.shape}"
            )
        if not np.issubdtype(actions.dtype, np.integer):
            raise TypeError(
                f"actions must be integers of {self.single_action_space}, got dtype {actions.dtype}"
            )
        n = self.single_action_space.n
        bad = np.flatnonzero((actions < 0) | (actions >= n))
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"environment {i}: action {actions[i]} is outside the action space "
                f"Discrete({n}): give integers from 0 to {n - 1}"
            )
        resetting = self._ended
        out = self._vec.step(np.ascontiguousarray(actions, dtype=np.int64))
        obs, rewards, terminated, truncated, info = self._unpack(out, with_feedback=True)
        if resetting.any():
            # A copy that only reset has no feedback this step (Gymnasium's `_key` masks).
            for key in ("_rejected", "_effective"):
                info[key] = ~resetting
        self._ended = terminated | truncated
        return obs, rewards, terminated, truncated, info

    def _unpack(self, out, with_feedback: bool):
        batch, extras, rewards, terminated, truncated, rejected, effective, mask = out
        obs = self._observation(batch, extras)
        info: dict = {}
        everywhere = np.ones(self.num_envs, dtype=bool)
        if with_feedback:
            info = {
                "rejected": rejected,
                "_rejected": everywhere,
                "effective": effective,
                "_effective": everywhere,
            }
        if mask is not None:
            info["action_mask"] = mask
            info["_action_mask"] = everywhere
        return obs, rewards, terminated, truncated, info

    def _observation(self, batch, extras):
        if self.family == "forbidden_rooms":
            return batch
        if self.family == "fetch_attr":
            image_shape = self.single_observation_space["image"].shape
            tokens = self.single_observation_space["mission_tokens"].shape[0]
            flat = batch.reshape(self.num_envs, -1)
            size = int(np.prod(image_shape))
            return {
                "image": flat[:, :size].reshape((self.num_envs, *image_shape)),
                "mission": extras,
                "mission_tokens": flat[:, size : size + tokens],
            }
        directions, missions = extras
        return {"image": batch, "direction": directions, "mission": missions}

    def render(self):
        """Copy 0 of the vector is not the Python copy: frames come from that copy only."""
        gym.logger.warn(
            "AgirVectorEnv.render() is not supported: render a single environment "
            "(agir.make(id, render_mode='rgb_array'))"
        )
        return None

    def close_extras(self, **kwargs):
        self._single.close()
