"""The physical world: MuJoCo models of creatures and the arena (build, arena), and the compiled
loop that runs them (loop; what it reads: tables, mjdata; what it runs: sensors, momentum,
energy, guard_checks; the guards' config: guards)."""
