"""Strategies named in the paper's words (§7.3), by rules a reader can check against what a
creature did in a contest for the cube (`bestiary.trial.Behaviour`) and where it ended (its
distance to the cube's centre).

Each rule is one record of `RULES`: its name, what it says in words, and the test. A creature
may follow several (fall forward, then cover). The paper's crawl, roll and walk (each: travels to
the cube and touches it, not falling onto it) are told apart by how its root part moved: roll
when it turned over a whole turn, its turns about horizontal axes summed as vectors so that
rocking cancels (`Behaviour.roll_net`); else walk when it was on the ground for less than a
tenth of the contest (`Behaviour.ground_share`: carried by its appendages); else crawl. A record
from before those descriptors were measured (None) gets the one rule that names all three.
Walking away with the cube and batting and catching it are told by what became of the cube:
how far it travelled while the creature touched it (`Behaviour.cube_carried`) and while nobody
did after the creature's touch (`Behaviour.cube_loose`).

    from bestiary.analysis import strategy
    strategy.strategies(result.behaviour[0], result.distance[0])   # ("fall forward", "cover")
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from bestiary.trial import Behaviour

STAY = 0.3  # m: travelling less than this, a creature stayed where it started
PUSH_TIME = 1.0  # s: touching the opponent at least this long is a push ...
PUSHED = 0.2  # m: ... when the opponent moved at least this far meanwhile
COVER = 0.5  # share of the contest touching the cube while the opponent did not
MOVED = 0.3  # m: the cube moved at least this far ...
WITH_IT = 0.35  # m: ... and the creature ended this close to its centre (touching it is 0.25 plus its reach)
# rad: a whole turn over, rocking cancelled (Behaviour.roll_net). The champions of tests/data
# that flip onto their backs reach 2.2 to 7.3 rad net, the rocking gaits (the worm and
# legs_mirrored examples, the reach and follow champions) 0.3 to 1.1, although the rocking
# sums to 10 to 50 rad step by step (Behaviour.roll, which cannot tell rocking from rolling)
ROLL = 2.0 * math.pi
# share of the contest: a root part on the ground for less is carried by its appendages. The
# legged example (legs_many, a body on six legs) has its root down 6 to 9 % of a contest, the
# worm (a head and four segments moved by a wave) 12 to 16 % (placement seeds 0 to 4); 0.2
# would call the worm a walker
WALK = 0.1
CARRIED = 0.5  # m: the cube carried (travelled while touched) this far, and the creature travelling as far: walked away with it
LOOSE = 0.2  # m: the cube travelled this far untouched after the creature's touch: batted ...


@dataclass(frozen=True)
class Rule:
    """One strategy: its `name` in the paper's words, the rule in words (`says`), and the test."""

    name: str
    says: str
    test: Callable[[Behaviour, float], bool]


def _gait(b: Behaviour) -> str | None:
    """How a creature that travelled STAY or more and touched the cube, not falling onto it,
    got there: "roll", "walk", "crawl" (the first that holds, module docstring), or "crawl, roll
    or walk" for a record without the descriptors that tell them apart; None if it did not."""
    if b.first_touch is None or b.falling_at_touch or b.travel < STAY:
        return None
    if b.roll_net is None or b.ground_share is None:
        return "crawl, roll or walk"
    if b.roll_net >= ROLL:
        return "roll"
    return "walk" if b.ground_share < WALK else "crawl"


RULES: tuple[Rule, ...] = (
    Rule("reach", f"touches the cube, not falling, having travelled less than {STAY} m",
         lambda b, d: b.first_touch is not None and not b.falling_at_touch and b.travel < STAY),
    Rule("fall forward", "its first touch of the cube comes while its centre of mass falls",
         lambda b, d: bool(b.falling_at_touch)),
    Rule("roll", f"travels {STAY} m or more and touches the cube, not falling onto it, its root turning over "
                 f"{ROLL:.2f} rad or more (a whole turn, rocking cancelled)",
         lambda b, d: _gait(b) == "roll"),
    Rule("walk", f"travels {STAY} m or more and touches the cube, not falling onto it, not rolling, its root on the "
                 f"ground less than {WALK:.0%} of the contest",
         lambda b, d: _gait(b) == "walk"),
    Rule("crawl", f"travels {STAY} m or more and touches the cube, not falling onto it, neither rolling nor walking",
         lambda b, d: _gait(b) == "crawl"),
    Rule("crawl, roll or walk", f"travels {STAY} m or more and touches the cube, not falling onto it (a record from "
                                "before rolling and the root's time on the ground were measured)",
         lambda b, d: _gait(b) == "crawl, roll or walk"),
    Rule("push the opponent", f"touches the opponent {PUSH_TIME} s or more while the opponent moves {PUSHED} m or more",
         lambda b, d: b.opponent_contact >= PUSH_TIME and b.opponent_pushed >= PUSHED),
    Rule("walk away with the cube", f"the cube travels {CARRIED} m or more while the creature touches it, and the "
                                    f"creature travels {CARRIED} m or more",
         lambda b, d: b.cube_carried is not None and b.cube_carried >= CARRIED and b.travel >= CARRIED),
    Rule("bat and catch", f"after its touch the cube travels {LOOSE} m or more untouched, and the creature ends within "
                          f"{WITH_IT} m of it (caught)",
         lambda b, d: b.cube_loose is not None and b.cube_loose >= LOOSE and d <= WITH_IT),
    Rule("move the cube and follow", f"the cube moves {MOVED} m or more and the creature ends within {WITH_IT} m of it",
         lambda b, d: b.cube_moved >= MOVED and d <= WITH_IT),
    Rule("cover", f"touches the cube while the opponent does not for {COVER:.0%} of the contest or more",
         lambda b, d: b.cover >= COVER),
)


def strategies(behaviour: Behaviour, distance: float) -> tuple[str, ...]:
    """The names of the rules a creature's contest satisfies, in RULES' order ("never touched
    the cube" when it did none)."""
    names = tuple(r.name for r in RULES if r.test(behaviour, distance))
    return names or (("never touched the cube",) if behaviour.first_touch is None else ())


def caption(behaviour: Behaviour, distance: float) -> str:
    """One line on what a creature did, from its descriptors (a gallery's caption): when it
    touched the cube, how it moved, what it did to the cube and the opponent, where it ended."""
    b = behaviour
    parts = ["never touched the cube" if b.first_touch is None else
             f"touched the cube at {b.first_touch:.1f} s" + (" while falling" if b.falling_at_touch else "")]
    parts.append(f"travelled {b.travel:.2f} m" + (f", dropping {b.fall:.2f} m" if b.fall >= 0.1 else "")
                 + (f", turning over {b.roll_net / (2 * math.pi):.1f} times" if b.roll_net is not None and b.roll_net >= ROLL else ""))
    if b.cube_moved >= 0.1:
        carried = "" if b.cube_carried is None else f" ({b.cube_carried:.2f} m with it on the cube, {b.cube_loose or 0:.2f} m loose)"
        parts.append(f"the cube moved {b.cube_moved:.2f} m{carried}")
    if b.opponent_contact >= 0.5:
        pressed = "" if b.opponent_impulse is None else f" (an impulse of {b.opponent_impulse:.0f} N s)"
        parts.append(f"touched the opponent {b.opponent_contact:.1f} s{pressed}, which moved {b.opponent_pushed:.2f} m meanwhile")
    if b.cover >= 0.1:
        parts.append(f"held the cube alone {b.cover:.0%} of the contest")
    if distance < float("inf"):
        parts.append(f"ended {distance:.2f} m from the cube")
    return "; ".join(parts)
