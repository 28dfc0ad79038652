"""Raw access to MuJoCo from compiled code: mjData's memory as numpy views, and the step's stages.

The compiled loop (world.loop) runs without Python between steps, so it reads and writes mjData
through views of its memory and calls MuJoCo's C step functions itself:

- `buffer_view`: one flat float64 view of mjData's buffer (qpos, xpos, cvel, ...; mjData keeps
  its fixed-size arrays in one allocation), and each array's offset in it;
- `contact_views`: the contacts, through a view of mjData's arena, where MuJoCo always keeps
  them (d->contact = d->arena); the arena also holds the constraints of the step (efc_*), after
  the contacts, at addresses that change every step;
- `struct_views`: ncon, the warning counters and the efc_force pointer, through views of the
  mjData struct, located from the bindings' own arrays and verified by test writes (ncon) and
  by comparison with the bindings' arrays (efc_force: `efc_force_offset`);
- `FUNCTIONS`: the addresses of the MuJoCo functions the loop calls (the stages of a step, and
  mj_mulM, M v, for world.drift), from the library the bindings loaded, which compiled code
  calls through `call2` and `call4`. Addresses, not ctypes handles: numba types a ctypes
  argument in Python on every call (half a millisecond a call), an integer array in C.

This is why `mujoco` is pinned to one minor version (4.1, pyproject.toml): the struct layout is checked at
start-up (a `Ticker` refuses a layout it cannot verify), and moving the pin needs the tests of
tests/world to pass. `point_velocity` and `warned` are the compiled readers of mjData's cvel
and warning counters. `quiet_mujoco` routes MuJoCo's warning printer to nowhere: warnings are
read from the counters and become disqualification reasons.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os
from collections.abc import Sequence

import mujoco
import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic


@numba.njit(nogil=True, inline="always")
def point_velocity(buf, v, rx, ry, rz):
    """World velocity of the point at (rx, ry, rz) from its tree's centre of mass, moving with
    the body whose cvel (angular, then linear velocity at that centre) is buf[v:v+6]."""
    wx, wy, wz = buf[v], buf[v + 1], buf[v + 2]
    return buf[v + 3] + wy * rz - wz * ry, buf[v + 4] + wz * rx - wx * rz, buf[v + 5] + wx * ry - wy * rx


@numba.njit(nogil=True, inline="always")
def warned(warn):
    """Whether any of MuJoCo's warning counters (the view of `struct_views`) is non-zero."""
    for k in range(1, warn.shape[0], 2):  # noqa: SIM110 (numba compiles no any() of a generator); (lastinfo, number) pairs
        if warn[k] != 0:
            return True
    return False


# The MuJoCo functions of FUNCTIONS, in order (their slots in it)
FUNCTION_NAMES = ("mj_checkPos", "mj_checkVel", "mj_fwdPosition", "mj_comVel", "mj_fwdVelocity", "mj_step2", "mj_mulM")
FN_CHECKPOS, FN_CHECKVEL, FN_FWDPOSITION, FN_COMVEL, FN_FWDVELOCITY, FN_STEP2, FN_MULM = range(len(FUNCTION_NAMES))


def _load_functions() -> np.ndarray | None:
    """The addresses of FUNCTION_NAMES in the MuJoCo library the bindings use, or None."""
    folder = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        for path in sorted(glob.glob(os.path.join(folder, pattern))):
            try:
                lib = ctypes.CDLL(path)
            except OSError:
                continue
            addresses = [ctypes.cast(getattr(lib, name), ctypes.c_void_p).value for name in FUNCTION_NAMES]
            return np.array(addresses, dtype=np.int64)
    return None


FUNCTIONS = _load_functions()


@intrinsic
def call2(typingctx, fn, a, b):
    """Call the C function at address `fn` with two pointer arguments (addresses)."""
    if not all(isinstance(t, types.Integer) for t in (fn, a, b)):
        return None

    def codegen(context, builder, signature, args):
        return _call(context, builder, args)

    return types.void(fn, a, b), codegen


@intrinsic
def call4(typingctx, fn, a, b, c, d):
    """Call the C function at address `fn` with four pointer arguments (addresses)."""
    if not all(isinstance(t, types.Integer) for t in (fn, a, b, c, d)):
        return None

    def codegen(context, builder, signature, args):
        return _call(context, builder, args)

    return types.void(fn, a, b, c, d), codegen


def _call(context, builder, args):
    """LLVM: call args[0] as void f(void*, ...) with the remaining arguments as pointers."""
    pointer = ir.IntType(8).as_pointer()
    function = ir.FunctionType(ir.VoidType(), [pointer] * (len(args) - 1))
    target = builder.inttoptr(args[0], function.as_pointer())
    builder.call(target, [builder.inttoptr(a, pointer) for a in args[1:]])
    return context.get_dummy_value()


def quiet_mujoco() -> None:
    """Route MuJoCo's warning printer (stdout and MUJOCO_LOG.TXT in the working directory) to
    nowhere, unless the user installed one: warnings are read from mjData's counters and
    become disqualification reasons."""
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_ignore)


def _ignore(message: str) -> None:
    return None


def address(array: np.ndarray) -> int:
    """The memory address of an array's first element."""
    return array.__array_interface__["data"][0]


def _flat_view(at: int, nbytes: int, dtype: type) -> np.ndarray:
    raw = (ctypes.c_char * nbytes).from_address(at)
    return np.frombuffer(raw, dtype=dtype)  # type: ignore[call-overload]  # a ctypes array is a buffer


def buffer_view(data: mujoco.MjData, names: Sequence[str]) -> tuple[np.ndarray, dict[str, int]]:
    """One float64 array over mjData's buffer spanning `names`, and each array's offset in it.

    mjData keeps all its fixed-size arrays in one allocation for its lifetime; keep `data`
    alive as long as the view.
    """
    arrays = {n: getattr(data, n) for n in names}
    base = min(address(a) for a in arrays.values())
    end = max(address(a) + a.nbytes for a in arrays.values())
    view = _flat_view(base, end - base, np.float64)
    offsets = {}
    for n, a in arrays.items():
        delta = address(a) - base
        if delta % 8 or a.dtype != np.float64:
            raise RuntimeError(f"mjData.{n} is not an aligned float64 array")
        offsets[n] = delta // 8
    return view, offsets


def contact_views(data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """float64 and int32 views of mjData's contact array at full arena capacity.

    MuJoCo places the contacts at the start of the arena (d->contact = d->arena after every
    mj_clearEfc), so the address is fixed for the data's lifetime; only the first `data.ncon`
    rows are meaningful. Returns (floats (cap, stride/8), ints (cap, stride/4), columns): the
    int view's columns of geom (2), exclude, dim and efc_address, the float view's of frame (9).
    The float view's first element is the arena's first byte: an arena address `a` (efc_force's)
    is element (a - address(floats)) // 8 of `floats.ravel()` while it lies in the view.
    """
    restore = data.ncon == 0
    if restore:
        data.ncon = 1  # to see the arena's address through the bindings; nothing is read
    try:
        c = data.contact
        base = address(c.dist)
        stride = c.dist.strides[0]
        columns = {
            "frame": (address(c.frame) - base) // 8,
            "geom": (address(c.geom) - base) // 4,
            "exclude": (address(c.exclude) - base) // 4,
            "dim": (address(c.dim) - base) // 4,
            "efc_address": (address(c.efc_address) - base) // 4,
        }
    finally:
        if restore:
            data.ncon = 0
    capacity = max(1, data.narena // stride)
    raw_f = _flat_view(base, capacity * stride, np.float64).reshape(capacity, stride // 8)
    raw_i = _flat_view(base, capacity * stride, np.int32).reshape(capacity, stride // 4)
    return raw_f, raw_i, columns


def struct_views(data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """int32 views of mjData.ncon (1,) and of the warning counters ((lastinfo, number) pairs),
    and an int64 view (1,) of mjData.efc_force, the pointer (where in the arena the step's
    constraint forces are: they move every step with the contacts before them).

    mjData declares `int ncon` right after its timer statistics; the address is derived from
    the bindings' view of those and verified by writing through the bindings and reading
    back. efc_force is located by `efc_force_offset` and checked on `data` (its signature in the
    field after the next, and, with constraints, the address of the bindings' data.efc_force).
    None if a check fails.
    """
    warn = data.warning
    warn_view = _flat_view(address(warn.lastinfo), 8 * len(warn.number), np.int32)
    timer = data.timer
    after_timer = address(timer.duration) + timer.duration.strides[0] * len(timer.duration)
    ncon_view = _flat_view(after_timer, 4, np.int32)
    saved = data.ncon
    try:
        for probe in (123457, 7654321, saved):
            data.ncon = probe
            if int(ncon_view[0]) != probe:
                return None
    finally:
        data.ncon = saved
    probe_warn = warn_view.copy()
    if not np.array_equal(probe_warn[1::2], warn.number) or not np.array_equal(probe_warn[0::2], warn.lastinfo):
        return None
    offset = efc_force_offset()
    if offset is None:
        return None
    efc_view = _flat_view(data._address + offset, 8, np.int64)
    signature = _flat_view(data._address + offset + 16, 8, np.uint64)
    if int(signature[0]) != int(data.signature) or data.nefc > 0 and int(efc_view[0]) != address(data.efc_force):
        return None
    return ncon_view, warn_view, efc_view


_PROBE = """<mujoco><worldbody><geom type="plane" size="5 5 .1"/>
<body pos="0 0 .099"><freejoint/><geom type="box" size=".1 .1 .1"/></body>
<body pos="1 0 .099"><freejoint/><geom type="box" size=".1 .1 .1"/></body></worldbody></mujoco>"""


@functools.cache
def efc_force_offset() -> int | None:
    """The offset in bytes of mjData's `efc_force` pointer from the struct's start, or None.

    mjData's pointers (and last, the uint64 `signature`) follow its info header, which ends with
    `energy[2]`: buffer, arena, qpos, ..., efc_force, ifrc_constraint, signature. Where efc_force
    is among them comes from the bindings' own description of the struct (mujoco.introspect),
    and is verified on a probe world, two boxes resting on a plane (two islands, so efc_force and
    its island-sorted copy iefc_force are distinct arrays), in two states with different
    contacts, so at two addresses: the field must hold the bindings' data.efc_force, an arena
    address 8-byte aligned from the arena's start, the second pointer the arena's (the
    contacts' address), the third qpos, and the field two after it the signature. Located once
    per process.
    """
    from mujoco.introspect import structs

    names = [f.name for f in structs.STRUCTS["mjData"].fields]
    if not {"energy", "efc_force", "signature"} <= set(names):
        return None
    field = names.index("efc_force") - names.index("energy") - 1  # 8-byte fields after energy
    signature = names.index("signature") - names.index("energy") - 1
    if signature != field + 2:
        return None
    model = mujoco.MjModel.from_xml_string(_PROBE)
    data = mujoco.MjData(model)
    start = address(data.energy) + data.energy.nbytes  # the first pointer, `buffer`
    words = _flat_view(start, 8 * (signature + 1), np.uint64)
    seen = set()
    for lifted in (False, True):
        data.qpos[9] = 0.5 if lifted else 0.099  # the second box in the air: fewer contacts
        mujoco.mj_forward(model, data)
        arena, efc = address(data.contact.dist), address(data.efc_force)
        if data.nefc == 0 or int(words[signature]) != int(data.signature) or int(words[1]) != arena:
            return None
        if int(words[2]) != address(data.qpos) or int(words[field]) != efc or (efc - arena) % 8:
            return None
        seen.add(efc)
    if len(seen) != 2:
        return None
    return start + 8 * field - data._address
