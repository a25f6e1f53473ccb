"""Gymnasium environments of the slung-load airship: station keeping and payload placement.

Both fly the BQR with the 20-ton container on its four cables (``config = "slung"``),
the full nonlinear model (hla_mj.simulation.Airship: the compiled force kernel,
MuJoCo's RK4 at the vehicle's step, 0.025 s for the BQR). The agent acts every :attr:`HLAEnv.control_dt` (0.1 s, 10 Hz).

Actions (``action_type``)
-------------------------
``"commands"`` (default): the six mixer commands (surge, sway, heave, roll, pitch,
yaw), each in [-1, 1], scaled by :data:`COMMAND_SCALE_DEG` (deg) about the trim
commands: ``ctrl[0:6] = trim + a * scale``. ``"controls"``: the 16 LPU controls
(rotor collective, lateral and longitudinal cyclic, propeller collective of each of
the four LPUs, ``hla_mj.vehicle.mjcf.CTRL_NAMES[6:22]``), each in [-1, 1], scaled
by :data:`CONTROL_SCALE_DEG` and added to the mixer's output (the commands held at
trim). The mixer's limits clip the result in both cases.

Observations (float32, paper units)
-----------------------------------
======  ====================================================================
0-2     hull c.g. velocity u, v, w, body axes (x fwd, y right, z down), ft/s
3-5     body rates p, q, r, deg/s
6-8     Euler angles phi, theta, psi (psi from the trim heading), deg
9-11    hull c.g. position from the target point above the pad or station:
        north, east, up, ft
12-14   container c.g. velocity u_p, v_p, w_p, its body axes, ft/s
15-17   container rates p_p, q_p, r_p, deg/s
18-20   container Euler angles phi_p, theta_p, psi_p, deg
21-23   container c.g. from its trim place under the hull (hull axes FRD): the
        swing x_p, y_p and the stretch z_p, ft
24-26   (placement only) container c.g. from the pad centre north, east, ft, and the
        height of its lowest corner above the ground, ft
27      (placement only) ground force on the container over its weight, nd
======  ====================================================================

Episodes, rewards and termination
---------------------------------
Both start at a hover trim (in the steady wind), with a small random offset of
position, velocity and heading drawn from the seed (``reset(seed=...)``; the
turbulence field is seeded from it too, so a seed gives the same episode bit for
bit). ``render()`` draws the scene with hla_mj's offscreen renderer
(:class:`hla_mj.experiments.render.SceneRenderer`; ``render_mode="rgb_array"``).

:class:`StationKeepingEnv` (``hla_mj/StationKeeping-v0``): hold the hull over a point
at its altitude for 120 s in a 10 ft/s steady wind with moderate Dryden turbulence.
Reward per step (0.1 s), at most 1::

    r = 1 - (d_h / 50 ft)^2 - (d_z / 20 ft)^2 - (swing / 10 ft)^2 - 0.1 |a|^2 / n_a

(``d_h`` horizontal and ``d_z`` vertical distance to the point, ``swing`` the
container's horizontal offset from its trim place). Terminated (failure) when the hull
rolls or pitches beyond 30 deg or drifts more than 300 ft from the point; truncated at
120 s.

:class:`PayloadPlacementEnv` (``hla_mj/PayloadPlacement-v0``): set the container down on
a pad 40-60 ft ahead (its place drawn from the seed) in an 8 ft/s crosswind from the
right, starting with the container about 50 ft above the ground. Reward per step::

    r = -(d_pad / 100 ft) - 0.5 (h_c / 50 ft) - 0.1 |a|^2 / n_a

(``d_pad`` the container's horizontal distance to the pad centre, ``h_c`` its height);
on touchdown (ground force over 3/4 of the container's weight) the episode ends with
``+100 (1 - min(d_pad / 20 ft, 1))`` and ``info["success"]`` True when within 10 ft of
the centre and the touchdown's vertical speed below 3 ft/s. Terminated also (failure,
-50) beyond 30 deg of roll or pitch, the hull c.g. below 20 ft (its c.v. about 50 ft: the
hull at the ground), or the container 400 ft from the pad;
truncated at 180 s.
"""
from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hla_mj.core import units

__all__ = ["HLAEnv", "StationKeepingEnv", "PayloadPlacementEnv", "COMMAND_SCALE_DEG", "CONTROL_SCALE_DEG",
           "OBS_NAMES"]

#: Half range of each mixer command action, deg (surge, sway, heave, roll, pitch, yaw).
COMMAND_SCALE_DEG = np.array([10.0, 10.0, 8.0, 5.0, 5.0, 10.0])
#: Bound of every observation (paper units): far beyond any flight the episodes end in.
OBS_BOUND = 1.0e5
#: Half range of each LPU control action, deg.
CONTROL_SCALE_DEG = 8.0
#: Observation names (units in the names), station keeping; placement adds the last four.
OBS_NAMES = ("u_ft_s", "v_ft_s", "w_ft_s", "p_deg_s", "q_deg_s", "r_deg_s", "phi_deg", "theta_deg", "psi_deg",
             "north_ft", "east_ft", "up_ft", "u_p_ft_s", "v_p_ft_s", "w_p_ft_s", "p_p_deg_s", "q_p_deg_s",
             "r_p_deg_s", "phi_p_deg", "theta_p_deg", "psi_p_deg", "x_p_ft", "y_p_ft", "z_p_ft",
             "pad_north_ft", "pad_east_ft", "container_height_ft", "ground_force_nd")

_SCALE = np.array([1 / units.FT] * 3 + [1 / units.DEG] * 6 + [1 / units.FT] * 3
                  + [1 / units.FT] * 3 + [1 / units.DEG] * 6 + [1 / units.FT] * 3)


_FLIP = np.array([1.0, -1.0, -1.0])


def _euler(R: np.ndarray) -> np.ndarray:
    """3-2-1 Euler angles (rad) of FRD body axes to NED of a MuJoCo body matrix (FLU to NWU):
    ``S R S`` with ``S = diag(1, -1, -1)``, as :func:`hla_mj.core.frames.euler_from_R`."""
    r20, r21, r22 = -R[2, 0], R[2, 1], R[2, 2]          # elements of S R S
    r10, r00 = -R[1, 0], R[0, 0]
    return np.array([math.atan2(r21, r22), -math.asin(max(-1.0, min(1.0, r20))), math.atan2(r10, r00)])


class HLAEnv(gym.Env):
    """Shared machinery: one slung ship, trimmed once, reset from the trim by the seed."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    #: Agent step, s (4 physics steps of the BQR's 0.025 s).
    control_dt = 0.1
    episode_s = 120.0
    wind_ft_s = 10.0
    wind_from_deg = 0.0
    turbulence = True
    ground_contact = False
    n_obs = 24
    trim_kw: dict = {}

    def __init__(self, action_type: str = "commands", render_mode: str | None = None, vehicle=None):
        from hla_mj.analysis.trim import trim
        from hla_mj.simulation.airship import Airship
        if action_type not in ("commands", "controls"):
            raise ValueError(f"action_type: {action_type!r} is not 'commands' or 'controls'")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: {render_mode!r} is not one of {self.metadata['render_modes']}")
        self.action_type = action_type
        self.render_mode = render_mode
        self.ship = Airship(vehicle, config="slung", ground_contact=self.ground_contact)
        self.op = trim(self.ship, speed=0.0, wind_speed=self.wind_ft_s * units.FT,
                       wind_from=math.radians(self.wind_from_deg), check_limits=False, **self.trim_kw)
        self._state0 = None
        self.n_sub = max(1, int(round(self.control_dt / self.ship.model.opt.timestep)))
        n_a = 6 if action_type == "commands" else 16
        self.action_space = spaces.Box(-1.0, 1.0, (n_a,), dtype=np.float32)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (self.n_obs,), dtype=np.float32)
        self._scale = (np.radians(COMMAND_SCALE_DEG) if n_a == 6 else np.full(16, math.radians(CONTROL_SCALE_DEG)))
        self._sl = slice(0, 6) if n_a == 6 else slice(6, 22)
        self._ctrl0 = self.op.ctrl.copy()
        self._renderer = None
        from hla_mj.analysis.linearize import state_map
        self._state_map = state_map
        self.op.apply(self.ship)
        self._y_trim = state_map(self.ship, self.op.qpos, self.op.qvel)
        self._y = np.zeros(24)
        self._cg_flu = np.asarray(self.ship.cg_flu, dtype=float)
        self.t = 0.0
        self.target = np.zeros(3)

    # ------------------------------------------------------------------ hooks
    def _wind(self, seed: int):
        from hla_mj.atmosphere.turbulence import DrydenTurbulence
        from hla_mj.atmosphere.wind import WindField
        steady = self.op.condition.wind().steady_e
        dist = []
        if self.turbulence:
            h = float(self.op.qpos[2])
            dist.append(DrydenTurbulence.from_milspec(h, "moderate", seed=seed,
                                                      airspeed=max(self.wind_ft_s * units.FT, 1.0)))
        return WindField(steady, dist)

    def _perturb(self, rng: np.random.Generator) -> None:
        """The whole vehicle (hull and container together) moved up to 15 ft horizontally and
        given a random velocity (0.5 ft/s standard deviation per axis, earth axes)."""
        ship, d, m = self.ship, self.ship.data, self.ship.model
        dx = np.append(rng.uniform(-15.0, 15.0, 2) * units.FT, 0.0)
        dv = rng.normal(0.0, 0.5, 3) * units.FT
        for body in (ship.hull_id, ship.payload_id):
            qa = m.jnt_qposadr[m.body_jntadr[body]]
            va = m.jnt_dofadr[m.body_jntadr[body]]
            d.qpos[qa:qa + 3] += dx
            d.qvel[va:va + 3] += dv

    def _extra_obs(self) -> np.ndarray:
        return np.zeros(0)

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        self.op.apply(self.ship)
        wf = self._wind(int(rng.integers(0, 2 ** 31 - 1)))
        self.ship.set_wind(wf)
        for dist in wf.disturbances:        # anchored at the trim's state, t = 0
            dist.attach(self.ship)
        self.ship.set_wind(wf)
        self._on_reset(rng)
        self._perturb(rng)
        import mujoco
        mujoco.mj_forward(self.ship.model, self.ship.data)
        self.t = 0.0
        return self._obs(), self._info()

    def _on_reset(self, rng) -> None:
        self.target = self._cg_world()            # the trim's place, before the random offset

    def _cg_world(self) -> np.ndarray:
        y = self._paper_states()
        return np.array([y[9], y[10], y[11]])      # x north, y east, h up (m)

    def _apply_action(self, action) -> np.ndarray:
        a = np.clip(np.asarray(action, dtype=float).reshape(-1), -1.0, 1.0)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action: expected shape {self.action_space.shape}, got {a.shape}")
        d = self.ship.data
        d.ctrl[:22] = self._ctrl0[:22]
        d.ctrl[self._sl] = self._ctrl0[self._sl] + a * self._scale
        return a

    def step(self, action):
        from hla_mj.simulation.airship import SimulationDiverged
        a = self._apply_action(action)
        diverged = False
        try:
            self.ship.step(self.n_sub)
        except SimulationDiverged:
            diverged = True
        return self._finish_step(a, diverged)

    def _finish_step(self, a: np.ndarray, diverged: bool):
        """Observation, reward and flags after the agent step's physics (``step``, and the
        vector environment's batched physics, :func:`hla_mj.simulation.batch.step_ships`)."""
        self.t += self.n_sub * float(self.ship.model.opt.timestep)
        obs = self._obs()
        reward, terminated, info = self._reward(obs, a)
        if diverged or not np.all(np.isfinite(obs)):
            terminated, reward = True, -50.0
            obs = np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
            info["diverged"] = True
        truncated = (not terminated) and self.t >= self.episode_s - 1e-9
        return obs, float(reward), bool(terminated), bool(truncated), info

    def _paper_states(self) -> np.ndarray:
        """The 24 paper states of :func:`hla_mj.analysis.linearize.state_map` (SI), from MuJoCo's
        kinematics of the step (the same formulas, without the general function's overhead;
        tested equal)."""
        ship, d = self.ship, self.ship.data
        y = self._y
        a, b = ship.hull_dof, ship.payload_dof
        R = d.xmat[ship.hull_id].reshape(3, 3)
        x_o = d.xpos[ship.hull_id]
        w = d.qvel[a + 3:a + 6]
        c = self._cg_flu
        v = R.T @ d.qvel[a:a + 3] + np.array([w[1] * c[2] - w[2] * c[1], w[2] * c[0] - w[0] * c[2],
                                              w[0] * c[1] - w[1] * c[0]])
        y[0:3] = v * _FLIP
        y[3:6] = w * _FLIP
        y[6:9] = _euler(R)
        xc = x_o + R @ c
        y[9], y[10], y[11] = xc[0], -xc[1], xc[2]
        Rp = d.xmat[ship.payload_id].reshape(3, 3)
        y[12:15] = (Rp.T @ d.qvel[b:b + 3]) * _FLIP
        y[15:18] = d.qvel[b + 3:b + 6] * _FLIP
        y[18:21] = _euler(Rp)
        y[21:24] = (R.T @ (d.xpos[ship.payload_id] - x_o)) * _FLIP
        return y

    def _obs(self) -> np.ndarray:
        y = self._paper_states()
        o = (y - self._y_trim) * _SCALE
        o[0:6] = y[0:6] * _SCALE[0:6]
        o[9:12] = (y[9:12] - self.target) * _SCALE[9:12]
        o[12:21] = y[12:21] * _SCALE[12:21]
        for k in (8, 20):                     # headings: wrapped change from the trim
            o[k] = (o[k] + 180.0) % 360.0 - 180.0
        return np.concatenate([o, self._extra_obs()]).astype(np.float32)

    def _info(self) -> dict[str, Any]:
        return {"t_s": self.t}

    def _attitude_bad(self, obs) -> bool:
        return abs(obs[6]) > 30.0 or abs(obs[7]) > 30.0

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from hla_mj.experiments.render import SceneRenderer, VideoSpec
            self._renderer = SceneRenderer(self.ship.model, self.ship.vehicle,
                                           VideoSpec.preset("quick", distance=700.0 * units.FT, elevation_deg=-10.0))
        return self._renderer.image(self.ship.data.qpos, self.t)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class StationKeepingEnv(HLAEnv):
    """Hover over a point with the slung container in turbulence (see the module doc)."""

    def _reward(self, obs, a):
        dh = math.hypot(obs[9], obs[10])
        dz = abs(obs[11])
        swing = math.hypot(obs[21], obs[22])
        r = 1.0 - (dh / 50.0) ** 2 - (dz / 20.0) ** 2 - (swing / 10.0) ** 2 - 0.1 * float(a @ a) / a.size
        term = self._attitude_bad(obs) or dh > 300.0
        info = self._info()
        info.update(distance_ft=dh, height_error_ft=dz, swing_ft=swing)
        if term:
            r -= 50.0
        return r, term, info


class PayloadPlacementEnv(HLAEnv):
    """Set the container down on a target pad in a crosswind (see the module doc)."""

    episode_s = 180.0
    wind_ft_s = 8.0
    wind_from_deg = 90.0
    turbulence = False
    ground_contact = True
    n_obs = 28
    trim_kw = {"altitude": 135.0 * units.FT}

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._weight = float(self.ship.vehicle.payload.mass) * 9.80665
        self.pad = np.zeros(2)

    def _on_reset(self, rng) -> None:
        super()._on_reset(rng)
        c = self._container()
        self.pad = c[:2] + np.array([rng.uniform(40.0, 60.0), rng.uniform(-10.0, 10.0)]) * units.FT
        # the hull's target: above the pad, as high above the ground as the container hangs below it
        self.target = np.array([self.pad[0] + (self.target[0] - c[0]), self.pad[1] + (self.target[1] - c[1]),
                                self.target[2]])

    def _container(self) -> np.ndarray:
        d, m = self.ship.data, self.ship.model
        pa = m.jnt_qposadr[m.body_jntadr[self.ship.payload_id]]
        p = d.qpos[pa:pa + 3]
        return np.array([p[0], -p[1], p[2]])     # north, east, up (MuJoCo's world is x north, y west)

    def _extra_obs(self) -> np.ndarray:
        c = self._container()
        return np.array([(c[0] - self.pad[0]) / units.FT, (c[1] - self.pad[1]) / units.FT,
                         self.ship.payload_height() / units.FT, self.ship.payload_ground_force() / self._weight])

    def _reward(self, obs, a):
        dpad = math.hypot(obs[24], obs[25])
        hc = max(float(obs[26]), 0.0)
        r = -dpad / 100.0 - 0.5 * hc / 50.0 - 0.1 * float(a @ a) / a.size
        info = self._info()
        info.update(pad_distance_ft=dpad, container_height_ft=hc, success=False)
        term = False
        if obs[27] > 0.75:
            term = True
            vz = abs(float(self.ship.data.qvel[self.ship.payload_dof + 2])) / units.FT
            info["touchdown_speed_ft_s"] = vz
            info["success"] = dpad <= 10.0 and vz < 3.0
            r += 100.0 * (1.0 - min(dpad / 20.0, 1.0))
        elif self._attitude_bad(obs) or dpad > 400.0 or (obs[11] + self.target[2] / units.FT) < 20.0:
            term = True
            r -= 50.0
        return r, term, info
