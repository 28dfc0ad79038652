"""What decides a trial and how it came out: `ContestConfig`, `Ended`, `ContestResult`.

Plain data with no MuJoCo behind it, so that what only configures, stores or reports trials (the
run configuration, the CLI) loads without the simulator. The trials themselves are
bestiary.contest (which re-exports these three, their usual import).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from enum import StrEnum

from bestiary import checks, tasks
from bestiary.checks import bounded
from bestiary.genome import bounds
from bestiary.world.guard_config import GuardConfig


@dataclass(frozen=True)
class ContestConfig:
    """Everything that decides a contest (SI units); bad values raise checks.Invalid naming
    every field. The guards' thresholds are the nested `guard` (world.guards.GuardConfig)."""

    seconds: float = bounded(8.0, 0.0, 600.0, open_low=True)  # simulated contest time
    timestep: float = bounded(0.004, 1e-4, 0.02)  # physics step, s (benchmarks/PHYSICS.md, physics version 8)
    # the brains' clock, s: a whole number of physics steps (`substeps`), so refining the
    # physics step leaves the brains' updates where they were (physics version 14)
    control_timestep: float = bounded(0.004, 1e-4, 0.1)
    still_seconds: float = bounded(1.0, 0.0, 600.0)  # end early after this long without movement
    still_distance: float = bounded(0.01, 0.0, 1.0)  # m: "movement" is any box corner moving further
    repel_seconds: float = bounded(0.2, 0.0, 10.0)  # viability: passive simulation pushing parts apart
    interpenetration: float = bounded(0.02, 0.0, 1.0)  # m: deepest own-part overlap tolerated after that
    relax_seconds: float = bounded(3.0, 0.0, 60.0)  # cap on the relaxation
    relax_rest: float = bounded(1e-3, 0.0, 100.0)  # J/kg: kinetic energy per unit mass counted as at rest
    relax_settle: float = bounded(0.2, 0.0, 60.0)  # s the creature must stay at rest to end relaxation
    max_parts: int = bounded(bounds.MAX_PARTS, 1, 1000, integer=True)
    max_cost: int | None = bounded(None, 0, None, integer=True, optional=True)  # None: unlimited
    # None: the paper's exact start; else a seeded jitter of it
    placement_seed: int | None = bounded(None, 0, None, integer=True, optional=True)
    # m: the target's start moved sideways (world y, across the line between the starting zones)
    # after the creatures are placed; 0 is the paper's place (tasks with a movable target: the cube)
    target_shift: float = bounded(0.0, -3.0, 3.0)
    guard: GuardConfig = GuardConfig()  # the guards' thresholds (world.guards)
    task: str = tasks.DEFAULT  # what the trial asks (bestiary.tasks.NAMES)

    def __post_init__(self) -> None:
        task = tasks.problem(self.task)
        extra = checks.nested("guard", self.guard, GuardConfig) + ([("task", task)] if task else [])
        if not task and self.target_shift != 0 and not tasks.get(self.task).movable_target:
            extra.append(("target_shift", f"{self.target_shift!r}: the {self.task} task's target cannot be moved; "
                                          "only 0 is allowed"))  # fmt: skip
        if _positive(self.timestep) and _positive(self.control_timestep) and not _whole(self.control_timestep / self.timestep):
            extra.append(("timestep", f"{self.timestep!r} does not divide control_timestep {self.control_timestep!r} "
                                      "into a whole number of physics steps"))  # fmt: skip
        checks.enforce(self, extra)

    @property
    def substeps(self) -> int:
        """Physics steps per brain update."""
        return round(self.control_timestep / self.timestep)


def _positive(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and 0 < x < math.inf


def _whole(ratio: float) -> bool:
    """Whether a ratio of two steps is a whole number of at least 1 (up to rounding)."""
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= 1e-6 * ratio


class Ended(StrEnum):
    """How a trial ended (str-valued, so run.db and JSON keep the words).

    Scored (`scored`): TIME, the whole trial ran; STILL, it ended early after `still_seconds`
    without movement. Truncated: CUT, the cost budget ran out (or the straggler rule cut it), so
    nothing was scored. Invalid: NOT_VIABLE, a creature failed before relaxation (development,
    part bound, persistent interpenetration); DISQUALIFIED, a guard tripped (or the simulator
    crashed). The creatures' reasons are `ContestResult.disqualified`."""

    TIME = "time"
    STILL = "still"
    CUT = "cut"
    NOT_VIABLE = "not-viable"
    DISQUALIFIED = "disqualified"

    @property
    def scored(self) -> bool:
        """The trial ran to an end of its own and its creatures were scored."""
        return self in (Ended.TIME, Ended.STILL)


@dataclass(frozen=True)
class Behaviour:
    """What one creature did in a contest for the cube, measured as it ran (world.track.DESCRIBE)
    and at its end: the descriptors the paper's strategies are told apart by (§7.3: reach, fall
    forward, crawl, push the opponent, move the cube and follow, cover).

    first_touch: s from the start to its first contact with the cube (None: never);
    falling_at_touch: its centre of mass was falling (faster than world.track.FALLING) at that
    touch (None without one); fall: how far its centre of mass dropped below its start, at the
    lowest, m; travel: how far its centre of mass moved horizontally, start to end, m; reach: at
    the end, how far its boxes extend horizontally from its centre of mass toward the cube's
    centre, m; cube_moved: how far the cube's centre moved horizontally, start to end, m (the same
    for both creatures); opponent_contact: s it touched the opponent; opponent_pushed: the
    opponent's horizontal travel while they touched, m; cover: the share of the contest it
    touched the cube while the opponent did not.

    How its body moved and met the others (None in a record from before they were measured:
    run.db rows written before them lack them): opponent_impulse: the impulse exchanged with the
    opponent, N s, the normal forces of the contacts between its parts and the opponent's summed
    over the contest's steps times the timestep (the same for both creatures; 0 in a solo);
    ground_share: the share of the contest's steps its root part (its first) touched the ground;
    roll: how far its root part turned about horizontal axes, rad, the angles of its steps'
    turns summed (the angle the world's vertical turned in the root's frame: turning about the
    vertical adds nothing, and rocking back and forth adds both ways, so a rocking gait sums to
    tens of radians without ever turning over); roll_net: the length of the sum of those turns as
    vectors (angle times axis, in the world), rad: how far it turned over, rocking cancelled
    (rolling on in one direction it is roll; a whole turn over is 2 pi).

    What became of the cube (None likewise): cube_carried: how far the cube's centre travelled
    horizontally while the creature touched it, m (summed step by step: carried or pushed along);
    cube_loose: how far it travelled while no creature touched it, after the creature's first
    touch, m (batted away, or sliding on).
    """

    first_touch: float | None
    falling_at_touch: bool | None
    fall: float
    travel: float
    reach: float
    cube_moved: float
    opponent_contact: float
    opponent_pushed: float
    cover: float
    opponent_impulse: float | None = None
    ground_share: float | None = None
    roll: float | None = None
    roll_net: float | None = None
    cube_carried: float | None = None
    cube_loose: float | None = None


@dataclass(frozen=True)
class ContestResult:
    """The outcome of a contest (or of `solo`, whose second entries are placeholders).

    distance: each creature's score in the task's unit (`tasks.get(task).score_kind`; the cube:
    distance to the cube, m, after the control credit; inf if never scored); reach: the cube's
    plain shortest distances (the score itself for other tasks); control: the credit
    subtracted; sim_time: simulated contest seconds; steps: contest physics steps; cost: see the
    module docstring; task: the task's name; ended: an `Ended` (a plain string naming one is
    converted); constraint_work: the net work contacts and joint limits did on each creature
    over the contest, J (negative: they took energy out, as they honestly do; world.guards, the
    constraint audit); behaviour: what each creature that played did (`Behaviour`), for the cube
    task's scored contests, else empty.
    """

    fitness: tuple[float, float]
    distance: tuple[float, float]
    disqualified: tuple[str | None, str | None]
    sim_time: float
    steps: int
    ended: Ended
    cost: int
    reach: tuple[float, float] = (math.inf, math.inf)
    control: tuple[float, float] = (0.0, 0.0)
    solo: bool = False
    task: str = tasks.DEFAULT
    constraint_work: tuple[float, float] = (0.0, 0.0)
    behaviour: tuple[Behaviour, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "ended", Ended(self.ended))
        object.__setattr__(self, "behaviour", tuple(b if isinstance(b, Behaviour) else Behaviour(**b)
                                                    for b in self.behaviour))  # from to_dict's form too

    def to_dict(self) -> dict:
        """JSON-ready: tuples become lists, infinite distances None."""
        d = asdict(self)
        for key in ("distance", "reach"):
            d[key] = [x if math.isfinite(x) else None for x in d[key]]
        for key in ("fitness", "disqualified", "control", "constraint_work"):
            d[key] = list(d[key])
        return d
