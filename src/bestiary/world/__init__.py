"""The physical world: MuJoCo models of creatures and the scene (build, scene), and the compiled
loop that runs them (loop; what it reads: tables, mjdata; what it runs: sensors, momentum,
energy, guard_checks; the guards' config: guards)."""
