"""Plots, renders and viewers."""
