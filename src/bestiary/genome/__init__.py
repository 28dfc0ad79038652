"""Genomes: the nested directed graphs of §4-5, their bounds, files and random generation."""
