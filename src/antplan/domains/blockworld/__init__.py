"""The 2D blockworld of the paper (sections III, IV and VI): the first antplan domain.

Reach it through the registry (``antplan.domains.get_domain("blockworld")``); the names below
are for code inside ``antplan.domains.blockworld`` and its tests.
"""

from antplan.domains.blockworld.config import WorldConfig
from antplan.domains.blockworld.generate import generate
from antplan.domains.blockworld.tasks import Task, task_distribution
from antplan.domains.blockworld.world import Block, Env, Location, Region, State

__all__ = [
    "Block",
    "Env",
    "Location",
    "Region",
    "State",
    "Task",
    "WorldConfig",
    "generate",
    "task_distribution",
]
