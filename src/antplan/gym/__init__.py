"""Gymnasium environments over every registered domain (optional extra ``antplan[gym]``).

``import antplan.gym`` registers ``antplan/<Domain>-v0`` for every domain of
:func:`antplan.domains.domain_names` (``antplan/Blockworld-v0``), so that
``gymnasium.make("antplan/Blockworld-v0", mode="primitive", seeds="test")`` works; so does
``gymnasium.make("antplan.gym:antplan/Blockworld-v0")`` without the import. See docs/gym.md.
"""

from __future__ import annotations

import gymnasium

from antplan.domains import domain_names
from antplan.gym.env import AntplanEnv, seed_range
from antplan.gym.policies import (
    AnticipatoryPolicy,
    MyopicPolicy,
    RandomPolicy,
    run_episode,
)
from antplan.gym.wrappers import FlatObservation

NAMESPACE = "antplan"
ENTRY_POINT = "antplan.gym.env:AntplanEnv"


def env_id(domain: str) -> str:
    """The Gymnasium id of ``domain``: ``blockworld`` -> ``antplan/Blockworld-v0``."""
    name = "".join(part.capitalize() for part in domain.replace("_", "-").split("-"))
    return f"{NAMESPACE}/{name}-v0"


def register_all() -> list[str]:
    """Register every domain (idempotent); return the ids."""
    ids = []
    for domain in domain_names():
        gid = env_id(domain)
        if gid not in gymnasium.registry:
            gymnasium.register(id=gid, entry_point=ENTRY_POINT, kwargs={"domain": domain})
        ids.append(gid)
    return ids


ENV_IDS = tuple(register_all())

__all__ = [
    "ENV_IDS",
    "AnticipatoryPolicy",
    "AntplanEnv",
    "FlatObservation",
    "MyopicPolicy",
    "RandomPolicy",
    "env_id",
    "register_all",
    "run_episode",
    "seed_range",
]
