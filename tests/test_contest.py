"""The contest (paper §2) and viability (§7): scoring, early stop, outcomes, determinism, API."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bestiary import checks
from bestiary import contest as C
from bestiary.develop import develop
from bestiary.genome.model import FACES, Connection, Genome, Input, JointType, Node, Source
from bestiary.world.guards import GuardConfig

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "genomes"
SHORT = C.ContestConfig(seconds=2.0, relax_seconds=1.0)


def box(dims=(0.4, 0.3, 0.2)) -> Genome:
    return Genome(nodes=(Node(dimensions=dims),))


def arm(effector: float = 10.0, limit: float = 1.5) -> Genome:
    """A body with an arm on its front face, driven by a constant."""
    child = Node(dimensions=(0.4, 0.1, 0.1), joint=JointType.REVOLUTE, limits=(limit,),
                 effectors=(Input(Source.CONSTANT, effector),))  # fmt: skip
    root = Node(dimensions=(0.4, 0.4, 0.2), connections=(Connection(child=1, face=FACES.index("+x")),))
    return Genome(nodes=(root, child))


def example(name: str) -> Genome:
    from bestiary.genome import io

    path = EXAMPLES / f"{name}.json"
    if not path.exists():
        pytest.skip(f"{path} not written yet")
    return io.load(path)


# --- scoring -------------------------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(st.floats(0, 100), st.floats(0, 100))
def test_fitnesses_sum_to_two_and_stay_in_range(d1, d2):
    f1, f2 = C.fitness(d1, d2)
    assert 0.0 <= f1 <= 2.0 and 0.0 <= f2 <= 2.0
    assert f1 + f2 == pytest.approx(2.0)
    if d1 < d2:  # nearer wins; strictly once the difference is beyond rounding of 1 + (d2 - d1) / (d1 + d2)
        assert f1 >= f2
        if d2 - d1 > 1e-12 * (d1 + d2):
            assert f1 > f2


def test_equal_distances_tie_at_one():
    assert C.fitness(0.7, 0.7) == (1.0, 1.0)
    assert C.fitness(0.0, 0.0) == (1.0, 1.0)
    assert C.fitness(0.0, 3.0) == (2.0, 0.0)


def test_control_credit_only_for_the_far_side():
    centre, com = np.zeros(3), np.array([-1.0, 0.0, 0.0])  # the creature's mass is on the -x side
    near = np.array([[-0.25, 0.0, 0.0]])
    far = np.array([[0.25, 0.0, 0.1]])
    side = np.array([[0.0, 0.25, 0.0]])
    assert C.control_credit(near, centre, com) == 0.0
    assert C.control_credit(side, centre, com) == 0.0
    assert C.control_credit(far, centre, com) == pytest.approx(C.CONTROL_CREDIT * 0.25 / math.hypot(0.25, 0.1))
    assert C.control_credit(np.vstack([near, far]), centre, com) == C.control_credit(far, centre, com)
    assert C.control_credit(np.zeros((0, 3)), centre, com) == 0.0
    assert C.CONTROL_CREDIT < 0.5 * 0.5  # a touching creature's distance stays positive


def test_solo_fitness_is_one_at_the_reference_distance():
    assert C.solo_fitness(1.0) == pytest.approx(1.0)
    assert C.solo_fitness(0.2) > 1.0 > C.solo_fitness(3.0)


# --- contests ------------------------------------------------------------------------------


def test_two_motionless_creatures_stop_after_a_second_of_stillness():
    r = C.contest(box(), box((0.3, 0.3, 0.3)), C.ContestConfig(seconds=8.0))
    assert r.ended == "still"
    assert 1.0 <= r.sim_time <= 1.2
    assert r.steps == round(r.sim_time / C.ContestConfig().timestep)


def test_a_reacher_beats_a_motionless_creature():
    reacher, still = example("reacher"), example("still")
    r = C.contest(reacher, still, SHORT)
    assert r.disqualified == (None, None)
    assert r.fitness[0] > 1.1
    swapped = C.contest(still, reacher, SHORT)  # the 180 degree turn makes the sides equivalent
    assert swapped.fitness[1] == pytest.approx(r.fitness[0], abs=1e-6)


def test_a_trial_is_play_of_prepared_values_and_a_preparation_serves_many_trials():
    reacher, worm = example("reacher"), example("worm")
    a, b = C.prepare(reacher, SHORT), C.prepare(worm, SHORT)
    whole = C.contest(reacher, worm, SHORT)
    assert C.play(a, b, SHORT) == whole and C.play(a, b, SHORT) == whole  # the values are not used up
    later = dataclasses.replace(SHORT, seconds=1.0, placement_seed=2)  # another trial, the same preparation
    assert C.preparation_config(later) == C.preparation_config(SHORT)
    assert C.play(a, b, later) == C.contest(reacher, worm, later)
    moved = C.Prepared.from_pose(reacher, a.pose)  # as a worker that did not prepare it takes it over
    assert C.play(moved, b, SHORT) == whole
    with pytest.raises(ValueError, match="task"):
        C.play(a, b, dataclasses.replace(SHORT, task="walk"))  # walking takes one creature


def test_the_same_contest_twice_is_bit_identical():
    a, b = arm(effector=7.0), example("reacher")
    rec1, rec2 = C.Recording(), C.Recording()
    r1 = C.run_contest(develop(a), develop(b), SHORT, record=rec1)
    r2 = C.run_contest(develop(a), develop(b), SHORT, record=rec2)
    assert r1 == r2
    np.testing.assert_array_equal(rec1.qpos, rec2.qpos)
    assert C.contest(a, b, SHORT) == r1  # recording does not change the contest


def test_effectors_beyond_strength_are_clamped():
    # the effector asks for 10 times the motor's strength; the command is clamped to 1 before the
    # activation follows it (world.activation), so the torque stays within the strength and
    # approaches it
    pa = develop(arm(effector=10.0))
    seen = []

    def on_step(model, data, step):
        seen.append((data.ctrl.copy(), data.qfrc_actuator.copy(), model.actuator_gear[:, 0].copy(),
                     model.actuator_trnid[:, 0].copy(), model.jnt_dofadr.copy()))  # fmt: skip

    C.run_contest(pa, develop(box()), SHORT, on_step=on_step)
    assert seen
    for ctrl, qfrc, gear, joint, dofadr in seen:
        assert 0.0 < ctrl.max() <= 1.0  # the activation, of a command clamped to 1
        torque = qfrc[dofadr[joint]]
        assert np.all(np.abs(torque) <= gear * (1 + 1e-12))
    ctrl, qfrc, gear, joint, dofadr = seen[-1]  # 1 s on: 33 activation time constants
    assert np.abs(qfrc[dofadr[joint]]).max() == pytest.approx(gear.max(), rel=1e-9)


def test_a_creature_that_cannot_develop_loses_without_an_exception():
    bad = Genome(nodes=(Node(dimensions=(0.3, 0.3, 0.3), connections=(Connection(child=5),)),))
    r = C.contest(bad, box(), SHORT)
    assert r.ended == "not-viable"
    assert r.disqualified[0].startswith("development failed") and r.disqualified[1] is None
    assert r.fitness == (0.0, 2.0)


def test_the_cost_bound_cuts_a_contest():
    full = C.contest(arm(), box(), SHORT)
    assert full.cost > 0 and full.ended in ("time", "still")
    cut = C.contest(arm(), box(), dataclasses.replace(SHORT, max_cost=full.cost // 2))
    assert cut.ended == "cut" and cut.fitness == (0.0, 0.0)
    assert cut.cost <= full.cost // 2
    again = C.contest(arm(), box(), dataclasses.replace(SHORT, max_cost=full.cost))
    assert again == full  # a bound the contest fits in changes nothing


def test_solo_scores_one_creature_against_the_reference():
    r = C.solo(arm(effector=3.0), SHORT)
    assert r.solo and r.disqualified == (None, None)
    assert r.fitness[1] == 0.0 and math.isinf(r.distance[1])
    assert r.fitness[0] == pytest.approx(C.solo_fitness(r.distance[0]))
    assert 0.0 < r.fitness[0] < 2.0


def test_recording_gives_qpos_at_30_frames_per_second():
    rec = C.Recording()
    r = C.run_contest(develop(arm()), develop(box()), SHORT, record=rec)
    assert rec.model is not None and rec.qpos.shape == (len(rec.frames), rec.model.nq)
    assert len(rec.frames) == math.floor(r.sim_time * 30 + 1e-9) + 1
    np.testing.assert_allclose(np.diff(rec.times), 1 / 30, atol=C.ContestConfig().timestep)


def test_a_recording_ends_with_the_state_the_contest_ended_in():
    """An early stop between two frame times still gives its final state as the last frame."""
    config = C.ContestConfig(seconds=2.0, still_seconds=0.25)
    rec = C.Recording(fps=7)
    r = C.run_contest(develop(box()), develop(box()), config, record=rec)
    assert r.ended == C.Ended.STILL and (r.sim_time * 7) % 1 > 1e-6  # the premise: between frames
    final = []
    C.run_contest(develop(box()), develop(box()), config, on_step=lambda m, d, step: final.append(d.qpos.copy()))
    assert rec.times[-1] == pytest.approx(r.sim_time) and rec.times[-2] < rec.times[-1]
    np.testing.assert_allclose(rec.frames[-1], final[-1], atol=1e-12)  # (the check's projection moves it 1e-17)


def test_result_is_json_ready():
    r = C.contest(arm(), box(), SHORT)
    data = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert data["ended"] == r.ended and data["fitness"] == list(r.fitness)
    solo = C.solo(box(), SHORT).to_dict()
    assert solo["distance"][1] is None
    json.dumps(solo, allow_nan=False)


def test_build_arena_gives_an_exportable_start():
    import mujoco

    world = C.build_world(arm(), box(), SHORT)
    xml = world.spec.to_xml()
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("start").id)
    np.testing.assert_allclose(data.qpos, world.data.qpos, atol=1e-5)  # MJCF keeps 6 digits
    with pytest.raises(ValueError, match="too many parts"):
        C.build_world(_too_many_parts(), box(), SHORT)


# --- viability -----------------------------------------------------------------------------


def _too_many_parts() -> Genome:
    segment = Node(dimensions=(0.1, 0.1, 0.1), joint=JointType.REVOLUTE, limits=(0.5,), recursive_limit=6,
                   effectors=(Input(Source.CONSTANT, 0.0),),
                   connections=tuple(Connection(child=1, face=f) for f in (FACES.index("+x"), FACES.index("+y"))))  # fmt: skip
    return Genome(nodes=(Node(dimensions=(0.2, 0.2, 0.2), connections=(Connection(child=1),)), segment))


def test_viability():
    assert C.viability(arm()) is None
    assert C.viability(_too_many_parts()) == "too many parts"
    # two rigid blocks grown into the same place: welded, they can never separate
    twin = Node(dimensions=(0.3, 0.1, 0.1))
    welded = Genome(nodes=(Node(dimensions=(0.3, 0.3, 0.3), connections=(Connection(child=1), Connection(child=1, orientation=(0.0, 0.0, 0.3)))), twin))
    assert C.viability(welded).startswith("persistent interpenetration")
    # a child turned into its parent with a joint too stiff to let it out
    stuck = Node(dimensions=(0.4, 0.1, 0.1), joint=JointType.TWIST, limits=(0.05,), effectors=(Input(Source.CONSTANT, 0.0),))
    inside = Genome(nodes=(Node(dimensions=(0.5, 0.5, 0.5), connections=(Connection(child=1, orientation=(0.0, 0.0, 2.6)),)), stuck))
    assert C.viability(inside).startswith("persistent interpenetration")
    r = C.contest(inside, box(), SHORT)
    assert r.ended == "not-viable" and r.fitness == (0.0, 2.0)


def test_config_problems_name_the_field():
    assert checks.problems(C.ContestConfig()) == []
    with pytest.raises(checks.Invalid) as e:
        C.ContestConfig(seconds=-1.0, timestep=0.5, max_cost=-3, placement_seed=1.5)
    assert [name for name, _ in e.value.problems] == ["seconds", "timestep", "max_cost", "placement_seed", "timestep"]
    assert e.value.problems[1] == ("timestep", "0.5 is outside [0.0001, 0.02]")
    assert e.value.problems[4] == ("timestep", "0.5 does not divide control_timestep 0.004 into a whole number of "
                                               "physics steps")
    assert isinstance(e.value, ValueError)
    with pytest.raises(checks.Invalid) as e:
        C.ContestConfig(guard=GuardConfig(interval=0))
    assert e.value.problems == [("interval", "0 is outside [1, 1000]")]
    with pytest.raises(checks.Invalid, match="guard: expected a GuardConfig"):
        C.ContestConfig(guard=3)
