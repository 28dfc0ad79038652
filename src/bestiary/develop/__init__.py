"""Development: genome -> phenotype (parts tree and wired brain)."""

from __future__ import annotations

from bestiary.develop.body import grow
from bestiary.develop.phenotype import Phenotype
from bestiary.develop.wiring import wire
from bestiary.genome.model import Genome

__all__ = ["develop", "grow", "wire"]


def develop(genome: Genome) -> Phenotype:
    """Grow the genome's body and wire its brain (see `body` and `wiring` for the rules)."""
    body = grow(genome)
    return Phenotype(body=body, wiring=wire(genome, body))
