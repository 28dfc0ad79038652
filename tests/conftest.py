"""Shared test set-up."""

import bestiary  # noqa: F401  (first, so it picks MuJoCo's headless GL backend before MuJoCo loads)
