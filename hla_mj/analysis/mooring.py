"""The moored trim: every equilibrium of the ship at rest on its mast, and its modes.

The ship hangs on a ball at the masthead (:mod:`hla_mj.vehicle.mooring`): three
rotational degrees of freedom, heading ``psi``, pitch ``theta`` and roll ``phi``.
An equilibrium is an attitude at rest where the moment about the masthead of
everything but the coupling (aerodynamics, static lift, weight, and with the
LPUs holding their thrust) is zero. :func:`moored_equilibria`

1. scans the sideslip ``beta`` (the relative wind's angle off the nose, + from
   the right: ``beta = wind_from - psi``) round the compass; at each heading it
   solves pitch and roll for zero pitching and rolling moment (about horizontal
   axes along and across the heading) and records the yawing moment ``N``
   (a solve that stalls is restarted at pitches off the guess: the pitching moment
   can have a minimum that stays above zero between the guess and the root); a
   heading where ``N`` is zero to the solve's accuracy (head or tail to wind) is
   itself a candidate;
2. refines every sign change of ``N`` with a root solver on all three angles;
3. linearizes about each equilibrium on ``mjd_transitionFD``
   (:func:`hla_mj.analysis.linearize.continuous_jacobians`; the coupling is
   MuJoCo's constraint, solved with the apparent mass in MuJoCo's mass matrix,
   :mod:`hla_mj.simulation.apparent_mass`), drops the
   coupling's own fast roots (eigenvectors that move the fitting off the
   masthead: MuJoCo's constraint reference, ``solref``) and counts them, and
   names the rest by the axis they turn about: ``weathervane`` (yaw about the
   mast), ``pitch`` and ``roll`` (about the masthead).

A ball coupling has no heave freedom: the ship's "bounce" on a mast is its
pitch about the masthead (the heaviness changes its stiffness).

Mast load: the force the ship puts on the masthead (at an equilibrium the sum of
every force but the coupling's, :func:`static_mast_force`; in a run the coupling's
constraint force, :meth:`~hla_mj.simulation.airship.Airship.mast_force`) in the horizontal
wind frame: ``downwind`` (along the wind), ``crosswind`` (horizontal, to the
right looking downwind), ``up``; lb in the outputs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from hla_mj.atmosphere.wind import WindField
from hla_mj.core import units
from hla_mj.core.validation import ParameterError, check_range
from hla_mj.simulation.airship import Airship

__all__ = ["MooredEquilibrium", "MooredTrim", "MooredSweep", "moored_equilibria", "place_on_mast", "mast_moment",
           "static_mast_force",
           "moored_modes", "lowest_point", "wind_frame_load", "earth_wind", "moored_ship", "moored_trim",
           "moored_sweep", "moored_operating_point", "yaw_loop_check", "MOORED_STARTS"]

_FLIP = np.array([1.0, -1.0, -1.0])      # MuJoCo world (x N, y W, z up) <-> NED


def earth_wind(speed: float, from_deg: float) -> np.ndarray:
    """Steady horizontal wind, NED earth axes, m/s, blowing FROM ``from_deg`` (0 = north, 90 = east)."""
    a = math.radians(from_deg)
    return -speed * np.array([math.cos(a), math.sin(a), 0.0])


def _wrap(deg: float) -> float:
    return (deg + 180.0) % 360.0 - 180.0


def wind_frame_load(F_world_mj: np.ndarray, from_deg: float) -> dict:
    """A force in MuJoCo's world axes as ``downwind``, ``crosswind`` (right, looking
    downwind), ``up`` and ``total``, lb."""
    F = np.asarray(F_world_mj, dtype=float) * _FLIP            # NED
    a = math.radians(from_deg)
    down = -np.array([math.cos(a), math.sin(a)])               # direction the wind blows to
    right = np.array([-down[1], down[0]])
    lb = 1.0 / units.LBF
    return {"downwind": float(F[:2] @ down * lb), "crosswind": float(F[:2] @ right * lb),
            "up": float(-F[2] * lb), "total": float(np.linalg.norm(F) * lb)}


def place_on_mast(ship: Airship, psi: float, theta: float, phi: float) -> None:
    """Put the ship at rest at an attitude (rad), its fitting on the masthead; ``mj_forward``."""
    ship.set_flight_state(phi=phi, theta=theta, psi=psi)
    m, d = ship.model, ship.data
    d.qpos[0:3] += d.site("masthead").xpos - d.site("mooring_fitting").xpos
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)


def mast_moment(ship: Airship) -> np.ndarray:
    """Moment about the masthead of every force but the coupling's, N m, NED axes
    (at the state of the last ``mj_forward``, the coupling active)."""
    d = ship.data
    a = ship.hull_dof
    f = ship.smooth_force
    R = d.xmat[ship.hull_id].reshape(3, 3)
    r = d.xpos[ship.hull_id] - d.site("masthead").xpos
    M_w = np.cross(r, f[a:a + 3]) + R @ f[a + 3:a + 6]
    return M_w * _FLIP


def static_mast_force(ship: Airship) -> np.ndarray:
    """The force the ship at rest puts on the masthead, N, MuJoCo world axes: the sum of
    every force but the coupling's (at an equilibrium the coupling carries it all). Exact
    whatever the coupling's compliance: MuJoCo's constraint force (:meth:`Airship.mast_force`)
    of a ship placed exactly on the masthead is 1e-4 short of it (MuJoCo's largest
    impedance, 0.9999) until the fitting has settled."""
    a = ship.hull_dof
    return ship.smooth_force[a:a + 3].copy()


def lowest_point(ship: Airship) -> tuple[float, str]:
    """Height above the ground of the vehicle's lowest point (its ground-contact geoms,
    :data:`hla_mj.vehicle.ground.VEHICLE_CONTACT_GEOMS`), m, and that geom's name."""
    from hla_mj.vehicle.ground import VEHICLE_CONTACT_GEOMS
    m, d = ship.model, ship.data
    best, name = math.inf, ""
    for gname in VEHICLE_CONTACT_GEOMS:
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, gname)
        if g < 0:
            continue
        R = d.geom_xmat[g].reshape(3, 3)
        s = m.geom_size[g]
        t = mujoco.mjtGeom(int(m.geom_type[g]))
        c = d.geom_xpos[g][2]
        if t == mujoco.mjtGeom.mjGEOM_MESH:
            k = int(m.geom_dataid[g])
            v = m.mesh_vert[m.mesh_vertadr[k]:m.mesh_vertadr[k] + m.mesh_vertnum[k]]
            z = c + float(np.min(v @ R[2]))
        elif t == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            z = c - math.sqrt(float(np.sum((R[2] * s) ** 2)))
        elif t == mujoco.mjtGeom.mjGEOM_BOX:
            z = c - float(np.sum(np.abs(R[2]) * s))
        elif t in (mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_CAPSULE):
            az = abs(R[2, 2])
            rad = s[0] if t == mujoco.mjtGeom.mjGEOM_CAPSULE else s[0] * math.sqrt(max(1.0 - az * az, 0.0))
            z = c - s[1] * az - rad
        elif t == mujoco.mjtGeom.mjGEOM_SPHERE:
            z = c - s[0]
        else:
            continue
        if z < best:
            best, name = z, m.geom(g).name
    return best, name


@dataclass
class MooredEquilibrium:
    """One equilibrium on the mast (SI inside; :meth:`as_dict` in paper units)."""
    psi: float                   #: heading, rad
    theta: float                 #: pitch, rad
    phi: float                   #: roll, rad
    beta: float                  #: sideslip, rad (wind from the right +)
    mast_force: np.ndarray       #: (3,) N, MuJoCo world axes, the ship's force on the masthead
    wind_from_deg: float
    commands: np.ndarray         #: (6,) rad, the mixer commands (zero with the LPUs off)
    residual: float              #: N m, largest moment left
    stable: bool = False
    roots: list = field(default_factory=list)      #: named moored modes (dicts)
    constraint_roots: int = 0    #: the coupling's own fast roots, filtered out
    clearance: float = math.inf  #: m, lowest point above the ground
    lowest_geom: str = ""        #: the geom that is lowest
    state: np.ndarray | None = None

    @property
    def head_to_wind(self) -> bool:
        return abs(math.degrees(self.beta)) < 0.5

    @property
    def grounded(self) -> bool:
        """Part of the ship (hull, LPU or tail) is below the ground here: the free-hanging
        statics are not an equilibrium the ship can take (the ground would carry it)."""
        return self.clearance < 0.0

    def mast_load_lb(self) -> dict:
        return wind_frame_load(self.mast_force, self.wind_from_deg)

    def as_dict(self) -> dict:
        deg = 180.0 / math.pi
        return {"heading_deg": float(_wrap(self.psi * deg) % 360.0), "sideslip_deg": float(_wrap(self.beta * deg)),
                "theta_deg": float(self.theta * deg), "phi_deg": float(self.phi * deg), "stable": bool(self.stable),
                "mast_load_lb": self.mast_load_lb(), "clearance_ft": float(self.clearance / units.FT),
                "grounded": bool(self.grounded),
                "residual_lb_ft": self.residual / (units.LBF * units.FT),
                "modes": self.roots, "constraint_roots_filtered": self.constraint_roots}


@dataclass
class MooredTrim:
    """Every equilibrium found at one wind, and the one the ship rides at."""
    wind_speed: float            #: m/s
    wind_from_deg: float
    lpus: str
    heaviness: float             #: N
    equilibria: list
    converged: bool
    ship: Airship

    @property
    def riding(self) -> MooredEquilibrium | None:
        """The stable equilibrium the ship rides at: head to wind when that is stable,
        else the stable one of least sideslip (the positive one of a symmetric pair);
        never a grounded one."""
        stable = [e for e in self.equilibria if e.stable and not e.grounded]
        if not stable:
            return None
        return min(stable, key=lambda e: (not e.head_to_wind, round(abs(e.beta), 4), -e.beta))

    @property
    def head_to_wind(self) -> MooredEquilibrium | None:
        h = [e for e in self.equilibria if e.head_to_wind]
        return h[0] if h else None

    def apply(self, eq: MooredEquilibrium | None = None) -> None:
        """Put the ship at an equilibrium (default the riding one)."""
        eq = eq or self.riding or self.head_to_wind
        self.ship.set_state(eq.state)

    def as_dict(self) -> dict:
        out = {"converged": bool(self.converged), "wind_ft_s": self.wind_speed / units.FT,
               "wind_from_deg": self.wind_from_deg, "lpus": self.lpus,
               "heaviness_lb": self.heaviness / units.LBF,
               "equilibria": [e.as_dict() for e in self.equilibria]}
        r = self.riding
        out["riding"] = bool(r is not None)
        if r is not None:
            d = r.as_dict()
            for k in ("heading_deg", "sideslip_deg", "theta_deg", "phi_deg", "mast_load_lb"):
                out[k] = d[k]
        return out


def _set_controls(ship: Airship, cmd: np.ndarray) -> None:
    ship.data.ctrl[0:6] = cmd


class _Problem:
    """Residuals of the moored statics for a ship and a wind."""

    def __init__(self, ship: Airship, from_deg: float, hold: bool):
        self.ship, self.from_deg, self.hold = ship, from_deg, hold
        mp = ship.mass_properties()
        # moment scale: weight times the pivot arm (residual tolerance relative to it)
        self.scale = mp["mass"] * ship.vehicle.g * float(np.linalg.norm(ship.mooring.fitting_b - mp["cg_b"]))
        self.fscale = mp["mass"] * ship.vehicle.g

    def evaluate(self, psi: float, theta: float, phi: float, cmd: np.ndarray | None = None) -> np.ndarray:
        """[L, M, N] about the masthead in the heading frame (+ [vertical mast load, 0] with hold)."""
        ship = self.ship
        if cmd is not None:
            _set_controls(ship, cmd)
        place_on_mast(ship, psi, theta, phi)
        M = mast_moment(ship)
        c, s = math.cos(psi), math.sin(psi)
        Mh = np.array([c * M[0] + s * M[1], -s * M[0] + c * M[1], M[2]])
        return Mh / self.scale

    def vertical_load(self) -> float:
        return float(static_mast_force(self.ship)[2]) / self.fscale


#: Largest scaled moment (of weight times the pivot arm) accepted at an equilibrium.
_RES_TOL = 1e-7

#: Pitch offsets (deg) from the guess a stalled pitch-and-roll solve is restarted at.
_PITCH_RESTARTS_DEG = (5.0, -5.0, 10.0, -10.0, 20.0, -20.0, 30.0, -30.0, 45.0, -45.0)


def _solve(fun, x0: np.ndarray, tol: float = 1e-10) -> tuple[np.ndarray, float, bool]:
    from scipy.optimize import root
    sol = root(fun, x0, method="hybr", tol=tol)
    return sol.x, float(np.max(np.abs(sol.fun))), bool(sol.success)


def _solve_pitch_restarts(fun, x0: np.ndarray) -> tuple[np.ndarray, float, bool]:
    """:func:`_solve` on ``x = [theta, phi]``, restarted with the pitch moved off the guess
    if it stalls.

    The pitching moment about the masthead need not be monotonic in pitch: a heavy ship
    tail to the wind (2000 lb at 30 ft/s) has a deep minimum of it near 19 deg nose up that
    stays above zero (the root is at 40 deg), and MINPACK's ``hybr`` started below it
    stops there, "not making good progress", at a point that is no equilibrium. Of the
    restarts that converge to an upright attitude (pitch and roll within 90 deg: not the
    ship upside down, nor the same attitude a turn of an angle away), the one whose pitch
    is nearest the guess is taken (the branch the scan is following)."""
    x, res, ok = _solve(fun, x0)
    if ok and res < _RES_TOL:
        return x, res, True
    upright = (c for c in _restarts(fun, x0, 0, np.radians(_PITCH_RESTARTS_DEG), relative=True)
               if np.all(np.abs(c[0]) < 0.5 * math.pi))
    best = min(upright, key=lambda c: abs(c[0][0] - x0[0]), default=None)
    return (best[0], best[1], True) if best is not None else (x, res, False)


def _restarts(fun, x0: np.ndarray, i: int, angles, relative: bool):
    """The converged solves (``x``, residual) of :func:`_solve` started from ``x0`` with its
    angle ``i`` at each of ``angles`` (rad; off ``x0[i]`` if ``relative``), in that order."""
    for a in angles:
        x1 = np.array(x0, dtype=float)
        x1[i] = x1[i] + a if relative else a
        xt, rt, okt = _solve(fun, x1)
        if okt and rt < _RES_TOL:
            yield xt, rt


def moored_equilibria(ship: Airship, wind_speed: float, wind_from_deg: float = 0.0, *,
                      step_deg: float = 10.0, modes: bool = True, check_clearance: bool = True) -> MooredTrim:
    """Every equilibrium of the moored ship in a steady wind.

    Parameters
    ----------
    ship : Airship
        ``config="moored"`` (its mooring sets heaviness and LPU state).
    wind_speed : float
        m/s (0: still air; the heading is then neutral and the equilibrium is
        reported at ``wind_from_deg``).
    wind_from_deg : float
        Direction the wind blows from, deg (0 = north, 90 = east).
    step_deg : float
        Sideslip scan step, deg (at most 15: each sign change of the yawing
        moment between two samples is refined, so two equilibria closer than a
        step can be missed; the BQR's are 17.7 deg apart).
    modes : bool
        Linearize about each equilibrium and judge its stability.
    check_clearance : bool
        Raise :class:`ParameterError` (``mooring.mast_height_ft``) if the hull, an
        LPU or the tail is below the ground at the equilibrium the ship would ride
        at (or at every one); other equilibria below the ground are flagged
        ``grounded``.

    Returns
    -------
    MooredTrim
    """
    if ship.mooring is None:
        raise ValueError("moored_equilibria needs an Airship with config='moored'")
    check_range(step_deg, "step_deg", 0.5, 15.0, unit="deg")
    # The statics and modes of the ship hanging on its mast: the ground's contacts are
    # off while they are computed (an equilibrium below the ground is flagged, not solved
    # with the ground carrying it), and back on after.
    opt = ship.model.opt
    flags = int(opt.disableflags)
    opt.disableflags = flags | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    try:
        tr = _equilibria(ship, wind_speed, wind_from_deg, step_deg, modes)
    finally:
        opt.disableflags = flags
        mujoco.mj_forward(ship.model, ship.data)
    if check_clearance:
        _check_clearance(ship, tr)
    return tr


def _equilibria(ship: Airship, wind_speed: float, wind_from_deg: float, step_deg: float,
                modes: bool) -> MooredTrim:
    if not ship.moored:
        ship.data.eq_active[ship._eq_id] = 1
    ship.set_wind(WindField(earth_wind(wind_speed, wind_from_deg)))
    hold = ship.mooring.lpus == "hold"
    prob = _Problem(ship, wind_from_deg, hold)
    D = math.radians(wind_from_deg)
    cmd0 = np.zeros(6)

    def lateral(beta: float, guess: np.ndarray):
        psi = D - beta
        if hold:
            def f(x):
                cmd = cmd0.copy()
                cmd[2], cmd[4] = x[1], x[2]
                r = prob.evaluate(psi, 0.0, x[0], cmd)
                return [r[0], r[1], prob.vertical_load()]
        else:
            def f(x):
                r = prob.evaluate(psi, x[0], x[1])
                return r[:2]
            x, res, ok = _solve_pitch_restarts(f, guess)
            return x, ok
        x, res, ok = _solve(f, guess)
        return x, ok and res < _RES_TOL

    def full(x):
        if hold:
            cmd = cmd0.copy()
            cmd[2], cmd[4] = x[2], x[3]
            r = prob.evaluate(x[0], 0.0, x[1], cmd)
            return [r[0], r[1], r[2], prob.vertical_load()]
        r = prob.evaluate(*x)
        return r

    def unpack(x):
        if hold:
            cmd = cmd0.copy()
            cmd[2], cmd[4] = x[2], x[3]
            return x[0], 0.0, x[1], cmd
        return x[0], x[1], x[2], cmd0.copy()

    found: list[MooredEquilibrium] = []
    converged = True
    if wind_speed <= 0.0:
        x, _ = lateral(0.0, np.zeros(3 if hold else 2))
        xs = [np.concatenate([[D], x])]
    else:
        betas = np.radians(np.arange(-180.0, 180.0 + 0.5 * step_deg, step_deg))
        guess = np.zeros(3 if hold else 2)
        Ns, lats = [], []
        # start at head to wind and walk both ways, carrying the guess
        order = np.argsort(np.abs(betas), kind="stable")
        sol, lat_ok = {}, {}
        for i in order:
            b = betas[i]
            near = min(sol, key=lambda j: abs(betas[j] - b)) if sol else None
            g = sol[near] if near is not None else guess
            x, ok = lateral(b, g)
            sol[i], lat_ok[i] = x, ok
        for i in range(len(betas)):
            x = sol[i]
            if hold:
                cmd = cmd0.copy()
                cmd[2], cmd[4] = x[1], x[2]
                r = prob.evaluate(D - betas[i], 0.0, x[0], cmd)
            else:
                r = prob.evaluate(D - betas[i], x[0], x[1])
            Ns.append(r[2])
            lats.append(x)
        Ns = np.array(Ns)
        xs = []
        for i in range(len(betas) - 1):
            # on a symmetric heading (head or tail to wind) N is zero to the lateral solve's
            # accuracy, its sign whatever that solve's last digits make it
            small = lat_ok[i] and abs(Ns[i]) < _RES_TOL
            if small or Ns[i] * Ns[i + 1] < 0.0:
                w = 0.0 if small else Ns[i] / (Ns[i] - Ns[i + 1])
                b = betas[i] + w * (betas[i + 1] - betas[i])
                lat = lats[i] + w * (lats[i + 1] - lats[i])
                xs.append(np.concatenate([[D - b], lat]))
    eqs = []
    for x0 in xs:
        x, res, ok = _solve(full, x0)
        if not hold and not (ok and res < _RES_TOL):
            # the hull's pitch stiffness on the mast can be near zero at theta = 0 (head to a
            # strong wind: the Munk moment against the cross-flow drag, which grows as
            # alpha^2); start the pitch off zero on either side
            for xt, rt in _restarts(full, x0, 1, np.radians([-1.0, 1.0, -2.0, 2.0, -4.0, 4.0]), relative=False):
                x, res, ok = xt, rt, True
                break
        psi, theta, phi, cmd = unpack(x)
        beta = math.radians(_wrap(math.degrees(D - psi)))
        if any(abs(_wrap(math.degrees(beta - e.beta))) < 0.05 for e in eqs):
            continue
        full(x)                                   # leave the ship at the solution
        ok = ok and res < _RES_TOL
        converged &= ok
        e = MooredEquilibrium(psi=psi, theta=theta, phi=phi, beta=beta, mast_force=static_mast_force(ship),
                              wind_from_deg=wind_from_deg, commands=cmd, residual=res * prob.scale,
                              state=ship.get_state())
        e.clearance, e.lowest_geom = lowest_point(ship)
        if modes:
            e.roots, e.constraint_roots, e.stable = moored_modes(ship, zero_yaw_ok=wind_speed <= 0.0)
        eqs.append(e)
    found = sorted(eqs, key=lambda e: e.beta)
    return MooredTrim(wind_speed=wind_speed, wind_from_deg=wind_from_deg, lpus=ship.mooring.lpus,
                      heaviness=ship.mooring.heaviness, equilibria=found, converged=converged and bool(found),
                      ship=ship)


def _check_clearance(ship: Airship, tr: MooredTrim) -> None:
    """The mast is too short if the ship would rest below the ground: the equilibrium it
    rides at (stable; head to wind when stable) is grounded, or every one is. A grounded
    unstable equilibrium (e.g. tail to wind) is only flagged (``grounded``)."""
    cands = [e for e in tr.equilibria if e.stable] or tr.equilibria
    if not cands:
        return
    e = min(cands, key=lambda e: (not e.head_to_wind, round(abs(e.beta), 4), -e.beta))
    if e.grounded or all(x.grounded for x in tr.equilibria):
        z, name = e.clearance, e.lowest_geom
        h = ship.mooring.mast_height
        raise ParameterError(
            f"mooring.mast_height_ft: a {h / units.FT:.1f} ft mast is too short for the ship: at the "
            f"equilibrium (heading {math.degrees(e.psi) % 360.0:.1f} deg, pitch {math.degrees(e.theta):.1f} "
            f"deg, roll {math.degrees(e.phi):.1f} deg) {name} is {-z / units.FT:.1f} ft below the ground; "
            f"accepted: at least {(h - z) / units.FT:.1f} ft")


def moored_modes(ship: Airship, *, zero_yaw_ok: bool = False, tol: float = 1e-6,
                 A: np.ndarray | None = None) -> tuple[list, int, bool]:
    """Named moored modes about the ship's current (equilibrium) state.

    Returns
    -------
    modes : list of dict
        ``name`` (``weathervane``, ``pitch``, ``roll``; numbered when several
        roots share an axis), ``real_1_s``, ``imag_rad_s``, and for a pair
        ``omega_rad_s`` and ``zeta``; for a real root ``inv_T_1_s`` (the
        paper's 1/T, negative = unstable).
    constraint_roots : int
        The coupling's own fast roots filtered out (their eigenvectors move
        the fitting off the masthead).
    stable : bool
        Every named root has a negative real part (with ``zero_yaw_ok``, a
        yaw root at zero, the neutral heading of still air, is allowed).

    ``A`` (optional): a continuous-time system matrix whose first ``2 nv`` states
    are MuJoCo's tangent positions and velocities (e.g. with controller states
    appended); default the open loop at the current state.
    """
    from hla_mj.analysis.linearize import continuous_jacobians
    m, d = ship.model, ship.data
    if A is None:
        A, _ = continuous_jacobians(m, d)
    lam, V = np.linalg.eig(A)
    nv = m.nv
    a = ship.hull_dof
    jacp = np.zeros((3, nv))
    mujoco.mj_jacSite(m, d, jacp, None, d.site("mooring_fitting").id)
    R = d.xmat[ship.hull_id].reshape(3, 3)
    psi = math.atan2(-R[1, 0], R[0, 0])       # heading from the hull's x axis (world y is west)
    c, s = math.cos(psi), math.sin(psi)
    arm = float(np.linalg.norm(d.xpos[ship.hull_id] - d.site("masthead").xpos))
    kept, n_con = [], 0
    for k in range(len(lam)):
        dq = V[:nv, k]
        rot = dq[a + 3:a + 6]
        off = np.linalg.norm(jacp @ dq)
        if off > 0.5 * arm * np.linalg.norm(rot):
            n_con += 1
            continue
        if lam[k].imag < -1e-9:
            continue                               # one of each pair
        w = (R @ rot) * _FLIP                      # NED
        h = np.abs([c * w[0] + s * w[1], -s * w[0] + c * w[1], w[2]])
        kept.append((lam[k], ("roll", "pitch", "weathervane")[int(np.argmax(h))]))
    kept.sort(key=lambda t: (t[1], -abs(t[0])))
    names = [n for _, n in kept]
    out, stable = [], True
    count: dict = {}
    for lk, n in kept:
        count[n] = count.get(n, 0) + 1
        label = n if names.count(n) == 1 else f"{n} {count[n]}"
        row = {"name": label, "real_1_s": float(lk.real), "imag_rad_s": float(lk.imag)}
        if abs(lk.imag) > 1e-9:
            om = abs(lk)
            row.update(omega_rad_s=float(om), zeta=float(-lk.real / om))
        else:
            row["inv_T_1_s"] = float(-lk.real)
        out.append(row)
        neutral = zero_yaw_ok and n == "weathervane" and abs(lk) < 1e-4
        if lk.real > tol and not neutral:
            stable = False
    return out, n_con, stable


def moored_ship(vehicle=None, *, heaviness_lb: float | None = None, lpus: str | None = None,
                mooring=None, **kw) -> Airship:
    """An :class:`Airship` on its mast, the vehicle folder's mooring with some fields replaced
    (paper units: heaviness in lb; ``lpus`` ``off`` or ``hold``)."""
    from hla_mj.vehicle.definition import load_vehicle
    from hla_mj.vehicle.mooring import load_mooring
    v = vehicle if vehicle is not None else load_vehicle()
    moor = mooring if mooring is not None else load_mooring(v)
    changes = {}
    if heaviness_lb is not None:
        changes["heaviness"] = check_range(heaviness_lb, "--heaviness-lb", -1e6, 1e6, unit="lb") * units.LBF
    if lpus is not None:
        changes["lpus"] = lpus
    if changes:
        moor = moor.with_(**changes)
    return Airship(v, "moored", mooring=moor, **kw)


def moored_trim(wind_ft_s: float, wind_from_deg: float = 0.0, *, vehicle=None, heaviness_lb=None,
                lpus=None, modes: bool = True, ship: Airship | None = None) -> MooredTrim:
    """:func:`moored_equilibria` in paper units (wind in ft/s), on a new moored ship unless given."""
    V = check_range(wind_ft_s, "--wind-ft-s", 0.0, 300.0, unit="ft/s")
    check_range(wind_from_deg, "--wind-from-deg", -360.0, 360.0, unit="deg")
    ship = ship if ship is not None else moored_ship(vehicle, heaviness_lb=heaviness_lb, lpus=lpus)
    return moored_equilibria(ship, V * units.FT, wind_from_deg, modes=modes)


@dataclass
class MooredSweep:
    """Riding (and head-to-wind) equilibria against wind speed."""
    speeds_ft_s: np.ndarray
    trims: list

    def series(self, key: str, which: str = "riding") -> np.ndarray:
        """A riding-equilibrium quantity against speed: ``theta_deg``, ``phi_deg``, ``sideslip_deg``,
        ``heading_deg`` or a mast load component (``downwind``, ``crosswind``, ``up``, ``total``)."""
        out = []
        for t in self.trims:
            e = t.riding if which == "riding" else t.head_to_wind
            if e is None or (t.wind_speed <= 0.0 and key in ("sideslip_deg", "heading_deg")):
                out.append(np.nan)
                continue
            d = e.as_dict()
            out.append(d["mast_load_lb"][key] if key in d["mast_load_lb"] else d[key])
        return np.array(out, dtype=float)

    def mode_series(self, name: str, part: str, which: str = "riding") -> np.ndarray:
        out = []
        for t in self.trims:
            e = t.riding if which == "riding" else t.head_to_wind
            row = next((m for m in (e.roots if e else []) if m["name"] == name), None)
            out.append(np.nan if row is None else (row["real_1_s"] if part == "re" else row["imag_rad_s"]))
        return np.array(out, dtype=float)

    def mode_names(self, which: str = "riding") -> list:
        names: list = []
        for t in self.trims:
            e = t.riding if which == "riding" else t.head_to_wind
            for m in (e.roots if e else []):
                if m["name"] not in names:
                    names.append(m["name"])
        return names

    def as_dict(self) -> dict:
        rows = []
        for V, t in zip(self.speeds_ft_s, self.trims):
            d = t.as_dict()
            h = t.head_to_wind
            rows.append({"wind_ft_s": float(V), **{k: d.get(k) for k in ("converged", "heading_deg", "sideslip_deg",
                                                                            "theta_deg", "phi_deg", "mast_load_lb")},
                         "riding_modes": t.riding.roots if t.riding else [],
                         "head_to_wind_stable": bool(h.stable) if h else None,
                         "head_to_wind_modes": h.roots if h else [],
                         "n_equilibria": len(t.equilibria)})
        return {"sweep": rows}


def moored_sweep(speeds_ft_s, wind_from_deg: float = 0.0, *, vehicle=None, heaviness_lb=None,
                 lpus=None) -> MooredSweep:
    """:func:`moored_trim` at each wind speed (one ship reused)."""
    ship = moored_ship(vehicle, heaviness_lb=heaviness_lb, lpus=lpus)
    speeds = np.asarray(speeds_ft_s, dtype=float)
    trims = [moored_trim(float(V), wind_from_deg, ship=ship) for V in speeds]
    return MooredSweep(speeds_ft_s=speeds, trims=trims)


#: The equilibria a moored run can start at (:func:`moored_operating_point`).
MOORED_STARTS = ("riding", "head_to_wind")


def moored_operating_point(ship: Airship, condition, equilibrium: str = "riding"):
    """The riding equilibrium in a trim condition's steady wind, as an
    :class:`~hla_mj.analysis.trim.OperatingPoint` (for experiments on the mast).

    The condition's ``wind_speed`` and ``wind_from`` (with its ``psi``: the
    direction the wind blows from, from north) set the steady wind; speed,
    sideslip and climb must be zero (the ship is on the mast). The point's
    attitude is the riding equilibrium's (head to wind if no stable one), or
    with ``equilibrium="head_to_wind"`` the head-to-wind one, stable or not;
    ``extras["mooring"]`` holds that equilibrium (paper units).
    """
    from dataclasses import replace

    from hla_mj.analysis.trim import OperatingPoint
    if equilibrium not in MOORED_STARTS:
        raise ParameterError(f"trim.equilibrium: {equilibrium!r} is not one of {list(MOORED_STARTS)}")
    if condition.speed or condition.sideslip or condition.climb:
        raise ParameterError("trim: on the mast speed_ft_s, sideslip_deg and climb_ft_s must be 0 "
                             "(the steady wind is wind_ft_s from wind_from_deg)")
    from_deg = math.degrees(condition.wind_from + condition.psi)
    tr = moored_equilibria(ship, condition.wind_speed, from_deg)
    eq = tr.head_to_wind if equilibrium == "head_to_wind" else (tr.riding or tr.head_to_wind)
    if eq is None:
        raise ParameterError(f"trim: no moored {'head-to-wind ' if equilibrium == 'head_to_wind' else ''}"
                             f"equilibrium found at {condition.wind_speed / units.FT:g} ft/s")
    tr.apply(eq)
    d, loads = ship.data, ship.loads
    rot, prop = loads.rotor, loads.propeller
    z = np.zeros(4)
    rp = np.asarray(rot.power) if rot is not None else z
    pp = np.asarray(prop.power) if prop is not None else z
    mx = ship.mixer
    margin = np.minimum(mx.upper - loads.controls, loads.controls - mx.lower)
    cond = replace(condition, phi=eq.phi, theta=eq.theta, psi=eq.psi,
                   wind_from=math.radians(from_deg) - eq.psi)
    return OperatingPoint(
        config=ship.config, condition=cond, qpos=d.qpos.copy(), qvel=d.qvel.copy(), ctrl=d.ctrl.copy(),
        commands=d.ctrl[0:6].copy(), controls=loads.controls.copy(), limit_margin=margin,
        power=rp + pp, residual=d.qacc.copy(), rotor_power=rp.copy(), propeller_power=pp.copy(),
        rotor_thrust=(np.asarray(rot.thrust) if rot is not None else z).copy(),
        propeller_thrust=(np.asarray(prop.thrust) if prop is not None else z).copy(),
        converged=tr.converged, extras={"mooring": {k: v for k, v in eq.as_dict().items() if k != "modes"}},
        wind_e=earth_wind(condition.wind_speed, from_deg))


def yaw_loop_check(trim: MooredTrim, controller=None) -> dict:
    """With the LPUs holding (``lpus = "hold"``): does the flight control system's yaw loop
    (differential propeller collective) hold the ship head to wind?

    Linear check about the head-to-wind equilibrium: the open loop of
    ``mjd_transitionFD`` (the yaw command's column among the inputs) closed with
    the yaw loop of the controller file (``y = Kp (psi_ref - psi) - Kd r + I``,
    ``dI/dt = Ki (psi_ref - psi)``, gains scheduled at the wind speed as the
    airspeed; the heading reference is the wind's direction), the other loops
    open (their commands held at the equilibrium's). Output limits are not
    modelled (small perturbations).

    Returns
    -------
    dict
        ``stable`` (bool), ``modes`` (named as :func:`moored_modes`; the
        integrator's root joins the weathervane ones), ``open_loop_stable``,
        ``gains`` (``kp_deg_per_deg``, ``kd_deg_per_deg_per_s``, ``ki_deg_per_deg_s``).
    """
    from hla_mj.analysis.linearize import continuous_jacobians
    from hla_mj.control.controller_file import load_controller
    h = trim.head_to_wind
    if h is None:
        raise ValueError("no head-to-wind equilibrium")
    ship = trim.ship
    ship.set_state(h.state)
    m, d = ship.model, ship.data
    fcs = load_controller(controller, vehicle=ship.vehicle)
    g = fcs.at(trim.wind_speed)
    kp, kd, ki = float(g["kp"][5]), float(g["kd"][5]), float(g["ki"][5])
    A, B = continuous_jacobians(m, d)
    nv, a = m.nv, ship.hull_dof
    R = d.xmat[ship.hull_id].reshape(3, 3)
    c_psi = np.zeros(2 * nv)
    c_psi[a + 3:a + 6] = -R[2]               # yaw about the down axis from the body rotation vector
    c_r = np.zeros(2 * nv)
    c_r[nv + a + 5] = -1.0                   # body r (z down) from MuJoCo's z-up rate
    b = B[:, 5]                              # cmd_yaw
    n = 2 * nv
    Acl = np.zeros((n + 1, n + 1))
    Acl[:n, :n] = A + np.outer(b, -kp * c_psi - kd * c_r)
    Acl[:n, n] = b
    Acl[n, :n] = -ki * c_psi
    roots, n_con, stable = moored_modes(ship, A=Acl)
    # rad/rad = deg/deg; rad/(rad/s) = deg/(deg/s); Ki in 1/s either way
    return {"stable": bool(stable), "modes": roots, "constraint_roots_filtered": n_con,
            "open_loop_stable": bool(h.stable),
            "gains": {"kp_deg_per_deg": kp, "kd_deg_per_deg_per_s": kd, "ki_deg_per_deg_s": ki}}
