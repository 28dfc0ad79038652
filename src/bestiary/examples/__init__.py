"""Hand-written example creatures, shipped with the package (`genomes/*.json`).

Load one by name wherever a genome file is accepted: `example:worm` on the command line
(`bestiary contest example:reacher example:worm`) or `bestiary.load_genome("example:worm")`;
`bestiary genome examples` lists them. The name resolution lives in `bestiary.genome.io`.
"""

from __future__ import annotations

# What each example is for, in a phrase (its sizes are computed where they are shown).
DESCRIPTIONS = {
    "legs_many": "a body on six copies of one leg node, rowed by two phase-shifted oscillators",
    "legs_mirrored": "a body with a leg and a reflex-driven shin on one side, reflected onto the other",
    "reacher": "a turret and a three-segment arm steered by its photosensors towards the cube",
    "still": "a single box with no joint and no brain: an opponent that never moves",
    "tree": "a branching tree (recursive limit 3) with terminal-only hands, waved by an oscillator",
    "worm": "a head and four segments grown by a self-loop, driven by an oscillator wave",
}
