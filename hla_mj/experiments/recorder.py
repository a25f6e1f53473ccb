"""Named, unit-carrying channels of a simulation, recorded into preallocated arrays.

The paper's simulation could access "over 1000 states, component loads and
other dependent variables ... at each time step". :class:`Catalogue` makes
everything of an :class:`~hla_mj.simulation.airship.Airship` reachable by a name that ends
in its unit (paper units: ft, lb, deg, hp, s; ``_nd`` for a pure number):

* flight state of the vehicle c.g.: ``t_s``, ``u_ft_s``, ``v_ft_s``,
  ``w_ft_s``, ``p_deg_s``, ``q_deg_s``, ``r_deg_s``, ``phi_deg``,
  ``theta_deg``, ``psi_deg``, ``h_ft``, ``hdot_ft_s``, ``airspeed_ft_s``,
  ``alpha_deg``, ``beta_deg`` (:data:`BASIC` are the first 13), position
  and ground velocity (``north_ft``, ``vn_ft_s``, ...);
* inputs: ``cmd_<surge|sway|heave|roll|pitch|yaw>_deg``, the direct
  additions ``ctl_<control>_deg``, the gust channels ``gust_hull_u_ft_s``
  ...; the 16 applied controls ``<control>_deg`` (e.g.
  ``lpu1_rotor_collective_deg``) and their limit flags ``<control>_clipped_nd``;
* every component point (``hull``, ``tail_right``, ``tail_left``,
  ``rotor1..4``, ``prop1..4``, ``payload`` when rigid): velocity relative
  to the air ``<pt>_vrel_<u|v|w>_ft_s``, local ``<pt>_airspeed_ft_s``,
  ``<pt>_alpha_deg``, ``<pt>_beta_deg``, force ``<pt>_force_<x|y|z>_lb``,
  moment ``<pt>_moment_<l|m|n>_ft_lb``, wind ``<pt>_wind_<n|e|d>_ft_s``;
* each rotor ``rotor<i>_<field>`` and propeller ``prop<i>_<field>`` for
  every field of :class:`~hla_mj.forces.rotor.RotorLoads` and
  :class:`~hla_mj.forces.propeller.PropellerLoads` (thrust, power, torque,
  inflow, flapping, ...), power per LPU and in total, totals of force and
  moment about the c.v., buoyancy;
* slung payload: cable tensions, stretches and lengths, the payload's
  aerodynamic loads, its attitude, rates, velocity and position relative
  to the hull;
* the raw MuJoCo state ``mj_qpos<i>_si``, ``mj_qvel<i>_si``, ``mj_qacc<i>_si``;
* controller internals, when a controller provides ``channels()``.

The catalogue is generated from these structures, not listed by hand, so a
new load field becomes a channel by itself. :class:`Recorder` records a
chosen subset at a chosen decimation into a preallocated array: per sample
it evaluates only the sources the chosen channels come from, each a few
array operations. Load channels are those of the last force evaluation;
the recorder calls ``mj_forward`` before a sample that needs them, so that
loads and state belong to the same instant (one extra force evaluation
per recorded sample, i.e. 1/4 of a step's cost per sample with RK4).

:class:`Recording` holds the result and saves it as Parquet (Apache Arrow
columnar format, read directly by ``pandas.read_parquet``, polars, R's
arrow, ...), with the units as column metadata and the run's metadata
(vehicle, experiment, versions, seed, stop reason) in the file's metadata.
"""
from __future__ import annotations

import difflib
import fnmatch
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import mujoco
import numpy as np

from hla_mj.core import units
from hla_mj.core.frames import S, euler_from_R
from hla_mj.core.validation import ParameterError
from hla_mj.forces.hull_stations import COMPONENTS
from hla_mj.forces.mixer import COMMANDS, CONTROL_NAMES, FIN_CONTROL_NAMES, SPEED_CONTROL_NAMES
from hla_mj.simulation.kernel_layout import N_CTRL, W_PAYLOAD, W_SLING

__all__ = ["BASIC", "Channel", "Catalogue", "Recorder", "Recording", "channel_groups", "PartWriter",
           "RunningStats", "memory_budget",
           "POINT_NAMES"]

#: The basic channels, named exactly so.
BASIC = ("t_s", "u_ft_s", "v_ft_s", "w_ft_s", "p_deg_s", "q_deg_s", "r_deg_s", "phi_deg",
         "theta_deg", "psi_deg", "h_ft", "hdot_ft_s", "airspeed_ft_s")
#: Catalogue sources the step writes only while asked (``hull_stations.on``, at a sample).
HULL_STATION_SOURCES = ("hull_stations", "hull_strips", "energy_state")
#: Names of the component points (rows of ``Airship.points_b``).
POINT_NAMES = ("hull", "tail_right", "tail_left", "rotor1", "rotor2", "rotor3", "rotor4",
               "prop1", "prop2", "prop3", "prop4", "payload")

_FT = 1.0 / units.FT
_DEG = 1.0 / units.DEG
_LB = 1.0 / units.LBF
_FTLB = 1.0 / units.FT_LBF
_HP = 1.0 / units.HP
_FLIP = np.array([1.0, -1.0, -1.0])

# Units (and the SI -> unit factor) of the load fields, by field name.
_ROTOR_FIELDS = {
    "thrust": ("lb", _LB), "power": ("hp", _HP), "torque": ("ft_lb", _FTLB),
    "power_induced": ("hp", _HP), "power_profile": ("hp", _HP), "power_parasite": ("hp", _HP),
    "inflow_ratio": ("nd", 1.0), "induced_inflow_ratio": ("nd", 1.0),
    "advance_ratio": ("nd", 1.0), "coning": ("deg", _DEG), "flap_lon": ("deg", _DEG),
    "flap_lat": ("deg", _DEG), "thrust_coefficient": ("nd", 1.0),
}
_UNIT_TEXT = {"s": "s", "ft_s": "ft/s", "deg_s": "deg/s", "deg": "deg", "ft": "ft", "lb": "lb",
              "ft_lb": "ft lb", "hp": "hp", "nd": "-", "si": "SI", "ft_s2": "ft/s^2",
              "deg_s2": "deg/s^2", "lb_ft2": "lb/ft^2", "rpm": "rpm"}
#: The unit suffixes, longest first (``_ft_s`` before ``_s``), with their text.
_SUFFIXES = [("_" + k, _UNIT_TEXT[k]) for k in sorted(_UNIT_TEXT, key=len, reverse=True)]
_PSF = units.FT ** 2 / units.LBF        # Pa -> lb/ft^2


@dataclass(frozen=True)
class Channel:
    """One recordable variable.

    Attributes
    ----------
    name : str
        Ends in its unit (``theta_deg``).
    unit : str
        Human-readable unit (``deg``, ``ft/s``, ``-``).
    description : str
    source : str
        Name of the source array it is taken from.
    index : int
        Position in that source's flat array.
    scale : float
        Factor from the source's SI value to ``unit``.
    """
    name: str
    unit: str
    description: str
    source: str
    index: int
    scale: float


@dataclass
class _Source:
    name: str
    fn: Callable[[Any], np.ndarray]
    needs_forward: bool


def _hull_motion(s):
    """The hull's rotation (FLU -> world), origin velocity (world) and body rates (FLU)."""
    if s.hull_free:
        d = s.data
        a = s.hull_dof
        return d.xmat[s.hull_id].reshape(3, 3), d.qvel[a:a + 3], d.qvel[a + 3:a + 6]
    return s._R_fixed, np.zeros(3), np.zeros(3)


def _unit_of(name: str) -> str:
    for suf, text in _SUFFIXES:
        if name.endswith(suf):
            return text
    raise AssertionError(f"channel {name!r} has no unit suffix")


class Catalogue:
    """Every channel of a ship, by name (see the module notes).

    Parameters
    ----------
    ship : hla_mj.simulation.airship.Airship
    controller : object, optional
        A controller with ``channels() -> {name: callable() -> float}``
        (names ending in a unit suffix); its internals become channels.
    """

    def __init__(self, ship, controller=None):
        self.ship = ship
        self.channels: dict[str, Channel] = {}
        self.sources: dict[str, _Source] = {}
        self._groups: dict | None = None
        self._build(ship)
        if controller is not None and hasattr(controller, "channels"):
            self._add_controller(controller)

    # -- construction ---------------------------------------------------------------
    def _add(self, source: str, fn, needs_forward: bool, names: Sequence[str],
             descriptions: Sequence[str], scales) -> None:
        self.sources[source] = _Source(source, fn, needs_forward)
        self._groups = None
        scales = np.broadcast_to(np.asarray(scales, dtype=float), (len(names),))
        for i, (n, dsc) in enumerate(zip(names, descriptions)):
            if n in self.channels:
                raise AssertionError(f"duplicate channel {n}")
            self.channels[n] = Channel(n, _unit_of(n), dsc, source, i, float(scales[i]))

    def _build(self, ship) -> None:
        m = ship.model
        npt = len(ship.points_b)
        pts = POINT_NAMES[:npt]

        # flight state (the Airship's own definition)
        keys = list(ship.flight_state().keys())
        self._add("flight_state", lambda s: np.fromiter(s.flight_state().values(), float, len(keys)),
                  False, keys, [_FLIGHT_STATE_TEXT.get(k, f"vehicle c.g. {k} (Airship.flight_state)")
                                for k in keys], 1.0)

        # position and ground velocity of the c.g., NED
        def nav(s):
            d = s.data
            R, v_o, w = _hull_motion(s)
            x = (d.xpos[s.hull_id] + R @ s.cg_flu) * _FLIP
            v = (v_o + R @ np.cross(w, s.cg_flu)) * _FLIP
            return np.concatenate([x, v, [math.hypot(v[0], v[1])]])
        names = ["north_ft", "east_ft", "down_ft", "vn_ft_s", "ve_ft_s", "vd_ft_s", "ground_speed_ft_s"]
        self._add("nav", nav, False, names, ["c.g. position north", "c.g. position east",
                  "c.g. position down", "c.g. velocity north", "c.g. velocity east",
                  "c.g. velocity down", "horizontal ground speed"], _FT)

        # inputs (ctrl channels)
        cmd = [f"cmd_{c}_deg" for c in COMMANDS]
        ctl = [f"ctl_{c}_deg" for c in CONTROL_NAMES]
        gst = [f"gust_{g}_{a}_ft_s" for g in ("hull", "tail") for a in "uvw"]
        # the paper's other control points (issue 27): fin commands, rotor and propeller speeds
        fin = [f"ctl_{c}_deg" for c in FIN_CONTROL_NAMES]
        spd = [f"ctl_{c}_rpm" for c in SPEED_CONTROL_NAMES]
        self._add("ctrl", lambda s: s.data.ctrl[:N_CTRL], False, cmd + ctl + gst + fin + spd,
                  [f"mixer command {c}" for c in COMMANDS]
                  + [f"direct addition to {c}" for c in CONTROL_NAMES]
                  + [f"gust input channel at the {g}, body {a}" for g in ("hull", "tail") for a in "uvw"]
                  + [f"fin command {c[4:]} (onto the tail panels' surfaces)" for c in FIN_CONTROL_NAMES]
                  + [f"{c[:4]} {c[5:-6]} speed above its rated speed" for c in SPEED_CONTROL_NAMES],
                  [_DEG] * 22 + [_FT] * 6 + [_DEG] * 3 + [1.0 / units.RPM] * 8)

        # applied controls and limit flags
        self._add("controls", lambda s: s.loads.controls, True, [f"{c}_deg" for c in CONTROL_NAMES],
                  [f"applied control {c} (after the limits)" for c in CONTROL_NAMES], _DEG)
        self._add("clipped", lambda s: s.loads.clipped.astype(float), True,
                  [f"{c}_clipped_nd" for c in CONTROL_NAMES],
                  [f"{c} at its upper (+1) or lower (-1) limit" for c in CONTROL_NAMES], 1.0)

        # component points: relative velocity, local air data, loads
        def point_air(s):
            v = s.loads.v_rel_b
            V = np.sqrt((v * v).sum(1))
            return np.concatenate([v.ravel(), V, np.arctan2(v[:, 2], v[:, 0]),
                                   np.arctan2(v[:, 1], v[:, 0])])
        names = ([f"{p}_vrel_{a}_ft_s" for p in pts for a in "uvw"] + [f"{p}_airspeed_ft_s" for p in pts]
                 + [f"{p}_alpha_deg" for p in pts] + [f"{p}_beta_deg" for p in pts])
        desc = ([f"{p} velocity relative to the local air, body {a}" for p in pts for a in "uvw"]
                + [f"{p} local airspeed" for p in pts] + [f"{p} local angle of attack atan(w/u)" for p in pts]
                + [f"{p} local sideslip atan(v/u)" for p in pts])
        self._add("point_air", point_air, True, names, desc, [_FT] * (4 * npt) + [_DEG] * (2 * npt))
        self._add("point_force", lambda s: s.loads.force_b.ravel(), True,
                  [f"{p}_force_{a}_lb" for p in pts for a in "xyz"],
                  [f"force at {p}, body {a}" for p in pts for a in "xyz"], _LB)
        self._add("point_moment", lambda s: s.loads.moment_b.ravel(), True,
                  [f"{p}_moment_{a}_ft_lb" for p in pts for a in "lmn"],
                  [f"moment at {p} about it, body {a}" for p in pts for a in "lmn"], _FTLB)

        # each point's local dynamic pressure and its force in the local wind axes: x_w along
        # the air-relative velocity, z_w the stability axis (-sin a, 0, cos a) (a = atan(w/u),
        # in the body x-z plane, normal to x_w), y_w = z_w x x_w; drag -F.x_w, side force
        # F.y_w, lift -F.z_w (the loads of the same evaluation: lift and drag of a tail panel,
        # a propeller or the hull as the local air sees them)
        rho = ship.vehicle.rho

        def point_aero(s):
            v = s.loads.v_rel_b
            F = s.loads.force_b
            V = np.sqrt((v * v).sum(1))
            out = np.zeros(4 * npt)
            for i in range(npt):
                out[i] = 0.5 * rho * V[i] * V[i]
                if V[i] <= 0.0:
                    out[3 * npt + i] = -F[i, 2]
                    continue
                xw = v[i] / V[i]
                a = math.atan2(v[i, 2], v[i, 0])
                zw = np.array([-math.sin(a), 0.0, math.cos(a)])
                yw = np.cross(zw, xw)
                out[npt + i] = -(F[i] @ xw)
                out[2 * npt + i] = F[i] @ yw
                out[3 * npt + i] = -(F[i] @ zw)
            return out
        self._add("point_aero", point_aero, True,
                  [f"{p}_qbar_lb_ft2" for p in pts] + [f"{p}_drag_lb" for p in pts]
                  + [f"{p}_side_force_lb" for p in pts] + [f"{p}_lift_lb" for p in pts],
                  [f"{p} local dynamic pressure 0.5 rho V^2" for p in pts]
                  + [f"{p} drag: force along the local relative wind (wind axes)" for p in pts]
                  + [f"{p} side force (local wind axes, right +)" for p in pts]
                  + [f"{p} lift: force normal to the local relative wind in the body x-z plane, up +"
                     for p in pts], [_PSF] * npt + [_LB] * (3 * npt))

        # the power of each component's loads on the vehicle, F.v + M.omega (v the point's
        # inertial velocity, body axes): what each component does to the vehicle's energy,
        # as the evaluation computed it (hla_mj.simulation.work.component_powers)
        def load_power(s):
            P = s._forces.out.load_power[:npt]
            return np.concatenate([P, [P.sum()]])
        self._add("load_power", load_power, True,
                  [f"{p}_load_power_hp" for p in pts] + ["total_load_power_hp"],
                  [f"power of the loads at {p} on the vehicle, F.v + M.omega" for p in pts]
                  + ["power of every component load on the vehicle"], _HP)

        # the work of each component since the run's start, integrated by the step with the
        # integrator's own quadrature (hla_mj.simulation.work.integrate_work)
        slots = list(range(npt)) + ([W_PAYLOAD, W_SLING] if ship.payload_free else [])

        def work(s):
            Wk = s._forces.out.work[slots]
            return np.concatenate([Wk, [Wk.sum()]])
        wdesc = [f"work of the loads at {p} on the vehicle since the run's start (the time integral of "
                 f"{p}_load_power_hp)" for p in pts]
        wdesc[0] = ("work of the hull's loads since the run's start: its aerodynamics and the apparent mass's "
                    "non-ideal part (the ideal part is kinetic energy, energy_apparent_mass_kinetic_ft_lb)")
        wnames = [f"work_{p}_ft_lb" for p in pts]
        if ship.payload_free:
            wnames += ["work_payload_ft_lb", "work_sling_ft_lb"]
            wdesc += ["work of the slung container's own loads (aerodynamics, its apparent mass's non-ideal "
                      "part) since the run's start",
                      "work of the sling cables' pull on hull and container since the run's start, "
                      "-integral of sum T dL/dt (the stored part is energy_sling_elastic_ft_lb, the rest the "
                      "cables' damping)"]
        self._add("work", work, False, wnames + ["work_total_ft_lb"],
                  wdesc + ["work of every component since the run's start: in flight (no mast, no ground "
                           "contact) energy_mechanical_ft_lb - energy_sling_elastic_ft_lb changes by it "
                           "(to the integrator's error)"], _FTLB)

        bound = {}      # the wind field's evaluator for the points, rebound if the field changes

        def point_wind(s):
            if s.wind.is_calm:
                return np.zeros(3 * npt)
            d = s.data
            R = d.xmat[s.hull_id].reshape(3, 3) if s.hull_free else s._R_fixed
            p_w = d.xpos[s.hull_id] + s._r_flu @ R.T
            if bound.get("of") is not s.wind:
                bound["of"], bound["eval"] = s.wind, s.wind.bind(s.point_groups)
            return bound["eval"](d.time, p_w * _FLIP).ravel().copy()
        self._add("point_wind", point_wind, False, [f"{p}_wind_{a}_ft_s" for p in pts for a in "ned"],
                  [f"wind at {p}, earth {a} (wind field, not the gust ctrl channels)"
                   for p in pts for a in ("north", "east", "down")], _FT)

        # rotors and propellers
        from hla_mj.forces.propeller import PropellerLoads
        from hla_mj.forces.rotor import RotorLoads
        for kind, cls, attr in (("rotor", RotorLoads, "rotor"), ("prop", PropellerLoads, "propeller")):
            fields = [f for f in cls._fields if f in _ROTOR_FIELDS]
            scales = [_ROTOR_FIELDS[f][1] for f in fields for _ in range(4)]

            def fn(s, attr=attr, fields=fields):
                L = getattr(s.loads, attr)
                if L is None:
                    return np.zeros(4 * len(fields))
                return np.concatenate([np.asarray(getattr(L, f), dtype=float).reshape(4) for f in fields])
            self._add(kind, fn, True,
                      [f"{kind}{i + 1}_{f}_{_ROTOR_FIELDS[f][0]}" for f in fields for i in range(4)],
                      [f"{'rotor' if kind == 'rotor' else 'propeller'} {i + 1} {f.replace('_', ' ')}"
                       for f in fields for i in range(4)], scales)

        # each unit's force and moment on the airframe at its hub (body axes): a rotor's H and Y
        # forces are the x and y parts (shaft along body z), a propeller's normal forces y and z
        for kind, attr, word in (("rotor", "rotor", "rotor"), ("prop", "propeller", "propeller")):
            def hub(s, attr=attr):
                L = getattr(s.loads, attr)
                if L is None:
                    return np.zeros(24)
                return np.concatenate([np.asarray(L.force_b).ravel(), np.asarray(L.moment_b).ravel()])
            self._add(f"{kind}_hub", hub, True,
                      [f"{kind}{i + 1}_hub_force_{a}_lb" for i in range(4) for a in "xyz"]
                      + [f"{kind}{i + 1}_hub_moment_{a}_ft_lb" for i in range(4) for a in "lmn"],
                      [f"{word} {i + 1} force on the airframe at its hub, body {a}" for i in range(4) for a in "xyz"]
                      + [f"{word} {i + 1} moment on the airframe about its hub, body {a}"
                         for i in range(4) for a in "lmn"], [_LB] * 12 + [_FTLB] * 12)

        def power(s):
            r, p = s.loads.rotor, s.loads.propeller
            pw = (np.zeros(4) if r is None else np.asarray(r.power)) + \
                 (np.zeros(4) if p is None else np.asarray(p.power))
            return np.concatenate([pw, [pw.sum()]])
        self._add("power", power, True, [f"lpu{i + 1}_power_hp" for i in range(4)] + ["total_power_hp"],
                  [f"LPU {i + 1} shaft power (rotor + propeller)" for i in range(4)] + ["total shaft power"],
                  _HP)

        # the drive trains ([drive_train] enabled; hla_mj.forces.drive_train): each shaft's speed,
        # its engine torque and governor integrator, each engine's power (the step's outputs)
        if ship.drive_train:
            dnames, ddesc, dscale = drive_train_channels()
            self._add("drive_train", lambda s: drive_train_values(s._forces.out, s.data.act), True,
                      dnames, ddesc, dscale)

        def totals(s):
            L = s.loads
            F = L.force_b.sum(0)
            M = (np.cross(s.points_b, L.force_b) + L.moment_b).sum(0)
            return np.concatenate([F, M, [L.buoyancy]])
        self._add("totals", totals, True,
                  ["total_force_x_lb", "total_force_y_lb", "total_force_z_lb", "total_moment_l_ft_lb",
                   "total_moment_m_ft_lb", "total_moment_n_ft_lb", "buoyancy_lb"],
                  [f"sum of the component forces, body {a}" for a in "xyz"]
                  + [f"sum of the component moments about the c.v., body {a}" for a in "lmn"]
                  + ["buoyancy (gross static lift)"], [_LB] * 3 + [_FTLB] * 3 + [_LB])

        # body-axis accelerations of the hull c.v.
        if ship.hull_free:
            def accel(s):
                d = s.data
                a = s.hull_dof
                R = d.xmat[s.hull_id].reshape(3, 3)
                return np.concatenate([(d.qacc[a:a + 3] @ R) * _FLIP, d.qacc[a + 3:a + 6] * _FLIP])
            self._add("accel", accel, True,
                      ["ax_cv_ft_s2", "ay_cv_ft_s2", "az_cv_ft_s2", "pdot_deg_s2", "qdot_deg_s2", "rdot_deg_s2"],
                      [f"inertial acceleration of the hull c.v., body {a}" for a in "xyz"]
                      + [f"angular acceleration, body {a}" for a in "xyz"], [_FT] * 3 + [_DEG] * 3)

        # the hull's structural loads at its stations (hla_mj.forces.hull_stations), computed by
        # the step itself at a sample that records them (Recorder: HULL_STATION_SOURCES)
        if ship.hull_free:
            self._add_hull_stations(ship)

        # slung payload
        if ship.payload_free:
            cab = list(ship.vehicle.payload.sling.names)
            ids = ship.cable_ids
            rest = ship.vehicle.payload.sling.rest_length

            def cables(s):
                T = s.loads.cable_tension if s.loads.cable_tension is not None else np.zeros(len(ids))
                Ln = s.data.ten_length[ids]
                return np.concatenate([T, Ln, Ln - rest])
            self._add("cables", cables, True,
                      [f"cable_{c}_tension_lb" for c in cab] + [f"cable_{c}_length_ft" for c in cab]
                      + [f"cable_{c}_stretch_ft" for c in cab],
                      [f"cable {c} tension" for c in cab] + [f"cable {c} length" for c in cab]
                      + [f"cable {c} stretch beyond its rest length" for c in cab],
                      [_LB] * len(cab) + [_FT] * (2 * len(cab)))

            hs = np.array([m.site(f"hull_{c}").id for c in cab])
            ps = np.array([m.site(f"payload_{c}").id for c in cab])

            def cable_geometry(s):
                d = s.data
                dv = (d.site_xpos[ps] - d.site_xpos[hs]) * _FLIP
                n = np.sqrt((dv * dv).sum(1))
                return np.concatenate([d.ten_velocity[ids], (dv / n[:, None]).ravel()])
            self._add("cable_geometry", cable_geometry, True,
                      [f"cable_{c}_stretch_rate_ft_s" for c in cab]
                      + [f"cable_{c}_dir_{a}_nd" for c in cab for a in "ned"],
                      [f"cable {c} rate of stretch" for c in cab]
                      + [f"cable {c} direction from the hull's attachment to the payload's, earth {a}"
                         for c in cab for a in ("north", "east", "down")],
                      [_FT] * len(cab) + [1.0] * (3 * len(cab)))

            def payload_loads(s):
                f = s.loads.payload_force_b
                mo = s.loads.payload_moment_b
                return np.concatenate([np.zeros(3) if f is None else f, np.zeros(3) if mo is None else mo])
            self._add("payload_loads", payload_loads, True,
                      [f"payload_force_{a}_lb" for a in "xyz"] + [f"payload_moment_{a}_ft_lb" for a in "lmn"],
                      [f"payload aerodynamic force, payload axes {a}" for a in "xyz"]
                      + [f"payload aerodynamic moment, payload axes {a}" for a in "lmn"],
                      [_LB] * 3 + [_FTLB] * 3)

            def payload_state(s):
                d = s.data
                b = s.payload_dof
                Rp = d.xmat[s.payload_id].reshape(3, 3)
                v = (d.qvel[b:b + 3] @ Rp) * _FLIP
                w = d.qvel[b + 3:b + 6] * _FLIP
                eul = euler_from_R(S @ Rp @ S)
                if s.hull_free:
                    Rh = d.xmat[s.hull_id].reshape(3, 3)
                else:
                    Rh = s._R_fixed
                rel = ((d.xpos[s.payload_id] - d.xpos[s.hull_id]) @ Rh) * _FLIP
                h = d.xpos[s.payload_id][2]
                return np.concatenate([v, w, eul, rel, [h, s.payload_height(), s.hook_offset()]])
            names = (["payload_u_ft_s", "payload_v_ft_s", "payload_w_ft_s", "payload_p_deg_s",
                      "payload_q_deg_s", "payload_r_deg_s", "payload_phi_deg", "payload_theta_deg",
                      "payload_psi_deg", "payload_x_rel_ft", "payload_y_rel_ft", "payload_z_rel_ft",
                      "payload_cg_h_ft", "payload_h_ft", "hook_offset_ft"])
            desc = ([f"payload c.g. velocity, payload axes {a}" for a in "uvw"]
                    + [f"payload angular rate {a}" for a in "pqr"]
                    + [f"payload attitude {a}" for a in ("phi", "theta", "psi")]
                    + [f"payload c.g. relative to the hull c.v., hull axes {a}" for a in "xyz"]
                    + ["payload c.g. height above the ground plane",
                       "payload height above the ground: the container's lowest corner",
                       "hook offset: horizontal distance of the hull's sling attachment point (mean of the "
                       "hull cable points) from the container c.g."])
            self._add("payload_state", payload_state, False, names, desc,
                      [_FT] * 3 + [_DEG] * 6 + [_FT] * 6)

            def sling_state(s):
                T = s.loads.cable_tension
                taut = float(T is not None and np.any(np.asarray(T) > 0.0))
                return np.array([float(s.sling_attached), taut * float(s.sling_attached),
                                 s.payload_ground_force()])
            self._add("sling_state", sling_state, True,
                      ["sling_attached_nd", "sling_taut_nd", "payload_ground_force_lb"],
                      ["sling attached (1) or released (0)", "some cable carries load (1) or every one is slack (0)",
                       "normal contact force of the ground on the container (0 without ground contact)"],
                      [1.0, 1.0, _LB])

        # the mast's coupling (moored)
        if getattr(ship, "mooring", None) is not None:
            def mooring(s):
                F = s.mast_force() * _FLIP                  # NED, the ship's force on the masthead
                return np.concatenate([F, [np.linalg.norm(F), float(s.moored)]])
            self._add("mooring", mooring, True,
                      ["mast_load_north_lb", "mast_load_east_lb", "mast_load_down_lb", "mast_load_total_lb",
                       "mooring_coupled_nd"],
                      [f"force of the ship on the masthead, earth {a}" for a in ("north", "east", "down")]
                      + ["magnitude of the mast load", "nose coupling on (1) or released (0)"],
                      [_LB] * 4 + [1.0])

        # raw MuJoCo state
        nq, nv = m.nq, m.nv
        self._add("mj", lambda s: np.concatenate([s.data.qpos, s.data.qvel, s.data.qacc]), False,
                  [f"mj_qpos{i}_si" for i in range(nq)] + [f"mj_qvel{i}_si" for i in range(nv)]
                  + [f"mj_qacc{i}_si" for i in range(nv)],
                  [f"MuJoCo qpos[{i}] (m or quaternion)" for i in range(nq)]
                  + [f"MuJoCo qvel[{i}] (m/s or rad/s, MuJoCo axes)" for i in range(nv)]
                  + [f"MuJoCo qacc[{i}] (of the last force evaluation)" for i in range(nv)], 1.0)

    def _add_hull_stations(self, ship) -> None:
        from hla_mj.forces.hull_stations import QUANTITIES
        st = ship._forces.block.hull_stations
        n = int(st.count)
        x_nose = [(float(st.half_length) - float(x)) * _FT for x in st.x_cut[:n]]
        qty = {"axial": ("lb", _LB, "axial force N (forward +)"),
               "shear_y": ("lb", _LB, "lateral shear force V_y (right +)"),
               "shear_z": ("lb", _LB, "vertical shear force V_z (down +)"),
               "torsion": ("ft_lb", _FTLB, "torsion T (about body x)"),
               "bending_m": ("ft_lb", _FTLB, "vertical-plane bending moment M_y (about body y, nose up +)"),
               "bending_n": ("ft_lb", _FTLB, "lateral-plane bending moment M_z (about body z, nose right +)")}
        what = {"total": "every load", "aero": "the hull's aerodynamic loads",
                "static": "buoyancy and the weights", "inertia": "the inertia (d'Alembert) loads and the "
                "apparent mass's reaction", "lpu": "the LPUs', tail panels' (and a rigid payload's) loads",
                "sling": "the sling cables' pulls",
                "constraint": "the mast coupling's and the ground contacts' constraint forces"}
        names, desc, scales = [], [], []
        for ci, comp in enumerate(COMPONENTS):
            tag = "" if comp == "total" else f"{comp}_"
            for k in range(n):
                for q in QUANTITIES:
                    unit, sc, text = qty[q]
                    names.append(f"hull_st{k:02d}_{tag}{q}_{unit}")
                    desc.append(f"hull station {k} ({x_nose[k]:.1f} ft aft of the nose): {text} of {what[comp]} "
                                "on the hull forward of the station, about the section centre")
                    scales.append(sc)

        def stations(s):            # (component, station, quantity), as the names
            return s._forces.out.hull_stations[:, :n, :].ravel()
        self._add("hull_stations", stations, True, names, desc, scales)

        hp = ship._hull_p
        ns = int(hp.strip_count)
        xs = [float(x) * _FT for x in hp.x_stations[:ns]]
        xb = [float(x) * _FT for x in st.bay_x[1, :n - 1]]

        def strips(s):
            o = s._forces.out
            return np.concatenate([o.hull_strips[:ns].ravel(), o.hull_bays[:n - 1].ravel(), o.hull_relief[6:12]])
        parts = ("hull_kinetic", "apparent_mass_kinetic", "hull_weight_potential", "hull_buoyancy_potential",
                 "payload_kinetic", "payload_weight_potential", "payload_buoyancy_potential", "sling_elastic",
                 "mechanical")
        text = ("kinetic energy of the hull and the bodies it carries (rigid)",
                "kinetic energy of the apparent mass (the air moved with the hull)",
                "potential energy of the hull's weights (m g z of their c.g.)",
                "potential energy of the hull's buoyancy (-B z of the c.v.)",
                "kinetic energy of the slung payload", "potential energy of the payload's weight",
                "potential energy of the payload's buoyancy", "elastic energy stored in the sling cables",
                "total mechanical energy (the sum of the energy channels)")
        self._add("energy_state", lambda s: s._forces.out.energy, True,
                  [f"energy_{p}_ft_lb" for p in parts], list(text), _FTLB)
        self._add("hull_strips", strips, True,
                  [f"hull_strip{i:02d}_crossflow_{a}_lb" for i in range(ns) for a in "yz"]
                  + [f"hull_bay{k:02d}_potential_{a}_lb" for k in range(n - 1) for a in "xyz"]
                  + [f"apparent_mass_force_{a}_lb" for a in "xyz"]
                  + [f"apparent_mass_moment_{a}_ft_lb" for a in "lmn"],
                  [f"hull strip {i} ({xs[i]:+.1f} ft from the c.v.): viscous cross-flow force, body {a}"
                   for i in range(ns) for a in "yz"]
                  + [f"hull bay {k} (centroid {xb[k]:+.1f} ft from the c.v.): the hull's aerodynamic load "
                     f"other than the strips' cross-flow (axial drag, potential flow, Kirchhoff terms) "
                     f"spread as the section area, body {a}" for k in range(n - 1) for a in "xyz"]
                  + [f"the apparent mass's reaction -A a on the hull, body {a}" for a in "xyz"]
                  + [f"the apparent mass's reaction moment about the c.v., body {a}" for a in "lmn"],
                  [_LB] * (2 * ns + 3 * (n - 1) + 3) + [_FTLB] * 3)

    def with_controller(self, controller) -> "Catalogue":
        """This catalogue and ``controller``'s channels (a new catalogue; this one unchanged)."""
        c = Catalogue.__new__(Catalogue)
        c.ship, c.channels, c.sources, c._groups = self.ship, dict(self.channels), dict(self.sources), None
        if controller is not None and hasattr(controller, "channels"):
            c._add_controller(controller)
        return c

    def _add_controller(self, controller) -> None:
        ch = dict(controller.channels())
        names = list(ch)
        fns = [ch[n] for n in names]
        for n in names:
            _unit_of(n)
        self._add("controller", lambda s: np.array([f() for f in fns], dtype=float), False,
                  names, [f"controller internal {n}" for n in names], 1.0)

    # -- queries ---------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.channels)

    def __contains__(self, name: str) -> bool:
        return name in self.channels

    def names(self) -> list[str]:
        """All channel names, in catalogue order."""
        return list(self.channels)

    def select(self, patterns: Iterable[str] | str | None = None, path: str = "record.channels") -> list[str]:
        """Channel names for a list of names, glob patterns and group names.

        Groups (see :func:`channel_groups`): ``"basic"``, ``"state"``,
        ``"longitudinal"``, ``"lateral"``, ``"inputs"``, ``"controls"``,
        ``"rotors"``, ``"propellers"``, ``"points"``, ``"wind"``,
        ``"payload"``, ``"mooring"``, ``"mujoco"``, ``"hull_stations"`` (the running loads at
        each station), ``"hull_station_components"`` (and by component), ``"hull_strips"``,
        ``"all"``. ``t_s`` is always first.
        Unknown names raise :class:`ParameterError` with the closest matches.
        """
        if patterns is None:
            patterns = ["basic"]
        if isinstance(patterns, str):
            patterns = [patterns]
        if self._groups is None:        # (the catalogue is complete once built)
            self._groups = channel_groups(self)
        groups = self._groups
        out = ["t_s"]
        seen = {"t_s"}
        for p in patterns:
            if not isinstance(p, str):
                raise ParameterError(f"{path}: expected channel names or patterns, got {p!r}")
            if p in groups:
                hits = groups[p]
            elif any(ch in p for ch in "*?["):
                hits = [n for n in self.channels if fnmatch.fnmatchcase(n, p)]
                if not hits:
                    raise ParameterError(f"{path}: the pattern {p!r} matches no channel")
            elif p in self.channels:
                hits = [p]
            else:
                close = difflib.get_close_matches(p, list(self.channels) + list(groups), n=4)
                raise ParameterError(f"{path}: no channel {p!r}" + (f"; did you mean {close}?" if close else
                                     "; see `hla-mj channels` for the list"))
            for h in hits:
                if h not in seen:
                    seen.add(h)
                    out.append(h)
        return out

    def table(self) -> list[dict]:
        """The catalogue as rows ``{name, unit, description}``."""
        return [{"name": c.name, "unit": c.unit, "description": c.description}
                for c in self.channels.values()]


def channel_groups(cat: Catalogue) -> dict[str, list[str]]:
    """Named groups of channels of a catalogue (for :meth:`Catalogue.select`)."""
    names = cat.names()
    by_source: dict[str, list[int]] = {}
    for i, c in enumerate(cat.channels.values()):
        by_source.setdefault(c.source, []).append(i)

    def src(*s):         # in catalogue order
        return [names[i] for i in sorted(i for k in s for i in by_source.get(k, ()))]
    lon = ["t_s", "u_ft_s", "w_ft_s", "q_deg_s", "theta_deg", "h_ft", "hdot_ft_s", "airspeed_ft_s",
           "alpha_deg"]
    lat = ["t_s", "v_ft_s", "p_deg_s", "r_deg_s", "phi_deg", "psi_deg", "beta_deg"]
    return {
        "basic": list(BASIC), "state": src("flight_state", "nav", "payload_state"),
        "longitudinal": lon, "lateral": lat,
        "inputs": src("ctrl"), "controls": src("controls", "clipped"),
        "rotors": src("rotor", "rotor_hub"), "propellers": src("prop", "prop_hub"), "power": src("power"),
        "drive_train": src("drive_train"),
        "points": src("point_air", "point_force", "point_moment", "point_aero"), "wind": src("point_wind"),
        "energy": src("load_power", "energy_state", "work"),
        "payload": src("cables", "cable_geometry", "payload_loads", "payload_state", "sling_state"),
        "mujoco": src("mj"),
        "mooring": src("mooring"),
        "hull_stations": [n for n in src("hull_stations") if n.split("_")[2] not in COMPONENTS],
        "hull_station_components": src("hull_stations"), "hull_strips": src("hull_strips"),
        "all": names,
    }


def drive_train_channels():
    """The drive-train channels' names, descriptions and SI -> unit factors (in the order of
    :func:`drive_train_values`)."""
    names, desc, scale = [], [], []
    for shaft in ("rotor", "propeller"):
        for i in range(4):
            names.append(f"lpu{i + 1}_{shaft}_speed_rpm")
            desc.append(f"LPU {i + 1} {shaft} shaft speed (drive-train state)")
            scale.append(1.0 / units.RPM)
    for shaft in ("rotor", "propeller"):
        for i in range(4):
            names.append(f"lpu{i + 1}_{shaft}_engine_torque_ft_lb")
            desc.append(f"LPU {i + 1} engine torque on the {shaft} shaft (governor, within the limits)")
            scale.append(_FTLB)
    for i in range(4):
        names.append(f"lpu{i + 1}_engine_power_hp")
        desc.append(f"LPU {i + 1} engine power, both shafts (at most Fig. 4's power available / 4)")
        scale.append(_HP)
    for shaft in ("rotor", "propeller"):
        for i in range(4):
            names.append(f"lpu{i + 1}_{shaft}_governor_ft_lb")
            desc.append(f"LPU {i + 1} {shaft} governor's integrator (engine torque at zero speed error)")
            scale.append(_FTLB)
    return names, desc, scale


def drive_train_values(out, act) -> np.ndarray:
    """The drive-train channels' SI values from the step's outputs and the states."""
    return np.concatenate([out.shaft_speed, out.engine_torque, out.engine_power, act[8:16]])


#: What each :meth:`Airship.flight_state` key is (paper axes, at the vehicle c.g.).
_FLIGHT_STATE_TEXT = {
    "t_s": "time", "u_ft_s": "forward velocity u", "v_ft_s": "side velocity v (right +)",
    "w_ft_s": "vertical velocity w (down +)", "p_deg_s": "roll rate p", "q_deg_s": "pitch rate q",
    "r_deg_s": "yaw rate r", "phi_deg": "roll attitude phi", "theta_deg": "pitch attitude theta",
    "psi_deg": "heading psi", "h_ft": "height of the c.g.", "hdot_ft_s": "rate of climb",
    "airspeed_ft_s": "airspeed", "alpha_deg": "angle of attack alpha", "beta_deg": "sideslip beta",
}


@dataclass
class Recording:
    """Recorded channels: ``data[:n]`` rows of ``names`` columns, in ``units``.

    Attributes
    ----------
    names : list of str
    units : list of str
    data : ndarray (capacity, n_channels)
        Preallocated; only the first ``n`` rows are valid.
    n : int
    meta : dict
        Run metadata (JSON-serialisable): vehicle, experiment, versions,
        seed, ``stop_reason``, ...
    """
    names: list
    units: list
    data: np.ndarray
    n: int = 0
    meta: dict = field(default_factory=dict)
    #: ``{name: description}`` of the channels (from the :class:`Catalogue`; plot labels).
    descriptions: dict = field(default_factory=dict)

    def label(self, name: str) -> str:
        """An axis label: the channel's description and unit, else its name and unit."""
        u = self.units[self.names.index(name)] if name in self.names else ""
        d = self.descriptions.get(name) or self.meta.get("descriptions", {}).get(name) or name
        return f"{d}, {u}" if u else d

    def __getitem__(self, name: str) -> np.ndarray:
        """Column ``name`` (a view of the valid rows)."""
        try:
            i = self.names.index(name)
        except ValueError:
            close = difflib.get_close_matches(name, self.names, n=4)
            raise KeyError(f"channel {name!r} was not recorded" + (f"; did you mean {close}?" if close else ""))
        return self.data[:self.n, i]

    def __contains__(self, name: str) -> bool:
        return name in self.names

    @property
    def values(self) -> np.ndarray:
        """The valid rows, (n, n_channels)."""
        return self.data[:self.n]

    def as_dict(self) -> dict[str, np.ndarray]:
        return {n: self.data[:self.n, i] for i, n in enumerate(self.names)}

    def to_pandas(self):
        """A ``pandas.DataFrame`` (needs pandas), units in ``df.attrs['units']``."""
        import pandas as pd
        df = pd.DataFrame(self.values, columns=self.names)
        df.attrs["units"] = dict(zip(self.names, self.units))
        df.attrs["meta"] = self.meta
        return df

    def save(self, path: str | Path) -> Path:
        """Write a Parquet file (one float64 column per channel).

        Column metadata ``unit``; file metadata ``hla_mj`` (JSON of
        :attr:`meta`) and ``hla_mj_units``.
        """
        import pyarrow as pa
        import pyarrow.parquet as pq
        path = Path(path)
        fields = [pa.field(n, pa.float64(), metadata={"unit": u}) for n, u in zip(self.names, self.units)]
        meta = {"hla_mj": json.dumps(self.meta, default=_json_default),
                "hla_mj_units": json.dumps(dict(zip(self.names, self.units))),
                "hla_mj_descriptions": json.dumps(self.descriptions)}
        schema = pa.schema(fields, metadata=meta)
        cols = [pa.array(np.ascontiguousarray(self.data[:self.n, i])) for i in range(len(self.names))]
        tmp = path.with_name(f".{path.name}.tmp")
        pq.write_table(pa.Table.from_arrays(cols, schema=schema), tmp)
        os.replace(tmp, path)            # whole or not at all
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Recording":
        """Read a file written by :meth:`save`."""
        import pyarrow.parquet as pq
        t = pq.read_table(path)
        names = list(t.column_names)
        md = t.schema.metadata or {}
        units_map = json.loads(md.get(b"hla_mj_units", b"{}"))
        meta = json.loads(md.get(b"hla_mj", b"{}"))
        data = np.column_stack([t.column(n).to_numpy() for n in names]) if names else np.zeros((0, 0))
        desc = json.loads(md.get(b"hla_mj_descriptions", b"{}"))
        return cls(names, [units_map.get(n, "") for n in names], data, data.shape[0], meta, desc)


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    if isinstance(o, (set, frozenset)):
        return sorted(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


class Recorder:
    """Records chosen channels of a ship every ``decimation`` steps.

    Parameters
    ----------
    catalogue : Catalogue
    channels : list of str, optional
        Names/patterns/groups (:meth:`Catalogue.select`); default ``"basic"``.
    capacity : int
        Rows to preallocate (samples).
    """

    def __init__(self, catalogue: Catalogue, channels=None, capacity: int = 1000):
        self.catalogue = catalogue
        self.names = catalogue.select(channels)
        chans = [catalogue.channels[n] for n in self.names]
        by_src: dict[str, tuple[list, list, list]] = {}
        for j, c in enumerate(chans):
            dst, idx, sc = by_src.setdefault(c.source, ([], [], []))
            dst.append(j)
            idx.append(c.index)
            sc.append(c.scale)
        self._plan = [(catalogue.sources[s].fn, np.array(d), np.array(i), np.array(k))
                      for s, (d, i, k) in by_src.items()]
        self.needs_forward = any(catalogue.sources[s].needs_forward for s in by_src)
        #: the hull's station loads wanted: the step computes them at each sample's evaluation
        self.stations = any(s in HULL_STATION_SOURCES for s in by_src)
        #: wall time spent in :meth:`sample`, s
        self.cost_s = 0.0
        self.recording = Recording(self.names, [c.unit for c in chans],
                                   np.full((max(int(capacity), 1), len(chans)), np.nan),
                                   descriptions={c.name: c.description for c in chans})

    def sample(self, ship=None) -> np.ndarray:
        """Record one row now; returns it. Grows the array if it is full."""
        ship = ship if ship is not None else self.catalogue.ship
        t0 = time.perf_counter()
        rec = self.recording
        if self.stations:
            ship.hull_station_loads()
        elif self.needs_forward:
            mujoco.mj_forward(ship.model, ship.data)
        else:
            mujoco.mj_kinematics(ship.model, ship.data)
        if rec.n >= rec.data.shape[0]:
            rec.data = np.vstack([rec.data, np.full_like(rec.data, np.nan)])
        row = rec.data[rec.n]
        for fn, dst, idx, sc in self._plan:
            row[dst] = np.asarray(fn(ship), dtype=float)[idx] * sc
        rec.n += 1
        self.cost_s += time.perf_counter() - t0
        return row

    def index(self, name: str) -> int:
        return self.names.index(name)


# ---------------------------------------------------------------------------- streaming to disk
def memory_budget() -> int:
    """Bytes a run may hold in memory for its recording: a quarter of the memory available
    now, at most 1 GiB (the rest streams to disk)."""
    try:
        avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        avail = 4 << 30
    return int(min(1 << 30, avail // 4))


class RunningStats:
    """Per-channel statistics of a recording fed in blocks (so that a streamed run's
    summary covers every sample): trim row, min, max, peak |change from trim| and its
    time, final value."""

    def __init__(self, row0: np.ndarray, t_col: int):
        self.row0 = np.array(row0, dtype=float)
        n = self.row0.size
        self.t_col = t_col
        self.min = np.full(n, np.inf)
        self.max = np.full(n, -np.inf)
        self.peak = np.full(n, -1.0)
        self.t_peak = np.full(n, np.nan)
        self.final = np.full(n, np.nan)
        self.rows = 0

    #: Rows taken at a time (the temporaries stay a few MB whatever the block).
    ROWS = 256

    def update(self, block: np.ndarray) -> None:
        """Add rows ``block`` (k, n_channels)."""
        for i in range(0, block.shape[0], self.ROWS):
            self._update(block[i:i + self.ROWS])

    def _update(self, block: np.ndarray) -> None:
        if block.shape[0] == 0:
            return
        fin = np.isfinite(block)
        self.min = np.fmin(self.min, np.where(fin, block, np.inf).min(axis=0))
        self.max = np.fmax(self.max, np.where(fin, block, -np.inf).max(axis=0))
        dl = np.where(fin, np.abs(block - self.row0), -1.0)
        j = np.argmax(dl, axis=0)
        best = dl[j, np.arange(block.shape[1])]
        better = best > self.peak
        self.peak[better] = best[better]
        self.t_peak[better] = block[j[better], self.t_col]
        self.final = block[-1].copy()
        self.rows += block.shape[0]

    def channel(self, j: int) -> dict:
        ok = self.peak[j] >= 0.0
        return {"trim": float(self.row0[j]),
                "peak_abs_delta": float(self.peak[j]) if ok else None,
                "t_peak_s": float(self.t_peak[j]) if ok else None,
                "min": float(self.min[j]) if ok else None,
                "max": float(self.max[j]) if ok else None,
                "final": float(self.final[j]) if self.rows else None}


class PartWriter:
    """Writes a recording to disk while it runs, in place, valid after every flush.

    The rows go into one Parquet file, ``<folder>/data.parts/part-00000.parquet``, page by
    page (:class:`hla_mj.core.parquet_stream.StreamWriter`: one page of rows in memory,
    whatever the run's length); after each :meth:`write` that file is a complete Parquet
    file of every row written (a run killed outright keeps it: ``pyarrow.parquet.read_table``
    or ``pyarrow.dataset.dataset(folder / "data.parts")`` reads it). :meth:`finish` writes
    the rows still buffered and the run's metadata (as :meth:`Recording.save` writes it)
    and renames the file to ``data.parquet``.

    Parameters
    ----------
    folder : path
    names, units_ : list of str
    rows_hint : int, optional
        Rows the run can record at most (sizes the file's last row group).
    """

    def __init__(self, folder: str | Path, names: Sequence[str], units_: Sequence[str],
                 rows_hint: int | None = None):
        from hla_mj.core.parquet_stream import StreamWriter
        self.folder = Path(folder)
        self.parts_dir = self.folder / "data.parts"
        self.parts_dir.mkdir(parents=True, exist_ok=True)
        self.names, self.units = list(names), list(units_)
        self.path = self.parts_dir / "part-00000.parquet"
        self._w = StreamWriter(self.path, self.names, rows_hint,
                               {"hla_mj_units": json.dumps(dict(zip(self.names, self.units)))})
        self.parts: list[Path] = [self.path]

    @property
    def rows(self) -> int:
        """Rows taken so far (on disk or in the page buffer)."""
        return self._w.rows + self._w._nbuf

    def write(self, block: np.ndarray) -> None:
        """Take rows ``block`` (k, n_channels); the file on disk then holds every full page
        (the rest, under one page, is written by the next call or :meth:`finish`)."""
        if block.shape[0] == 0:
            return
        self._w.write(block)
        self._w.commit()

    def finish(self, meta: dict, descriptions: dict | None = None, name: str = "data.parquet") -> Path:
        """The last rows and the run's metadata (as :meth:`Recording.save` writes it); the
        file renamed to ``name`` and ``data.parts/`` removed."""
        import shutil
        out = self.folder / name
        kv = {"hla_mj": json.dumps(meta, default=_json_default),
              "hla_mj_units": self._w.key_value["hla_mj_units"],
              "hla_mj_descriptions": json.dumps(descriptions or {})}
        # pyarrow's own schema entry (units as field metadata), written without pyarrow
        from hla_mj.core.arrow_schema import arrow_schema_entry
        self._w.close({**kv, **arrow_schema_entry(self.names, self.units, kv)})
        os.replace(self.path, out)
        shutil.rmtree(self.parts_dir, ignore_errors=True)
        return out

    def abort(self) -> None:
        """Close the file as it is (what was flushed stays readable in ``data.parts/``)."""
        self._w.abort()
