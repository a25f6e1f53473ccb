"""The linear model: the paper's state names and units, and :class:`LinearModel` (A, B in
SI with named states and inputs, truncations, paper-unit views, ``control.StateSpace``
output).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

__all__ = ["HULL_STATES", "PAYLOAD_STATES", "FLIGHT_STATES", "LONGITUDINAL_STATES", "LATERAL_STATES", "PAYLOAD_LONGITUDINAL_STATES", "PAYLOAD_LATERAL_STATES", "DRIVE_TRAIN_STATES", "TPP_STATES", "INPUT_GROUPS", "STATE_UNITS", "LinearModel"]

if TYPE_CHECKING:
    import control

from dataclasses import dataclass, field, replace
from typing import Iterable, Sequence

import numpy as np

from hla_mj.core import units
from hla_mj.forces.drive_train import STATE_NAMES as _DT_STATES
from hla_mj.forces.rotor import TPP_STATE_NAMES as _TPP_STATES
from hla_mj.vehicle.mjcf import CTRL_NAMES

#: Hull (vehicle) states, in order.
HULL_STATES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "x", "y", "h")


#: Slung-payload states, in order.
PAYLOAD_STATES = ("u_p", "v_p", "w_p", "p_p", "q_p", "r_p", "phi_p", "theta_p", "psi_p",
                  "x_p", "y_p", "z_p")


#: The nine flight-dynamics states of the vehicle (no position).
FLIGHT_STATES = HULL_STATES[:9]


LONGITUDINAL_STATES = ("u", "w", "q", "theta")


LATERAL_STATES = ("v", "p", "r", "phi", "psi")


PAYLOAD_LONGITUDINAL_STATES = ("u_p", "w_p", "q_p", "theta_p", "x_p", "z_p")


PAYLOAD_LATERAL_STATES = ("v_p", "p_p", "r_p", "phi_p", "psi_p", "y_p")


#: Input groups (names of ``ctrl`` channels).
#: ``control_points``: the paper's 27 (the 16 mixed LPU controls, the three fin commands,
#: each LPU's rotor and propeller speed; issue 27).
INPUT_GROUPS = {"commands": CTRL_NAMES[0:6], "controls": CTRL_NAMES[6:22],
                "gusts": CTRL_NAMES[22:28], "control_points": CTRL_NAMES[6:22] + CTRL_NAMES[28:39],
                "all": CTRL_NAMES}


_KIND = {"u": "vel", "v": "vel", "w": "vel", "p": "rate", "q": "rate", "r": "rate",
         "phi": "ang", "theta": "ang", "psi": "ang", "x": "pos", "y": "pos", "h": "pos"}


#: SI unit of each state.
STATE_UNITS = {s + suf: {"vel": "m/s", "rate": "rad/s", "ang": "rad", "pos": "m"}[_KIND[s]]
               for s in _KIND for suf in ("", "_p")}


#: The drive trains' states ([drive_train] enabled; hla_mj.forces.drive_train.STATE_NAMES):
#: shaft speeds above rated and governor integrators.
DRIVE_TRAIN_STATES = _DT_STATES
for _n in DRIVE_TRAIN_STATES:
    STATE_UNITS[_n] = "rad/s shaft" if _n.endswith("_speed") else "N m"
#: The rotors' flapping states ([rotor] flapping = "first-order"): TPP tilts, rad.
TPP_STATES = _TPP_STATES
for _n in TPP_STATES:
    STATE_UNITS[_n] = "rad"


_PAPER_SCALE = {"rad/s shaft": 1.0 / units.RPM, "N m": 1.0 / units.FT_LBF,
                "m/s": 1.0 / units.FT, "rad/s": 1.0 / units.DEG, "rad": 1.0 / units.DEG,
                "m": 1.0 / units.FT}


_PAPER_UNIT = {"m/s": "ft/s", "rad/s": "deg/s", "rad": "deg", "m": "ft", "rad/s shaft": "rpm",
               "N m": "ft lb"}


# --------------------------------------------------------------------------- the model
def _resolve_inputs(inputs) -> tuple[str, ...]:
    if isinstance(inputs, str):
        inputs = (inputs,)
    out: list[str] = []
    for it in inputs:
        if it in INPUT_GROUPS:
            out += INPUT_GROUPS[it]
        elif it in CTRL_NAMES:
            out.append(it)
        else:
            raise ValueError(f"inputs: {it!r} is neither an input group {list(INPUT_GROUPS)} "
                             f"nor a ctrl channel of hla_mj.vehicle.mjcf.CTRL_NAMES")
    return tuple(dict.fromkeys(out))


@dataclass
class LinearModel:
    """A continuous-time linear model in the paper's states (SI unless converted).

    Attributes
    ----------
    A_full : ndarray (n, n)
        System matrix of all states of the configuration (``all_states``).
    B_full : ndarray (n, 28)
        Input matrix of all ``ctrl`` channels (``hla_mj.vehicle.mjcf.CTRL_NAMES``).
    all_states : tuple of str
    states : tuple of str
        The selection this model presents (``A``, ``B``, ``ss``).
    inputs : tuple of str
        The selected inputs.
    config : str
    airspeed : float
        Trim airspeed of the vehicle c.g. (payload-only: of the payload), m/s.
    cg_b : ndarray (3,)
        Vehicle c.g. from the hull c.v., body axes FRD, m.
    units : {"SI", "paper"}
    operating_point : OperatingPoint or None
    tangent : (A_mj, B_mj, G)
        MuJoCo tangent-space matrices and the change of coordinates.
    timestep : float
        Step of the finite differencing, s.
    ref_length : float
        Half the hull length, m (scales translations for mode naming).
    payload_ref_length : float
        Sling drop (hull attach points to payload c.g., vertical), m.
    """
    A_full: np.ndarray
    B_full: np.ndarray
    all_states: tuple
    states: tuple
    inputs: tuple
    config: str
    airspeed: float
    cg_b: np.ndarray
    units: str = "SI"
    operating_point: object = None
    tangent: tuple = field(default=None, repr=False)
    timestep: float = float("nan")
    ref_length: float = 36.6
    payload_ref_length: float = 10.0

    # selections --------------------------------------------------------------
    def _idx(self, names: Iterable[str]) -> list[int]:
        missing = [n for n in names if n not in self.all_states]
        if missing:
            raise ValueError(f"states: {missing} not in this model's states {list(self.all_states)}")
        return [self.all_states.index(n) for n in names]

    @property
    def A(self) -> np.ndarray:
        """System matrix of the selected states (n_s x n_s)."""
        i = self._idx(self.states)
        return self.A_full[np.ix_(i, i)]

    @property
    def B(self) -> np.ndarray:
        """Input matrix of the selected states and inputs (n_s x n_i)."""
        i = self._idx(self.states)
        j = [CTRL_NAMES.index(n) for n in self.inputs]
        return self.B_full[np.ix_(i, j)]

    def submodel(self, states: Sequence[str] | None = None, inputs=None) -> "LinearModel":
        """The same model presenting other states (a truncation) and inputs."""
        st = tuple(states) if states is not None else self.states
        self._idx(st)
        inp = _resolve_inputs(inputs) if inputs is not None else self.inputs
        return replace(self, states=st, inputs=inp)

    def system(self, states: Sequence[str] | None = None, inputs=None,
               outputs: Sequence[str] | None = None) -> "control.StateSpace":
        """A ``control.StateSpace`` of chosen states, inputs and outputs (default: states).

        Parameters
        ----------
        states : sequence of str, optional
            State names (default: this model's selection). A subset is a
            truncation: couplings to the dropped states are ignored.
        inputs : str or sequence of str, optional
            Input group(s) (``"commands"``, ``"controls"``, ``"gusts"``,
            ``"all"``) or ``ctrl`` channel names.
        outputs : sequence of str, optional
            Output states (``C`` picks them; ``D = 0``).
        """
        import control
        sub = self.submodel(states, inputs)
        A, B = sub.A, sub.B
        outs = tuple(outputs) if outputs is not None else sub.states
        C = np.zeros((len(outs), len(sub.states)))
        for k, o in enumerate(outs):
            if o not in sub.states:
                raise ValueError(f"outputs: {o!r} is not a state of the system {list(sub.states)}")
            C[k, sub.states.index(o)] = 1.0
        D = np.zeros((len(outs), len(sub.inputs)))
        return control.ss(A, B, C, D, states=list(sub.states), inputs=list(sub.inputs),
                          outputs=list(outs))

    @property
    def ss(self):
        """The selected states and inputs as a ``control.StateSpace`` (outputs = states)."""
        return self.system()

    @property
    def commands(self):
        """Selected states driven by the six mixer commands (rad)."""
        return self.system(inputs="commands")

    @property
    def controls(self):
        """Selected states driven by the 16 direct LPU controls (rad)."""
        return self.system(inputs="controls")

    @property
    def gusts(self):
        """Selected states driven by the gusts at hull and tail (m/s, body axes)."""
        return self.system(inputs="gusts")

    def _decoupled(self, hull: tuple, payload: tuple) -> tuple:
        st = tuple(s for s in hull if s in self.all_states)
        st += tuple(s for s in payload if s in self.all_states)
        return st

    @property
    def longitudinal_states(self) -> tuple:
        return self._decoupled(LONGITUDINAL_STATES, PAYLOAD_LONGITUDINAL_STATES)

    @property
    def lateral_states(self) -> tuple:
        return self._decoupled(LATERAL_STATES, PAYLOAD_LATERAL_STATES)

    def longitudinal(self, inputs=None, outputs=None):
        """Decoupled 3-DOF longitudinal model (u, w, q, theta; slung: with the payload's)."""
        return self.system(self.longitudinal_states, inputs, outputs)

    def lateral(self, inputs=None, outputs=None):
        """Decoupled lateral-directional model (v, p, r, phi, psi; slung: with the payload's)."""
        return self.system(self.lateral_states, inputs, outputs)

    def _states_for(self, model: str, names: Sequence[str]) -> tuple:
        if model == "full":
            st = self.states
        elif model == "longitudinal":
            st = self.longitudinal_states
        elif model == "lateral":
            st = self.lateral_states
        else:
            raise ValueError(f"model: {model!r} is not 'full', 'longitudinal' or 'lateral'")
        for n in names:
            if n not in st:
                raise ValueError(f"{n!r} is not a state of the {model} model")
        return st

    def transfer_function(self, output: str, input: str, model: str = "full"):
        """SISO ``control.TransferFunction`` from one input to one state.

        Parameters
        ----------
        output : str
            State name (e.g. ``"theta"``).
        input : str
            ``ctrl`` channel (e.g. ``"cmd_surge"``, ``"gust_tail_w"``).
        model : {"full", "longitudinal", "lateral"}
        """
        import warnings

        import control
        st = self._states_for(model, [output])
        sys = self.system(st, (input,), (output,))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")       # scipy's BadCoefficients on ~1e-17 leading terms
            G = control.ss2tf(sys)
        num = np.atleast_1d(np.asarray(G.num[0][0], dtype=float))
        den = np.atleast_1d(np.asarray(G.den[0][0], dtype=float))
        big = max(np.max(np.abs(num)), 1e-300)
        nz = np.flatnonzero(np.abs(num) > 1e-10 * big)
        num = num[nz[0]:] if nz.size else np.zeros(1)
        return control.tf(num, den, inputs=[input], outputs=[output])

    def frequency_response(self, output: str, input: str, omega: np.ndarray,
                           model: str = "full") -> tuple[np.ndarray, np.ndarray]:
        """Magnitude (output unit per input unit) and phase (rad) at ``omega`` (rad/s)."""
        import control
        st = self._states_for(model, [output])
        fr = control.frequency_response(self.system(st, (input,), (output,)), np.asarray(omega))
        return np.squeeze(fr.magnitude), np.squeeze(fr.phase)

    def step_response(self, output: str, input: str, T: np.ndarray, model: str = "full",
                      amplitude: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Response of one state to a step of one input (``control.forced_response``).

        Parameters
        ----------
        output, input : str
            State name and ``ctrl`` channel.
        T : array (nt,)
            Times, s, from 0.
        model : {"full", "longitudinal", "lateral"}
        amplitude : float
            Step size in the input's unit (rad or m/s; deg or ft/s in paper units).

        Returns
        -------
        t, y : arrays (nt,)
            Times (s) and the change of the state (its unit).
        """
        import control
        st = self._states_for(model, [output])
        T = np.asarray(T, dtype=float)
        r = control.forced_response(self.system(st, (input,), (output,)), T=T,
                                    U=np.full(len(T), float(amplitude)))
        return np.asarray(r.time), np.squeeze(r.outputs)

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the selected system matrix, 1/s."""
        return np.linalg.eigvals(self.A)

    def in_paper_units(self) -> "LinearModel":
        """The same model in ft/s, deg/s, deg, ft (states) and deg, ft/s (inputs)."""
        if self.units == "paper":
            return self
        d = np.array([_PAPER_SCALE[STATE_UNITS[s]] for s in self.all_states])
        e = np.array([1.0 / units.FT if n.startswith("gust") else 1.0 / units.DEG for n in CTRL_NAMES])
        A = (d[:, None] * self.A_full) / d[None, :]
        B = (d[:, None] * self.B_full) / e[None, :]
        return replace(self, A_full=A, B_full=B, units="paper")

    def state_unit(self, name: str) -> str:
        """Unit of a state in this model's unit system."""
        u = STATE_UNITS[name]
        return u if self.units == "SI" else _PAPER_UNIT[u]
