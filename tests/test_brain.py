"""The brain runtime: every neuron function's value, the stateful ones over time, synchronous
update, edge cases, effectors, and finiteness of random networks."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bestiary.brain import DIVIDE_EPS, LOG_FLOOR, MAX_FREQUENCY, SIGNAL_LIMIT, Brain
from bestiary.develop.phenotype import FIRST_SENSOR_SLOT, ONE_SLOT, ZERO_SLOT, Wiring
from bestiary.genome.model import SENSORS_PER_PART, NeuronFn

L = SIGNAL_LIMIT
DT = 0.01  # seconds per physics step: two substeps of 5 ms


def sensor(k: int, part: int = 0) -> int:
    return FIRST_SENSOR_SLOT + part * SENSORS_PER_PART + k


def neuron(i: int, n_parts: int = 1) -> int:
    return FIRST_SENSOR_SLOT + n_parts * SENSORS_PER_PART + i


def make_wiring(
    neurons: Sequence[tuple[NeuronFn, Sequence[tuple[int, float]]]],
    n_parts: int = 1,
    effectors: Sequence[tuple[int, float]] = (),
) -> Wiring:
    """A wiring from (function, [(slot, weight), ...]) per neuron; unused inputs read ZERO."""
    n = len(neurons)
    sources = np.full((n, 3), ZERO_SLOT, np.int32)
    weights = np.zeros((n, 3))
    for i, (fn, inputs) in enumerate(neurons):
        assert len(inputs) == fn.arity
        for k, (slot, weight) in enumerate(inputs):
            sources[i, k], weights[i, k] = slot, weight
    return Wiring(
        functions=np.array([fn.code for fn, _ in neurons], np.int8),
        sources=sources,
        weights=weights,
        effector_sources=np.array([slot for slot, _ in effectors], np.int32),
        effector_weights=np.array([w for _, w in effectors], np.float64),
        neuron_part=np.zeros(n, np.int32),
        n_parts=n_parts,
    )


def single(fn: NeuronFn, weights: Sequence[float]) -> Brain:
    """A brain with one neuron whose inputs read sensors 0, 1, 2 of part 0 with these weights."""
    return Brain(make_wiring([(fn, [(sensor(k), w) for k, w in enumerate(weights)])]))


def output(brain: Brain, i: int = 0) -> float:
    return float(brain.signals[brain.wiring.neuron_slot0 + i])


def evaluate(fn: NeuronFn, weights: Sequence[float], values: Sequence[float]) -> float:
    brain = single(fn, weights)
    brain.sensors[0, : len(values)] = values
    brain.step(DT)
    return output(brain)


F = NeuronFn
STATELESS = [
    # (function, weights, sensor values, expected): weights other than 1 check the scaling
    (F.SUM, (2, -3), (1.5, 0.5), 1.5),
    (F.PRODUCT, (2, 0.5), (3, -4), -12.0),
    (F.DIVIDE, (3, 2), (1, 4), 0.375),
    (F.SUM_THRESHOLD, (1, 2, 1), (0.5, 0.5, 1.4), 1.0),
    (F.SUM_THRESHOLD, (1, 1, 1), (0.5, 0.5, 1.4), -1.0),
    (F.SUM_THRESHOLD, (1, 1, 1), (0.5, 0.5, 1.0), -1.0),  # strictly greater
    (F.GREATER_THAN, (1, 1), (2, 1), 1.0),
    (F.GREATER_THAN, (1, 3), (2, 1), -1.0),
    (F.GREATER_THAN, (1, 1), (1, 1), -1.0),
    (F.SIGN_OF, (1,), (3,), 1.0),
    (F.SIGN_OF, (-2,), (0.5,), -1.0),
    (F.SIGN_OF, (5,), (0,), 0.0),
    (F.MIN, (1, -1), (2, 3), -3.0),
    (F.MAX, (1, -1), (2, 3), 2.0),
    (F.MAX, (-1, 1), (2, 3), 3.0),
    (F.ABS, (-4,), (0.5,), 2.0),
    (F.IF, (1, 2, 3), (0.1, 1, 1), 2.0),
    (F.IF, (1, 2, 3), (-0.1, 1, 1), 3.0),
    (F.IF, (-1, 2, 3), (0.1, 1, 1), 3.0),
    (F.IF, (1, 2, 3), (0.0, 1, 1), 3.0),
    (F.INTERPOLATE, (1, 1, 1), (-1, 2, 6), 2.0),
    (F.INTERPOLATE, (1, 1, 1), (1, 2, 6), 6.0),
    (F.INTERPOLATE, (1, 1, 1), (0, 2, 6), 4.0),
    (F.INTERPOLATE, (1, 1, 1), (0.5, 2, 6), 5.0),
    (F.INTERPOLATE, (2, 1, 1), (0.25, 2, 6), 5.0),
    (F.INTERPOLATE, (1, 1, 1), (5, 2, 6), 6.0),  # t is limited to [0, 1]
    (F.INTERPOLATE, (1, 1, 1), (-5, 2, 6), 2.0),
    (F.SIN, (2,), (0.3,), math.sin(0.6)),
    (F.COS, (2,), (0.3,), math.cos(0.6)),
    (F.ATAN, (3,), (0.5,), math.atan(1.5)),
    (F.LOG, (2,), (math.e / 2,), 1.0),
    (F.LOG, (-1,), (math.e,), 1.0),  # log of the magnitude
    (F.EXPT, (2,), (0.5,), math.e),
    (F.SIGMOID, (2,), (0.5,), 1 / (1 + math.exp(-1))),
    (F.SIGMOID, (-2,), (0.5,), 1 / (1 + math.exp(1))),
]


@pytest.mark.parametrize(("fn", "weights", "values", "expected"), STATELESS)
def test_stateless_function_value(fn, weights, values, expected):
    assert evaluate(fn, weights, values) == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_every_function_is_covered():
    tested = {case[0] for case in STATELESS}
    stateful = {F.INTEGRATE, F.DIFFERENTIATE, F.SMOOTH, F.MEMORY, F.OSCILLATE_WAVE, F.OSCILLATE_SAW}
    assert tested | stateful == set(NeuronFn)


# --- edge cases -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("fn", "weights", "values", "expected"),
    [
        (F.DIVIDE, (1, 1), (2, 0), L),  # b = 0 counts as positive
        (F.DIVIDE, (1, 1), (-2, 0), -L),
        (F.DIVIDE, (1, 1), (0, 0), 0.0),
        (F.DIVIDE, (1, 1), (1, -DIVIDE_EPS / 10), -L),
        (F.DIVIDE, (1, 1), (1e-12, DIVIDE_EPS / 10), 1e-12 / DIVIDE_EPS),  # moved out to eps
        (F.LOG, (1,), (0,), math.log(LOG_FLOOR)),
        (F.LOG, (1,), (-1e-300,), math.log(LOG_FLOOR)),
        (F.EXPT, (10,), (1e300,), L),
        (F.EXPT, (1,), (-1e300,), 0.0),
        (F.SIGMOID, (10,), (1e300,), 1.0),
        (F.SIGMOID, (10,), (-1e300,), 0.0),
        (F.ATAN, (1,), (1e300,), math.atan(L)),
        (F.PRODUCT, (10, 10), (1e300, 1e300), L),
        (F.PRODUCT, (10, 10), (1e300, -1e300), -L),
        (F.SUM, (1, 1), (math.inf, -math.inf), 0.0),  # inputs are limited to [-L, L] first
        (F.SUM, (1, 1), (math.nan, 2.0), 2.0),  # NaN reads as 0
        (F.ABS, (1e308,), (1e308,), L),  # the product overflows to inf before the limit
    ],
)
def test_edge_cases_are_finite_and_documented(fn, weights, values, expected):
    value = evaluate(fn, weights, values)
    assert math.isfinite(value) and abs(value) <= L
    assert value == pytest.approx(expected, rel=1e-12, abs=1e-300)


def test_atan_and_log_stay_inside_their_ranges_for_huge_inputs():
    assert evaluate(F.ATAN, (1,), (1e300,)) < math.pi / 2
    assert evaluate(F.ATAN, (1,), (-1e300,)) > -math.pi / 2
    assert evaluate(F.LOG, (10,), (1e300,)) == pytest.approx(math.log(L))


# --- stateful functions over time -------------------------------------------------------------


def run(brain: Brain, steps: int, dt: float = DT) -> list[float]:
    """Neuron 0's output after each of `steps` steps."""
    trace = []
    for _ in range(steps):
        brain.step(dt)
        trace.append(output(brain))
    return trace


def test_integrate_accumulates_a_constant_input_linearly():
    brain = single(F.INTEGRATE, (2.0, 1.0))
    brain.sensors[0, :2] = (1.5, 0.0)  # a = 3 per second, no leak
    trace = run(brain, 20)
    assert trace == pytest.approx([3.0 * DT * (k + 1) for k in range(20)], rel=1e-12)


def test_integrate_leaks_at_rate_abs_b():
    brain = single(F.INTEGRATE, (1.0, -1.0))  # the leak reads abs(b)
    brain.sensors[0, :2] = (1.0, 0.0)
    run(brain, 100)
    charged = output(brain)
    assert charged == pytest.approx(1.0)
    brain.sensors[0, :2] = (0.0, 4.0)
    trace = run(brain, 10)
    h = DT / 2
    assert trace == pytest.approx([charged / (1 + 4 * h) ** (2 * (k + 1)) for k in range(10)])


def test_integrate_with_a_constant_leak_settles_at_a_over_b():
    brain = single(F.INTEGRATE, (1.0, 1.0))
    brain.sensors[0, :2] = (3.0, 2.0)
    run(brain, 1000)
    assert output(brain) == pytest.approx(1.5)


def test_integrate_is_reset_by_a_large_b_and_limited():
    brain = single(F.INTEGRATE, (1.0, 10.0))
    brain.sensors[0, :2] = (1000.0, 0.0)
    run(brain, 200)  # 1000 per second for 2 s would be 2000
    assert output(brain) == L
    brain.sensors[0, :2] = (0.0, 100.0)  # b = 1000 per second: / 6 per 5 ms substep
    run(brain, 5)
    assert abs(output(brain)) < 1e-3


def test_differentiate_of_a_sensor_ramp_is_its_slope_without_a_start_spike():
    brain = single(F.DIFFERENTIATE, (2.0,))
    trace = []
    for k in range(10):
        brain.sensors[0, 0] = 5.0 + 0.25 * k * DT  # the world updates once per physics step
        brain.step(DT)
        trace.append(output(brain))
    assert trace[0] == 0.0
    assert trace[1:] == pytest.approx([0.5] * 9, rel=1e-9)


def test_differentiate_of_a_neuron_ramp_is_its_slope():
    # neuron 0 integrates 3 per second, so its output ramps every substep; neuron 1 reads it
    wiring = make_wiring(
        [
            (F.INTEGRATE, [(ONE_SLOT, 3.0), (ZERO_SLOT, 0.0)]),
            (F.DIFFERENTIATE, [(neuron(0), 1.0)]),
        ]
    )
    brain = Brain(wiring)
    for _ in range(10):
        brain.step(DT)
    assert output(brain, 1) == pytest.approx(3.0, rel=1e-9)


def test_differentiate_is_limited():
    brain = single(F.DIFFERENTIATE, (1.0,))
    brain.step(DT)
    brain.sensors[0, 0] = 100.0  # a jump of 100 in one 10 ms step: 10000 per second
    brain.step(DT)
    assert output(brain) == L


def test_smooth_converges_to_a_step_input_with_time_constant_b():
    brain = single(F.SMOOTH, (1.0, 0.5))
    brain.sensors[0, :2] = (2.0, 0.2)  # time constant 0.1 s
    trace = run(brain, 100)
    assert trace[9] == pytest.approx(2.0 * (1 - math.exp(-1)), rel=0.02)  # after one tau
    assert all(np.diff(trace) > 0)
    assert trace[-1] == pytest.approx(2.0, rel=1e-4)


def test_smooth_with_b_zero_passes_the_input_through():
    assert evaluate(F.SMOOTH, (3.0, 1.0), (0.5, 0.0)) == 1.5


def test_memory_holds_after_write_goes_low():
    brain = single(F.MEMORY, (2.0, 1.0))
    brain.sensors[0, :2] = (1.5, -1.0)  # not writing: the initial 0 is kept
    assert run(brain, 3) == [0.0] * 3
    brain.sensors[0, :2] = (1.5, 1.0)
    assert run(brain, 1) == [3.0]
    brain.sensors[0, :2] = (-4.0, 0.0)  # write low (0 is not a write), input changes
    assert run(brain, 5) == [3.0] * 5
    brain.sensors[0, :2] = (-4.0, 0.5)
    assert run(brain, 1) == [-8.0]


@pytest.mark.parametrize("frequency", [1.0, 2.5])
def test_oscillate_wave_has_the_documented_period_and_range(frequency):
    brain = single(F.OSCILLATE_WAVE, (frequency, 1.0))
    brain.sensors[0, :2] = (1.0, 0.0)
    steps = round(2 / frequency / DT)  # two periods
    trace = np.array(run(brain, steps))
    t = DT * np.arange(1, steps + 1)
    assert trace == pytest.approx(np.sin(2 * np.pi * frequency * t), abs=1e-9)
    assert trace.max() == pytest.approx(1.0, abs=1e-3)
    assert trace.min() == pytest.approx(-1.0, abs=1e-3)


def test_oscillate_wave_phase_offset_frequency_limit_and_hold():
    brain = single(F.OSCILLATE_WAVE, (1.0, math.pi / 2))  # offset by a quarter cycle: cosine
    brain.sensors[0, :2] = (1.0, 1.0)
    assert np.array(run(brain, 50)) == pytest.approx(np.cos(2 * np.pi * DT * np.arange(1, 51)))
    fast = single(F.OSCILLATE_WAVE, (100.0, 1.0))
    fast.sensors[0, :2] = (1.0, 0.0)  # 100 Hz asked, MAX_FREQUENCY given
    trace = np.array(run(fast, 20, dt=0.001))
    t = 0.001 * np.arange(1, 21)
    assert trace == pytest.approx(np.sin(2 * np.pi * MAX_FREQUENCY * t), abs=1e-9)
    still = single(F.OSCILLATE_WAVE, (1.0, 1.0))
    still.sensors[0, :2] = (0.0, 0.5)  # a = 0 holds the phase
    assert run(still, 5) == pytest.approx([math.sin(0.5)] * 5)


def saw(x: np.ndarray) -> np.ndarray:
    return 2 * ((x + 0.5) % 1.0) - 1


def same_saw(got: np.ndarray, expected: np.ndarray) -> bool:
    """Equal up to rounding, where rounding at the jump may land on either side of it."""
    gap = np.abs(got - expected)
    return bool((np.minimum(gap, 2 - gap) < 1e-9).all())


@pytest.mark.parametrize("frequency", [1.0, -2.0])
def test_oscillate_saw_has_the_documented_period_and_range(frequency):
    brain = single(F.OSCILLATE_SAW, (frequency, 1.0))
    brain.sensors[0, :2] = (1.0, 0.0)
    steps = round(2 / abs(frequency) / DT)
    trace = np.array(run(brain, steps))
    t = DT * np.arange(1, steps + 1)
    assert same_saw(trace, saw(frequency * t))
    assert trace.min() >= -1.0 and trace.max() < 1.0
    assert trace.max() > 0.95 and trace.min() < -0.95
    rising = np.diff(trace)
    assert ((rising > 0) == (frequency > 0)).mean() > 0.9  # mostly ramps, with the odd jump


def test_oscillate_saw_phase_offset_is_in_radians():
    brain = single(F.OSCILLATE_SAW, (1.0, 1.0))
    brain.sensors[0, :2] = (1.0, math.pi)  # half a cycle
    trace = np.array(run(brain, 50))
    assert same_saw(trace, saw(DT * np.arange(1, 51) + 0.5))


# --- synchronous update -----------------------------------------------------------------------


def chain(order: Sequence[int]) -> Brain:
    """Neurons copying one another: order[0] reads sensor 0, order[k] reads order[k - 1]."""
    neurons: list = [None] * len(order)
    previous = sensor(0)
    for i in order:
        neurons[i] = (F.SUM, [(previous, 1.0), (ZERO_SLOT, 0.0)])
        previous = neuron(i)
    return Brain(make_wiring(neurons))


@pytest.mark.parametrize("order", [(0, 1, 2, 3), (3, 2, 1, 0), (2, 0, 3, 1)])
def test_one_step_propagates_exactly_two_neurons_deep(order):
    brain = chain(order)
    brain.sensors[0, 0] = 1.0
    depth = lambda: [output(brain, i) for i in order]  # noqa: E731
    brain.step(DT)
    assert depth() == [1.0, 1.0, 0.0, 0.0]
    brain.step(DT)
    assert depth() == [1.0, 1.0, 1.0, 1.0]


def test_a_neuron_reading_itself_uses_its_previous_value():
    brain = Brain(make_wiring([(F.SUM, [(neuron(0), 1.0), (ONE_SLOT, 1.0)])]))
    assert run(brain, 3) == [2.0, 4.0, 6.0]


def test_two_neurons_swapping_values_use_the_old_values():
    wiring = make_wiring(
        [
            (F.MAX, [(neuron(1), 1.0), (ZERO_SLOT, 0.0)]),  # n0 <- max(n1, 0)
            (F.SUM, [(neuron(0), 1.0), (ONE_SLOT, 1.0)]),  # n1 <- n0 + 1
        ]
    )
    brain = Brain(wiring)
    brain.step(DT)  # substep 1: (0, 1); substep 2: (1, 1)
    assert (output(brain, 0), output(brain, 1)) == (1.0, 1.0)
    brain.step(DT)  # (1, 2), (2, 2)
    assert (output(brain, 0), output(brain, 1)) == (2.0, 2.0)


# --- effectors, buffers, reset, validation ----------------------------------------------------


def test_effectors_are_weight_times_source_in_order_and_not_clamped():
    wiring = make_wiring(
        [(F.SUM, [(sensor(0, part=1), 10.0), (ZERO_SLOT, 0.0)])],
        n_parts=2,
        effectors=[(neuron(0, n_parts=2), 2.0), (sensor(4, part=1), -3.0), (ONE_SLOT, 0.5)],
    )
    brain = Brain(wiring)
    brain.sensors[1, 0] = 5.0
    brain.sensors[1, 4] = 0.25
    effectors = brain.step(DT)
    assert effectors is brain.effectors
    assert effectors.tolist() == [100.0, -0.75, 0.5]


def test_effectors_read_nan_as_zero():
    brain = Brain(make_wiring([], effectors=[(sensor(2), 1.0), (sensor(3), 0.0)]))
    brain.sensors[0, 2] = math.nan
    brain.sensors[0, 3] = math.inf  # 0 * inf
    assert brain.step(DT).tolist() == [0.0, 0.0]


def test_sensors_is_a_writable_view_into_signals():
    brain = Brain(make_wiring([], n_parts=3))
    assert brain.sensors.shape == (3, SENSORS_PER_PART)
    brain.sensors[2, 7] = 0.5
    assert brain.signals[sensor(7, part=2)] == 0.5
    assert brain.signals[ZERO_SLOT] == 0.0 and brain.signals[ONE_SLOT] == 1.0


def test_step_reuses_its_buffers():
    brain = single(F.OSCILLATE_WAVE, (1.0, 1.0))
    signals, sensors, effectors = brain.signals, brain.sensors, brain.effectors
    for _ in range(3):
        assert brain.step(DT) is effectors
    assert brain.signals is signals and brain.sensors is sensors
    assert np.shares_memory(brain.sensors, brain.signals)


def test_int_dt_is_accepted_and_bad_dt_is_an_error():
    brain = single(F.INTEGRATE, (1.0, 0.0))
    brain.sensors[0, 0] = 1.0
    brain.step(1)
    assert output(brain) == 1.0
    for dt in (0.0, -0.01, math.nan, math.inf):
        with pytest.raises(ValueError, match="dt"):
            brain.step(dt)


def random_wiring(rng: np.random.Generator, n: int, n_parts: int, dofs: int) -> Wiring:
    n_signals = FIRST_SENSOR_SLOT + n_parts * SENSORS_PER_PART + n
    return Wiring(
        functions=rng.integers(0, len(NeuronFn), n).astype(np.int8),
        sources=rng.integers(0, n_signals, (n, 3)).astype(np.int32),
        weights=rng.uniform(-10, 10, (n, 3)),
        effector_sources=rng.integers(0, n_signals, dofs).astype(np.int32),
        effector_weights=rng.uniform(-10, 10, dofs),
        neuron_part=np.zeros(n, np.int32),
        n_parts=n_parts,
    )


def test_reset_restores_the_initial_state_and_runs_are_bit_identical():
    rng = np.random.default_rng(7)
    wiring = random_wiring(rng, n=60, n_parts=4, dofs=8)
    inputs = rng.uniform(-2, 2, (50, 4, SENSORS_PER_PART))

    def record(brain: Brain) -> np.ndarray:
        out = []
        for frame in inputs:
            brain.sensors[:] = frame
            out.append(np.concatenate([brain.step(DT), brain.signals]))
        return np.array(out)

    brain = Brain(wiring)
    first = record(brain)
    brain.reset()
    assert np.array_equal(brain.signals, Brain(wiring).signals)
    assert np.array_equal(record(brain), first)
    assert np.array_equal(record(Brain(wiring)), first)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("sources", np.array([[0, 0, 999]], np.int32), r"sources: 999 is outside \[0, 17\]"),
        ("functions", np.array([23], np.int8), r"functions: 23 is outside \[0, 22\]"),
        ("weights", np.array([[0.0, math.nan, 0.0]]), r"weights: nan is not a finite number"),
        ("effector_sources", np.array([-1], np.int32), r"effector_sources: -1 is outside"),
        ("sources", np.zeros((1, 2), np.int32), r"sources: shape \(1, 2\)"),
    ],
)
def test_bad_wiring_is_a_clear_error(field, value, message):
    good = make_wiring([(F.ABS, [(sensor(0), 1.0)])], effectors=[(ONE_SLOT, 1.0)])
    arrays = {name: getattr(good, name) for name in Wiring.__dataclass_fields__}
    arrays[field] = value
    with pytest.raises(ValueError, match=message):
        Brain(Wiring(**arrays))


# --- random networks stay finite --------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 12),
    n_parts=st.integers(1, 3),
    weight=st.floats(allow_nan=False, allow_infinity=False),
    value=st.floats(allow_nan=False, allow_infinity=False),
    dt=st.sampled_from([1e-4, 2e-3, 0.01, 0.1]),
)
def test_random_networks_stay_finite(seed, n, n_parts, weight, value, dt):
    rng = np.random.default_rng(seed)
    wiring = random_wiring(rng, n, n_parts, dofs=3)
    # one extreme weight and one extreme sensor value among ordinary ones
    wiring.weights[rng.integers(n), rng.integers(3)] = weight
    brain = Brain(wiring)
    for _ in range(40):
        brain.sensors[:] = rng.normal(0, 3, brain.sensors.shape)
        brain.sensors[rng.integers(n_parts), rng.integers(SENSORS_PER_PART)] = value
        effectors = brain.step(dt)  # not limited: weight * a huge sensor value may be inf
        assert not np.isnan(effectors).any()
        neurons = brain.signals[wiring.neuron_slot0 :]
        assert np.isfinite(neurons).all() and (np.abs(neurons) <= L).all()
