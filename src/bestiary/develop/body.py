"""Grow a genome's morphology graph into a tree of box parts (paper §4).

Development starts at the root node (nodes[0]) and follows connections depth-first: parents
precede their children and a part's children come in its node's connection order, so the parts
tuple is both the development order and a valid build order.

Recursion. Along the path from the root to the part being grown, count how many parts each
node has generated. A connection to node n is followed only if n occurs fewer than
n.recursive_limit times on that path (the parent included). Self-loops and cycles thus unroll
into chains: a node with a self-loop and recursive limit k yields a chain of exactly k parts.

Terminal-only connections. A part whose node occurs exactly recursive_limit times on its path
(itself included) is at the end of its chain; only such a part applies its node's terminal-only
connections (a node that never recurs is always at its end). Other connections are followed
everywhere, subject to the recursive limit of their child.

Geometry (creature frame, metres; a part's frame has its origin at the box centre):
- The root sits at the origin with the identity rotation.
- Size: node.dimensions times the product of the connection scales along the path (the
  accumulated scale stays unclamped), each edge clamped to bounds.PART_SIZE. A part whose
  every edge would be under PART_SIZE.low is not grown, nor anything below it: a chain that
  shrinks ends there. (Clamped up instead, such parts went on as centimetre cubes, each with a
  full joint and motor; in full runs they became half of all parts, most of the degrees of
  freedom and most of the cost: benchmarks/PHYSICS.md, "Centimetre parts".)
- Attachment: face f has outward normal n and tangent axes (t_u, t_v) listed in FACE_FRAMES;
  the point is half_size * (n + u t_u + v t_v) in the parent's frame, (u, v) =
  connection.position, so it lies on the parent's surface.
- Child rotation relative to the parent: FACE_FRAMES[f] (columns n, t_u, t_v: the child's x
  goes along the normal, its y along t_u, its z along t_v), then the connection's orientation:
  roll about x, pitch about y, yaw about z, intrinsic, applied in that order.
- The child's -x face centre (its joint anchor) sits on the attachment point.

Reflection. With M = diag(1, -1, 1), a reflected connection mirrors its child's subtree through
the parent's y = 0 plane. A part's parity (`mirrored`) is its parent's parity XOR the
connection's reflection flag. A mirrored part's placement relative to its parent is conjugated
by M (attachment point M a, relative rotation M R M, which stays proper); since a box is
symmetric under M this reproduces the mirror image of the whole subtree, and a reflection
inside a mirrored subtree un-mirrors. A mirrored part's joint axes are -M a instead of a, so
equal joint angles (and equal torques) give mirror-image motion.
"""

from __future__ import annotations

import numpy as np

from bestiary.develop.phenotype import Body, PartInstance
from bestiary.genome import bounds
from bestiary.genome.model import DOF_AXES, FACES, Connection, Genome, JointType, Node

_AXIS = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}

# Per face (in FACES order), the rotation whose columns are (normal, t_u, t_v). Side faces turn
# about z (t_v = +z), the top and bottom faces about y (t_u = +y).
FACE_FRAMES: tuple[np.ndarray, ...] = tuple(
    np.array(columns, dtype=float).T
    for columns in (
        ((1, 0, 0), (0, 1, 0), (0, 0, 1)),  # +x: identity
        ((-1, 0, 0), (0, -1, 0), (0, 0, 1)),  # -x: half turn about z
        ((0, 1, 0), (-1, 0, 0), (0, 0, 1)),  # +y: quarter turn about z
        ((0, -1, 0), (1, 0, 0), (0, 0, 1)),  # -y: quarter turn about -z
        ((0, 0, 1), (0, 1, 0), (-1, 0, 0)),  # +z: quarter turn about -y
        ((0, 0, -1), (0, 1, 0), (1, 0, 0)),  # -z: quarter turn about y
    )
)
assert len(FACE_FRAMES) == len(FACES)

MIRROR = np.diag([1.0, -1.0, 1.0])
_NO_AXES = np.zeros((0, 3))


def orientation_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Intrinsic rotation: roll about x, then pitch about the new y, then yaw about the new z."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rx @ ry @ rz


def attachment_point(connection: Connection, parent_size: np.ndarray) -> np.ndarray:
    """Where `connection` attaches on the parent's surface, in the parent's frame, metres."""
    frame = FACE_FRAMES[connection.face]
    u, v = connection.position
    return 0.5 * parent_size * (frame[:, 0] + u * frame[:, 1] + v * frame[:, 2])


def joint_axes(joint: JointType, mirrored: bool) -> np.ndarray:
    """The (dofs, 3) unit DOF axes in the part's frame; a mirrored part's axis a becomes -M a."""
    if joint.dofs == 0:
        return _NO_AXES.copy()
    axes = np.array([_AXIS[name] for name in DOF_AXES[joint]])
    return -axes @ MIRROR if mirrored else axes


def _size(node: Node, scale: float) -> np.ndarray:
    size = np.asarray(node.dimensions, dtype=float) * scale
    return np.clip(size, bounds.PART_SIZE.low, bounds.PART_SIZE.high)


def _too_small(node: Node, scale: float) -> bool:
    """Whether every edge of the node's part at this accumulated scale is under the smallest
    part size: such a part is not grown, nor anything below it."""
    return max(node.dimensions) * scale < bounds.PART_SIZE.low


def _check(genome: Genome) -> None:
    """Reject structure that would otherwise develop silently wrong."""
    if not genome.nodes:
        raise ValueError("nodes: a genome needs at least one node (the root)")
    for i, node in enumerate(genome.nodes):
        if len(node.limits) != node.joint.dofs:
            raise ValueError(
                f"nodes[{i}].limits: {len(node.limits)} values, joint {node.joint.value!r} "
                f"has {node.joint.dofs} DOFs"
            )
        for j, c in enumerate(node.connections):
            if not 0 <= c.child < len(genome.nodes):
                raise ValueError(
                    f"nodes[{i}].connections[{j}].child: {c.child} is outside "
                    f"[0, {len(genome.nodes) - 1}]"
                )
            if not 0 <= c.face < len(FACES):
                raise ValueError(
                    f"nodes[{i}].connections[{j}].face: {c.face} is outside [0, {len(FACES) - 1}]"
                )


class _PartBound(Exception):
    """Raised inside growth when one more part would exceed max_parts."""


def grow(genome: Genome, max_parts: int = bounds.MAX_PARTS) -> Body:
    """Develop the genome's parts tree (rules in the module docstring).

    Growth stops at the first part that would exceed `max_parts`; the parts grown so far are
    returned with over_limit=True (such a creature is not viable).
    """
    _check(genome)
    nodes = genome.nodes
    parts: list[PartInstance] = []
    on_path = [0] * len(nodes)  # parts each node has generated along the current root path

    def add(part: PartInstance) -> int:
        if len(parts) >= max_parts:
            raise _PartBound
        parts.append(part)
        return len(parts) - 1

    def expand(index: int, scale: float) -> None:
        part = parts[index]
        node = nodes[part.node]
        at_end = on_path[part.node] == node.recursive_limit
        for c_index, c in enumerate(node.connections):
            child = nodes[c.child]
            if c.terminal_only and not at_end:
                continue
            if on_path[c.child] >= child.recursive_limit:
                continue
            mirrored = part.mirrored != c.reflection
            attach = attachment_point(c, part.size)
            relative = FACE_FRAMES[c.face] @ orientation_matrix(*c.orientation)
            if mirrored:
                attach = MIRROR @ attach
                relative = MIRROR @ relative @ MIRROR
            child_scale = scale * c.scale
            if _too_small(child, child_scale):
                continue
            size = _size(child, child_scale)
            rotation = part.rotation @ relative
            anchor = part.position + part.rotation @ attach
            child_index = add(
                PartInstance(
                    node=c.child,
                    parent=index,
                    connection=c_index,
                    depth=part.depth + 1,
                    size=size,
                    position=anchor + rotation[:, 0] * (0.5 * size[0]),
                    rotation=rotation,
                    mirrored=mirrored,
                    joint=child.joint,
                    joint_axes=joint_axes(child.joint, mirrored),
                    limits=tuple(child.limits),
                )
            )
            on_path[c.child] += 1
            expand(child_index, child_scale)
            on_path[c.child] -= 1

    root = PartInstance(
        node=0,
        parent=-1,
        connection=-1,
        depth=0,
        size=_size(nodes[0], 1.0),
        position=np.zeros(3),
        rotation=np.eye(3),
        mirrored=False,
        joint=JointType.RIGID,
        joint_axes=_NO_AXES.copy(),
        limits=(),
    )
    over_limit = False
    try:
        add(root)
        on_path[0] = 1
        expand(0, 1.0)
    except _PartBound:
        over_limit = True
    return Body(parts=tuple(parts), over_limit=over_limit)
