"""Evolution by competition: populations, patterns, reproduction and runs."""
