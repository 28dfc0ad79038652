"""MuJoCo models of developed creatures, built with `mujoco.MjSpec` (paper §6).

A creature becomes one kinematic tree: each part is a body holding one box geom (its frame is
the part frame: origin at the box centre); the root has a free joint; every other part hangs
from its parent at the joint anchor (the centre of its -x face) with one hinge per DOF about
`PartInstance.joint_axes`. Spherical joints are three hinges, so every DOF keeps its own limit,
motor and angle sensor. A rigid part has no joint: MuJoCo welds it to its parent.

Physical constants (SI units) and why:

- DENSITY = 1000 kg/m^3 for every part (water): one material, so mass grows with volume.
- Motors: one per DOF, gear = strength, ctrlrange [-1, 1]; MuJoCo clamps the control, so the
  torque never exceeds the strength. strength = STRENGTH_PER_AREA * the larger of the two
  joined parts' largest face areas (paper §5.3: strength grows with area, mass with volume).
  STRENGTH_PER_AREA = 6000 N m per m^2, chosen by measurement (benchmarks/PHYSICS.md): with
  it 88 % of the joints of random creatures can hold their whole subtree out horizontally
  against gravity (70 % at 1000, 92 % at 12000: the rest are heavy blocks on small joints,
  which stay weak as in the paper), a limb of 0.1 m section can lift itself up to 12 m long
  (L <= 2 k / (rho g a)), a cube-shaped part can lift an equal neighbour up to 1.2 m edge,
  and a 0.6 m arm on a 0.5 m body shoves the cube.
- Joint damping b = strength / MAX_JOINT_SPEED per DOF: a motor's torque falls linearly with
  joint speed and vanishes at MAX_JOINT_SPEED = 10 rad/s (the force-velocity relation of
  muscles and DC motors). Without it a light part on a heavy parent (strength set by the
  heavy part's area) whips at thousands of rad/s; MuJoCo integrates joint damping implicitly,
  so it also keeps those parts stable. This is an addition to the paper. (Physics version 14
  halved it from 20 rad/s: the most violent gaits, parts hammering the ground at 10 m/s,
  were the ones whose scores the 4 ms step changed most; benchmarks/PHYSICS.md, "Convergence".)
- Motor armature a = strength / MAX_JOINT_ACCEL per DOF (MAX_JOINT_ACCEL = 1250 rad/s^2): the
  rotor inertia of a motor grows with its strength. It keeps MuJoCo's mass matrix well
  conditioned where the body alone would not: a tiny part driven by a motor sized for its big
  neighbour, and a spherical joint (three chained hinges) in gimbal lock, when its middle angle
  reaches +-90 degrees and the first and third axes align. Together with the damping it sets
  the fastest a motorized joint responds, (I + a) / b >= MAX_JOINT_SPEED / MAX_JOINT_ACCEL =
  8 ms, two physics steps: at the 2 ms of versions up to 13 (1e4 rad/s^2), a light limb on a
  strong motor hammered its joint limit faster than the step resolves, and the soft limit did
  net positive work on it (benchmarks/PHYSICS.md, "Convergence").
- Activation (world.activation): a motor follows its brain's command through a first-order
  lag of ACTIVATION_TIMECONST = 30 ms, as muscles do, so no command can make it chatter at the
  brain's rate.
- Joint limits: each DOF moves freely in [-l, l]; beyond it MuJoCo's soft limit constraint acts
  as a critically damped spring, solreflimit = (LIMIT_TIMECONST = 0.02 s, 1) and solimplimit =
  LIMIT_SOLIMP. Measured (benchmarks/PHYSICS.md): a full-strength motor holds a joint 0.002 to
  0.04 rad past its limit, and a full-speed swing overshoots by 0.1 to 0.25 rad before the
  spring returns it (the softer 0.05 s let motors hold joints 0.2 to 0.5 rad past).
- Friction: sliding coefficient FRICTION = 1.0 for every contact, pyramidal cones (see
  `configure`), torsional and rolling friction at MuJoCo's defaults (condim 3: none).
- Contacts (`Contacts`, measured in benchmarks/PHYSICS.md, section 5): contacts with the ground
  and the cube are stiffer than MuJoCo's defaults: impedance 0.99 (static friction holds
  below the Coulomb limit: creep 0.8 mm/s at 0.9 of it with our pyramidal cones, 4.2 with the
  defaults; a part pressed as hard as a motor can sinks 1.3 mm, 25 with the defaults) and a
  time constant of 10 ms (an impact is stopped within about 5 ms: a 5 cm part thrown at the
  cube passes through it from 75-80 m/s on, 40 with the defaults). Stiffer still costs no more
  but makes sliding parts hop (MuJoCo's convex contacts turn some sliding into normal motion,
  the more so the shorter the time constant is against the timestep). Contacts between parts keep MuJoCo's defaults:
  stiffer ones make a creature's own parts that overlap within the viability tolerance jam
  against joint limits and gain energy when released.

Collisions. Every part collides with the ground, the cube, the other creature and the parts of
its own creature that are not its parent or child. MuJoCo's parent-child filter is disabled
(it would also hide a part from parts welded to its neighbour); instead each jointed
parent-child pair is excluded explicitly, and, following the paper, the smaller of the two
(by volume) gets a collision-only proxy box covering the half of it farther from the
attachment (a child: x >= 0 in its frame; a parent: the half opposite the attachment face),
paired explicitly with the other part's box. So joined parts may interpenetrate near the
joint but cannot rotate through each other. Welded (rigid) neighbours cannot move relative to
each other and never collide (MuJoCo treats a weld group as one body).

Names in the model: part 3 of creature "a" is body and geom "a/3"; its DOF k is joint and
actuator "a/3/k"; the proxy of part 3 against part 5 is geom "a/3/clip5" (viewer group 3,
hidden by default); the root's free joint is "a/root".
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from bestiary.develop.phenotype import Body, PartInstance, Phenotype
from bestiary.genome.model import JointType
from bestiary.palette import CREATURE_RGBA

DENSITY = 1000.0  # kg/m^3, every part
STRENGTH_PER_AREA = 6000.0  # N m of motor torque per m^2 of the larger joined face area
MAX_JOINT_SPEED = 10.0  # rad/s at which a motor's net torque vanishes (damping = strength / this)
MAX_JOINT_ACCEL = 1250.0  # rad/s^2 a motor's rotor alone would reach (armature = strength / this)
ACTIVATION_TIMECONST = 0.03  # s: a motor's activation follows its brain's command (world.activation)
LIMIT_TIMECONST = 0.02  # s, soft joint limit spring (critically damped)
LIMIT_SOLIMP = (0.95, 0.99, 0.001)  # MuJoCo impedance of the joint limits
FRICTION = 1.0  # sliding friction coefficient of every contact
GRAVITY = 9.81  # m/s^2

# Collision bits. The ground and the cube (WORLD) collide with everything; creature k's parts
# carry CREATURE_BITS[k] and collide with the world and the other creature, never by default with
# their own parts: those pairs are explicit, frictionless (condim 1), see `add_creature`.
_WORLD = 1
CREATURE_BITS = (2, 4)
_ALL = _WORLD | CREATURE_BITS[0] | CREATURE_BITS[1]
_FRICTION3 = (FRICTION, 0.005, 0.0001)
_FRICTION5 = (FRICTION, FRICTION, 0.005, 0.0001, 0.0001)


def face_area(size: np.ndarray) -> float:
    """The largest face area of a box with edge lengths `size`, m^2 (its cross-section)."""
    a, b, c = sorted(float(x) for x in size)
    return b * c


def strength(parent_size: np.ndarray, child_size: np.ndarray) -> float:
    """Maximum motor torque of a joint between two parts, N m (paper §5.3)."""
    return STRENGTH_PER_AREA * max(face_area(parent_size), face_area(child_size))


def part_name(prefix: str, part: int) -> str:
    return f"{prefix}/{part}"


def dof_name(prefix: str, part: int, dof: int) -> str:
    return f"{prefix}/{part}/{dof}"


@dataclass(frozen=True)
class Contacts:
    """How MuJoCo resolves contacts (SI units); CONTACTS is the one in use (module docstring).

    World contacts (a part or the cube against the ground or the cube) and part contacts (two
    parts, of one creature or of both) have their own settings: the ground and the cube geoms
    have priority 1, so theirs win in every contact they take part in.

    timeconst (s), dampratio: solref of world contacts, a damped spring; MuJoCo raises the
        time constant to 2 timesteps (refsafe).
    solimp: (dmin, dmax, width m), impedance of world contacts: the fraction of the reference
        acceleration a contact achieves (dmin at no penetration, dmax from `width` on); dmin
        is also the friction's (higher: less creep).
    part_timeconst, part_solimp: the same for part contacts (dampratio shared).
    impratio: friction impedance over normal impedance (elliptic cones).
    noslip_iterations: MuJoCo's NoSlip post-pass (hard friction), 0 = off.
    cone: "elliptic" or "pyramidal" friction cones.
    tolerance, iterations: the constraint solver's.
    speculative: MuJoCo's speculative contacts (contacts before an impact, against tunnelling).
    """

    timeconst: float = 0.01
    dampratio: float = 1.0
    solimp: tuple[float, float, float] = (0.99, 0.99, 0.001)
    part_timeconst: float = 0.02
    part_solimp: tuple[float, float, float] = (0.9, 0.95, 0.001)
    impratio: float = 1.0
    noslip_iterations: int = 0
    cone: str = "pyramidal"  # x0.6 of elliptic's cost on cube-pushing evolved pairs; creep 0.78 mm/s at 0.9
    tolerance: float = 1e-6
    iterations: int = 100
    speculative: bool = False

    def world_geom(self) -> dict[str, object]:
        """add_geom options of a world geom (ground, cube): its contact settings, priority 1."""
        return {"solref": (self.timeconst, self.dampratio), "solimp": (*self.solimp, 0.5, 2.0), "priority": 1}


CONTACTS = Contacts()

CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}


def configure(spec: mujoco.MjSpec, timestep: float) -> None:
    """World options: gravity, integrator, the contact model (CONTACTS), no silent auto-reset.

    implicitfast (MuJoCo's recommendation; evidence for the timestep in benchmarks/PHYSICS.md).
    The part contact settings go into the spec's default classes, so every part and proxy
    added after this call has them (world geoms take `CONTACTS.world_geom()`). Auto-reset is
    disabled so a numerical blow-up stays visible to the guards instead of being silently
    undone; the parent-child contact filter is disabled because pairs are excluded explicitly
    (module docstring).
    """
    spec.compiler.degree = False  # angles in radians, like the genome
    opt = spec.option
    opt.timestep = timestep
    opt.gravity = (0.0, 0.0, -GRAVITY)
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET | mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    c = CONTACTS
    opt.cone = CONES[c.cone]
    opt.impratio = c.impratio
    opt.noslip_iterations = c.noslip_iterations
    opt.tolerance = c.tolerance
    opt.iterations = c.iterations
    if c.speculative:
        opt.enableflags |= mujoco.mjtEnableBit.mjENBL_SPECULATIVE
    for default in (spec.default.geom, spec.default.pair):  # parts and proxies
        default.solref, default.solimp = (c.part_timeconst, c.dampratio), (*c.part_solimp, 0.5, 2.0)


# The constraint Jacobian's form by degrees of freedom (benchmarks/PHYSICS.md, "Dense Jacobians
# up to 128 DOFs"): dense is cheaper up to about 130 DOFs (x0.70-0.97 on evolved heaps of 60-120),
# sparse beyond (dense x1.35-1.5 at 190-230). MuJoCo's own rule switches at 60.
DENSE_MAX_DOFS = 128
_DOFS = {mujoco.mjtJoint.mjJNT_FREE: 6, mujoco.mjtJoint.mjJNT_BALL: 3}


def choose_jacobian(spec: mujoco.MjSpec) -> None:
    """Dense constraint Jacobians for a world of at most DENSE_MAX_DOFS degrees of freedom,
    sparse above: call once every body is in the spec."""
    dofs = sum(_DOFS.get(joint.type, 1) for joint in spec.joints)
    dense = dofs <= DENSE_MAX_DOFS
    spec.option.jacobian = mujoco.mjtJacobian.mjJAC_DENSE if dense else mujoco.mjtJacobian.mjJAC_SPARSE


def add_ground(spec: mujoco.MjSpec) -> None:
    """The ground: the plane z = 0 (infinite for collisions); its contacts are world contacts
    (`Contacts`). What it looks like is world.scene.decorate's."""
    spec.worldbody.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=(20.0, 20.0, 0.1),
        friction=_FRICTION3,
        contype=_WORLD,
        conaffinity=_ALL,
        **CONTACTS.world_geom(),
    )


def _quat(rotation: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rotation, dtype=float).ravel())
    return q


def _attachment_axis(parent_size: np.ndarray, anchor_in_parent: np.ndarray) -> tuple[int, float]:
    """The parent face an attachment point lies on: (axis, sign) of its outward normal."""
    ratio = np.abs(anchor_in_parent) / (0.5 * parent_size)
    axis = int(np.argmax(ratio))
    return axis, 1.0 if anchor_in_parent[axis] >= 0 else -1.0


def add_creature(
    spec: mujoco.MjSpec,
    phenotype: Phenotype | Body,
    prefix: str,
    rgba: tuple[float, float, float, float] = CREATURE_RGBA[0],
    slot: int = 0,
) -> None:
    """Add one creature to `spec` in its developed pose (its root where development put it);
    `slot` (0 or 1) picks its collision bit."""
    body = phenotype.body if isinstance(phenotype, Phenotype) else phenotype
    bodies: list[mujoco.MjsBody] = []
    for i in range(len(body.parts)):
        bodies.append(_add_part(spec, body, i, bodies, prefix, rgba, CREATURE_BITS[slot]))
    _add_own_pairs(spec, body, prefix)
    for i, part in enumerate(body.parts):
        if part.parent >= 0 and part.joint is not JointType.RIGID:
            _add_clipped_proxy(spec, body, i, bodies, prefix)


def _add_part(spec: mujoco.MjSpec, body: Body, i: int, bodies: list[mujoco.MjsBody], prefix: str,
              rgba: tuple[float, float, float, float], own: int) -> mujoco.MjsBody:
    """Part i as a body (the root with a free joint) with its box, its joint's hinges and their motors."""
    parts = body.parts
    part, name = parts[i], part_name(prefix, i)
    if part.parent < 0:
        b = spec.worldbody.add_body(name=name, pos=np.asarray(part.position, float), quat=_quat(part.rotation))
        b.add_freejoint(name=f"{prefix}/root")
    else:
        parent = parts[part.parent]
        rel_rot = parent.rotation.T @ part.rotation
        rel_pos = parent.rotation.T @ (part.position - parent.position)
        b = bodies[part.parent].add_body(name=name, pos=rel_pos, quat=_quat(rel_rot))
        if part.joint is not JointType.RIGID:
            _add_joint(spec, b, part, strength(parent.size, part.size), prefix, i)
    b.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=0.5 * np.asarray(part.size, float),
               density=DENSITY, friction=_FRICTION3, contype=own, conaffinity=_ALL & ~own, rgba=rgba)
    return b


def _add_joint(spec: mujoco.MjSpec, b: mujoco.MjsBody, part: PartInstance, s: float, prefix: str, i: int) -> None:
    """One hinge per DOF of part i's joint, soft-limited, with its motor of strength s (N m)."""
    for k, (axis, limit) in enumerate(zip(part.joint_axes, part.limits)):
        jname = dof_name(prefix, i, k)
        b.add_joint(
            name=jname,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=np.asarray(axis, float),
            pos=part.anchor,
            range=(-float(limit), float(limit)),
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            solref_limit=(LIMIT_TIMECONST, 1.0),
            solimp_limit=(*LIMIT_SOLIMP, 0.5, 2.0),
            damping=s / MAX_JOINT_SPEED,
            armature=s / MAX_JOINT_ACCEL,
        )
        spec.add_actuator(
            name=jname,
            target=jname,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=(s, 0.0, 0.0, 0.0, 0.0, 0.0),
            ctrlrange=(-1.0, 1.0),
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )


def _add_own_pairs(spec: mujoco.MjSpec, body: Body, prefix: str) -> None:
    """Own parts that are neither joined nor welded together collide through explicit pairs,
    frictionless: they may not pass through each other, but a creature's friction against
    itself would only cost (three constraint rows a contact instead of one; PHYSICS.md)."""
    parts = body.parts
    weld = [_weld_root(body, i) for i in range(len(parts))]
    for i in range(len(parts)):
        for j in range(i + 1, len(parts)):
            if weld[i] == weld[j] or parts[j].parent == i or parts[i].parent == j:
                continue
            spec.add_pair(geomname1=part_name(prefix, i), geomname2=part_name(prefix, j), condim=1)


def _add_clipped_proxy(spec: mujoco.MjSpec, body: Body, i: int, bodies: list[mujoco.MjsBody], prefix: str) -> None:
    """Jointed part i and its parent do not collide; instead the smaller of the two, clipped
    halfway back from the attachment (a hidden proxy box), collides with the other: they may
    interpenetrate but not rotate through each other (paper §2)."""
    parts = body.parts
    part = parts[i]
    parent = parts[part.parent]
    spec.add_exclude(bodyname1=part_name(prefix, part.parent), bodyname2=part_name(prefix, i))
    half = 0.5 * np.asarray(part.size, float)
    if np.prod(part.size) <= np.prod(parent.size):
        owner, other = i, part.parent
        centre = np.array([0.5 * half[0], 0.0, 0.0])
        extent = half * np.array([0.5, 1.0, 1.0])
    else:
        owner, other = part.parent, i
        parent_half = 0.5 * np.asarray(parent.size, float)
        anchor = parent.rotation.T @ (part.position + part.rotation @ part.anchor - parent.position)
        axis, sign = _attachment_axis(parent.size, anchor)
        centre = np.zeros(3)
        centre[axis] = -0.5 * sign * parent_half[axis]
        extent = parent_half.copy()
        extent[axis] *= 0.5
    clip = f"{part_name(prefix, owner)}/clip{other}"
    bodies[owner].add_geom(
        name=clip,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=centre,
        size=extent,
        density=0.0,
        contype=0,
        conaffinity=0,
        group=3,  # hidden by default in viewers: it is not a part of its own
        rgba=(1.0, 1.0, 1.0, 0.2),
    )
    spec.add_pair(geomname1=clip, geomname2=part_name(prefix, other), condim=1)


@dataclass(frozen=True, eq=False)
class CreatureIndex:
    """Where one creature lives in a compiled model: ids, addresses and static properties."""

    prefix: str
    bodies: np.ndarray  # (n_parts,) int32 body id of each part
    geoms: np.ndarray  # (n_parts,) int32 box geom id of each part
    half_size: np.ndarray  # (n_parts, 3) box half-extents, metres
    mirrored: np.ndarray  # (n_parts,) bool
    angle_qpos: np.ndarray  # (n_parts, 3) int32 qpos address of each joint-angle slot, -1: none
    qpos: slice  # the creature's qpos (free joint first)
    dofs: slice  # the creature's qvel / dof range
    actuators: slice  # its actuators, in body order (= the brain's effector order)
    mass: float  # kg

    @property
    def n_parts(self) -> int:
        return len(self.bodies)

    @property
    def root(self) -> int:
        return int(self.bodies[0])


def index_creature(model: mujoco.MjModel, body: Body, prefix: str) -> CreatureIndex:
    """Look up a creature added by `add_creature` in the compiled `model`."""
    n = len(body.parts)
    bodies = np.array([model.body(part_name(prefix, i)).id for i in range(n)], dtype=np.int32)
    geoms = np.array([model.geom(part_name(prefix, i)).id for i in range(n)], dtype=np.int32)
    angle_qpos = np.full((n, 3), -1, dtype=np.int32)
    actuators = []
    for i, part in enumerate(body.parts):
        if part.parent < 0 or part.joint is JointType.RIGID:
            continue
        for k in range(part.dofs):
            name = dof_name(prefix, i, k)
            angle_qpos[i, k] = model.jnt_qposadr[model.joint(name).id]
            actuators.append(model.actuator(name).id)
    root_joint = model.joint(f"{prefix}/root").id
    q0 = int(model.jnt_qposadr[root_joint])
    v0 = int(model.jnt_dofadr[root_joint])
    ndof = 6 + body.dofs
    nq = 7 + body.dofs
    act = slice(actuators[0], actuators[-1] + 1) if actuators else slice(0, 0)
    assert actuators == list(range(act.start, act.stop)), "actuators must be contiguous"
    return CreatureIndex(
        prefix=prefix,
        bodies=bodies,
        geoms=geoms,
        half_size=np.array([0.5 * np.asarray(p.size, float) for p in body.parts]).reshape(n, 3),
        mirrored=np.array([p.mirrored for p in body.parts], dtype=bool),
        angle_qpos=angle_qpos,
        qpos=slice(q0, q0 + nq),
        dofs=slice(v0, v0 + ndof),
        actuators=act,
        mass=float(model.body_subtreemass[bodies[0]]),
    )


def _weld_root(body: Body, i: int) -> int:
    while body.parts[i].parent >= 0 and body.parts[i].joint is JointType.RIGID:
        i = body.parts[i].parent
    return i


def box_overlap(
    p1: np.ndarray, r1: np.ndarray, h1: np.ndarray, p2: np.ndarray, r2: np.ndarray, h2: np.ndarray
) -> float:
    """Penetration depth of two boxes (centre, rotation whose columns are the box axes,
    half-extents), m: the smallest overlap of their projections over the 15 separating-axis
    candidates; 0 when they are apart."""
    axes = [r1[:, i] for i in range(3)] + [r2[:, i] for i in range(3)]
    axes += [np.cross(r1[:, i], r2[:, j]) for i in range(3) for j in range(3)]
    d = p2 - p1
    depth = np.inf
    for a in axes:
        norm = np.linalg.norm(a)
        if norm < 1e-9:
            continue
        a = a / norm
        reach = np.abs(r1.T @ a) @ h1 + np.abs(r2.T @ a) @ h2
        depth = min(depth, reach - abs(d @ a))
        if depth <= 0:
            return 0.0
    return float(depth)


def welded_overlap(body: Body) -> float:
    """Deepest overlap of two non-adjacent parts welded together by rigid joints, m.

    MuJoCo never collides parts of one weld group, so the viability check tests these pairs
    geometrically (their relative pose never changes).
    """
    parts = body.parts
    groups: dict[int, list[int]] = {}
    for i in range(len(parts)):
        groups.setdefault(_weld_root(body, i), []).append(i)
    depth = 0.0
    for members in groups.values():
        for x, i in enumerate(members):
            for j in members[x + 1 :]:
                if parts[j].parent == i or parts[i].parent == j:
                    continue
                a, b = parts[i], parts[j]
                depth = max(depth, box_overlap(a.position, a.rotation, 0.5 * a.size, b.position, b.rotation, 0.5 * b.size))
    return depth
