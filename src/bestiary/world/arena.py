"""The old name of bestiary.world.scene (`arena_spec` is now `trial_spec`), kept for one release
(CHANGELOG.md)."""

from bestiary.world.scene import *  # noqa: F403
from bestiary.world.scene import trial_spec

arena_spec = trial_spec
