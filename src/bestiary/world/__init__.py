"""The physical world: MuJoCo models of creatures and the arena, and their sensors."""
