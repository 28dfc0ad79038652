"""The brain runtime (paper §5.2): steps a developed `Wiring` as a synchronous dataflow network.

Each `Brain.step(dt)` performs two brain substeps of h = dt/2 seconds (the paper runs two brain
steps per physics step so signals cross two neurons per physics step; here dt is the brains' own
clock, `ContestConfig.control_timestep`, whatever the physics step), then computes the effector
values. Within a substep every neuron reads the outputs of the previous substep (a double buffer),
so the order of the neurons never matters. The compiled kernel does the whole step in one call.

Inputs a, b, c below are already multiplied by their weights and then limited to [-L, L], with
L = SIGNAL_LIMIT = 1000 (NaN reads as 0), so a non-finite sensor value or a huge weight cannot
poison the network. Every output is finite and limited to [-L, L] ("clip"); y is the neuron's
internal state, h = dt/2 the substep in seconds.

| function       | output                                                         | range         |
| -------------- | -------------------------------------------------------------- | ------------- |
| sum            | clip(a + b)                                                    | [-L, L]       |
| product        | clip(a * b)                                                    | [-L, L]       |
| divide         | clip(a / b), b moved out to +-DIVIDE_EPS (1e-9) if nearer 0;   | [-L, L]       |
|                | b = 0 counts as positive: 1/0 -> +L, -1/0 -> -L, 0/0 -> 0      |               |
| sum-threshold  | +1 if a + b > c else -1                                        | {-1, 1}       |
| greater-than   | +1 if a > b else -1                                            | {-1, 1}       |
| sign-of        | -1, 0 or +1                                                    | {-1, 0, 1}    |
| min, max       | min(a, b), max(a, b)                                           | [-L, L]       |
| abs            | abs(a)                                                         | [0, L]        |
| if             | b if a > 0 else c                                              | [-L, L]       |
| interpolate    | b + t (c - b), t = (a + 1) / 2 limited to [0, 1]: a = -1 gives | [-L, L]       |
|                | b, a = +1 gives c (signals here are bipolar, like contacts)    |               |
| sin, cos       | sin(a), cos(a), a in radians                                   | [-1, 1]       |
| atan           | atan(a)                                                        | (-pi/2, pi/2) |
| log            | ln(max(abs(a), LOG_FLOOR)), LOG_FLOOR = 1e-9                   | [-20.8, ln L] |
| expt           | exp(min(a, ln L))                                              | [0, L]        |
| sigmoid        | 1 / (1 + exp(-a)), the logistic (atan is the bipolar squash)   | [0, 1]        |
| integrate      | y <- clip((y + a h) / (1 + abs(b) h)): integrates a, leaking   | [-L, L]       |
|                | at rate abs(b) per second (implicit Euler, stable for any b);  |               |
|                | b = 0 is a pure integrator, a large abs(b) resets it to ~0     |               |
| differentiate  | clip((a - a two substeps ago) / dt): the slope over one        | [-L, L]       |
|                | physics step, so a sensor ramp (which changes once per physics |               |
|                | step) and a neuron ramp (which changes every substep) both     |               |
|                | read as their slope; the first input stands in for the missing |               |
|                | history, so the output starts at 0 rather than with a spike    |               |
| smooth         | y <- y + (a - y) h / (abs(b) + h): follows a with time         | [-L, L]       |
|                | constant abs(b) seconds (implicit Euler); b = 0 passes a       |               |
| memory         | y <- a if b > 0, else y is kept                                | [-L, L]       |
| oscillate-wave | sin(2 pi phase + b); the phase (cycles) advances f h per       | [-1, 1]       |
|                | substep, f = a limited to +-MAX_FREQUENCY (10) Hz: a = 1 is    |               |
|                | 1 Hz, a < 0 runs backwards, a = 0 holds; b is an offset, rad   |               |
| oscillate-saw  | 2 frac(phase + b / 2 pi + 1/2) - 1: a sawtooth with the wave's | [-1, 1)       |
|                | phase, frequency and offset; like the wave it starts at 0 and  |               |
|                | rises (falls for a < 0)                                        |               |

The oscillators advance their phase before computing the output, so after a time t of constant
inputs the wave reads sin(2 pi f t + b). The initial state (a new brain, or after `reset`) is all
zeros: every neuron output, integrator, smoother, memory, phase and sensor.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from bestiary.develop.phenotype import FIRST_SENSOR_SLOT, ONE_SLOT, Wiring
from bestiary.genome.model import SENSORS_PER_PART, NeuronFn

SIGNAL_LIMIT = 1000.0  # bound of every neuron output and every weighted input
DIVIDE_EPS = 1e-9  # divisors closer to 0 than this are moved out to it
LOG_FLOOR = 1e-9  # log reads abs(a) no smaller than this
MAX_FREQUENCY = 10.0  # oscillator frequency limit, Hz
_LOG_LIMIT = math.log(SIGNAL_LIMIT)
_STATE = 3  # internal state values per neuron

# The kernel's operation numbers are literals here, not NeuronFn.code lookups: numba's cache
# watches only this file, so a compiled kernel must not depend on values defined elsewhere.
# `_OP_OF_CODE` translates the wiring's codes, so reordering NeuronFn stays harmless.
(
    _SUM, _PRODUCT, _DIVIDE, _SUM_THRESHOLD, _GREATER_THAN, _SIGN_OF, _MIN, _MAX, _ABS, _IF,
    _INTERPOLATE, _SIN, _COS, _ATAN, _LOG, _EXPT, _SIGMOID, _INTEGRATE, _DIFFERENTIATE, _SMOOTH,
    _MEMORY, _OSCILLATE_WAVE, _OSCILLATE_SAW,
) = range(23)  # fmt: skip
_OPS = {
    NeuronFn.SUM: _SUM, NeuronFn.PRODUCT: _PRODUCT, NeuronFn.DIVIDE: _DIVIDE,
    NeuronFn.SUM_THRESHOLD: _SUM_THRESHOLD, NeuronFn.GREATER_THAN: _GREATER_THAN,
    NeuronFn.SIGN_OF: _SIGN_OF, NeuronFn.MIN: _MIN, NeuronFn.MAX: _MAX, NeuronFn.ABS: _ABS,
    NeuronFn.IF: _IF, NeuronFn.INTERPOLATE: _INTERPOLATE, NeuronFn.SIN: _SIN, NeuronFn.COS: _COS,
    NeuronFn.ATAN: _ATAN, NeuronFn.LOG: _LOG, NeuronFn.EXPT: _EXPT, NeuronFn.SIGMOID: _SIGMOID,
    NeuronFn.INTEGRATE: _INTEGRATE, NeuronFn.DIFFERENTIATE: _DIFFERENTIATE,
    NeuronFn.SMOOTH: _SMOOTH, NeuronFn.MEMORY: _MEMORY,
    NeuronFn.OSCILLATE_WAVE: _OSCILLATE_WAVE, NeuronFn.OSCILLATE_SAW: _OSCILLATE_SAW,
}  # fmt: skip
assert len(_OPS) == len(NeuronFn)
_OP_OF_CODE = np.array([_OPS[fn] for fn in sorted(NeuronFn, key=lambda fn: fn.code)], np.int64)

# The kernel receives two packed buffers, one float64 and one int64: passing two arrays instead
# of eleven halves the cost of each call from Python. The int buffer starts with a header of the
# sizes; `_layout` says where everything is, for `Brain` (plain Python) and the kernel (compiled).
_HEADER = 3  # ints[0] neurons, ints[1] signals, ints[2] effectors (DOFs)


def _layout(n_signals: int, n: int, dofs: int) -> tuple[int, ...]:
    """Start of each array in the float buffer, then in the int buffer, each ending with its size.

    Floats: signals (at 0), weights (n, 3), state (n, _STATE), scratch (n,), effector weights,
    effectors. Ints: header (at 0), ops (n,), sources (n, 3), effector sources.
    """
    weights = n_signals
    state = weights + 3 * n
    scratch = state + _STATE * n
    effector_weights = scratch + n
    effectors = effector_weights + dofs
    ops = _HEADER
    sources = ops + n
    effector_sources = sources + 3 * n
    return (
        weights, state, scratch, effector_weights, effectors, effectors + dofs,
        ops, sources, effector_sources, effector_sources + dofs,
    )  # fmt: skip


_compiled_layout = njit(cache=True, inline="always")(_layout)


@njit(cache=True, fastmath=False, nogil=True, inline="always")
def _clip(x: float) -> float:
    """Limit to [-SIGNAL_LIMIT, SIGNAL_LIMIT]; NaN becomes 0."""
    if x > SIGNAL_LIMIT:
        return SIGNAL_LIMIT
    if x < -SIGNAL_LIMIT:
        return -SIGNAL_LIMIT
    if x != x:
        return 0.0
    return x


@njit(cache=True, fastmath=False, nogil=True, inline="always")
def _wrap(phase: float) -> float:
    return phase - math.floor(phase)


@njit(cache=True, fastmath=False, nogil=True, inline="always")
def _neuron(op: int, a: float, b: float, c: float, f: np.ndarray, s: int, h: float) -> float:
    """One neuron's new output from its weighted inputs; f[s:s+3] is its internal state."""
    if op == _SUM:
        return a + b
    if op == _PRODUCT:
        return a * b
    if op == _DIVIDE:
        if a == 0.0:
            return 0.0
        if -DIVIDE_EPS < b < DIVIDE_EPS:
            b = -DIVIDE_EPS if b < 0.0 else DIVIDE_EPS
        return a / b
    if op == _SUM_THRESHOLD:
        return 1.0 if a + b > c else -1.0
    if op == _GREATER_THAN:
        return 1.0 if a > b else -1.0
    if op == _SIGN_OF:
        return 1.0 if a > 0.0 else (-1.0 if a < 0.0 else 0.0)
    if op == _MIN:
        return min(a, b)
    if op == _MAX:
        return max(a, b)
    if op == _ABS:
        return abs(a)
    if op == _IF:
        return b if a > 0.0 else c
    if op == _INTERPOLATE:
        t = min(max(0.5 * (a + 1.0), 0.0), 1.0)
        return b + t * (c - b)
    if op == _SIN:
        return math.sin(a)
    if op == _COS:
        return math.cos(a)
    if op == _ATAN:
        return math.atan(a)
    if op == _LOG:
        return math.log(max(abs(a), LOG_FLOOR))
    if op == _EXPT:
        return math.exp(min(a, _LOG_LIMIT))
    if op == _SIGMOID:
        if a >= 0.0:
            return 1.0 / (1.0 + math.exp(-a))
        e = math.exp(a)
        return e / (1.0 + e)
    if op == _INTEGRATE:
        f[s] = _clip((f[s] + a * h) / (1.0 + abs(b) * h))
        return f[s]
    if op == _DIFFERENTIATE:
        # f[s] = input one substep ago, f[s+1] = two substeps ago, f[s+2] = 1 once primed.
        if f[s + 2] == 0.0:
            f[s] = a
            f[s + 1] = a
            f[s + 2] = 1.0
        slope = (a - f[s + 1]) / (2.0 * h)
        f[s + 1] = f[s]
        f[s] = a
        return slope
    if op == _SMOOTH:
        f[s] += (a - f[s]) * (h / (abs(b) + h))
        return f[s]
    if op == _MEMORY:
        if b > 0.0:
            f[s] = a
        return f[s]
    if op == _OSCILLATE_WAVE:
        f[s] = _wrap(f[s] + min(max(a, -MAX_FREQUENCY), MAX_FREQUENCY) * h)
        return math.sin(2.0 * math.pi * f[s] + b)
    if op == _OSCILLATE_SAW:
        f[s] = _wrap(f[s] + min(max(a, -MAX_FREQUENCY), MAX_FREQUENCY) * h)
        return 2.0 * _wrap(f[s] + b / (2.0 * math.pi) + 0.5) - 1.0
    return 0.0


@njit(cache=True, fastmath=False, nogil=True)
def step_kernel(f: np.ndarray, ints: np.ndarray, dt: float) -> None:
    """Two synchronous substeps of dt/2, then the effectors, all in the packed buffers.

    `Brain.step` is this on `Brain.floats` and `Brain.ints`; compiled loops (world.loop)
    call it directly to step brains without returning to Python."""
    if not (dt > 0.0 and dt < math.inf):
        raise ValueError("dt must be a positive, finite number of seconds")
    n = ints[0]
    n_signals = ints[1]
    dofs = ints[2]
    slot0 = n_signals - n
    weights, state, scratch, effector_weights, effectors, _, ops, sources, effector_sources, _ = (
        _compiled_layout(n_signals, n, dofs)
    )
    h = 0.5 * dt
    for _ in range(2):
        for i in range(n):
            k = 3 * i
            a = _clip(f[weights + k] * f[ints[sources + k]])
            b = _clip(f[weights + k + 1] * f[ints[sources + k + 1]])
            c = _clip(f[weights + k + 2] * f[ints[sources + k + 2]])
            y = _neuron(ints[ops + i], a, b, c, f, state + _STATE * i, h)
            f[scratch + i] = _clip(y)
        for i in range(n):
            f[slot0 + i] = f[scratch + i]
    for j in range(dofs):
        v = f[effector_weights + j] * f[ints[effector_sources + j]]
        f[effectors + j] = 0.0 if v != v else v


def _compile_once() -> None:
    """Compile (or load from numba's cache) the kernel for its one signature, on first use.

    Lazily, so that importing this module stays cheap for processes that never step a brain;
    with one fixed signature, so that an int or float32 dt is converted instead of compiling
    another specialisation.
    """
    if step_kernel.signatures:
        return
    step_kernel.compile("void(float64[::1], int64[::1], float64)")
    step_kernel.disable_compile()


class Brain:
    """A running brain: write `sensors`, call `step(dt)`, read the effector values it returns.

    `signals` is the whole signal vector [0, 1, sensors..., neuron outputs...] (float64);
    `sensors` is a writable (n_parts, SENSORS_PER_PART) view into it that the world fills in
    place; `effectors` (shape (dofs,)) is the buffer `step` refills and returns: weight times
    source signal, not clamped (the world clamps), NaN read as 0. `floats` and `ints` are the
    packed buffers that `step_kernel` advances (signals, sensors and effectors are views into
    `floats`).
    """

    def __init__(self, wiring: Wiring) -> None:
        _check(wiring)
        _compile_once()
        self.wiring = wiring
        n, dofs, n_signals = wiring.n_neurons, len(wiring.effector_sources), wiring.n_signals
        layout = _layout(n_signals, n, dofs)
        weights, state, _, effector_weights, effectors, n_floats = layout[:6]
        ops, sources, effector_sources, n_ints = layout[6:]
        self.floats = np.zeros(n_floats, np.float64)
        self.floats[weights:state] = np.asarray(wiring.weights, np.float64).reshape(-1)
        self.floats[effector_weights:effectors] = wiring.effector_weights
        self.ints = np.zeros(n_ints, np.int64)
        self.ints[:_HEADER] = (n, n_signals, dofs)
        self.ints[ops:sources] = _OP_OF_CODE[np.asarray(wiring.functions, np.int64)]
        self.ints[sources:effector_sources] = np.asarray(wiring.sources).reshape(-1)
        self.ints[effector_sources:] = wiring.effector_sources
        self.signals = self.floats[:n_signals]
        self._state = self.floats[state:effector_weights]  # state and scratch
        sensor_slots = slice(FIRST_SENSOR_SLOT, wiring.neuron_slot0)
        self.sensors = self.signals[sensor_slots].reshape(wiring.n_parts, SENSORS_PER_PART)
        self.effectors = self.floats[effectors:]
        self.reset()

    def step(self, dt: float) -> np.ndarray:
        """Advance the brain by one update of `dt` seconds (two substeps of dt/2)."""
        try:
            step_kernel(self.floats, self.ints, dt)
        except ValueError:
            raise ValueError(f"dt: {dt!r} is outside (0, inf) seconds") from None
        return self.effectors

    def reset(self) -> None:
        """Back to the initial state: all neuron outputs, internal states and sensors 0."""
        for array in (self.signals, self._state, self.effectors):
            array[:] = 0.0
        self.signals[ONE_SLOT] = 1.0


def _check(wiring: Wiring) -> None:
    """Reject a wiring the kernel could not run safely (it does no bounds checks)."""
    n, n_signals = wiring.n_neurons, wiring.n_signals
    if wiring.n_parts < 0:
        raise ValueError(f"Wiring.n_parts: {wiring.n_parts} is outside [0, inf)")
    _check_array("functions", wiring.functions, (n,), integer=True, low=0, high=len(NeuronFn) - 1)
    _check_array("sources", wiring.sources, (n, 3), integer=True, low=0, high=n_signals - 1)
    _check_array("weights", wiring.weights, (n, 3))
    dofs = len(wiring.effector_sources)
    _check_array("effector_sources", wiring.effector_sources, (dofs,), True, 0, n_signals - 1)
    _check_array("effector_weights", wiring.effector_weights, (dofs,))


def _check_array(
    name: str,
    value: np.ndarray,
    shape: tuple[int, ...],
    integer: bool = False,
    low: float = -math.inf,
    high: float = math.inf,
) -> None:
    array = np.asarray(value)
    if array.shape != shape:
        raise ValueError(f"Wiring.{name}: shape {array.shape} is not the expected {shape}")
    if integer and array.size and not np.issubdtype(array.dtype, np.integer):
        raise ValueError(f"Wiring.{name}: dtype {array.dtype} is not an integer type")
    if not integer and not np.isfinite(array).all():
        bad = array[~np.isfinite(array)][0]
        raise ValueError(f"Wiring.{name}: {bad} is not a finite number")
    outside = (array < low) | (array > high)
    if outside.any():
        bad = array[outside][0]
        raise ValueError(f"Wiring.{name}: {bad} is outside [{low:g}, {high:g}]")
