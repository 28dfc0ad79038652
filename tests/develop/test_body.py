"""Growing the parts tree: recursion, terminal-only ends, geometry, reflection, the part bound."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bestiary.develop.body import FACE_FRAMES, MIRROR, grow
from bestiary.genome import bounds
from bestiary.genome.model import FACES, Connection, Genome, JointType, Node

BOX = (0.4, 0.2, 0.1)


def node(*connections: Connection, limit: int = 1, dims=BOX, joint=JointType.RIGID) -> Node:
    limits = (0.5,) * joint.dofs
    return Node(dimensions=dims, joint=joint, limits=limits, recursive_limit=limit,
                connections=connections)


def face(name: str) -> int:
    return FACES.index(name)


def node_sequence(genome: Genome) -> list[int]:
    return [p.node for p in grow(genome).parts]


def world_anchor(part) -> np.ndarray:
    return part.position + part.rotation @ part.anchor


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: rotation by `angle` about the unit `axis` (right-handed)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


# ---------------------------------------------------------------- recursion


@pytest.mark.parametrize("k", range(1, 7))
def test_self_loop_with_limit_k_gives_a_chain_of_k_parts(k):
    body = grow(Genome(nodes=(node(Connection(child=0), limit=k),)))
    assert len(body.parts) == k
    assert [p.parent for p in body.parts] == list(range(-1, k - 1))
    assert [p.depth for p in body.parts] == list(range(k))
    assert not body.over_limit


@pytest.mark.parametrize(
    ("limit_a", "limit_b", "expected"),
    [
        (1, 1, [0, 1]),  # A B, then A already once on the path
        (2, 3, [0, 1, 0, 1]),  # A B A B, then A has reached 2
        (3, 1, [0, 1, 0]),  # A B A, then B has reached 1
        (3, 3, [0, 1, 0, 1, 0, 1]),
    ],
)
def test_two_cycle_unrolls_until_either_limit_is_reached(limit_a, limit_b, expected):
    genome = Genome(nodes=(node(Connection(child=1), limit=limit_a),
                           node(Connection(child=0), limit=limit_b)))
    body = grow(genome)
    assert [p.node for p in body.parts] == expected
    assert [p.parent for p in body.parts] == list(range(-1, len(expected) - 1))


def test_recursive_limit_counts_along_the_path_not_in_total():
    # A body with two self-looping legs: each leg chain gets its own budget of 3.
    leg = node(Connection(child=1), limit=3)
    genome = Genome(nodes=(node(Connection(child=1), Connection(child=1, face=face("-x"))), leg))
    assert node_sequence(genome) == [0, 1, 1, 1, 1, 1, 1]


def test_terminal_only_connection_applies_only_at_the_end_of_the_chain():
    segment = node(Connection(child=0), Connection(child=1, terminal_only=True), limit=4)
    hand = node(dims=(0.1, 0.1, 0.1))
    body = grow(Genome(nodes=(segment, hand)))
    assert [p.node for p in body.parts] == [0, 0, 0, 0, 1]
    hand_part = body.parts[4]
    assert hand_part.parent == 3 and hand_part.connection == 1
    assert body.parts[3].depth == 3  # the fourth segment, the chain's last


def test_terminal_only_in_a_two_cycle_follows_its_own_nodes_count():
    # A -> B -> A ..., B carries a terminal-only tail; B reaches its limit 2 at its second part.
    a = node(Connection(child=1), limit=3)
    b = node(Connection(child=0), Connection(child=2, terminal_only=True), limit=2)
    tail = node()
    assert node_sequence(Genome(nodes=(a, b, tail))) == [0, 1, 0, 1, 0, 2]


def test_terminal_only_applies_on_a_node_that_never_recurs_only_if_its_limit_is_one():
    hand = node()
    once = Genome(nodes=(node(Connection(child=1, terminal_only=True), limit=1), hand))
    twice = Genome(nodes=(node(Connection(child=1, terminal_only=True), limit=2), hand))
    assert node_sequence(once) == [0, 1]
    assert node_sequence(twice) == [0]  # the root occurs once on its path, below its limit 2


def test_terminal_only_connection_still_obeys_the_childs_limit():
    # The tail is the segment itself: at the chain's end it has no budget left.
    segment = node(Connection(child=0, terminal_only=True), limit=3)
    assert node_sequence(Genome(nodes=(segment,))) == [0]


# ---------------------------------------------------------------- order


def test_parts_grow_depth_first_in_connection_order():
    root = node(Connection(child=1, face=face("+y")), Connection(child=2, face=face("+z")),
                Connection(child=1, face=face("-y")))
    limb = node(Connection(child=2), Connection(child=2, face=face("-z")))
    tip = node()
    body = grow(Genome(nodes=(root, limb, tip)))
    assert [(p.node, p.parent, p.connection) for p in body.parts] == [
        (0, -1, -1),
        (1, 0, 0), (2, 1, 0), (2, 1, 1),
        (2, 0, 1),
        (1, 0, 2), (2, 5, 0), (2, 5, 1),
    ]
    for i, part in enumerate(body.parts[1:], start=1):
        assert part.parent < i
        assert part.depth == body.parts[part.parent].depth + 1


def test_root_is_at_the_origin_unrotated_and_without_a_joint():
    root = node(Connection(child=0), limit=2, joint=JointType.SPHERICAL)
    body = grow(Genome(nodes=(root,)))
    first, second = body.parts
    assert np.array_equal(first.position, np.zeros(3))
    assert np.array_equal(first.rotation, np.eye(3))
    assert first.joint is JointType.RIGID and first.dofs == 0
    assert first.joint_axes.shape == (0, 3) and first.limits == ()
    assert second.joint is JointType.SPHERICAL and second.dofs == 3
    assert body.dofs == 3


# ---------------------------------------------------------------- geometry


def random_connection(rng: np.random.Generator, child: int, **kw) -> Connection:
    return Connection(
        child=child,
        face=int(rng.integers(len(FACES))),
        position=tuple(rng.uniform(-1, 1, 2)),
        orientation=tuple(rng.uniform(-math.pi, math.pi, 3)),
        scale=float(rng.uniform(0.5, 1.5)),
        **kw,
    )


def random_tree_genome(seed: int) -> Genome:
    rng = np.random.default_rng(seed)
    nodes = []
    for _ in range(4):
        connections = tuple(random_connection(rng, int(rng.integers(4)),
                                              reflection=bool(rng.integers(2)))
                            for _ in range(2))
        nodes.append(node(*connections, limit=2, dims=tuple(rng.uniform(0.1, 0.6, 3))))
    return Genome(nodes=tuple(nodes))


@pytest.mark.parametrize("seed", range(5))
def test_joint_anchor_lies_on_the_parents_face(seed):
    genome = random_tree_genome(seed)
    body = grow(genome)
    assert len(body.parts) > 5
    for part in body.parts[1:]:
        parent = body.parts[part.parent]
        c = genome.nodes[parent.node].connections[part.connection]
        local = parent.rotation.T @ (world_anchor(part) - parent.position)
        half = 0.5 * parent.size
        assert np.all(np.abs(local) <= half + 1e-9)
        # The point is on the connection's face; a mirrored part is placed on the mirror face.
        normal = FACE_FRAMES[c.face][:, 0]
        if part.mirrored:
            normal = MIRROR @ normal
        axis = int(np.argmax(np.abs(normal)))
        assert local[axis] == pytest.approx(normal[axis] * half[axis])


def test_face_position_moves_along_the_documented_tangents():
    for f, name in enumerate(FACES):
        for u, v in [(0.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.5, 0.25)]:
            root = node(Connection(child=1, face=f, position=(u, v)))
            body = grow(Genome(nodes=(root, node(dims=(0.2, 0.2, 0.2)))))
            n, tu, tv = FACE_FRAMES[f].T
            expected = 0.5 * np.array(BOX) * (n + u * tu + v * tv)
            np.testing.assert_allclose(world_anchor(body.parts[1]), expected, atol=1e-12)
            # Unrotated child: its x along the outward normal, y along t_u, z along t_v.
            np.testing.assert_allclose(body.parts[1].rotation, FACE_FRAMES[f], atol=1e-12)
            sign = 1.0 if name[0] == "+" else -1.0
            assert n[{"x": 0, "y": 1, "z": 2}[name[1]]] == sign


def test_face_tangent_convention():
    # Side faces keep z up (t_v = +z); the top and bottom faces keep t_u = +y.
    for name in ("+x", "-x", "+y", "-y"):
        np.testing.assert_array_equal(FACE_FRAMES[face(name)][:, 2], [0, 0, 1])
    for name in ("+z", "-z"):
        np.testing.assert_array_equal(FACE_FRAMES[face(name)][:, 1], [0, 1, 0])
    # So mirroring through y = 0 maps each face's frame onto its mirror face's frame.
    mirror_face = {"+y": "-y", "-y": "+y"}
    for name in FACES:
        np.testing.assert_array_equal(MIRROR @ FACE_FRAMES[face(name)] @ MIRROR,
                                      FACE_FRAMES[face(mirror_face.get(name, name))])


def test_face_frames_are_proper_rotations():
    for frame in FACE_FRAMES:
        np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(frame) == pytest.approx(1.0)


def test_orientation_is_roll_then_pitch_then_yaw_intrinsic():
    roll, pitch, yaw = 0.3, -0.7, 1.1
    root = node(Connection(child=1, orientation=(roll, pitch, yaw)))
    child = grow(Genome(nodes=(root, node()))).parts[1]
    x, y, z = np.eye(3)
    expected = rotation_about(x, roll) @ rotation_about(y, pitch) @ rotation_about(z, yaw)
    np.testing.assert_allclose(child.rotation, expected, atol=1e-12)
    # The child hangs off the +x face centre along its own x axis.
    np.testing.assert_allclose(child.position, [0.2, 0, 0] + expected[:, 0] * 0.2, atol=1e-12)


def test_scale_accumulates_down_the_tree():
    chain = node(Connection(child=0, scale=0.8), limit=5)
    body = grow(Genome(nodes=(chain,)))
    for part in body.parts:
        np.testing.assert_allclose(part.size, np.array(BOX) * 0.8**part.depth)


def test_size_is_clamped_but_the_accumulated_scale_is_not():
    tiny = (0.05, 0.05, 0.05)
    a = node(Connection(child=1, scale=0.2), dims=tiny)
    b = node(Connection(child=2, scale=5.0), dims=(0.06, 0.05, 0.02))
    c = node(Connection(child=3, scale=5.0), dims=tiny)
    d = node(dims=(1.0, 1.0, 1.0))
    sizes = [p.size for p in grow(Genome(nodes=(a, b, c, d))).parts]
    np.testing.assert_allclose(sizes[1], [0.012, 0.01, bounds.PART_SIZE.low])  # 0.004 clamped to 0.01
    np.testing.assert_allclose(sizes[2], tiny)  # scale 0.2 * 5 = 1
    np.testing.assert_allclose(sizes[3], [bounds.PART_SIZE.high] * 3)  # 5 m clamped to 2 m


def test_a_part_smaller_than_the_smallest_size_in_every_edge_is_not_grown_nor_its_subtree():
    # A chain halving from 0.4 m: 0.4, 0.2, ..., 0.0125 m on its longest edge; the next (6.25 mm)
    # is under PART_SIZE.low (1 cm) in every edge, so the chain ends there (its limit is 10).
    chain = node(Connection(child=0, scale=0.5), limit=10)
    longest = [float(max(p.size)) for p in grow(Genome(nodes=(chain,))).parts]
    np.testing.assert_allclose(longest, [0.4 * 0.5**k for k in range(6)])
    # A 5 mm part is not grown, and neither is the 0.5 m part (scale 5 of its 0.1) hanging from it.
    root = node(Connection(child=1, scale=0.1), Connection(child=2, scale=0.5))
    tiny = node(Connection(child=2, scale=5.0), dims=(0.05, 0.05, 0.05))
    big = node(dims=(1.0, 1.0, 1.0))
    assert node_sequence(Genome(nodes=(root, tiny, big))) == [0, 2]  # only the root's own 0.5 m child
    # One edge under the smallest size but not all: grown, that edge clamped (a thin plate).
    plate = node(Connection(child=1, scale=0.5), dims=(0.4, 0.4, 0.05))
    thin = node(dims=(0.1, 0.1, 0.01))
    sizes = [p.size for p in grow(Genome(nodes=(plate, thin))).parts]
    np.testing.assert_allclose(sizes[1], [0.05, 0.05, bounds.PART_SIZE.low])


@pytest.mark.parametrize("seed", range(5))
def test_rotations_are_proper(seed):
    for part in grow(random_tree_genome(seed)).parts:
        np.testing.assert_allclose(part.rotation @ part.rotation.T, np.eye(3), atol=1e-9)
        assert np.linalg.det(part.rotation) == pytest.approx(1.0)


# ---------------------------------------------------------------- reflection


def subtree(body, top: int) -> list[int]:
    """Indices of the parts under `top` (itself included), in body order."""
    inside = {top}
    for i in range(top + 1, len(body.parts)):
        if body.parts[i].parent in inside:
            inside.add(i)
    return sorted(inside)


def legs_genome(inner_reflection: bool) -> Genome:
    """A body with two legs identical but for reflection; each leg has two bent sub-limbs."""
    leg_to_root = Connection(child=1, face=face("+y"), position=(0.5, 0.3),
                             orientation=(0.4, -0.3, 0.6), scale=0.9)
    mirrored = Connection(**{**leg_to_root.__dict__, "reflection": True})
    body = node(leg_to_root, mirrored, dims=(0.5, 0.3, 0.15))
    leg = node(Connection(child=2, face=face("+x"), position=(0.2, -0.4), orientation=(0.2, 0.5, -0.8)),
               Connection(child=2, face=face("+z"), position=(-0.6, 0.1), orientation=(-1.0, 0.3, 0.2),
                          reflection=inner_reflection),
               dims=(0.3, 0.08, 0.06), joint=JointType.UNIVERSAL)
    foot = node(dims=(0.12, 0.1, 0.04), joint=JointType.SPHERICAL)
    return Genome(nodes=(body, leg, foot))


@pytest.mark.parametrize("inner_reflection", [False, True])
def test_reflected_subtree_is_the_mirror_image_through_the_roots_y_plane(inner_reflection):
    body = grow(legs_genome(inner_reflection))
    right_top = next(i for i, p in enumerate(body.parts) if p.parent == 0 and p.connection == 1)
    left, right = subtree(body, 1), subtree(body, right_top)
    assert len(left) == len(right) == 3
    for i, j in zip(left, right):
        a, b = body.parts[i], body.parts[j]
        assert a.node == b.node
        np.testing.assert_allclose(b.size, a.size)
        np.testing.assert_allclose(b.position, MIRROR @ a.position, atol=1e-12)
        np.testing.assert_allclose(b.rotation, MIRROR @ a.rotation @ MIRROR, atol=1e-12)
        np.testing.assert_allclose(world_anchor(b), MIRROR @ world_anchor(a), atol=1e-12)
        assert b.mirrored != a.mirrored
    # Parity: a reflection inside a reflected subtree un-mirrors.
    assert [body.parts[i].mirrored for i in right] == [True, True, not inner_reflection]
    # The reflected leg lands on the -y face.
    assert world_anchor(body.parts[right[0]])[1] == pytest.approx(-0.15)


def test_mirrored_joint_axes_give_mirror_image_motion():
    body = grow(legs_genome(inner_reflection=True))
    pairs = [(1, 4), (2, 5), (3, 6)]
    assert all(body.parts[j].node == body.parts[i].node for i, j in pairs)
    for i, j in pairs:
        a, b = body.parts[i], body.parts[j]
        assert a.dofs > 0
        for k in range(a.dofs):
            wa, wb = a.rotation @ a.joint_axes[k], b.rotation @ b.joint_axes[k]
            assert np.linalg.norm(wb) == pytest.approx(1.0)
            for angle in (0.4, -1.2):
                # Rotate both parts by the same joint angle about their anchors.
                ra, rb = rotation_about(wa, angle) @ a.rotation, rotation_about(wb, angle) @ b.rotation
                pa = world_anchor(a) + rotation_about(wa, angle) @ (a.position - world_anchor(a))
                pb = world_anchor(b) + rotation_about(wb, angle) @ (b.position - world_anchor(b))
                np.testing.assert_allclose(rb, MIRROR @ ra @ MIRROR, atol=1e-12)
                np.testing.assert_allclose(pb, MIRROR @ pa, atol=1e-12)


def test_unmirrored_parts_keep_the_model_axes():
    body = grow(legs_genome(inner_reflection=False))
    np.testing.assert_array_equal(body.parts[1].joint_axes, [[0, 1, 0], [0, 0, 1]])
    np.testing.assert_array_equal(body.parts[4].joint_axes, [[0, 1, 0], [0, 0, -1]])  # -M a
    np.testing.assert_array_equal(body.parts[3].joint_axes, np.eye(3))


# ---------------------------------------------------------------- part bound


def bushy_genome() -> Genome:
    """Three self-connections with limit 6: 1 + 3 + ... + 3^5 = 364 parts."""
    faces = (face("+x"), face("+y"), face("-y"))
    return Genome(nodes=(node(*(Connection(child=0, face=f, scale=0.5) for f in faces), limit=6),))


def test_part_bound_stops_development_and_sets_over_limit():
    body = grow(bushy_genome())
    assert body.over_limit
    assert len(body.parts) == bounds.MAX_PARTS
    assert [p.parent for p in body.parts[:4]] == [-1, 0, 1, 2]  # still depth-first


def test_part_bound_is_inclusive():
    assert not grow(bushy_genome(), max_parts=364).over_limit
    assert len(grow(bushy_genome(), max_parts=364).parts) == 364
    assert grow(bushy_genome(), max_parts=363).over_limit


# ---------------------------------------------------------------- bad input


def test_inconsistent_limits_are_rejected_naming_the_field():
    bad = Node(dimensions=BOX, joint=JointType.UNIVERSAL, limits=(0.5,))
    with pytest.raises(ValueError, match=r"nodes\[0\]\.limits"):
        grow(Genome(nodes=(bad,)))


def test_dangling_child_is_rejected_naming_the_field():
    with pytest.raises(ValueError, match=r"nodes\[0\]\.connections\[0\]\.child: 3"):
        grow(Genome(nodes=(node(Connection(child=3)),)))
