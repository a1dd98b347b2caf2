"""agir's environments as Gymnasium environments.

:func:`make` builds the class of an id's family: :class:`MiniGridEnv` (every MiniGrid level,
Playground, BallPit, ColorMaze; ``rewardless=True`` for the thesis' rewardless variants),
:class:`ForbiddenRoomsEnv` (DQN-F's maze), :class:`FetchAttrEnv` (HIGhER's room) and
:class:`TextWorldEnv` (the text games, in the manner of ``textworld.gym``).

Seeding: ``reset(seed=S)`` starts the level agir's ``reset(S)`` generates (``agir render --seed
S`` shows it); later ``reset()`` calls go on with episode seeds derived from ``S``
(:func:`agir.episode_seed`), the same as copy 0 of an :class:`agir.AgirVectorEnv` seeded with
``S``. agir's levels are drawn from MiniGrid's distributions, not from numpy's stream, so a seed
gives another level than in Python MiniGrid.
"""

from __future__ import annotations

import enum
import json
import string
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from agir import _agir

# Mission strings: MiniGrid's use letters, spaces and commas; FetchAttr's underscores too.
MISSION_CHARSET = string.ascii_letters + string.digits + " ,.;:'_-"
MISSION_MAX_LENGTH = 256


def mission_space() -> spaces.Text:
    """The ``mission`` entry of MiniGrid-style observations."""
    return spaces.Text(max_length=MISSION_MAX_LENGTH, charset=MISSION_CHARSET)


class Actions(enum.IntEnum):
    """MiniGrid's actions (``minigrid.core.actions.Actions``)."""

    left = 0
    right = 1
    forward = 2
    pickup = 3
    drop = 4
    toggle = 5
    done = 6


def params_json(params: dict) -> str:
    """Keyword parameters as the JSON the Rust side reads; numpy scalars are accepted, a
    non-finite number or a value JSON cannot hold is refused naming its parameter."""
    clean = {}
    for key, value in params.items():
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, float) and not np.isfinite(value):
            raise ValueError(f"parameter {key}: {value!r} is not a finite number")
        try:
            json.dumps(value)
        except (TypeError, ValueError) as e:
            raise TypeError(f"parameter {key}: {type(value).__name__} {value!r} is not a "
                            "number, string, boolean or list of them") from e
        clean[key] = value
    return json.dumps(clean)


def make(env_id: str, render_mode: str | None = None, **params: Any) -> "AgirEnv":
    """The agir environment ``env_id`` with its parameters (``agir envs`` lists both)."""
    cls = FAMILY_CLASSES[_agir.family_of(env_id)]
    return cls(env_id, render_mode=render_mode, **params)


class AgirEnv(gym.Env):
    """What every agir environment shares: the Rust environment, seeding, the action
    feedback in ``info`` (``rejected``, ``effective``; ``action_mask`` where known), errors."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(self, env_id: str, render_mode: str | None = None, **params: Any):
        self._init_with(_agir.Env(env_id, params_json(params)), render_mode, params)

    def _init_with(self, raw, render_mode: str | None, params: dict) -> None:
        self._env = raw
        self.env_id = raw.id
        self.params = dict(params)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        self.action_space = spaces.Discrete(raw.n_actions)
        self._base_seed: int | None = None
        self._episode = 0
        self._window = None

    # --- seeding and stepping --------------------------------------------------------------

    def _episode_seed(self, seed: int | None) -> int:
        if seed is not None:
            if not 0 <= seed < 2**64:
                raise ValueError(f"seed must be from 0 to 2**64 - 1, got {seed}")
            self._base_seed, self._episode = seed, 0
        elif self._base_seed is None:
            self._base_seed = int(self.np_random.integers(0, 2**63))
            self._episode = 0
        else:
            self._episode += 1
        return _agir.episode_seed(self._base_seed, 0, self._episode)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs = self._observed(self._env.reset(self._episode_seed(seed)))
        info = self._reset_info()
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        if type(action) is not int:
            action = self._action_index(action)
        obs, reward, terminated, truncated, info = self._env.step(action)
        self._step_info(obs, info)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def _action_index(self, action) -> int:
        if isinstance(action, (bool, np.bool_)) or not isinstance(
            action, (int, np.integer, np.ndarray)
        ):
            raise TypeError(
                f"{self.env_id}: an action is an integer of {self.action_space}, "
                f"got {type(action).__name__} {action!r}"
            )
        if isinstance(action, np.ndarray):
            if action.shape != () or not np.issubdtype(action.dtype, np.integer):
                raise TypeError(
                    f"{self.env_id}: an action is an integer of {self.action_space}, "
                    f"got an array of shape {action.shape} and dtype {action.dtype}"
                )
            action = action.item()
        return int(action)

    def _observed(self, obs):
        """Hook: what a subclass records of an observation."""
        return obs

    def _reset_info(self) -> dict:
        info: dict = {}
        mask = self._env.action_mask()
        if mask is not None:
            info["action_mask"] = mask
        return info

    def _step_info(self, obs, info: dict) -> None:
        """Hook: what a subclass adds to a step's ``info``."""

    # --- rendering ---------------------------------------------------------------------------

    def get_frame(self, highlight: bool = True, tile_size: int = 32, agent_pov: bool = False):
        """An RGB frame ``(height, width, 3)`` uint8: the whole level, the agent's view
        highlighted, or (``agent_pov``) what the agent sees; the frames of ``agir render``."""
        if isinstance(tile_size, bool) or not isinstance(tile_size, (int, np.integer)) or tile_size < 1:
            raise ValueError(f"tile_size must be a positive integer of pixels, got {tile_size!r}")
        rgb, h, w = self._env.frame(bool(highlight), int(tile_size), bool(agent_pov))
        return rgb.reshape(h, w, 3)

    def _render_frame(self):
        return self.get_frame()

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                f"{self.env_id}: render() without a render_mode; give "
                "gymnasium.make(..., render_mode='rgb_array')"
            )
            return None
        frame = self._render_frame()
        if self.render_mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _show(self, frame) -> None:
        try:
            import pygame
        except ImportError as e:
            raise gym.error.DependencyNotInstalled(
                "render_mode='human' needs pygame: pip install pygame"
            ) from e
        if self._window is None:
            pygame.display.init()
            self._window = pygame.display.set_mode((frame.shape[1], frame.shape[0]))
            pygame.display.set_caption(self.env_id)
        surface = pygame.surfarray.make_surface(np.transpose(frame, (1, 0, 2)))
        self._window.blit(surface, (0, 0))
        pygame.event.pump()
        pygame.display.flip()

    def close(self):
        if self._window is not None:
            import pygame

            pygame.display.quit()
            self._window = None


class _GridView:
    """``env.grid`` as MiniGrid's wrappers read it: ``width``, ``height`` and ``encode()``."""

    def __init__(self, env: "MiniGridEnv"):
        self._env = env

    @property
    def width(self) -> int:
        return self._env._env.grid_size[0]

    @property
    def height(self) -> int:
        return self._env._env.grid_size[1]

    def encode(self, vis_mask=None) -> np.ndarray:
        """The grid as ``(width, height, 3)`` uint8 ``(type, colour, state)``, agent left out."""
        w, h = self._env._env.grid_size
        full = self._env._env.grid_encode().reshape(w, h, 3)
        if vis_mask is not None:
            full = full.copy()
            full[~np.asarray(vis_mask, dtype=bool)] = 0
        return full


class MiniGridEnv(AgirEnv):
    """A MiniGrid level with MiniGrid's spaces: observations ``Dict(image=Box(0, 255, (7, 7,
    3), uint8), direction=Discrete(4), mission=Text)``, the 7 actions, and the attributes
    MiniGrid's wrappers read (``width``, ``height``, ``agent_pos``, ``agent_dir``, ``grid``,
    ``mission``, ``get_frame``...). Parameters: ``rewardless``, ``view_size``."""

    def __init__(
        self,
        env_id: str,
        render_mode: str | None = None,
        highlight: bool = True,
        tile_size: int = 32,
        agent_pov: bool = False,
        **params: Any,
    ):
        super().__init__(env_id, render_mode=render_mode, **params)
        self._grid_setup(highlight, tile_size, agent_pov)

    def _init_from(self, raw, render_mode=None, highlight=True, tile_size=32, agent_pov=False):
        AgirEnv._init_with(self, raw, render_mode, {})
        self._grid_setup(highlight, tile_size, agent_pov)

    def _grid_setup(self, highlight: bool, tile_size: int, agent_pov: bool) -> None:
        v = self._env.view_size
        self.observation_space = spaces.Dict(
            {
                "image": spaces.Box(0, 255, (v, v, 3), np.uint8),
                "direction": spaces.Discrete(4),
                "mission": mission_space(),
            }
        )
        self.actions = Actions
        self.highlight = highlight
        self.tile_size = tile_size
        self.agent_pov = agent_pov
        self.grid = _GridView(self)
        self._view = v
        self._mission = ""

    @classmethod
    def from_trace(cls, trace: bytes, episode: int = 0, **kwargs: Any) -> "MiniGridEnv":
        """An environment whose every episode starts from episode ``episode`` of a MiniGrid
        conformance trace (the bytes of its ``.json.gz``; ``agir._agir.conformance_traces()``
        lists the shipped ones): replaying the recorded actions gives the recorded steps."""
        env = cls.__new__(cls)
        raw = _agir.Env.from_trace(trace, int(episode))
        env._init_from(raw, **kwargs)
        return env

    def _observed(self, obs):
        self._mission = obs["mission"]
        return obs

    def _step_info(self, obs, info: dict) -> None:
        self._mission = obs["mission"]

    def _render_frame(self):
        return self.get_frame(self.highlight, self.tile_size, self.agent_pov)

    @property
    def width(self) -> int:
        return self._env.grid_size[0]

    @property
    def height(self) -> int:
        return self._env.grid_size[1]

    @property
    def agent_pos(self) -> tuple[int, int]:
        return self._env.agent_pos

    @property
    def agent_dir(self) -> int:
        return self._env.agent_dir

    @property
    def front_pos(self) -> tuple[int, int]:
        return self._env.front_pos

    @property
    def dir_vec(self) -> np.ndarray:
        return np.array([(1, 0), (0, 1), (-1, 0), (0, -1)][self.agent_dir])

    @property
    def mission(self) -> str:
        return self._mission

    @property
    def step_count(self) -> int:
        return self._env.steps[0]

    @property
    def max_steps(self) -> int:
        return self._env.steps[1]

    @property
    def agent_view_size(self) -> int:
        return self._view

    @property
    def see_through_walls(self) -> bool:
        return self._env.see_through_walls

    @property
    def carrying(self):
        """The carried object's ``(type, colour, state)`` encoding, or ``None``."""
        return self._env.carrying


class ForbiddenRoomsEnv(MiniGridEnv):
    """DQN-F's maze (thesis 2.5.1): ``3 k`` actions (``k`` copies of left, right, forward), only
    the copy of the current room valid; the others are rejected (``info["rejected"]``) and
    ``info["action_mask"]`` says which are available. Observations are the stacked frames,
    ``Box(0, 255, (frames, 7, 7, 3), uint8)``. Parameters: ``size``, ``zones``, ``frames``,
    ``max_steps``."""

    def __init__(self, env_id: str, render_mode: str | None = None, **params: Any):
        super().__init__(env_id, render_mode=render_mode, **params)
        self.actions = None  # 3 k actions: k copies of left, right, forward
        self._shape = tuple(self._env.obs_shape)
        self.observation_space = spaces.Box(0, 255, self._shape, np.uint8)

    def _observed(self, obs):
        return obs

    def _step_info(self, obs, info: dict) -> None:
        pass


class FetchAttrEnv(AgirEnv):
    """HIGhER's room (thesis 4.6.1): observations ``Dict(image=Box(0, 255, (7, 7, 4), uint8)``
    (type, colour, shade, size), ``mission=Text``, ``mission_tokens=Box(0, 26, (10,), uint8))``
    (ids in :data:`FetchAttrEnv.vocabulary`), 4 actions (left, right, forward, pickup). After a
    wrong pickup ``info["hindsight_mission"]`` is the sentence of the object picked.
    Parameters: ``split``, ``attribute_order``, ``max_steps``."""

    vocabulary: tuple = tuple(_agir.Env.fetch_attr_vocabulary())

    def __init__(self, env_id: str, render_mode: str | None = None, **params: Any):
        super().__init__(env_id, render_mode=render_mode, **params)
        parts = {name: tuple(shape) for name, _offset, shape in self._env.obs_parts}
        self.observation_space = spaces.Dict(
            {
                "image": spaces.Box(0, 255, parts["image"], np.uint8),
                "mission": mission_space(),
                "mission_tokens": spaces.Box(0, len(self.vocabulary) - 1, parts["mission"], np.uint8),
            }
        )


class TextWorldEnv(AgirEnv):
    """A text game in the manner of ``textworld.gym``: the observation is the game's answer
    (text); actions are indices into :attr:`commands` (the verb-object commands, or the
    templates' with ``actions="templates"``), or a command string of that list;
    ``info`` holds ``admissible_commands``, ``action_mask``, ``description``, ``inventory``,
    ``score``, ``max_score``, ``won`` and ``lost`` (tw-simple's and tw-treasure_hunter's games
    can be lost). Parameters: ``game`` (a tw-make game file) or the
    generator's (``world_size``, ``nb_objects``, ``quest_length``, ``game_seed``...),
    ``actions``, ``reward``, ``max_steps`` (``tokens`` sizes the token observation agir's
    learners read; the Python observation is the text)."""

    metadata = {"render_modes": ["ansi", "human"], "render_fps": 4}

    def __init__(self, env_id: str, render_mode: str | None = None, **params: Any):
        super().__init__(env_id, render_mode=render_mode, **params)
        self.commands = list(self._env.commands())
        self._index = {c: i for i, c in enumerate(self.commands)}
        self.observation_space = spaces.Text(max_length=1 << 16, charset=string.printable)
        self._last = ""

    def _action_index(self, action) -> int:
        if isinstance(action, str):
            if action not in self._index:
                raise ValueError(
                    f"{action!r} is not one of the game's {len(self.commands)} commands "
                    "(env.unwrapped.commands lists them)"
                )
            return self._index[action]
        return super()._action_index(action)

    def _observed(self, obs):
        self._last = obs
        return obs

    def _text_info(self, info: dict) -> None:
        description, inventory, admissible, score, max_score, won, lost = self._env.text_state()
        info.update(
            description=description,
            inventory=inventory,
            admissible_commands=admissible,
            score=score,
            max_score=max_score,
            won=won,
            lost=lost,
        )

    def _reset_info(self) -> dict:
        info = super()._reset_info()
        self._text_info(info)
        return info

    def _step_info(self, obs, info: dict) -> None:
        self._last = obs
        self._text_info(info)

    def render(self):
        if self.render_mode == "ansi":
            return self._last
        if self.render_mode == "human":
            print(self._last)
        return None


#: The Gymnasium class of each environment family.
FAMILY_CLASSES = {
    "grid": MiniGridEnv,
    "forbidden_rooms": ForbiddenRoomsEnv,
    "fetch_attr": FetchAttrEnv,
    "text": TextWorldEnv,
}
