"""The vehicle's apparent mass by component, each a 6 x 6 about the hull c.v.

``[added_mass] method`` chooses the hull's:

* ``"panel"``: the hull's own meridian (its length, diameter and profile exponent)
  by the axisymmetric panel method of :mod:`hla_mj.forces.apparent_mass_shape`
  (within 0.2 % of an independent 5,120-panel BEM for the example hull);
* ``"spheroid"`` (or ``"lamb_prolate_spheroid"``): Lamb's k1, k2, k' of the prolate
  spheroid of the hull's fineness on the hull's volume and on the spheroid's
  ``rho V (a^2 + b^2) / 5`` (the 1983 assumption).

The other bodies (``[added_mass] tail`` and ``payload`` switch them):

* **tail panels**: each panel a flat plate, normal apparent mass
  :func:`~hla_mj.forces.apparent_mass_shape.flat_plate_added_mass` on its own chord and
  span, the span doubled by the hull's reflection (the same end-plate factor as the
  panel's lift, ``[tail] end_plate_factor``), at the panel's mid-chord point on its
  a.c. radius, along its normal; the plate's rotation about its span axis adds
  ``rho pi c^4 b / 128`` times the same factor;
* **payload container**: :func:`~hla_mj.forces.apparent_mass_shape.box_added_mass` at
  the container's c.g. in its own axes (pitched by ``[payload] pitch_deg``). Rigidly
  attached (``loaded``) it is moved to the hull c.v. and added to the hull's; slung (and
  ``payload-only``) it is on the payload's own free joint, in its own block of MuJoCo's
  mass matrix (:meth:`ApparentMass.payload_in_step`), and reported about the c.v. for
  comparison;
* **LPUs**: the rotor discs, a fraction ``[added_mass] rotor_disc_factor`` (default 0) of
  the impermeable disc's, at each hub; the nacelles neglected (figures in
  :data:`LPU_NOTE`).

Every matrix is in the paper's body axes (x forward, y right, z down), SI, about the
hull c.v.; off the c.v. a body's matrix is moved by
:func:`~hla_mj.forces.apparent_mass_shape.transfer` (its translation-rotation coupling).

``[added_mass] coupling`` chooses what the step carries (:meth:`ApparentMass.in_step`):

* ``"full"`` (default): the whole 6 x 6 total in MuJoCo's mass matrix (21 entries of the
  hull's block: the coupling of the bodies off the c.v.), its frame term, and its
  Kirchhoff velocity terms (a rigid container's included, taken from its own loads,
  :mod:`hla_mj.forces.payload`);
* ``"diagonal"``: the diagonal of the total only, for the mass matrix and the Kirchhoff
  terms alike: the model as it was before the coupled patch (kept so that its results,
  and the kernel snapshot of ``tests/test_kernel.py``, can be reproduced).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hla_mj.forces.added_mass import spheroid_added_mass
from hla_mj.forces.apparent_mass_shape import HULL_METHODS as METHODS
from hla_mj.forces.apparent_mass_shape import (
    box_added_mass,
    flat_plate_added_mass,
    hull_unit_solution,
    rotation_6x6,
    transfer,
)

#: ``[added_mass] coupling`` values (module docstring).
COUPLINGS = ("full", "diagonal")
#: ``[added_mass] tail_munk_couple`` values (:meth:`ApparentMass.tail_plates_in_step`).
TAIL_MUNK_COUPLES = ("lift", "both")

__all__ = ["METHODS", "COUPLINGS", "TAIL_MUNK_COUPLES", "ApparentMass", "hull_apparent_mass",
           "tail_plates", "tail_apparent_mass",
           "payload_apparent_mass", "rotor_disc_apparent_mass", "apparent_mass_from_definition",
           "LPU_NOTE"]

#: The LPUs' apparent mass, with the figures (example vehicle).
LPU_NOTE = (
    "Rotor discs: an impermeable disc of radius R carries (8/3) rho R^3 normal to itself "
    "(Lamb sec. 108; Carpenter & Fridovich's rotor apparent mass, NACA TN 3044, 1953, the "
    "uniform-inflow apparent mass of Pitt & Peters' dynamic inflow): 139 slug for a 56-ft rotor, "
    "557 slug for four, 8 % of the vehicle's z-mass. A rotor is porous: the air it accelerates "
    "is its inflow, which the model's quasi-steady inflow settles at once; with dynamic inflow "
    "the share a slow heave motion feels is (k / (k + c))^2 of it (k = rho A Omega R a sigma / 4 "
    "the blades' thrust slope, c = 2 rho A V' the momentum theory's), about 0.15 for the example "
    "rotors at 44 ft/s. [added_mass] rotor_disc_factor carries that fraction rigidly along each "
    "rotor shaft at its hub (0 = quasi-steady inflow, the default; 1 = the rigid disc). "
    "Nacelles: a 6 x 20 ft body carries ~0.3 slug, 1e-4 of the hull's heave term: neglected.")


def rotor_disc_apparent_mass(hubs_b: np.ndarray, radius: float, rho: float, factor: float) -> np.ndarray:
    """The rotor discs' 6 x 6 about the c.v.: ``factor (8/3) rho R^3`` along body z (the
    shafts) at each hub (:data:`LPU_NOTE`)."""
    M = np.zeros((6, 6))
    if factor == 0.0:
        return M
    m = factor * 8.0 / 3.0 * rho * radius ** 3
    for hub in np.asarray(hubs_b, float):
        own = np.zeros((6, 6))
        own[2, 2] = m
        M += transfer(own, hub)
    return 0.5 * (M + M.T)


def hull_apparent_mass(method: str, length: float, diameter: float, exponent: float,
                       volume: float, rho: float,
                       factors: tuple[float, float, float] = (1.0, 1.0, 1.0),
                       n_panels: int = 240, meridian=None) -> dict:
    """The hull's 6 x 6 about its c.v. (kg, kg m, kg m^2) by ``method``; ``"panel"`` on the
    profile exponent's meridian, or on ``meridian = (x, r)`` given as points (m, x from the
    c.v. forward: ``[added_mass] meridian_x_ft``, ``meridian_r_ft``).

    Returns
    -------
    dict
        ``matrix`` (6, 6); ``method`` (the reported name); ``k1``, ``k2``, ``k_prime``
        (``k_prime`` on the displaced air's transverse inertia of the method's body:
        the spheroid's ``rho V (a^2 + b^2) / 5`` or the hull's own
        ``rho int pi r^2 (x^2 + r^2 / 4) dx``); ``m11``, ``m22``, ``m33``, ``i44``,
        ``i55``, ``i66`` and ``diag``; ``displaced_air_mass``, ``displaced_air_inertia``.
    """
    if method not in METHODS:
        raise ValueError(f"added_mass.method: expected one of {sorted(METHODS)}, got {method!r}")
    fa, ft, fr = factors
    if method == "panel":
        M1, _, if1 = hull_unit_solution(length, diameter, exponent, n_panels, meridian)
        M = rho * M1
        M = M * np.outer([fa, ft, ft, 1.0, fr, fr], [1.0] * 6)
        M = 0.5 * (M + M.T)
        m_f = rho * volume
        i_f = rho * if1
        out = {"k1": M[0, 0] / m_f, "k2": M[2, 2] / m_f, "k_prime": M[4, 4] / i_f,
               "displaced_air_mass": m_f, "displaced_air_inertia": i_f}
    else:
        s = spheroid_added_mass(length, diameter, volume, rho, factors)
        M = np.diag(s["diag"])
        out = {k: s[k] for k in ("k1", "k2", "k_prime", "displaced_air_mass", "displaced_air_inertia")}
    d = np.diag(M).copy()
    name = METHODS[method]
    if meridian is not None:
        name = (f"panel: axisymmetric ring-source panel method on the meridian given as "
                f"{len(meridian[0])} points ([added_mass] meridian_x_ft, meridian_r_ft)")
    out.update({"matrix": M, "method": name, "method_key": "panel" if method == "panel" else "spheroid",
                "m11": d[0], "m22": d[1], "m33": d[2], "i44": d[3], "i55": d[4], "i66": d[5], "diag": d})
    return out


def tail_plates(tail, rho: float) -> dict:
    """The tail panels as flat plates (module docstring), from the
    :class:`~hla_mj.forces.tail.TailParams` geometry: ``mass`` (2,) each plate's normal
    apparent mass, kg; ``normal_b`` (2, 3); ``span_direction_b`` (2, 3); ``point_b`` (2, 3)
    its mid-chord point from the c.v., m (paper body axes); ``inertia_span`` (2,) its
    apparent inertia about its mid-chord span axis, kg m^2."""
    c, b = tail.chord, tail.span * tail.end_plate_factor
    plate = flat_plate_added_mass(span=b, chord=c, rho=rho)
    # Per panel: the half of the reflected plate (span b_e = k_ep b) that is real.
    m_n = plate["mass"] / tail.end_plate_factor
    j_s = plate["inertia_span"] / tail.end_plate_factor
    pos = np.asarray(tail.position_b, float)
    return {"mass": np.full(len(pos), m_n), "inertia_span": np.full(len(pos), j_s),
            "normal_b": np.asarray(tail.normal_b, float).copy(),
            "span_direction_b": np.asarray(tail.span_direction_b, float).copy(),
            "point_b": pos - np.array([0.25 * c, 0.0, 0.0])}          # a.c. at quarter chord


def tail_apparent_mass(tail, rho: float) -> np.ndarray:
    """The tail panels' 6 x 6 about the c.v. (module docstring): each plate of
    :func:`tail_plates` moved from its mid-chord point."""
    pl = tail_plates(tail, rho)
    M = np.zeros((6, 6))
    for m_n, j_s, n, s, p in zip(pl["mass"], pl["inertia_span"], pl["normal_b"],
                                 pl["span_direction_b"], pl["point_b"]):
        own = np.zeros((6, 6))
        own[:3, :3] = m_n * np.outer(n, n)
        own[3:, 3:] = j_s * np.outer(s, s)
        M += transfer(own, p)
    return 0.5 * (M + M.T)


def _payload_rotation(pitch: float) -> np.ndarray:
    """Payload axes in hull axes (columns), the container pitched ``pitch`` (rad, nose up
    positive) about hull y."""
    c, s = np.cos(pitch), np.sin(pitch)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def payload_apparent_mass(size: np.ndarray, rho: float) -> np.ndarray:
    """The container's own 6 x 6 about its c.g., payload axes."""
    L, w, h = (float(v) for v in size)
    return box_added_mass(L, w, h, rho=rho)["matrix"]


@dataclass(frozen=True, eq=False)
class ApparentMass:
    """The vehicle's apparent mass by component (SI, body axes, about the hull c.v.).

    Attributes
    ----------
    method : str
        The hull's method as reported.
    hull, tail, rotors : ndarray (6, 6)
        About the c.v. (``tail`` zero when ``[added_mass] tail = false``, ``rotors`` when
        ``rotor_disc_factor = 0``).
    payload_own : ndarray (6, 6)
        The container's, about its own c.g. in its own axes (zero when off).
    payload_cg_b : ndarray (3,)
        The container's c.g. from the c.v., hull axes (the hanging pose).
    payload_pitch : float
        rad.
    coupling : str
        ``"full"`` or ``"diagonal"`` (:data:`COUPLINGS`): what the step carries.
    tail_plates : dict or None
        The tail panels as plates (:func:`tail_plates`), None when the tail is off.
    tail_munk_couple : str
        ``"lift"`` or ``"both"`` (:data:`TAIL_MUNK_COUPLES`,
        :meth:`tail_plates_in_step`).
    """
    method: str
    hull: np.ndarray
    tail: np.ndarray
    payload_own: np.ndarray
    payload_cg_b: np.ndarray
    payload_pitch: float
    hull_info: dict = field(default_factory=dict, repr=False)
    rotors: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    coupling: str = "full"
    tail_plates: dict | None = field(default=None, repr=False)
    tail_munk_couple: str = "lift"

    @property
    def payload(self) -> np.ndarray:
        """The container's matrix moved to the c.v. in hull axes."""
        own = rotation_6x6(_payload_rotation(self.payload_pitch), self.payload_own)
        return transfer(own, self.payload_cg_b)

    def total(self, rigid_payload: bool) -> np.ndarray:
        """What the hull's free joint carries: hull and tail, and the container when it is
        rigidly attached."""
        M = self.hull + self.tail + self.rotors
        return M + self.payload if rigid_payload else M

    def in_step(self, rigid_payload: bool) -> np.ndarray:
        """What the compiled step carries, by :attr:`coupling`: the 6 x 6 about the c.v. in
        MuJoCo's mass matrix, whose frame and Kirchhoff velocity terms it adds as forces.

        ``"full"``: :meth:`total`; a rigid container's own Kirchhoff terms are then the
        vehicle's, not its loads' (:meth:`owns_container_potential`: the same terms moved
        to the c.v., so the added-mass switch owns every apparent-mass effect).
        ``"diagonal"``: the diagonal of :meth:`total` (the model before the coupled patch;
        a rigid container's Kirchhoff terms, 3 slug of 2,800, are then counted twice: in
        this diagonal and in its own loads)."""
        total = self.total(rigid_payload)
        return np.diag(np.diag(total)) if self.coupling == "diagonal" else total

    def payload_in_step(self) -> np.ndarray:
        """What a free (slung) container's own joint carries, about its c.g. in its own axes
        (paper axes): :attr:`payload_own` with full coupling, nothing with ``"diagonal"``
        (the model before: only its Kirchhoff terms, in its loads)."""
        return self.payload_own.copy() if self.coupling == "full" else np.zeros((6, 6))

    def tail_plates_in_step(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """The tail plates whose own Munk couple the step takes out of the Kirchhoff terms
        when the aerodynamics are on: ``mass`` (2,), ``normal_b`` (2, 3), ``point_b`` (2, 3)
        (SI, paper body axes, from the c.v.) and whether it does.

        A flat plate moving at ``v_p`` carries the fluid momentum ``P = m_n (v_p . n) n``;
        Kirchhoff's couple ``-v_p x P`` on it (Lamb sec. 124) is, in steady attached flow,
        the same moment about mid-chord as the circulatory lift acting at the quarter chord
        (thin-airfoil theory, Theodorsen's steady limit: ``L c / 4 = rho pi c^2 U^2 alpha /
        4 = m_n U^2 alpha`` per unit span), and the tail's aerodynamic model
        (:func:`hla_mj.forces.tail.tail_panel_loads`) already places its lift at the a.c.
        and its cross-flow normal force at mid-chord (where a separated plate has no Munk
        couple). ``"lift"`` (default): the tail's aerodynamic loads own the panels' steady
        couple, and the step removes the plates' Kirchhoff couple whenever the aerodynamics
        are on (with them off, the fluid is the ideal one and Kirchhoff's terms stay whole:
        the energy and impulse invariants hold); the plates' mass, their ``-omega x P``
        force and ``-omega x H`` terms stay. ``"both"``: the model before (the couple counted
        in the lift and in Kirchhoff's terms; 3 % of the hull's Munk moment). Only with
        ``coupling = "full"``: ``"diagonal"`` is the earlier model as a whole."""
        on = (self.tail_plates is not None and self.tail_munk_couple == "lift"
              and self.coupling == "full")
        if self.tail_plates is None:
            return np.zeros(2), np.zeros((2, 3)), np.zeros((2, 3)), False
        pl = self.tail_plates
        return pl["mass"].copy(), pl["normal_b"].copy(), pl["point_b"].copy(), bool(on)

    def owns_container_potential(self) -> bool:
        """Whether the vehicle's apparent mass carries the container's potential flow (its
        Kirchhoff terms) so that the container's own loads must not: full coupling and the
        container's apparent mass on (rigid: in the hull's 6 x 6; slung: on its own body)."""
        return bool(self.coupling == "full" and np.any(self.payload_own != 0.0))


def apparent_mass_from_definition(*, method: str, length: float, diameter: float, exponent: float,
                                  volume: float, rho: float, factors, tail_params, payload_size,
                                  payload_cg_b, payload_pitch, with_tail: bool, with_payload: bool,
                                  n_panels: int = 240, rotor_hubs_b=None, rotor_radius: float = 0.0,
                                  rotor_disc_factor: float = 0.0, coupling: str = "full",
                                  meridian=None, tail_munk_couple: str = "lift") -> ApparentMass:
    """Assemble :class:`ApparentMass` from a vehicle definition's values (SI)."""
    if coupling not in COUPLINGS:
        raise ValueError(f"added_mass.coupling: expected one of {list(COUPLINGS)}, got {coupling!r}")
    if tail_munk_couple not in TAIL_MUNK_COUPLES:
        raise ValueError(f"added_mass.tail_munk_couple: expected one of {list(TAIL_MUNK_COUPLES)}, "
                         f"got {tail_munk_couple!r}")
    hull = hull_apparent_mass(method, length, diameter, exponent, volume, rho, factors, n_panels, meridian)
    tail = tail_apparent_mass(tail_params, rho) if with_tail else np.zeros((6, 6))
    pay = payload_apparent_mass(payload_size, rho) if with_payload else np.zeros((6, 6))
    return ApparentMass(method=hull["method"], hull=hull["matrix"], tail=tail, payload_own=pay,
                        payload_cg_b=np.asarray(payload_cg_b, float), payload_pitch=float(payload_pitch),
                        hull_info=hull,
                        rotors=rotor_disc_apparent_mass(rotor_hubs_b if rotor_hubs_b is not None else np.zeros((0, 3)),
                                                        rotor_radius, rho, rotor_disc_factor),
                        coupling=coupling, tail_munk_couple=tail_munk_couple,
                        tail_plates=tail_plates(tail_params, rho) if with_tail else None)


def to_paper_units(M: np.ndarray) -> list:
    """A 6 x 6 in SI (kg, kg m, kg m^2) as nested lists in slug, slug ft, slug ft^2."""
    from hla_mj.core import units
    s = np.array([1.0 / units.SLUG] * 3 + [1.0 / (units.SLUG * units.FT)] * 3)
    r = np.array([1.0 / (units.SLUG * units.FT)] * 3 + [1.0 / units.SLUG_FT2] * 3)
    conv = np.vstack([np.tile(s, (3, 1)), np.tile(r, (3, 1))])
    return (np.asarray(M) * conv).tolist()


def apparent_mass_report(am: ApparentMass, in_model: np.ndarray, rigid_payload: bool) -> dict:
    """``hla-mj info``'s ``apparent_mass``: each component and the total about the hull c.v.
    in body axes (x forward, y right, z down), paper units; ``in_mass_matrix`` is what the
    hull's free joint carries in MuJoCo's mass matrix."""
    return {
        "method": am.method,
        "coupling": am.coupling,
        "reference": "about the hull c.v., body axes x forward, y right, z down; rows/columns u v w p q r",
        "units": "slug (translation), slug ft (coupling), slug ft^2 (rotation)",
        "hull": to_paper_units(am.hull),
        "tail": to_paper_units(am.tail),
        "tail_method": "flat plates normal to each panel, DNV-RP-C205 finite-span coefficient, "
                       "hull reflection, at mid-chord",
        "payload": to_paper_units(am.payload),
        "payload_method": "box, DNV-RP-C205 Tables A-1/A-2, at the container c.g. "
                          + ("(rigid: in the hull's total)" if rigid_payload else
                             "(slung: on the payload's own body, not in the hull's total)"),
        "lpu": to_paper_units(am.rotors),
        "lpu_method": LPU_NOTE,
        "total": to_paper_units(am.total(rigid_payload)),
        "in_mass_matrix": to_paper_units(in_model),
    }
