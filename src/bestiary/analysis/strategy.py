"""Strategies named in the paper's words (§7.3), by rules a reader can check against what a
creature did in a contest for the cube (`bestiary.trial.Behaviour`) and where it ended (its
distance to the cube's centre).

Each rule is one record of `RULES`: its name, what it says in words, and the test. A creature
may follow several (fall forward, then cover). The paper's crawl, roll and walk are told apart by
how a body moves, which the descriptors do not measure yet: one rule names all three.

    from bestiary.analysis import strategy
    strategy.strategies(result.behaviour[0], result.distance[0])   # ("fall forward", "cover")
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from bestiary.trial import Behaviour

STAY = 0.3  # m: travelling less than this, a creature stayed where it started
PUSH_TIME = 1.0  # s: touching the opponent at least this long is a push ...
PUSHED = 0.2  # m: ... when the opponent moved at least this far meanwhile
COVER = 0.5  # share of the contest touching the cube while the opponent did not
MOVED = 0.3  # m: the cube moved at least this far ...
WITH_IT = 0.35  # m: ... and the creature ended this close to its centre (touching it is 0.25 plus its reach)


@dataclass(frozen=True)
class Rule:
    """One strategy: its `name` in the paper's words, the rule in words (`says`), and the test."""

    name: str
    says: str
    test: Callable[[Behaviour, float], bool]


RULES: tuple[Rule, ...] = (
    Rule("reach", f"touches the cube, not falling, having travelled less than {STAY} m",
         lambda b, d: b.first_touch is not None and not b.falling_at_touch and b.travel < STAY),
    Rule("fall forward", "its first touch of the cube comes while its centre of mass falls",
         lambda b, d: bool(b.falling_at_touch)),
    Rule("crawl, roll or walk", f"travels {STAY} m or more and touches the cube, not falling onto it",
         lambda b, d: b.first_touch is not None and not b.falling_at_touch and b.travel >= STAY),
    Rule("push the opponent", f"touches the opponent {PUSH_TIME} s or more while the opponent moves {PUSHED} m or more",
         lambda b, d: b.opponent_contact >= PUSH_TIME and b.opponent_pushed >= PUSHED),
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
    parts.append(f"travelled {b.travel:.2f} m" + (f", dropping {b.fall:.2f} m" if b.fall >= 0.1 else ""))
    if b.cube_moved >= 0.1:
        parts.append(f"the cube moved {b.cube_moved:.2f} m")
    if b.opponent_contact >= 0.5:
        parts.append(f"touched the opponent {b.opponent_contact:.1f} s, which moved {b.opponent_pushed:.2f} m meanwhile")
    if b.cover >= 0.1:
        parts.append(f"held the cube alone {b.cover:.0%} of the contest")
    if distance < float("inf"):
        parts.append(f"ended {distance:.2f} m from the cube")
    return "; ".join(parts)
