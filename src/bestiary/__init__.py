"""Bestiary: evolve 3D virtual creatures that compete for a cube (Sims 1994), on MuJoCo."""

__version__ = "0.1.0"
