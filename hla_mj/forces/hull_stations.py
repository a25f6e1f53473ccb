"""The hull's running structural loads: shear force, bending moment, axial force and
torsion at stations along its length, from every load the step puts on the hull
structure (the structural design loads of a trade study).

The hull and every body rigidly attached to it (the lifting gas, the LPUs, a rigid
payload: the bodies moved by the hull's free joint) form one free-free beam along the
body x axis. Its loads, each at its station (paper body axes, x forward of the c.v.):

1. **hull aerodynamics** (component ``aero``): the viscous cross-flow of each strip of
   :func:`hla_mj.forces.hull.hull_loads`, strip by strip at its Gauss station; the rest of
   the hull's load (the axial drag, the Jones & DeLaurier potential flow, the Kirchhoff
   velocity terms of the apparent mass) spread over the hull as a slender body's
   potential-flow loads are, i.e. as those of an apparent-mass line density
   ``m'(x) ~ S(x)`` (strip theory; Munk, NACA TR 184, 1924): force in proportion to the
   section area ``S(x)``, pitch and yaw moment as a lateral force in proportion to
   ``S(x) x``, roll moment as couples in proportion to ``S(x)`` (a stated simplification:
   the separation station of the truncated potential flow is not resolved along the
   hull; the resultant is exact);
2. **buoyancy and weight** (``static``): buoyancy in proportion to ``S(x)`` (each
   section's displaced air, Archimedes), the weight of every body: the hull structure's
   spread as its shell (in proportion to the planform ``2 r(x)``, the local perimeter),
   the lifting gas's as ``S(x)``, an LPU's or a rigid payload's at its c.g.;
3. **inertia** (``inertia``, d'Alembert): ``-dm (a_o + alpha x r + omega x (omega x r))``
   of each mass element spread as its weight, and each element's own rotary inertia
   ``-(J alpha + omega x J omega)`` as couples; the apparent mass's reaction ``-A a``
   (:mod:`hla_mj.forces.added_mass`) spread as item 1's rest;
4. **the LPUs and the tail** (``lpu``): the rotors', propellers', LPU drag's and tail
   panels' loads (and a rigid payload's aerodynamics) at their points;
5. **the sling** (``sling``): each cable's tension at its hull attachment, along the cable;
6. **the constraints** (``constraint``): the mast coupling's force at the nose fitting and
   each ground contact's force (and torque) on the hull at its contact point, MuJoCo's
   constraint forces of the same evaluation (:func:`constraint_station_loads`, added after
   the constraint solve: :mod:`hla_mj.simulation.constraint_loads`).

The accelerations ``a_o`` (of the c.v.), ``alpha`` are those of the step's own equations
of motion, ``(M + A) qacc = qfrc_passive - qfrc_bias`` on the hull's free joint with
MuJoCo's mass matrix (holding the apparent mass) and bias forces (inertia relief, as in
a free-free structural analysis): in free flight they are MuJoCo's ``qacc`` itself. The
force evaluation runs before MuJoCo's constraint solve: on a moored or grounded hull the
constraints' part (their forces, their share of ``qacc`` in the inertia and apparent-mass
terms) is added once the solve has given it (item 6), so the station loads are then those
of MuJoCo's constrained ``qacc``.

A distributed load is integrated bay by bay between the cuts, exactly from the hull's
meridian at set-up, and applied as its resultant at the bay's centroid plus the bay's
second moment as a couple: at the cuts the running loads are then those of the
continuous distribution, not of a discretization.

The running loads at cut ``k`` (``x_k``, from the nose to the tail) are the resultant of
every load on the part of the hull forward of the cut, about the section's centre
``(x_k, 0, 0)``: ``(N, V_y, V_z, T, M_y, M_z) = (F_x, F_y, F_z, M_x, M_y, M_z)``, i.e. the
force and moment the forward part puts on the aft part through the section (axial force
``N``, forward +; shear ``V``; torsion ``T``; bending ``M_y`` in the vertical plane, nose
up +, ``M_z`` in the lateral plane). The free-free beam in equilibrium has zero loads at
both ends: at the nose (nothing forward of it) and at the tail (everything: the sum of
all the loads, inertia included, vanishes).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hla_mj.core.compiled import jit, params_dtype

__all__ = ["MAX_CUTS", "MAX_BODIES", "COMPONENTS", "QUANTITIES", "HullStationsParams", "HULL_STATIONS",
           "hull_station_loads", "station_bin", "constraint_station_loads"]

#: Cuts (stations) and bodies the compiled model holds at most.
MAX_CUTS, MAX_BODIES = 41, 8
MAX_BAYS = MAX_CUTS - 1
#: The load components, in the order of the output's first axis (the last entry, the sum).
COMPONENTS = ("aero", "static", "inertia", "lpu", "sling", "constraint", "total")
#: The running loads at a cut, in the order of the output's last axis.
QUANTITIES = ("axial", "shear_y", "shear_z", "torsion", "bending_m", "bending_n")
#: Body shapes: at its c.g., spread as the hull's shell, spread as its volume.
POINT, SHELL, VOLUME = 0.0, 1.0, 2.0
VOLUME_ROW = 1                   # the bay row of VOLUME (a spread body's: shape - 1)
C_AERO, C_STATIC, C_INERTIA, C_LPU, C_SLING, C_CONSTRAINT, C_TOTAL = range(7)


def _bays(density, s, edges):
    """Per bay between ``edges`` (indices into the fine grid ``s``, distance aft of the
    nose): the fraction of ``density`` (normalized to 1), its centroid (x forward of
    mid-length), its second moment about the centroid (fraction m^2)."""
    x = 0.5 * (s[-1] - s[0]) - s          # forward of mid-length
    dx = np.diff(s)

    def cum(f):
        return np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * dx)])
    c0, c1, c2 = cum(density), cum(density * x), cum(density * x * x)
    tot = c0[-1]
    w = np.diff(c0[edges]) / tot
    m1 = np.diff(c1[edges]) / tot
    m2 = np.diff(c2[edges]) / tot
    xb = np.where(w > 0, m1 / np.where(w > 0, w, 1.0), 0.5 * (x[edges[1:]] + x[edges[:-1]]))
    j = np.maximum(m2 - w * xb * xb, 0.0)
    return w, xb, j


def _pad(a, n, shape=()):
    out = np.zeros((n,) + shape)
    a = np.asarray(a, dtype=float)
    out[:len(a)] = a
    return out


@dataclass(frozen=True, eq=False)
class HullStationsParams:
    """The hull's stations and the bodies of its structure, SI, paper body axes (x forward
    of the c.v., y right, z down).

    Attributes
    ----------
    count : int
        Cuts from the nose to the tail (bays ``count - 1``), at most :data:`MAX_CUTS`.
    half_length, spacing : float
        ``L / 2`` and the distance between cuts, m.
    x_cut : ndarray (count,)
        The cuts, m forward of the c.v. (``L/2`` at the nose, ``-L/2`` at the tail).
    bay_w, bay_x, bay_j : ndarray (2, count - 1)
        Per bay, of the shell (row 0, the planform ``2 r(x)``) and of the volume (row 1,
        the section area ``S(x)``): the fraction of the whole, its centroid (m) and its
        second moment about it (fraction m^2).
    bay_x1, bay_x2 : ndarray (2,)
        ``sum w x`` and ``sum (w x^2 + j)`` over the bays (m, m^2).
    n_bodies : int
        Bodies of the hull's free joint.
    body_mass : ndarray (n_bodies,)
        kg.
    body_cg : ndarray (n_bodies, 3)
        c.g. from the c.v., m.
    body_inertia : ndarray (n_bodies, 3, 3)
        About the c.g., kg m^2; for a spread body, its rotary remainder (the inertia less
        the line inertia of its spread mass), carried as couples in proportion to its bays.
    body_shape : ndarray (n_bodies,)
        :data:`POINT`, :data:`SHELL` or :data:`VOLUME`.
    body_shift : ndarray (n_bodies,)
        A spread body's bays are shifted by this (m) to put their centroid on its c.g.
    mass, cg, inertia_o
        The whole: mass (kg), c.g. (m), inertia about the c.v. (kg m^2): its rigid-body
        mass matrix (the apparent mass's share of MuJoCo's is the rest).
    cable_site : ndarray (4, 3)
        The sling cables' hull attachments, m.
    gravity : ndarray (3,)
        MuJoCo's gravity, world axes (z up), m/s^2.
    M_index : ndarray (21,)
        Indices in ``mjData.M`` of the lower triangle of the hull's 6 x 6 block, rows
        ``(i, j <= i)`` in order.
    payload_M_index : ndarray (21,)
        The same for a slung payload's free joint (its kinetic energy).
    payload_mass : float
        A slung payload's mass, kg.
    payload_cg : ndarray (3,)
        Its c.g. in its body frame (MuJoCo axes), m.
    on : float
        1: the step computes the station loads (while a recording asks for them).
    """

    count: int
    half_length: float
    spacing: float
    x_cut: np.ndarray = field(repr=False)
    bay_w: np.ndarray = field(repr=False)
    bay_x: np.ndarray = field(repr=False)
    bay_j: np.ndarray = field(repr=False)
    bay_x1: np.ndarray = field(repr=False)
    bay_x2: np.ndarray = field(repr=False)
    n_bodies: int
    body_mass: np.ndarray = field(repr=False)
    body_cg: np.ndarray = field(repr=False)
    body_inertia: np.ndarray = field(repr=False)
    body_shape: np.ndarray = field(repr=False)
    body_shift: np.ndarray = field(repr=False)
    mass: float
    cg: np.ndarray = field(repr=False)
    inertia_o: np.ndarray = field(repr=False)
    cable_site: np.ndarray = field(repr=False)
    gravity: np.ndarray = field(repr=False)
    M_index: np.ndarray = field(repr=False)
    payload_M_index: np.ndarray = field(repr=False)
    payload_mass: float
    payload_cg: np.ndarray = field(repr=False)
    on: float = 0.0

    @classmethod
    def build(cls, *, length: float, diameter: float, exponent: float, bodies, cable_site=(),
              gravity=(0.0, 0.0, -9.80665), M_index=(), payload_M_index=(), payload_mass: float = 0.0,
              payload_cg=(0.0, 0.0, 0.0), count: int = 21,
              fine_per_bay: int = 2000) -> "HullStationsParams":
        """The stations of a hull of revolution (the meridian of
        :func:`hla_mj.core.geometry.hull_radius`) and its bodies.

        Parameters
        ----------
        length, diameter, exponent : float
            The hull (m; the profile exponent).
        bodies : sequence of (mass, cg, inertia, shape)
            kg, (3,) m, (3, 3) kg m^2 about the c.g., paper body axes; shape
            :data:`POINT`, :data:`SHELL` or :data:`VOLUME`.
        cable_site : sequence of (3,)
            The sling's hull attachments, m.
        count : int
            Cuts from the nose to the tail, equally spaced (3 to :data:`MAX_CUTS`).
        """
        from hla_mj.core.geometry import hull_radius
        if not 3 <= count <= MAX_CUTS:
            raise ValueError(f"hull stations: count {count} outside [3, {MAX_CUTS}]")
        if len(bodies) > MAX_BODIES:
            raise ValueError(f"hull stations: {len(bodies)} bodies; the compiled model holds {MAX_BODIES}")
        nb = count - 1
        s = np.linspace(0.0, length, nb * fine_per_bay + 1)
        edges = np.arange(0, s.size, fine_per_bay)
        r = hull_radius(s, length, diameter, exponent)
        rows = [_bays(2.0 * r, s, edges), _bays(np.pi * r * r, s, edges)]     # SHELL, VOLUME
        shapes = {SHELL: rows[0], VOLUME: rows[1]}
        mass, cgs, Is, shp, shift = [], [], [], [], []
        for m_b, c_b, I_b, sh in bodies:
            c_b = np.asarray(c_b, dtype=float)
            I_b = np.asarray(I_b, dtype=float).copy()
            d = 0.0
            if sh != POINT:
                w, xb, j = shapes[sh]
                x1 = float(w @ xb)
                d = float(c_b[0]) - x1
                # the spread mass's line inertia about the c.g. (about y and z): the rest is rotary
                line = m_b * float(w @ (xb - x1) ** 2 + j.sum())
                I_b[1, 1] -= line
                I_b[2, 2] -= line
            mass.append(m_b)
            cgs.append(c_b)
            Is.append(I_b)
            shp.append(sh)
            shift.append(d)
        M = float(sum(m for m, _, _, _ in bodies))
        cg = sum(m * np.asarray(c, dtype=float) for m, c, _, _ in bodies) / M
        Io = np.zeros((3, 3))
        for m_b, c_b, I_b, _ in bodies:
            c_b = np.asarray(c_b, dtype=float)
            Io += np.asarray(I_b, dtype=float) + m_b * (c_b @ c_b * np.eye(3) - np.outer(c_b, c_b))
        half = 0.5 * length
        return cls(count=count, half_length=half, spacing=length / nb,
                   x_cut=_pad(half - np.arange(count) * (length / nb), MAX_CUTS),
                   bay_w=np.array([_pad(w, MAX_BAYS) for w, _, _ in rows]),
                   bay_x=np.array([_pad(xb, MAX_BAYS) for _, xb, _ in rows]),
                   bay_j=np.array([_pad(j, MAX_BAYS) for _, _, j in rows]),
                   bay_x1=np.array([w @ xb for w, xb, _ in rows]),
                   bay_x2=np.array([w @ xb ** 2 + j.sum() for w, xb, j in rows]),
                   n_bodies=len(bodies), body_mass=_pad(mass, MAX_BODIES),
                   body_cg=_pad(cgs, MAX_BODIES, (3,)), body_inertia=_pad(Is, MAX_BODIES, (3, 3)),
                   body_shape=_pad(shp, MAX_BODIES), body_shift=_pad(shift, MAX_BODIES),
                   mass=M, cg=cg, inertia_o=Io,
                   cable_site=_pad(np.reshape(np.asarray(cable_site, dtype=float), (-1, 3)), 4, (3,)),
                   gravity=np.asarray(gravity, dtype=float), M_index=_pad(M_index, 21),
                   payload_M_index=_pad(payload_M_index, 21), payload_mass=float(payload_mass),
                   payload_cg=np.asarray(payload_cg, dtype=float))

    def station_x(self) -> np.ndarray:
        """The cuts, m forward of the c.v."""
        return np.asarray(self.x_cut[:self.count])


#: The stations' compiled parameters, by the names of :class:`HullStationsParams`.
HULL_STATIONS = params_dtype(HullStationsParams, {
    "x_cut": MAX_CUTS, "bay_w": (2, MAX_BAYS), "bay_x": (2, MAX_BAYS), "bay_j": (2, MAX_BAYS),
    "bay_x1": 2, "bay_x2": 2, "body_mass": MAX_BODIES, "body_cg": (MAX_BODIES, 3),
    "body_inertia": (MAX_BODIES, 3, 3), "body_shape": MAX_BODIES, "body_shift": MAX_BODIES,
    "cg": 3, "inertia_o": (3, 3), "cable_site": (4, 3), "gravity": 3, "M_index": 21, "payload_M_index": 21,
    "payload_cg": 3})


@jit
def station_bin(st, x):
    """The first cut aft of ``x`` (a load at ``x`` is forward of cuts ``k >= bin``); a load
    aft of the tail counts at the tail only."""
    k = int(math.floor((st.half_length - x) / st.spacing)) + 1
    n = int(st.count)
    if k < 0:
        return 0
    if k > n - 1:
        return n - 1
    return k


@jit
def _add(out, c, st, x, y, z, fx, fy, fz, cx, cy, cz):
    """A force ``f`` at ``(x, y, z)`` and a couple ``c`` into component ``c``'s bin (its
    resultant about the c.v.)."""
    k = station_bin(st, x)
    o = out[c, k]
    o[0] += fx
    o[1] += fy
    o[2] += fz
    o[3] += (y * fz - z * fy) + cx
    o[4] += (z * fx - x * fz) + cy
    o[5] += (x * fy - y * fx) + cz


@jit
def _spread(out, c, st, row, F, M, bay):
    """``F`` at the c.v. and ``M`` about it spread as an apparent-mass line density of
    the shape of bay row ``row``: the force in proportion to the bays' fractions, the pitch and yaw moment
    as a lateral force in proportion to ``w x`` (plus the bays' second moments as
    couples), the roll moment as couples. Resultant exactly ``(F, M)``. ``bay`` (bays, 3)
    receives each bay's force (if it has rows)."""
    w, xb, j, x1, x2 = st.bay_w[row], st.bay_x[row], st.bay_j[row], st.bay_x1[row], st.bay_x2[row]
    my = M[1] + x1 * F[2]              # the moment left after the forces' own (their centroid x1)
    mz = M[2] - x1 * F[1]
    cy = my / x2
    cz = mz / x2
    for k in range(int(st.count) - 1):
        wk, xk, jk = w[k], xb[k], j[k]
        fx = wk * F[0]
        fy = wk * F[1] + cz * wk * xk
        fz = wk * F[2] - cy * wk * xk
        _add(out, c, st, xk, 0.0, 0.0, fx, fy, fz, wk * M[0], cy * jk, cz * jk)
        if bay.shape[0] > k:
            bay[k, 0] += fx
            bay[k, 1] += fy
            bay[k, 2] += fz


@jit
def _inertia(out, st, m, x, y, z, J, a0, al, om, g):
    """Weight (``static``) and d'Alembert force and couple (``inertia``) of a mass ``m`` at
    ``(x, y, z)`` with its own inertia ``J`` (3, 3) about it, on a rigid body of origin
    acceleration ``a0``, angular acceleration ``al`` and rate ``om``; ``g`` gravity."""
    # a = a0 + al x r + om x (om x r)
    wr0 = om[1] * z - om[2] * y
    wr1 = om[2] * x - om[0] * z
    wr2 = om[0] * y - om[1] * x
    a_0 = a0[0] + (al[1] * z - al[2] * y) + (om[1] * wr2 - om[2] * wr1)
    a_1 = a0[1] + (al[2] * x - al[0] * z) + (om[2] * wr0 - om[0] * wr2)
    a_2 = a0[2] + (al[0] * y - al[1] * x) + (om[0] * wr1 - om[1] * wr0)
    # -(J al + om x J om)
    h0 = J[0, 0] * om[0] + J[0, 1] * om[1] + J[0, 2] * om[2]
    h1 = J[1, 0] * om[0] + J[1, 1] * om[1] + J[1, 2] * om[2]
    h2 = J[2, 0] * om[0] + J[2, 1] * om[1] + J[2, 2] * om[2]
    c0 = -(J[0, 0] * al[0] + J[0, 1] * al[1] + J[0, 2] * al[2] + (om[1] * h2 - om[2] * h1))
    c1 = -(J[1, 0] * al[0] + J[1, 1] * al[1] + J[1, 2] * al[2] + (om[2] * h0 - om[0] * h2))
    c2 = -(J[2, 0] * al[0] + J[2, 1] * al[1] + J[2, 2] * al[2] + (om[0] * h1 - om[1] * h0))
    _add(out, C_STATIC, st, x, y, z, m * g[0], m * g[1], m * g[2], 0.0, 0.0, 0.0)
    _add(out, C_INERTIA, st, x, y, z, -m * a_0, -m * a_1, -m * a_2, c0, c1, c2)


@jit
def _bodies(out, st, a0, al, om, g, J):
    """Weight and inertia (:func:`_inertia`) of every body: at its c.g., or spread bay by bay
    as its shape (each bay's mass, its line inertia about y and z and its share of the rotary
    rest). ``J`` (3, 3) scratch."""
    n = int(st.count)
    for b in range(int(st.n_bodies)):
        m = st.body_mass[b]
        cg = st.body_cg[b]
        shape = st.body_shape[b]
        if shape == POINT:
            _inertia(out, st, m, cg[0], cg[1], cg[2], st.body_inertia[b], a0, al, om, g)
            continue
        row = int(shape) - 1
        w, xb, jb = st.bay_w[row], st.bay_x[row], st.bay_j[row]
        for k in range(n - 1):
            mk = m * w[k]
            for i in range(3):
                for i2 in range(3):
                    J[i, i2] = w[k] * st.body_inertia[b, i, i2]
            J[1, 1] += m * jb[k]
            J[2, 2] += m * jb[k]
            _inertia(out, st, mk, xb[k] + st.body_shift[b], cg[1], cg[2], J, a0, al, om, g)


@jit
def hull_station_loads(st, hull, strips, Fp, Mp, r_pts, npts, buoy, cable_f, ncab, a0, al, om, g,
                       am_f, am_m, J, out, bay):
    """The running loads at every cut (the module's items 1 to 5), paper body axes, SI.

    ``st`` a :data:`HULL_STATIONS` record, ``hull`` the :data:`~hla_mj.forces.hull.HULL`
    record; ``strips`` (strips, 2) the cross-flow strip forces of
    :func:`~hla_mj.forces.hull.hull_loads`; ``Fp``, ``Mp`` (points, 3) each component
    point's force and moment (point 0 the hull's, at the c.v.) at ``r_pts`` (points, 3);
    ``buoy`` the buoyant force; ``cable_f`` (cables, 3) each cable's force on the hull
    at ``st.cable_site``; ``a0``, ``al``, ``om`` the c.v.'s acceleration, the angular
    acceleration and rate, ``g`` gravity; ``am_f``, ``am_m`` the apparent mass's reaction
    ``-A a`` (force, moment about the c.v.); ``J`` (3, 3) scratch. Writes ``out``
    (components, cuts, 6): component ``c``'s ``(N, V_y, V_z, T, M_y, M_z)`` at cut ``k``
    (:data:`COMPONENTS`, the last their sum) and ``bay`` (bays, 3): the hull's spread
    aerodynamic rest per bay (item 1)."""
    n = int(st.count)
    for c in range(C_TOTAL + 1):
        for k in range(n):
            for i in range(6):
                out[c, k, i] = 0.0
    for k in range(bay.shape[0]):
        for i in range(3):
            bay[k, i] = 0.0
    # 1. hull aerodynamics: the strips, then the rest spread
    ry = rz = my = mz = 0.0
    for i in range(int(hull.strip_count)):
        x = hull.x_stations[i]
        fy, fz = strips[i, 0], strips[i, 1]
        _add(out, C_AERO, st, x, 0.0, 0.0, 0.0, fy, fz, 0.0, 0.0, 0.0)
        ry += fy
        rz += fz
        my -= x * fz
        mz += x * fy
    F = (Fp[0, 0], Fp[0, 1] - ry, Fp[0, 2] - rz)
    M = (Mp[0, 0], Mp[0, 1] - my, Mp[0, 2] - mz)
    _spread(out, C_AERO, st, VOLUME_ROW, F, M, bay)
    # 2. buoyancy; weight and 3. inertia of each body
    _spread(out, C_STATIC, st, VOLUME_ROW, buoy, (0.0, 0.0, 0.0), bay[:0])
    _bodies(out, st, a0, al, om, g, J)
    _spread(out, C_INERTIA, st, VOLUME_ROW, am_f, am_m, bay[:0])
    # 4. the LPUs, the tail and a rigid payload at their points
    for i in range(1, npts):
        _add(out, C_LPU, st, r_pts[i, 0], r_pts[i, 1], r_pts[i, 2], Fp[i, 0], Fp[i, 1], Fp[i, 2],
             Mp[i, 0], Mp[i, 1], Mp[i, 2])
    # 5. the sling
    for i in range(ncab):
        s = st.cable_site[i]
        _add(out, C_SLING, st, s[0], s[1], s[2], cable_f[i, 0], cable_f[i, 1], cable_f[i, 2], 0.0, 0.0, 0.0)
    _running_sums(out, st)


@jit
def _running_sums(out, st):
    """Each component's loads per bin into its running sums from the nose, about each cut's
    section centre, and their total (``out[C_TOTAL]``, zero on entry)."""
    n = int(st.count)
    for c in range(C_TOTAL):
        F0 = F1 = F2 = M0 = M1 = M2 = 0.0
        for k in range(n):
            o = out[c, k]
            F0 += o[0]
            F1 += o[1]
            F2 += o[2]
            M0 += o[3]
            M1 += o[4]
            M2 += o[5]
            x = st.x_cut[k]
            o[0], o[1], o[2] = F0, F1, F2
            o[3], o[4], o[5] = M0, M1 + x * F2, M2 - x * F1
            for i in range(6):
                out[C_TOTAL, k, i] += o[i]


@jit
def constraint_station_loads(st, da0, dal, am_f, am_m, pts, frc, trq, npt, J, work, out):
    """Add the constraints' part to the running loads ``out`` (:func:`hull_station_loads`'s,
    computed with the accelerations the constraints leave out): the forces of the mast's
    coupling and of the ground's contacts on the hull (``constraint``: ``frc``, ``trq`` (npt, 3)
    at ``pts`` (npt, 3), paper body axes about the c.v.), the inertia of every mass element for
    the constraints' share of the acceleration ``da0``, ``dal`` (``inertia``), and the apparent
    mass's reaction to it ``am_f``, ``am_m`` (``inertia``, spread as in item 3). Loads are linear
    in the accelerations, so the sum is the running load of the constrained motion. ``work``
    (components, cuts, 6) and ``J`` (3, 3) scratch."""
    n = int(st.count)
    for c in range(C_TOTAL + 1):
        for k in range(n):
            for i in range(6):
                work[c, k, i] = 0.0
    zero = np.zeros(3)
    _bodies(work, st, da0, dal, zero, zero, J)
    _spread(work, C_INERTIA, st, VOLUME_ROW, am_f, am_m, work[0, :0, :3])
    for i in range(npt):
        _add(work, C_CONSTRAINT, st, pts[i, 0], pts[i, 1], pts[i, 2], frc[i, 0], frc[i, 1], frc[i, 2],
             trq[i, 0], trq[i, 1], trq[i, 2])
    _running_sums(work, st)
    for c in range(C_TOTAL + 1):
        for k in range(n):
            for i in range(6):
                out[c, k, i] += work[c, k, i]
