"""The constraint forces on the hull of the last force evaluation, read by compiled code:
the mast coupling's (its equality rows) and the ground's contacts on the hull's bodies,
each as a force (and a contact's torque) at its point on the hull.

MuJoCo keeps both in variable-size arena arrays (``efc_force``, ``contact``) that move with
every evaluation; compiled code reads them through the ``mjData`` struct, at the field
offsets :func:`layout` finds once per process on a probe model holding a contact (the
struct's layout is one for every model): ``nefc`` and ``ncon`` by a probe value,
the pointers at ``mjdata.h``'s pointer run (:func:`hla_mj.simulation.stepping.constraint_offsets`,
each checked against the bindings' array), ``mjContact``'s size and fields from the
bindings' views of the probe's contact. A contact's force is MuJoCo's own
``mj_contactForce``, in the contact frame, acting from the first geom on the second
(MuJoCo's convention: *Computation, Contact*).

:func:`mast_load` (the compiled run loop's mast load and weak link) and
:func:`hull_constraint_points` (the constraints' part of the hull's station loads,
:meth:`Airship.hull_station_loads` and the compiled run loop alike) use them.
"""
from __future__ import annotations

import ctypes
import functools
import math

import mujoco
import numpy as np
from numba import carray, njit, types

from hla_mj.core._native import as_f64p, as_i32p, as_voidptr
from hla_mj.simulation.kernel import hull_constraint_loads
from hla_mj.simulation.kernel_native import pointer_at

__all__ = ["layout", "hull_geoms", "mast_load", "hull_constraint_points", "add_to_station_loads",
           "ConstraintReader", "MAX_POINTS"]

#: Constraint points on the hull one evaluation reports at most (the mast and contacts).
MAX_POINTS = 64

_mj_contactForce = types.ExternalFunction("mj_contactForce",
                                          types.void(types.voidptr, types.voidptr, types.int32, types.voidptr))

# slots of a layout (int64): mjData byte offsets of nefc, efc_type, efc_id, efc_force, ncon,
# contact; mjContact's size and its fields pos, frame, geom, exclude; the ship's mast coupling
# (equality id, -1: none), MuJoCo's equality row type, the hull's body, its nose fitting's site
(L_NEFC, L_TYPE, L_ID, L_FORCE, L_NCON, L_CONTACT, L_CSIZE, L_CPOS, L_CFRAME, L_CGEOM, L_CEXCL, L_EQ,
 L_EQTYPE, L_HULL, L_FIT, L_SIZE) = range(16)


@njit(cache=True)
def i32_at(address):
    """The C ``int`` at ``address`` (compiled code)."""
    return carray(as_i32p(address), 1)[0]


@njit(cache=True)
def f64_word_at(address):
    """The double at ``address`` (compiled code)."""
    return carray(as_f64p(address), 1)[0]


def _int_field_offset(data, name: str, end: int) -> int:
    """Byte offset of the C ``int`` field ``name`` of ``mjData`` (below byte ``end``), found by
    a probe value written through the bindings and restored."""
    base = data._address
    saved = int(getattr(data, name))
    probe = 0x5A17C0DE
    setattr(data, name, probe)
    try:
        ints = np.frombuffer((ctypes.c_int32 * (end // 4)).from_address(base), dtype=np.int32)
        hits = np.flatnonzero(ints == probe)
    finally:
        setattr(data, name, saved)
    if hits.size != 1:
        raise RuntimeError(f"mjData.{name}: found {hits.size} times in the struct")
    return 4 * int(hits[0])


def pointer_run(data) -> int:
    """Byte offset in ``mjData`` of its run of pointer fields (``mjdata.h``'s order, as
    :func:`hla_mj.simulation.kernel_packing.data_offsets` finds it): the struct word holding
    ``qvel``'s address for which ``qpos``, ``qacc``, ``xpos`` and ``xmat`` sit where the header
    puts them too."""
    from hla_mj.simulation.kernel_packing import _header_order, _struct_words
    order = _header_order()
    base = data._address
    checks = {f: getattr(data, f).ctypes.data for f in ("qpos", "qvel", "qacc", "xpos", "xmat")}
    qi = order.index("qvel")
    pos, chunk = 0, 256
    while pos < (1 << 20):
        words = _struct_words(base + pos, chunk)
        for h in np.flatnonzero(words == checks["qvel"]):
            run0 = pos + int(h) * 8 - 8 * qi
            if run0 >= 0 and all(_struct_words(base + run0 + 8 * order.index(f), 8)[0] == a
                                 for f, a in checks.items()):
                return run0
        pos += chunk
    raise RuntimeError("mjData: no pointer run consistent with mjdata.h found")


def constraint_offsets(model, data) -> np.ndarray:
    """Where compiled code reads MuJoCo's constraint rows of the last evaluation: the byte
    offsets in ``mjData`` of ``nefc`` (an int) and of the pointers ``efc_type``, ``efc_id``
    and ``efc_force`` (arena arrays, moved by every evaluation: read through the struct
    each time).

    The pointer fields sit where :func:`hla_mj.simulation.kernel_packing.data_offsets` finds
    the struct's pointer run (MuJoCo's shipped ``mjdata.h`` order); each is checked against
    the bindings' array address, so ``data`` must hold at least one constraint row.

    Returns
    -------
    ndarray (4,) int64
        ``[nefc, efc_type, efc_id, efc_force]`` byte offsets.

    Raises
    ------
    RuntimeError
        The layout could not be confirmed (no rows to check against, or a mismatch).
    """
    from hla_mj.simulation.kernel_packing import _header_order, _struct_words
    if data.nefc <= 0:
        raise RuntimeError("mjData: no constraint rows to locate efc_force by")
    order = _header_order()
    run0 = pointer_run(data)
    out = [_int_field_offset(data, "nefc", run0)]
    base = data._address
    for f in ("efc_type", "efc_id", "efc_force"):
        o = run0 + 8 * order.index(f)
        if _struct_words(base + o, 8)[0] != getattr(data, f).ctypes.data:
            raise RuntimeError(f"mjData.{f}: not at the offset mjdata.h gives")
        out.append(o)
    return np.array(out, dtype=np.int64)


@functools.lru_cache(maxsize=1)
def _struct_layout() -> tuple:
    """The ``mjData`` and ``mjContact`` offsets, found on a probe model (a sphere resting on a
    plane: one contact, its constraint rows)."""
    from hla_mj.simulation.kernel_packing import _header_order, _struct_words

    # the probe is no vehicle: MuJoCo's control and activation callbacks (hla_mj's kernel
    # when every live vehicle runs it, which reads a vehicle's userdata) are detached
    # while it is compiled (MuJoCo runs forward on it) and run forward
    from hla_mj.vehicle.mjcf import callbacks_detached
    with callbacks_detached():
        m = mujoco.MjModel.from_xml_string(
            '<mujoco><worldbody><geom type="plane" size="5 5 .1"/><body pos="0 0 0.09"><freejoint/>'
            '<geom type="sphere" size=".1"/></body></worldbody></mujoco>')
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
    if d.ncon < 1 or d.nefc < 1:
        raise RuntimeError("mjData: the probe model made no contact")
    efc = [int(x) for x in constraint_offsets(m, d)]
    order = _header_order()
    run0 = pointer_run(d)
    ncon = _int_field_offset(d, "ncon", run0)
    c_off = run0 + 8 * order.index("contact")
    base = int(_struct_words(d._address + c_off, 8)[0])
    con = d.contact
    csize = int(con.pos.strides[0])
    fields = []
    for f in ("pos", "frame", "geom", "exclude"):
        o = getattr(con, f).ctypes.data - base
        if not 0 <= o < csize:
            raise RuntimeError(f"mjContact.{f}: not inside the contact the struct points at")
        fields.append(int(o))
    if con.geom.strides[0] != csize or con.geom.dtype != np.int32:
        raise RuntimeError("mjContact: unexpected layout of geom")
    return (*efc, ncon, c_off, csize, *fields)


def layout(ship, read: bool = True) -> np.ndarray:
    """The offsets and ids compiled code needs to read ``ship``'s constraint forces (int64,
    the module's ``L_*`` slots); with ``read`` False, a layout that reads none (-1s)."""
    m = ship.model
    L = np.full(L_SIZE, -1, dtype=np.int64)
    if not read:
        return L
    L[:L_EQ] = _struct_layout()
    L[L_EQTYPE] = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    L[L_HULL] = ship.hull_id
    if getattr(ship, "mooring", None) is not None:
        L[L_EQ] = ship._eq_id
        L[L_FIT] = m.site("mooring_fitting").id
    return L


def hull_geoms(ship) -> np.ndarray:
    """Per geom, 1 if it belongs to a body moved by the hull's free joint (uint8)."""
    m = ship.model
    return (m.body_weldid[m.geom_bodyid] == ship.hull_id).astype(np.uint8)


@njit(cache=True, error_model="numpy")
def mast_load(dp, L, eqa, F):
    """The ship's force on the masthead of the last evaluation, N, world axes, into ``F[0:3]``,
    and its magnitude: :meth:`Airship.mast_force` row for row (minus ``efc_force`` of the
    coupling's equality rows; zero when released). ``dp``: the ``mjData`` address, ``eqa``
    its ``eq_active``."""
    F[0] = F[1] = F[2] = 0.0
    eq = L[L_EQ]
    if eq < 0 or eqa[eq] == 0:
        return 0.0
    n = i32_at(dp + L[L_NEFC])
    pt = pointer_at(dp, L[L_TYPE])
    pid = pointer_at(dp, L[L_ID])
    pf = pointer_at(dp, L[L_FORCE])
    ty = L[L_EQTYPE]
    k = 0
    ss = 0.0
    for r in range(n):
        if i32_at(pt + 4 * r) == ty and i32_at(pid + 4 * r) == eq:
            f = -f64_word_at(pf + 8 * r)
            if k < 3:
                F[k] = f
            ss += f * f
            k += 1
    return math.sqrt(ss)


@njit(cache=True, error_model="numpy")
def hull_constraint_points(mp, dp, L, eqa, on_hull, site_xpos, pts, frc, trq, f6):
    """The constraint forces on the hull of the last evaluation, world axes: the mast
    coupling's force on the hull at its nose fitting, and each contact of a hull geom with
    another body's (the ground) at its point (force and torque, from ``mj_contactForce``).
    Writes rows of ``pts``, ``frc``, ``trq`` (MAX_POINTS, 3); returns their number (-1: more
    than fit). ``f6`` scratch (6,)."""
    n = 0
    eq = L[L_EQ]
    if eq >= 0 and eqa[eq] != 0:
        mast_load(dp, L, eqa, frc[0])
        s = L[L_FIT]
        for i in range(3):
            frc[0, i] = -frc[0, i]                  # the masthead's force on the hull
            pts[0, i] = site_xpos[3 * s + i]
            trq[0, i] = 0.0
        n = 1
    if L[L_NCON] < 0:                               # no contacts read (no ground)
        return n
    ncon = i32_at(dp + L[L_NCON])
    base = pointer_at(dp, L[L_CONTACT])
    for c in range(ncon):
        a = base + c * L[L_CSIZE]
        if i32_at(a + L[L_CEXCL]) != 0:
            continue
        g1 = i32_at(a + L[L_CGEOM])
        g2 = i32_at(a + L[L_CGEOM] + 4)
        h1, h2 = on_hull[g1] != 0, on_hull[g2] != 0
        if h1 == h2:
            continue
        if n >= pts.shape[0]:
            return -1
        _mj_contactForce(as_voidptr(mp), as_voidptr(dp), c, as_voidptr(f6.ctypes.data))
        sg = 1.0 if h2 else -1.0                    # from geom1 on geom2
        fr = a + L[L_CFRAME]
        for i in range(3):
            frc[n, i] = sg * (f6[0] * f64_word_at(fr + 8 * i) + f6[1] * f64_word_at(fr + 8 * (3 + i))
                              + f6[2] * f64_word_at(fr + 8 * (6 + i)))
            trq[n, i] = sg * (f6[3] * f64_word_at(fr + 8 * i) + f6[4] * f64_word_at(fr + 8 * (3 + i))
                              + f6[5] * f64_word_at(fr + 8 * (6 + i)))
            pts[n, i] = f64_word_at(a + L[L_CPOS] + 8 * i)
        n += 1
    return n


@njit(cache=True, error_model="numpy")
def add_to_station_loads(mp, dp, L, eqa, on_hull, site_xpos, qacc, qfrc_c, xmat, xpos, B, outs):
    """After an evaluation with the station loads on (and MuJoCo's constraint solve): the
    constraints' part of the hull's station loads (:func:`hla_mj.simulation.kernel.hull_constraint_loads`)
    into the outputs ``outs[0]``; nothing without a constraint force on the hull. Returns the
    number of constraint points (-1: more than :data:`MAX_POINTS`, not added)."""
    pts = np.empty((MAX_POINTS, 3))
    frc = np.empty((MAX_POINTS, 3))
    trq = np.empty((MAX_POINTS, 3))
    n = hull_constraint_points(mp, dp, L, eqa, on_hull, site_xpos.reshape(-1), pts, frc, trq, np.empty(6))
    if n > 0:
        hull_constraint_loads(B, outs[0], qacc, qfrc_c, xmat.reshape((-1, 9)), xpos.reshape((-1, 3)), pts, frc,
                              trq, n)
    return n


class ConstraintReader:
    """One ship's set-up for :func:`add_to_station_loads` (its layout and hull geoms)."""

    def __init__(self, ship, read: bool = True):
        from hla_mj.simulation.kernel_layout import OUTPUT, USERDATA_SIZE
        self.ship = ship
        self.L = layout(ship, read)
        self.on_hull = hull_geoms(ship)
        self.outs = ship.data.userdata[:USERDATA_SIZE].view(OUTPUT)

    def add_to_station_loads(self) -> int:
        s = self.ship
        m, d = s.model, s.data
        n = add_to_station_loads(m._address, d._address, self.L, d.eq_active, self.on_hull, d.site_xpos, d.qacc,
                                 d.qfrc_constraint, d.xmat, d.xpos, s._forces.block, self.outs)
        if n < 0:
            raise RuntimeError(f"hull station loads: more than {MAX_POINTS} constraint points on the hull")
        return n
