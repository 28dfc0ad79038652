"""The environment a run's results depend on, and how two of them are compared."""

import mujoco
import numba
import numpy

import bestiary
from bestiary import versions


def test_the_environment_names_the_physics_and_every_library_results_depend_on():
    env = versions.environment()
    assert list(env) == ["physics", "bestiary", "mujoco", "numba", "numpy"]
    assert env["physics"] == str(versions.PHYSICS_VERSION) and isinstance(versions.PHYSICS_VERSION, int)
    assert env["bestiary"] == bestiary.__version__
    assert (env["mujoco"], env["numba"], env["numpy"]) == (mujoco.__version__, numba.__version__, numpy.__version__)


def test_the_physics_version_is_read_when_asked(monkeypatch):
    monkeypatch.setattr(versions, "PHYSICS_VERSION", versions.PHYSICS_VERSION + 1)
    assert versions.environment()["physics"] == str(versions.PHYSICS_VERSION)


def test_differences_say_what_changed_in_order_and_unknown_for_what_was_not_recorded():
    now = {"physics": "2", "bestiary": "0.1.0", "mujoco": "4.0.2", "numba": "0.60", "numpy": "2.0"}
    recorded = {"physics": "1", "bestiary": "0.1.0", "mujoco": "4.0.1", "numba": "0.60", "numpy": None}
    assert versions.differences(recorded, now) == ["physics 1 -> 2", "mujoco 4.0.1 -> 4.0.2", "numpy unknown -> 2.0"]
    assert versions.differences({}, now)[0] == "physics unknown -> 2"
    assert versions.differences(now, now) == []
