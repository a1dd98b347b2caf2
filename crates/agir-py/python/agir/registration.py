"""Registration of every agir environment with Gymnasium, under the ``agir/`` namespace."""

from __future__ import annotations

import gymnasium

from agir import _agir
from agir.envs import FAMILY_CLASSES

NAMESPACE = "agir"

# Families whose copies the native vector environment steps.
_VECTOR_FAMILIES = {"grid", "forbidden_rooms", "fetch_attr"}


def environment_ids() -> list[str]:
    """Every registered agir id, without the namespace (``agir envs`` lists the same)."""
    return [entry[0] for entry in _agir.registered()]


def register_envs() -> None:
    """Registers ``agir/ID`` for every agir environment (idempotent)."""
    for env_id, family, _description, _params in _agir.registered():
        full = f"{NAMESPACE}/{env_id}"
        if full in gymnasium.registry:
            continue
        gymnasium.register(
            id=full,
            # The family's class (not a factory), so that Gymnasium reads its metadata.
            entry_point=f"agir.envs:{FAMILY_CLASSES[family].__name__}",
            vector_entry_point=(
                "agir.vector:AgirVectorEnv" if family in _VECTOR_FAMILIES else None
            ),
            kwargs={"env_id": env_id},
            # agir's environments cut their own episodes (truncated=True at their step limit).
            max_episode_steps=None,
            disable_env_checker=False,
        )
