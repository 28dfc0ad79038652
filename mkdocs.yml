site_name: Bestiary
site_description: Evolve 3D virtual creatures that compete for a cube (Sims 1994), on MuJoCo.
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            docstring_style: google
            show_if_no_docstring: false
            filters: ["!^_"]
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
nav:
  - Home: index.md
  - User guide:
      - The command line: guide/cli.md
      - The Python API: guide/python.md
      - Notebooks: guide/notebooks.md
      - Tasks: guide/tasks.md
      - Evolution and runs: guide/evolution.md
      - Tournaments and arms races: guide/analysis.md
      - Ray: guide/ray.md
      - Gymnasium and batch evaluation: guide/gymnasium.md
  - Physics: physics.md
  - Design: design.md
  - What evolved: evolved.md
  - Departures from the paper: departures.md
  - Benchmarks:
      - The figures now: benchmarks.md
      - Earlier physics versions: history.md
  - API reference:
      - Overview: reference/index.md
      - Genomes: reference/genome.md
      - Trials and contests: reference/contest.md
      - Tasks: reference/tasks.md
      - Evolution: reference/evolution.md
      - Analyses: reference/analysis.md
      - Brains: reference/brain.md
      - Development and evaluators: reference/develop.md
      - The physical world: reference/world.md
      - Figures: reference/viz.md
      - run.db: reference/store.md
