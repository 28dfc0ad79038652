"""Trials of a task (bestiary.tasks: the contest for the cube of paper §2, walking, swimming)
and the viability checks (§7).

The phases here are generic and know no task; the task (`ContestConfig.task`, a name for
`bestiary.tasks.get`) says what the world holds (its scene: ground, gravity, water; its own bodies: the cube), how
creatures are placed, what the photosensors' first colour sees, and how a trial is scored and
turned into fitness. A trial, step by step. Steps 1 and 2 happen for each creature alone, in a
world of the task's scene of its own (`prepare(genome, config) -> Prepared`: a function of the
genome and the configuration, task included, so a caller may keep it: the evaluator does); steps
3 to 5 in one MuJoCo model of all (world.scene: the scene, the creatures), `play(prepared_a,
prepared_b, config) -> ContestResult`. `run_contest` (and `contest`, `solo`) does both:

1. Viability, per creature (`viability`): no more parts than the bound, and no persistent
   interpenetration. The creature, parked far from the origin (`World.park`), is simulated passive,
   without gravity or ground contact, for `repel_seconds`, letting contacts push intersecting
   parts apart; if two parts of one creature then still overlap deeper than
   `interpenetration` metres (MuJoCo contacts, including the clipped proxies of joined parts,
   and a box overlap test for non-adjacent parts welded together, which MuJoCo never
   collides), it is not viable.
2. Relaxation: with the scene's gravity and ground, effectors off, from the repelled pose at
   rest with the lowest corner on the ground (if there is one), until the creature's kinetic
   energy stays below
   `relax_rest` J/kg for `relax_settle` seconds, or `relax_seconds` pass. Being passive, a
   creature may not gain mechanical energy (guard).
3. Placement (`Task.place`; the cube: wedged into its starting zone, the second creature
   turned by 180 degrees about z), at rest; each centre of mass is recorded there.
4. Simulation: brains on, `seconds` of simulated time, one brain update (two substeps) every
   `control_timestep`, `substeps` physics steps. It ends early ("still") when no corner of any part of any creature has
   moved more than `still_distance` metres for `still_seconds`.
5. Scoring (`Task.measure`, `Task.fitness`): the result's `distance` holds each creature's
   score in the task's unit (cube: distance to the cube, after the control credit, see
   bestiary.tasks.cube; walk, swim: distance travelled by the centre of mass).

Disqualification. A creature that cannot develop, is not viable, or trips a guard
(world.guards) gets fitness 0 and its reason; the other side wins with fitness 2 (both 0 when
both fail). ended is "not-viable" when a creature failed before the relaxation, "disqualified"
when a guard tripped. Nothing raises out of `contest`, `solo` or `run_contest` because of a
creature.

Solo. One creature (walk and swim always; the cube scored against a phantom opponent at the
starting plane's foot). The result's second entries are fitness 0, distance inf and
disqualified None.

Cost: the physics steps of every phase (repel, relaxation, contest) times the moving bodies of
the model (creature parts, and the cube if any), a deterministic measure of work. With `max_cost` set, a contest stops before the step that would
exceed it, with ended "cut" and fitness 0 for both (the evolution's straggler rule).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import cast

import mujoco
import numpy as np

from bestiary import tasks
from bestiary.brain import Brain
from bestiary.develop import develop
from bestiary.develop.phenotype import Phenotype
from bestiary.genome.model import Genome
from bestiary.tasks.base import Task

# The cube task's scoring, also here where it always was (the README's API)
from bestiary.tasks.cube import CONTROL_CREDIT, control_credit, fitness, score, solo_fitness  # noqa: E402, F401
from bestiary.trial import (  # at home there (no MuJoCo); imported from here too
    Behaviour,
    ContestConfig,
    ContestResult,
    Ended,
)
from bestiary.world import build, guards
from bestiary.world.loop import ACTIVE, PASSIVE, REPEL, REST, STILL, WARNED, Ticker
from bestiary.world.scene import PREFIXES, box_corners, solo_spec, trial_spec
from bestiary.world.track import DESCRIBE


@dataclass(eq=False)
class Recording:
    """Filled by `run_contest(record=...)`: the world and qpos at `fps` frames per second.

    frames[0] is the starting state, then one frame each time simulated time reaches k / fps,
    and the final state where the contest ended between two of those (an early stop, a guard).
    """

    fps: float = 30.0
    spec: mujoco.MjSpec | None = None
    model: mujoco.MjModel | None = None
    frames: list[np.ndarray] = field(default_factory=list)
    times: list[float] = field(default_factory=list)

    @property
    def qpos(self) -> np.ndarray:
        """(n_frames, nq) qpos of each frame."""
        return np.array(self.frames).reshape(len(self.frames), -1)


StepCallback = Callable[[mujoco.MjModel, mujoco.MjData, int], None]


class _Cut(Exception):
    """The cost bound was reached."""


@dataclass(eq=False)
class _Budget:
    """Running cost, against config.max_cost."""

    limit: int | None
    spent: int = 0

    def take(self, wanted: int, per_step: int) -> int:
        """How many of `wanted` steps costing `per_step` each fit; books them."""
        allowed = wanted if self.limit is None else min(wanted, max(0, (self.limit - self.spent) // per_step))
        self.spent += allowed * per_step
        return allowed


@dataclass(frozen=True)
class _Phase:
    """How a phase of simulation ended."""

    result: int  # the last tick's guard bits and flags
    steps: int
    culprits: tuple[int, ...] = ()  # creatures blamed for a MuJoCo warning
    warning: str | None = None


def _run(model: mujoco.MjModel, data: mujoco.MjData, ticker: Ticker, mode: int, steps: int,
         budget: _Budget, stop: int = 0, hook: Callable[[int], int] | None = None) -> _Phase:  # fmt: skip
    """Run a phase of up to `steps` physics steps; stop at guard bits, a `stop` flag or a
    MuJoCo warning. `hook(steps done)` is called between chunks and returns the size of the
    next chunk (without a hook the phase is one compiled call). Raises _Cut if the budget
    runs out first."""
    per_step = model.nbody - 1
    allowed = budget.take(steps, per_step)
    ticker.start()
    if hook is None:
        result, done = ticker.advance(mode, 0, allowed, stop, final=True)
    else:
        done, result, chunk = 0, 0, hook(0)
        while done < allowed:
            n = min(chunk, allowed - done)
            result, k = ticker.advance(mode, done, n, stop)
            done += k
            if k < n or result:
                break
            chunk = hook(done)
        else:
            result, _ = ticker.advance(mode, done, 0, stop, final=True)
    budget.spent -= (allowed - done) * per_step
    if result & WARNED:
        found = guards.warning_reason(data)
        if found is None:
            raise RuntimeError("the loop flagged a MuJoCo warning that mjData does not hold")
        text, kind, info = found
        creatures = ticker.creatures
        culprits = tuple(k for k, c in enumerate(creatures) if c.dofs.start <= info < c.dofs.stop)
        if kind not in guards.DOF_WARNINGS or not culprits:
            culprits = tuple(range(len(creatures)))
        return _Phase(result, done, culprits, text)
    if done == allowed < steps and not result & (guards.ALL_BITS | stop):
        raise _Cut
    return _Phase(result, done)


def _reasons(phase: _Phase, n: int) -> list[str | None]:
    """Per-creature disqualification reasons of a phase (None: clean)."""
    out: list[str | None] = [None] * n
    for k in range(n):
        bits = Ticker.bits(phase.result, k)
        if bits:
            out[k] = guards.reason(bits)
    for k in phase.culprits:
        out[k] = out[k] or phase.warning
    return out


# ---------------------------------------------------------------------------------------------
# The world and the phases before the contest


def _develop(creature: Genome | Phenotype) -> tuple[Phenotype | None, str | None]:
    if isinstance(creature, Phenotype):
        return creature, None
    try:
        return develop(creature), None
    except Exception as exc:  # a genome that cannot develop is a bad creature, not a crash
        return None, f"development failed: {exc}"


def _too_many(phenotype: Phenotype, config: ContestConfig) -> str | None:
    if phenotype.body.over_limit or len(phenotype.body.parts) > config.max_parts:
        return "too many parts"
    return None


@dataclass(eq=False)
class World:
    """One trial's world (the task's scene and bodies, one or two creatures) and where everything
    lives in it; what a task sees of it is `tasks.base.World`, and its MuJoCo model is built by
    `world.scene`.

    Preparation (`prepare`) runs the repel and relaxation in a world of one creature, parked
    (PARKING metres from the origin plus its own size) where nothing else can touch it.
    After `place`, `data` holds the starting state of the contest and `spec` holds it too, as
    keyframe "start" (added after `model` was compiled; recompile the spec for a model with
    the keyframe, the layout is the same).
    """

    spec: mujoco.MjSpec
    model: mujoco.MjModel
    data: mujoco.MjData
    creatures: tuple[build.CreatureIndex, ...]
    phenotypes: tuple[Phenotype, ...]
    target_body: int  # the photosensors' first target (Task.target); -1 for none
    ticker: Ticker
    brains: tuple[Brain, ...]
    task: Task
    start_com: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # set by `place`
    seconds: float = 0.0  # the trial's planned length (ContestConfig.seconds), s
    cube_start: np.ndarray = field(default_factory=lambda: np.zeros(3))  # the target's position at the start (`place`)

    @classmethod
    def of(cls, phenotypes: tuple[Phenotype, ...], config: ContestConfig, visual: bool = False) -> World:
        """The world of these creatures; `visual`: decorated to be drawn (scene.decorate), which
        changes nothing of the physics."""
        task = tasks.get(config.task)
        spec = trial_spec(phenotypes, config.timestep, task.scene, visual, task.build)
        model = spec.compile()
        data = mujoco.MjData(model)
        creatures = tuple(build.index_creature(model, p.body, PREFIXES[k]) for k, p in enumerate(phenotypes))
        brains = tuple(Brain(p.wiring) for p in phenotypes)
        world = cls(spec, model, data, creatures, phenotypes, -1, None, brains, task)  # type: ignore[arg-type]
        world.seconds = config.seconds
        world.target_body = target = task.target(world)
        path = task.path(config)
        world.ticker = Ticker(model, data, creatures, brains, target, config.guard,
                              still_distance=config.still_distance, still_seconds=config.still_seconds,
                              relax_rest=config.relax_rest, relax_settle=config.relax_settle,
                              substeps=config.substeps, track=task.tracks, path=path,
                              mocap=int(model.body_mocapid[target]) if path is not None else -1)  # fmt: skip
        return world

    @property
    def cube_body(self) -> int:
        """The cube's body, -1 in a world without one (kept for one release: the cube is the cube
        task's own, `bestiary.tasks.cube.cube_body`; the loop's is `target_body`)."""
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "cube")

    def tracked(self) -> np.ndarray:
        """(creatures, 2): what the trial so far tracked for the task (world.track)."""
        return self.ticker.tracked()

    def corners(self, k: int) -> np.ndarray:
        """(n_parts, 8, 3) world corners of creature k's boxes (from the current kinematics)."""
        c = self.creatures[k]
        return box_corners(self.data.xpos[c.bodies], self.data.xmat[c.bodies], c.half_size)

    def park(self) -> None:
        """Creatures in their developed poses, far from the origin and each other, at rest."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        mujoco.mj_forward(m, d)
        for k, c in enumerate(self.creatures):
            reach = float(np.abs(self.corners(k) - d.xpos[c.root]).max())
            d.qpos[c.qpos.start] = (-1.0 if k == 0 else 1.0) * (PARKING + 2.0 * reach)
            d.qpos[c.qpos.start + 2] = 1.0 + reach
        mujoco.mj_forward(m, d)

    def repel(self, config: ContestConfig, budget: _Budget) -> list[str | None]:
        """Viability: push every creature's own parts apart, without gravity or ground."""
        m, d = self.model, self.data
        gravity = int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
        ground = m.geom("ground").id if self.task.scene.ground else -1
        saved = (int(m.geom_contype[ground]), int(m.geom_conaffinity[ground])) if ground >= 0 else (0, 0)
        m.opt.disableflags |= gravity
        if ground >= 0:
            m.geom_contype[ground] = m.geom_conaffinity[ground] = 0
        try:
            mujoco.mj_forward(m, d)
            phase = _run(m, d, self.ticker, REPEL, round(config.repel_seconds / config.timestep), budget)
            reasons = _reasons(phase, len(self.creatures))
            mujoco.mj_forward(m, d)
            depth = self.self_penetration()
            for k, p in enumerate(self.phenotypes):
                deepest = max(depth[k], build.welded_overlap(p.body))
                if reasons[k] is None and deepest > config.interpenetration:
                    reasons[k] = f"{OVERLAP} ({deepest:.3f} m)"
            return reasons
        finally:
            m.opt.disableflags &= ~gravity
            if ground >= 0:
                m.geom_contype[ground], m.geom_conaffinity[ground] = saved

    def self_penetration(self) -> list[float]:
        """Per creature, the deepest penetration between two of its own geoms now, m."""
        m, d = self.model, self.data
        out = [0.0] * len(self.creatures)
        n = d.ncon
        if n == 0:
            return out
        owner = np.full(m.nbody, -1)
        for k, c in enumerate(self.creatures):
            owner[c.bodies] = k
        who = owner[m.geom_bodyid[d.contact.geom[:n]]]
        dist = d.contact.dist[:n]
        for k in range(len(self.creatures)):
            own = (who[:, 0] == k) & (who[:, 1] == k)
            if own.any():
                out[k] = max(0.0, float(-dist[own].min()))
        return out

    def lower(self) -> None:
        """The start of relaxation: each creature at rest with effectors off, its lowest corner on
        the ground (if there is one)."""
        m, d = self.model, self.data
        d.qvel[:] = 0.0
        d.ctrl[:] = 0.0
        mujoco.mj_forward(m, d)
        if self.task.scene.ground:
            for k, c in enumerate(self.creatures):
                d.qpos[c.qpos.start + 2] -= self.corners(k)[..., 2].min()
        mujoco.mj_forward(m, d)

    def relax(self, config: ContestConfig, budget: _Budget) -> list[str | None]:
        """Each creature, lowered (`lower`), settles passive."""
        self.lower()
        phase = _run(self.model, self.data, self.ticker, PASSIVE, round(config.relax_seconds / config.timestep),
                     budget, stop=REST)  # fmt: skip
        return _reasons(phase, len(self.creatures))

    def place(self, placement_seed: int | None = None, target_shift: float = 0.0) -> None:
        """Put each relaxed creature at its start as the task says (`Task.place`; the cube:
        wedged into its starting zone), at rest; time restarts at 0 and each centre of mass
        is recorded (`start_com`).

        With a seed, each start is turned and shifted sideways a little (scene.jitter); with a
        `target_shift`, the target (a free body: `Task.movable_target`) starts that many metres
        along world y from where the task put it."""
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        self.task.place(self, placement_seed)
        if target_shift:
            joint = m.body_jntadr[self.target_body]
            d.qpos[m.jnt_qposadr[joint] + 1] += target_shift
        d.qvel[:] = 0.0
        d.ctrl[:] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self.start_com = np.array([d.subtree_com[c.root] for c in self.creatures])
        self.cube_start = d.xpos[self.target_body].copy() if self.target_body >= 0 else np.zeros(3)
        self.spec.add_key(name="start", qpos=d.qpos.copy())


Arena = World  # the old name, kept for one release (CHANGELOG.md)

OVERLAP = "persistent interpenetration"  # the viability reason of own parts that repelling could not separate
PARKING = 5.0  # m between the origin (the cube) and a parked creature, beyond twice its own reach


@dataclass(frozen=True, eq=False)
class Prepared:
    """One creature made ready to enter a trial, alone in its own world (steps 1 and 2 of the
    module docstring): `prepare`'s value, a deterministic function of the genome and the
    configuration's preparation fields (`preparation_config`), so a caller may keep it and
    enter it into any number of trials (`play`); the evaluator does (`compute.Preparations`).

    reason: None if it may enter, else why not; ended: NOT_VIABLE (development, part bound,
    MuJoCo, the repel run) or DISQUALIFIED (a guard during relaxation); qpos: its own qpos
    (free joint first) at rest after relaxation; cost: physics steps x moving bodies spent."""

    phenotype: Phenotype | None
    reason: str | None = None
    ended: Ended | None = None
    qpos: np.ndarray | None = None
    cost: int = 0

    @property
    def pose(self) -> Pose:
        """What this preparation leaves for the creature's trials, as plain data."""
        return Pose(self.reason, self.ended, self.qpos, self.cost)

    @classmethod
    def from_pose(cls, genome: Genome, pose: Pose) -> Prepared:
        """The preparation another process made of `genome` (its `pose`), with only the
        development (cheap) done here: equal to `prepare(genome, config)` under the same
        configuration, since preparation is deterministic."""
        return cls(_develop(genome)[0], pose.reason, pose.ended, pose.qpos, pose.cost)


@dataclass(frozen=True, eq=False)
class Pose:
    """A preparation without its phenotype (`Prepared.pose`): small plain data that travels with
    a genome's trial jobs (`compute.Match.poses`), so that a process which did not prepare the
    genome itself takes it over (`Prepared.from_pose`) instead of repelling and relaxing it again."""

    reason: str | None
    ended: Ended | None
    qpos: np.ndarray | None
    cost: int


def preparation_config(config: ContestConfig) -> ContestConfig:
    """The configuration with the fields that do not touch preparation set to their defaults:
    two configurations with the same preparation config prepare a genome alike."""
    d = ContestConfig()
    return replace(config, seconds=d.seconds, still_seconds=d.still_seconds, still_distance=d.still_distance,
                   max_cost=None, placement_seed=None)  # fmt: skip


def prepare(creature: Genome | Phenotype, config: ContestConfig) -> Prepared:
    """Develop, check and relax one creature alone (steps 1 and 2 of the module docstring)."""
    phenotype, reason = _develop(creature)
    if phenotype is None:
        return Prepared(None, reason, Ended.NOT_VIABLE)
    reason = _too_many(phenotype, config)
    if reason:
        return Prepared(phenotype, reason, Ended.NOT_VIABLE)
    try:
        world = World.of((phenotype,), config)
    except Exception:  # e.g. MuJoCo refusing to compile an absurd body
        return Prepared(phenotype, _compile_problem(phenotype, config) or "cannot simulate", Ended.NOT_VIABLE)
    budget = _Budget(None)
    world.park()
    reason = world.repel(config, budget)[0]
    if reason:
        return Prepared(phenotype, reason, Ended.NOT_VIABLE, cost=budget.spent)
    reason = world.relax(config, budget)[0]
    if reason:
        return Prepared(phenotype, reason, Ended.DISQUALIFIED, cost=budget.spent)
    qpos = world.data.qpos[world.creatures[0].qpos].copy()
    return Prepared(phenotype, None, None, qpos, budget.spent)


def _enter(ready: Sequence[Prepared], config: ContestConfig, budget: _Budget, reasons: list[str | None],
           visual: bool = False) -> tuple[World | None, Ended | None]:  # fmt: skip
    """Placement of prepared creatures (step 3): (the world at the start, None), or (None, the
    ending) with `reasons` filled in for the creatures that are out; `visual`: a world to be
    drawn. The preparations' cost is booked; raises _Cut if it already exceeds the budget."""
    budget.spent += sum(r.cost for r in ready)
    for k, r in enumerate(ready):
        reasons[k] = r.reason
    if any(reasons):
        return None, Ended.NOT_VIABLE if any(r.ended is Ended.NOT_VIABLE for r in ready) else Ended.DISQUALIFIED
    if budget.limit is not None and budget.spent > budget.limit:
        raise _Cut
    world = World.of(tuple(cast(Phenotype, r.phenotype) for r in ready), config, visual)  # all entered: developed
    for c, r in zip(world.creatures, ready):
        world.data.qpos[c.qpos] = r.qpos
    world.place(config.placement_seed, config.target_shift)
    return world, None


def _compile_problem(phenotype: Phenotype, config: ContestConfig) -> str | None:
    """Why MuJoCo cannot build this creature on its own, or None."""
    try:
        solo_spec(phenotype, config.timestep, tasks.get(config.task).scene).compile()  # the creature alone
    except Exception as exc:
        return f"cannot simulate: {exc}".replace("\n", " ")
    return None


def viability(creature: Genome | Phenotype, config: ContestConfig = ContestConfig()) -> str | None:
    """None if the creature may compete, else why not: "too many parts", "persistent
    interpenetration (depth)", a development error, or a guard reason from the repel run. (It
    prepares the creature: `prepare` gives the relaxed pose as well.)"""
    ready = prepare(creature, config)
    return ready.reason if ready.ended is Ended.NOT_VIABLE else None


def build_world(a: Genome | Phenotype, b: Genome | Phenotype | None = None,
                config: ContestConfig = ContestConfig(), visual: bool = True) -> World:  # fmt: skip
    """The world at the start of a trial of a and b (or of a alone), relaxed and placed:
    for export (`world.spec.to_xml()`) or rendering, so decorated to be drawn unless not
    `visual`. Raises ValueError with the reasons if a creature cannot enter."""
    reasons: list[str | None] = [None, None]
    ready = [prepare(c, config) for c in ((a,) if b is None else (a, b))]
    world, ended = _enter(ready, config, _Budget(None), reasons, visual)
    if world is None:
        raise ValueError("; ".join(f"creature {PREFIXES[k]}: {r}" for k, r in enumerate(reasons) if r))
    return world


# ---------------------------------------------------------------------------------------------
# Running


def _outcome(reasons: list[str | None], solo: bool) -> tuple[float, float]:
    """Fitness when a creature is out: 0 for it, 2 for the other (0, 0 if both or solo)."""
    if solo or (reasons[0] and reasons[1]):
        return 0.0, 0.0
    return (0.0, 2.0) if reasons[0] else (2.0, 0.0)


def _pair(values: Sequence[float]) -> tuple[float, float]:
    """Two floats, as a result's per-creature fields hold them."""
    first, second = values
    return float(first), float(second)


def run_contest(
    a: Genome | Phenotype,
    b: Genome | Phenotype | None,
    config: ContestConfig = ContestConfig(),
    record: Recording | None = None,
    on_step: StepCallback | None = None,
) -> ContestResult:
    """A whole trial: `play(prepare(a), prepare(b))`, every phase from development to scoring.

    Each side is a genome (developed here) or an already developed phenotype; b None runs a
    solo (the only kind of trial the walk and swim tasks have: ValueError for two creatures).
    `record` and `on_step` as in `play`. A bad creature is a disqualification, never an exception.
    """
    _check_task(config, b is None)
    return play(prepare(a, config), None if b is None else prepare(b, config), config, record, on_step)


def play(a: Prepared, b: Prepared | None, config: ContestConfig = ContestConfig(),
         record: Recording | None = None, on_step: StepCallback | None = None) -> ContestResult:
    """The trial of prepared creatures (`prepare`, steps 3 to 5 of the module docstring):
    placement, simulation and scoring; b None for a solo. The preparations' cost counts in the
    result's. `record` receives the world and qpos frames; `on_step(model, data, step)` is called
    after every trial physics step (a viewer, or a test tampering with the state)."""
    solo = b is None
    _check_task(config, solo)
    budget = _Budget(config.max_cost)
    reasons: list[str | None] = [None, None]

    def result(ended: Ended, fit=None, dist=(math.inf, math.inf), reach=(math.inf, math.inf),
               control=(0.0, 0.0), steps: int = 0, work=(0.0, 0.0), behaviour=()) -> ContestResult:  # fmt: skip
        return ContestResult(
            fitness=_pair(fit if fit is not None else _outcome(reasons, solo)),
            distance=_pair(dist),
            disqualified=(reasons[0], reasons[1]),
            sim_time=steps * config.timestep,
            steps=int(steps),
            ended=ended,
            cost=int(budget.spent),
            reach=_pair(reach),
            control=_pair(control),
            solo=solo,
            task=config.task,
            constraint_work=_pair(work),
            behaviour=behaviour,
        )

    try:  # a recorded trial is drawn: its world is decorated (the same physics)
        world, ended = _enter((a,) if b is None else (a, b), config, budget, reasons, visual=record is not None)
        if world is None:
            return result(ended or Ended.NOT_VIABLE)
        return _contest(world, config, budget, reasons, result, record, on_step)
    except _Cut:
        return result(Ended.CUT, fit=(0.0, 0.0))


def _check_task(config: ContestConfig, solo: bool) -> None:
    if problem := tasks.problem(config.task, 1 if solo else 2):
        raise ValueError(f"task: {problem}")


def _contest(world: World, config: ContestConfig, budget: _Budget, reasons: list[str | None], result,
             record: Recording | None, on_step: StepCallback | None) -> ContestResult:  # fmt: skip
    m, d = world.model, world.data
    for brain in world.brains:
        brain.reset()
    hook = None
    if record is not None or on_step is not None:
        dt = config.timestep
        if record is not None:
            record.spec, record.model = world.spec, m
            record.frames.append(d.qpos.copy())
            record.times.append(0.0)
        frame = [1]  # the next frame to record

        def hook(done: int) -> int:
            """Call on_step / record a frame after `done` steps; the steps to the next call."""
            if done and on_step is not None:
                on_step(m, d, done)
            if record is None:
                return 1
            if done and done * dt * record.fps >= frame[0] - 1e-9:
                record.frames.append(d.qpos.copy())
                record.times.append(done * dt)
                frame[0] += 1
            if on_step is not None:
                return 1
            return max(1, math.ceil(frame[0] / (record.fps * dt) - 1e-9) - done)

    phase = _run(m, d, world.ticker, ACTIVE, round(config.seconds / config.timestep), budget, stop=STILL, hook=hook)
    if record is not None and phase.steps * config.timestep > record.times[-1] + 1e-9:
        record.frames.append(d.qpos.copy())  # the state the contest is scored in
        record.times.append(phase.steps * config.timestep)
    found = _reasons(phase, len(world.creatures))
    work = (*world.ticker.constraint_work(), 0.0)[:2]
    if any(found):
        reasons[: len(found)] = found
        return result(Ended.DISQUALIFIED, steps=phase.steps, work=work)
    ended = Ended.STILL if phase.result & STILL else Ended.TIME
    mujoco.mj_forward(m, d)
    measure = world.task.measure(world)
    fit = world.task.fitness(measure.score)
    described = _behaviour(world, phase.steps, config) if world.task.tracks & DESCRIBE else ()
    if len(world.creatures) == 1:
        return result(ended, fit=fit, dist=(measure.score[0], math.inf), reach=(measure.reach[0], math.inf),
                      control=(measure.control[0], 0.0), steps=phase.steps, work=work, behaviour=described)  # fmt: skip
    return result(ended, fit=fit, dist=measure.score, reach=measure.reach, control=measure.control,
                  steps=phase.steps, work=work, behaviour=described)  # fmt: skip


def _behaviour(world: World, steps: int, config: ContestConfig) -> tuple[Behaviour, ...]:
    """Each creature's Behaviour at the end of a trial (after mj_forward), from what the loop
    described as it ran (world.track.DESCRIBE) and the final state."""
    d = world.data
    accounts, body, moved = world.ticker.described(), world.ticker.described_body(), world.ticker.described_target()
    dt = config.timestep
    cube = world.target_body
    centre = d.xpos[cube]
    cube_moved = float(np.hypot(*(centre[:2] - world.cube_start[:2])))
    out = []
    for k, c in enumerate(world.creatures):
        first, falling, zmin, opp, push, cover = accounts[k]
        impulse, grounded, roll, net_x, net_y = body[k]
        carried, loose = moved[k]
        com = d.subtree_com[c.root]
        toward = centre[:2] - com[:2]
        norm = float(np.hypot(*toward))
        corners = world.corners(k).reshape(-1, 3)
        reach = float(((corners[:, :2] - com[:2]) @ (toward / norm)).max()) if norm > 0 else 0.0
        out.append(Behaviour(
            first_touch=float((first - 1) * dt) if first > 0 else None,
            falling_at_touch=bool(falling) if first > 0 else None,
            fall=max(0.0, float(world.start_com[k][2] - zmin)),
            travel=float(np.hypot(*(com[:2] - world.start_com[k][:2]))),
            reach=reach, cube_moved=cube_moved, opponent_contact=float(opp * dt), opponent_pushed=float(push),
            cover=float(cover / steps) if steps else 0.0, opponent_impulse=float(impulse),
            ground_share=float(grounded / steps) if steps else 0.0, roll=float(roll),
            roll_net=float(np.hypot(net_x, net_y)), cube_carried=float(carried), cube_loose=float(loose)))
    return tuple(out)


def contest(a: Genome | Phenotype, b: Genome | Phenotype, config: ContestConfig = ContestConfig()) -> ContestResult:
    """Develop two genomes and hold their contest (see the module docstring; the cube task)."""
    return run_contest(a, b, config)


def solo(a: Genome | Phenotype, config: ContestConfig = ContestConfig()) -> ContestResult:
    """One creature's trial of the configured task: alone with the cube, scored against the
    phantom opponent, by default; walking or swimming with `ContestConfig(task="walk")` etc."""
    return run_contest(a, None, config)


build_arena = build_world  # the old name, kept for one release (CHANGELOG.md)
