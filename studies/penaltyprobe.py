"""Could a creature's own-part contacts be penalty springs outside MuJoCo's solver? (issue 7, item 4)

Own-part contacts are most of the constraint rows of big evolved creatures, and removing them from
the solver halves a contest's cost (benchmarks/PHYSICS.md, "What collides with what"). The paper
resolves slow contacts with penalty springs. An explicit spring at our 4 ms step is stable only if
it is soft against the effective mass it pushes: this script measures, on the own contacts of full
contests between evolved creatures (played as in use, by the solver), how deep a penalty spring at
that stability limit would let each one sink under the load the solver finds it carrying.

For each own contact, every `--every` steps of the contest phase:
- m_eff (kg): the contact's effective mass along its normal, 1 / (n J M^-1 J' n), from MuJoCo's
  mass matrix (joints, armature, the whole tree);
- m_rigid (kg): the same for the two parts as free rigid bodies (their own mass and inertia
  only), the bound a spring could use without a solve per contact (it is never above m_eff);
- F (N): the normal force the solver puts in it;
- the depth of a spring of stiffness k = (w dt)^2 m / dt^2 / c carrying F: F / k, with w dt = 0.5
  (an explicit spring with critical damping is stable up to about 1) and c the number of own
  contacts on the busier of its two parts (their springs act on that part in parallel);
- the depth MuJoCo's own soft contact has there now (-dist).

    python studies/penaltyprobe.py --run RUN [--pairs 3] [--every 25] [--omega-dt 0.5]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1] / "benchmarks")]

from costlevers import LEVERS, distinct_pairs, owners, play  # noqa: E402  (studies/costlevers.py)

from bestiary import contest as C  # noqa: E402


def rigid_inverse_mass(m: mujoco.MjModel, d: mujoco.MjData, body: int, point: np.ndarray, normal: np.ndarray) -> float:
    """1 / effective mass (1/kg) of a free rigid body pushed at `point` along `normal`."""
    r = point - d.xipos[body]
    axis = np.cross(r, normal)
    R = d.ximat[body].reshape(3, 3)  # principal inertia frame in world
    local = R.T @ axis
    return 1.0 / m.body_mass[body] + float(np.sum(local * local / m.body_inertia[body]))


def probe(pairs, config: C.ContestConfig, every: int, omega_dt: float) -> dict[str, np.ndarray]:
    rows: dict[str, list] = {"meff": [], "mrigid": [], "force": [], "depth": [], "count": []}
    state: dict = {}
    jacp = None

    def on_step(m, d, step):
        nonlocal jacp
        if step % every:
            return
        if "owner" not in state or state["model"] is not m:
            state["owner"], state["model"] = owners(m), m
            jacp = np.zeros((3, m.nv))
        own = state["owner"]
        n = d.ncon
        picked = []
        per_body: dict[int, int] = {}
        for i in range(n):
            c = d.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if own[g1] < 0 or own[g1] != own[g2] or c.efc_address < 0:
                continue
            b1, b2 = int(m.geom_bodyid[g1]), int(m.geom_bodyid[g2])
            picked.append((i, b1, b2))
            per_body[b1] = per_body.get(b1, 0) + 1
            per_body[b2] = per_body.get(b2, 0) + 1
        x = np.zeros(m.nv)
        for i, b1, b2 in picked:
            c = d.contact[i]
            normal, point = c.frame[:3].copy(), c.pos.copy()
            jn = np.zeros(m.nv)
            for body, sign in ((b2, 1.0), (b1, -1.0)):
                mujoco.mj_jac(m, d, jacp, None, point, body)
                jn += sign * (normal @ jacp)
            mujoco.mj_solveM(m, d, x.reshape(1, -1), jn.reshape(1, -1))
            inv = float(jn @ x)
            rows["meff"].append(1.0 / inv)
            rows["mrigid"].append(1.0 / (rigid_inverse_mass(m, d, b1, point, normal)
                                         + rigid_inverse_mass(m, d, b2, point, normal)))  # fmt: skip
            rows["force"].append(float(d.efc_force[c.efc_address]))
            rows["depth"].append(max(0.0, -float(c.dist)))
            rows["count"].append(max(per_body[b1], per_body[b2]))

    for a, b in pairs:
        play(a, b, config, LEVERS["base"], on_step=on_step)
    out = {k: np.asarray(v) for k, v in rows.items()}
    dt = config.timestep
    for name in ("meff", "mrigid"):
        k = omega_dt**2 * out[name] / dt**2 / out["count"]  # N/m
        out[f"spring_{name}"] = out["force"] / k
    return out


def _pct(x: np.ndarray) -> str:
    q = np.percentile(x, [50, 90, 99]) * 1000
    return f"median {q[0]:.2f}, 90th {q[1]:.2f}, 99th {q[2]:.2f}, max {x.max() * 1000:.1f} mm"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", required=True)
    p.add_argument("--pairs", type=int, default=3)
    p.add_argument("--back", type=int, default=0, help="generations before the last")
    p.add_argument("--every", type=int, default=25, help="steps between samples")
    p.add_argument("--omega-dt", type=float, default=0.5)
    args = p.parse_args()
    config = C.ContestConfig(still_seconds=C.ContestConfig().seconds)  # full 8 s contests
    pairs = distinct_pairs(args.run, args.pairs, args.back)
    out = probe(pairs, config, args.every, args.omega_dt)
    loaded = out["force"] > 0
    print(f"{len(pairs)} evolved pairs of {args.run}: {len(out['force'])} own contacts sampled "
          f"every {args.every} steps, {loaded.mean():.0%} carrying a load; w dt = {args.omega_dt}")  # fmt: skip
    print(f"  effective mass along the normal: median {np.median(out['meff']):.3f} kg "
          f"(free rigid parts: {np.median(out['mrigid']):.4f}); own contacts on the busier part: "
          f"median {np.median(out['count']):.0f}, max {out['count'].max()}")  # fmt: skip
    print(f"  load F: median {np.median(out['force'][loaded]):.2f} N, 99th {np.percentile(out['force'][loaded], 99):.1f} N")
    print(f"  depth, MuJoCo's soft contact now:        {_pct(out['depth'][loaded])}")
    print(f"  depth, a spring at the limit, m_eff:     {_pct(out['spring_meff'][loaded])}")
    print(f"  depth, a spring at the limit, rigid m:   {_pct(out['spring_mrigid'][loaded])}")
    for limit in (0.005, 0.02):
        print(f"  loaded contacts deeper than {limit * 1000:.0f} mm: MuJoCo {np.mean(out['depth'][loaded] > limit):.1%}, "
              f"spring (m_eff) {np.mean(out['spring_meff'][loaded] > limit):.1%}, "
              f"spring (rigid) {np.mean(out['spring_mrigid'][loaded] > limit):.1%}")  # fmt: skip


if __name__ == "__main__":
    main()
