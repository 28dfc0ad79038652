"""Command groups of the `bestiary` CLI; each module has `register(app)`."""
