"""Offscreen videos of a run: MuJoCo's Renderer (EGL), mediapy, a following camera.

During a run :class:`FrameCapture` keeps the MuJoCo positions and the
overlay values at the video's frame times (cheap: a copy of ``qpos`` per
frame); after the run :meth:`FrameCapture.write` renders them offscreen
and streams them into an mp4, so a run that stops early still gets its
video up to the stop. Rendering uses a private ``MjData`` and a copy of
the model with visual settings only (wider cables so they show at report
scale, a large enough offscreen buffer): the physics model is untouched,
no degree of freedom is added.

* Camera (``camera``, :data:`CAMERA_MODES`): ``chase`` is fixed to the heading
  at the c.g. (the ship stands still on screen); ``trail`` follows the target
  through a critically damped lag of ``lag_s`` (steady flight stays centred,
  a climb, a surge or a turn moves the ship in the frame until the camera
  catches up); ``ground`` stands still in the world beside the target's path
  and pans and zooms to track it; ``orbit`` circles the target at
  ``orbit_deg_s``. ``auto`` (the default) picks by experiment
  (:func:`auto_camera`): payload operations get a ground camera close to
  where the container lifts off or touches down, with the container, its
  cables and the ground in frame; moored runs a ground camera beside the mast;
  flight the trailing camera. The camera path is computed after the run from
  all the frames (:func:`camera_path`), so the ground camera knows where to
  stand.
* Rotors turn: each rotor blade geom is rotated in the scene (``mjvScene``
  geoms, after ``mjv_updateScene``) about its shaft by ``Omega t`` in its
  sense of rotation; if the frame rate would alias the true rotor speed
  to near standstill, a visible display rate is used instead.
* Overlay: time, airspeed, attitudes, height and rate of climb, drawn with
  Pillow onto each frame.

Set ``MUJOCO_GL=egl`` before importing mujoco on a machine without a
display (the tests do); if it is unset there, the renderer uses EGL anyway.
Defaults (preset ``"quick"``): 640 x 360 at 15 frames/s, real time, so that a
minute of flight renders in well under a minute on two cores; ``preset = "hd"``
gives 1280 x 720 at 30 frames/s (about ten times the cost).
"""
from __future__ import annotations

import copy
import math
import os
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.validation import ParameterError, check_keys, get_bool, get_float, get_int, get_str

__all__ = ["VideoSpec", "VIDEO_PRESETS", "CAMERA_MODES", "FrameCapture", "SceneRenderer", "render_frames",
           "camera_path", "auto_camera", "video_kind", "read_video", "set_mediapy_ffmpeg"]

_FLIP = np.array([1.0, -1.0, -1.0])


def _offscreen_context_class():
    """EGL's GLContext when MuJoCo would otherwise pick GLFW on a Linux machine without a
    display (``MUJOCO_GL`` unset when mujoco was imported), else None (use MuJoCo's own)."""
    try:
        import mujoco.rendering.classic.gl_context as glc
    except ImportError:  # pragma: no cover
        return None
    if (sys.platform.startswith("linux") and not os.environ.get("DISPLAY")
            and getattr(glc, "_MUJOCO_GL", "x") in ("", "glfw", "enable", "enabled", "on", "true", "1")):
        from mujoco.egl import GLContext
        return GLContext
    return None


def _make_renderer(model, height: int, width: int):
    """``mujoco.Renderer``, offscreen through EGL where no display exists (see above)."""
    import mujoco
    ctx = _offscreen_context_class()
    if ctx is None:
        return mujoco.Renderer(model, height, width)
    import mujoco.rendering.classic.renderer as cr
    saved = cr.gl_context.GLContext
    cr.gl_context.GLContext = ctx          # for this renderer only; restored at once
    try:
        return mujoco.Renderer(model, height, width)
    finally:
        cr.gl_context.GLContext = saved


#: Camera modes of :class:`VideoSpec` (``auto`` picks one by experiment: :func:`auto_camera`).
CAMERA_MODES = ("auto", "chase", "trail", "ground", "orbit")
#: What the camera looks at: the vehicle c.g., the payload container, or ``auto``
#: (the container in payload operations, else the c.g.).
CAMERA_TARGETS = ("auto", "cg", "payload")

#: Each camera's framing where the experiment file gives none: distance (m),
#: azimuth and elevation (deg). Azimuth: the look direction from the heading
#: (0 = from behind, positive = the camera on the vehicle's right); the ground
#: camera takes it from the mean heading and stands where the chase camera would
#: at the anchor point (90 = on the right beam).
_FRAMING = {"chase": (400.0 * units.FT, 30.0, -12.0),
            "trail": (400.0 * units.FT, 30.0, -10.0),
            "ground": (500.0 * units.FT, 80.0, -4.0),
            "orbit": (450.0 * units.FT, 0.0, -15.0)}
#: Payload operations: a ground camera near the container (it is then about
#: 30 px tall at 640 x 360, against 15 px in the whole-ship view), a quarter
#: view from the right front, slightly above.
_FRAMING_PAYLOAD = (130.0 * units.FT, 120.0, -4.0)


@dataclass
class VideoSpec:
    """Video settings.

    Attributes
    ----------
    width, height : int
        Pixels (default 640 x 360, the ``quick`` preset; ``hd``: 1280 x 720).
    fps : float
        Frames per second of the file (default 15; ``hd``: 30).
    speed : float
        Simulated seconds per second of video (default 1: real time).
    camera : str
        One of :data:`CAMERA_MODES` (default ``auto``).
    target : str
        One of :data:`CAMERA_TARGETS` (default ``auto``).
    distance : float or None
        Camera distance from the target, m (None: the camera's default, e.g.
        400 ft for the trailing camera). For the ground camera, the distance
        from the anchor point; it zooms to keep this framing as the target moves.
    azimuth_deg : float or None
        Camera direction relative to the vehicle heading, deg (0 = looking
        along the nose from behind, positive = camera to the vehicle's right);
        for the ground camera, its bearing from the anchor point.
    elevation_deg : float or None
        deg, negative = looking down.
    lag_s : float
        Trailing camera: the time constant of its critically damped follower, s.
    orbit_deg_s : float
        Orbit: the camera's turn rate about the target, deg/s of simulated time.
    overlay : bool
        Draw the text overlay.
    cable_width : float
        Drawn cable width, m (visual only).
    shadows : bool
        Shadow mapping (off by default: it doubles the cost of software
        rendering, and the vehicle flies far above its shadow).
    antialias : int
        Multisampling samples of the offscreen buffer (default 0; ``hd``: 2; software
        rendering pays about three times the cost for 2).
    """
    width: int = 640
    height: int = 360
    fps: float = 15.0
    speed: float = 1.0
    camera: str = "auto"
    target: str = "auto"
    distance: float | None = None
    azimuth_deg: float | None = None
    elevation_deg: float | None = None
    lag_s: float = 2.0
    orbit_deg_s: float = 6.0
    overlay: bool = True
    cable_width: float = 0.35
    shadows: bool = False
    antialias: int = 0

    def __post_init__(self):
        if self.camera not in CAMERA_MODES:
            raise ParameterError(f"video.camera: {self.camera!r} is not one of {list(CAMERA_MODES)}")
        if self.target not in CAMERA_TARGETS:
            raise ParameterError(f"video.target: {self.target!r} is not one of {list(CAMERA_TARGETS)}")

    @classmethod
    def from_table(cls, t: Mapping, path: str = "video") -> "VideoSpec":
        """From an experiment file's ``[video]`` table (paper units)."""
        allowed = {"enabled", "preset", "width", "height", "fps", "speed", "camera", "target", "distance_ft",
                   "azimuth_deg", "elevation_deg", "lag_s", "orbit_deg_s", "overlay", "cable_width_ft",
                   "shadows", "antialias"}
        check_keys(t, allowed, path)
        d = cls.preset(get_str(t, "preset", path, tuple(VIDEO_PRESETS), default="quick"))
        dist = get_float(t, "distance_ft", path, 10.0, 1e5, unit="ft", default=None)
        return cls(width=get_int(t, "width", path, 16, 4096, default=d.width),
                   height=get_int(t, "height", path, 16, 4096, default=d.height),
                   fps=get_float(t, "fps", path, 1.0, 240.0, default=d.fps),
                   speed=get_float(t, "speed", path, 0.01, 100.0, default=d.speed),
                   camera=get_str(t, "camera", path, CAMERA_MODES, default="auto"),
                   target=get_str(t, "target", path, CAMERA_TARGETS, default="auto"),
                   distance=None if dist is None else dist * units.FT,
                   azimuth_deg=get_float(t, "azimuth_deg", path, -360.0, 360.0, default=None),
                   elevation_deg=get_float(t, "elevation_deg", path, -89.0, 89.0, default=None),
                   lag_s=get_float(t, "lag_s", path, 0.05, 60.0, unit="s", default=d.lag_s),
                   orbit_deg_s=get_float(t, "orbit_deg_s", path, -90.0, 90.0, unit="deg/s",
                                         default=d.orbit_deg_s),
                   overlay=get_bool(t, "overlay", path, default=True),
                   cable_width=get_float(t, "cable_width_ft", path, 0.01, 100.0, unit="ft",
                                         default=d.cable_width / units.FT) * units.FT,
                   shadows=get_bool(t, "shadows", path, default=False),
                   antialias=get_int(t, "antialias", path, 0, 16, default=d.antialias))

    @classmethod
    def preset(cls, name: str = "quick", **kw) -> "VideoSpec":
        """A preset of :data:`VIDEO_PRESETS` (``quick`` or ``hd``), with ``kw`` on top."""
        if name not in VIDEO_PRESETS:
            raise ParameterError(f"video.preset: {name!r} is not one of {sorted(VIDEO_PRESETS)}")
        return cls(**{**VIDEO_PRESETS[name], **kw})

    def n_frames(self, duration: float) -> int:
        """Frames for ``duration`` s of simulation: ``round(duration fps / speed)``, at least 1."""
        return max(1, int(round(duration * self.fps / self.speed)))

    def resolved(self, kind: str = "flight", track: float | None = None) -> "VideoSpec":
        """A copy with ``camera``, ``target``, distance, azimuth and elevation made
        concrete for an experiment of ``kind`` (:func:`video_kind`) whose path is about
        ``track`` m long: what the file gave is kept, the rest comes from :func:`auto_camera`."""
        cam, tgt = auto_camera(kind, track)
        cam = cam if self.camera == "auto" else self.camera
        tgt = tgt if self.target == "auto" else self.target
        fr = _FRAMING_PAYLOAD if (cam == "ground" and tgt == "payload") else _FRAMING[cam]
        return replace(self, camera=cam, target=tgt,
                       distance=fr[0] if self.distance is None else self.distance,
                       azimuth_deg=fr[1] if self.azimuth_deg is None else self.azimuth_deg,
                       elevation_deg=fr[2] if self.elevation_deg is None else self.elevation_deg)


#: Named video settings: ``quick`` (the default; a minute of flight renders in under a
#: minute on two cores) and ``hd`` (report quality, about eight times the cost).
VIDEO_PRESETS = {"quick": {"width": 640, "height": 360, "fps": 15.0, "antialias": 0},
                 "hd": {"width": 1280, "height": 720, "fps": 30.0, "antialias": 2}}


def video_kind(experiment=None) -> str:
    """The kind of run an experiment is, for the camera: ``payload_ops`` (slung with a
    payload on the ground, a release or hook-up event, or ground contact), ``moored``,
    ``slung`` (flight with the load) or ``flight``."""
    if experiment is None:
        return "flight"
    cfg = getattr(experiment, "config", "unloaded")
    if cfg == "moored":
        return "moored"
    if cfg == "slung":
        trim = getattr(experiment, "trim", None)
        if (getattr(trim, "payload_on_ground", False) or getattr(experiment, "events", None)
                or getattr(experiment, "ground_contact", False)):
            return "payload_ops"
        return "slung"
    return "flight"


#: Flight paths up to this long (m) get the ground camera's fly-by under ``auto``;
#: longer ones the trailing camera (the ground camera would zoom beyond its range).
FLYBY_MAX_TRACK = 1200.0


def auto_camera(kind: str, track: float | None = None) -> tuple[str, str]:
    """(camera, target) for ``camera = "auto"``.

    Payload operations: a ground camera on the container (lift-off, touchdown, the
    cables and the ground in frame). Moored: a ground camera beside the mast (the
    ship swings about a fixed point). Flight: a ground camera beside the middle of
    the path, for a path up to :data:`FLYBY_MAX_TRACK` long (``track``, m; unknown
    counts as short): the ship flies past, its pitch and heave seen against the
    ground and the horizon; beyond, the trailing camera on the c.g. (the ship moves
    in the frame when its flight path changes)."""
    if kind == "payload_ops":
        return "ground", "payload"
    if kind == "moored" or track is None or track <= FLYBY_MAX_TRACK:
        return "ground", "cg"
    return "trail", "cg"

_OVERLAY_KEYS = ("t_s", "airspeed_ft_s", "phi_deg", "theta_deg", "psi_deg", "h_ft", "hdot_ft_s")


class FrameCapture:
    """Keeps the state at each frame time of a run, then renders it.

    Parameters
    ----------
    ship : hla_mj.simulation.airship.Airship
    spec : VideoSpec
    duration : float
        Simulated time to cover, s.
    title : str
        First line of the overlay.
    experiment : hla_mj.experiments.experiment.Experiment, optional
        Its kind chooses the camera where the spec says ``auto`` (:func:`video_kind`).
    """

    def __init__(self, ship, spec: VideoSpec, duration: float, title: str = "", experiment=None):
        self.ship, self.title = ship, title
        trim = getattr(experiment, "trim", None)
        track = None if trim is None else (abs(getattr(trim, "speed", 0.0)) + abs(getattr(trim, "wind_speed", 0.0))) * duration
        self.spec = spec.resolved(video_kind(experiment), track)
        spec = self.spec
        self.n = spec.n_frames(duration)
        self.times = np.arange(self.n) * (spec.speed / spec.fps)
        self.qpos = np.zeros((self.n, ship.model.nq))
        self.values = np.zeros((self.n, len(_OVERLAY_KEYS)))
        self.attached = np.ones(self.n, dtype=bool)     # the sling hooked on (cables drawn)
        self.count = 0

    def maybe(self, ship=None) -> None:
        """Keep the present state for every frame whose time has come."""
        s = ship if ship is not None else self.ship
        t = s.data.time
        while self.count < self.n and t >= self.times[self.count] - 1e-9:
            self.qpos[self.count] = s.data.qpos
            st = s.flight_state()
            self.values[self.count] = [st[k] for k in _OVERLAY_KEYS]
            self.values[self.count, 0] = self.times[self.count]
            self.attached[self.count] = bool(getattr(s, "sling_attached", True))
            self.count += 1

    def write(self, path: str | Path, progress: bool | None = None) -> int:
        """Render the captured frames into an mp4; returns the number of frames.

        ``progress``: a bar of the frames rendered, with their rate and ETA (default:
        on a terminal)."""
        if self.count == 0:
            raise RuntimeError("no frame was captured")
        return render_frames(self.ship.model, self.ship.vehicle, self.qpos[:self.count],
                             self.values[:self.count], self.spec, path, title=self.title,
                             progress=progress, attached=self.attached[:self.count])


def _font(size: int):
    from PIL import ImageFont
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()


def _draw_overlay(img: np.ndarray, lines: list[str], font) -> np.ndarray:
    from PIL import Image, ImageDraw
    im = Image.fromarray(img)
    dr = ImageDraw.Draw(im, "RGBA")
    pad = max(4, img.shape[0] // 90)
    boxes = [dr.textbbox((0, 0), ln, font=font) for ln in lines]
    lh = max(b[3] - b[1] for b in boxes) + pad
    w = max(b[2] - b[0] for b in boxes) + 2 * pad
    dr.rectangle([pad, pad, pad + w, pad + lh * len(lines) + pad], fill=(0, 0, 0, 140))
    for i, ln in enumerate(lines):
        dr.text((2 * pad, 1.5 * pad + i * lh), ln, font=font, fill=(255, 255, 255, 255))
    return np.asarray(im)


def _spin_rate(omega: float, frame_dt: float) -> float:
    """Rotor display rate, rad/s: the true one unless the frame rate aliases it to standstill."""
    step = (omega * frame_dt) % math.pi        # a two-bladed rotor repeats every pi
    if 0.2 < step < math.pi - 0.2:
        return omega
    return 0.6 / frame_dt


@dataclass
class CameraPath:
    """A free camera per frame: ``lookat`` (n, 3) m in the world, ``distance`` (n,) m,
    ``azimuth`` and ``elevation`` (n,) deg (MuJoCo's free-camera angles), ``fovy`` (n,)
    deg, and ``target`` (n, 3) the point tracked."""
    lookat: np.ndarray
    distance: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray
    fovy: np.ndarray
    target: np.ndarray


def _follow(x: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """A critically damped second-order follower of the samples ``x`` (n, k) at
    interval ``dt``: ``(2 s / tau + 1 / tau^2) / (s^2 + 2 s / tau + 1 / tau^2)``, fed
    with ``x`` and its rate. It tracks a constant rate without error (steady flight
    stays centred) and lags a change of rate by about ``tau``. Started at rest
    relative to the first samples."""
    n = x.shape[0]
    v = np.gradient(x, dt, axis=0) if n > 1 else np.zeros_like(x)
    wn = 1.0 / tau
    sub = max(1, int(math.ceil(dt * wn * 10.0)))
    h = dt / sub
    y, yd = x[0].copy(), v[0].copy()
    out = np.empty_like(x)
    out[0] = y
    for i in range(1, n):
        for k in range(sub):
            f = (k + 1) / sub                          # inputs interpolated over the interval
            xi = x[i - 1] + f * (x[i] - x[i - 1])
            vi = v[i - 1] + f * (v[i] - v[i - 1])
            yd = yd + h * (wn * wn * (xi - y) + 2.0 * wn * (vi - yd))
            y = y + h * yd
        out[i] = y
    return out


def _keep_in_frame(look: np.ndarray, tgt: np.ndarray, half: np.ndarray, share: float = 0.5) -> np.ndarray:
    """The lagged look-at points ``look`` pulled toward the targets ``tgt`` so that none
    is farther than ``share`` of the frame's half-height ``half`` (m at the target): a
    fast motion (a released container falling) stays in frame."""
    e = look - tgt
    r = np.linalg.norm(e, axis=1)
    lim = share * half
    k = np.where(r > lim, lim / np.maximum(r, 1e-9), 1.0)
    return tgt + e * k[:, None]


def camera_path(model, qpos: np.ndarray, spec: VideoSpec, frame_dt: float | None = None) -> CameraPath:
    """The camera of every frame, from all the frames' positions (after the run).

    Parameters
    ----------
    model : mujoco.MjModel
    qpos : array (n_frames, nq)
    spec : VideoSpec
        Resolved (:meth:`VideoSpec.resolved`); an ``auto`` camera is taken as flight.
    frame_dt : float, optional
        Simulated seconds between frames (default ``spec.speed / spec.fps``).
    """
    import mujoco
    if spec.camera == "auto" or spec.target == "auto" or spec.distance is None:
        spec = spec.resolved("flight")
    dt = spec.speed / spec.fps if frame_dt is None else frame_dt
    d = mujoco.MjData(model)
    hull = model.body("hull").id
    try:
        pay = model.body("payload").id if spec.target == "payload" else -1
    except KeyError:
        pay = -1
    n = qpos.shape[0]
    tgt, psi = np.zeros((n, 3)), np.zeros(n)
    cg_local = None
    for i in range(n):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        R = d.xmat[hull].reshape(3, 3)
        if cg_local is None:
            cg_local = R.T @ (d.subtree_com[hull] - d.xpos[hull])
        cg = d.xpos[hull] + R @ cg_local
        if pay >= 0:
            # the container, raised 30 % of the way to the c.g. (at most as far as in the
            # first frame, for a released container): the cables and the hull's belly
            # above it, the ground below it when it is on the ground
            up = 0.3 * (cg - d.xpos[pay])
            if i == 0:
                up_max = float(np.linalg.norm(up))
            tgt[i] = d.xpos[pay] + up * min(1.0, up_max / max(float(np.linalg.norm(up)), 1e-9))
        else:
            tgt[i] = cg
        psi[i] = math.atan2(R[1, 0], R[0, 0])
    psi = np.unwrap(psi)
    t = np.arange(n) * dt
    fovy0 = float(model.vis.global_.fovy)
    dist = np.full(n, spec.distance)
    el = np.full(n, spec.elevation_deg)
    fovy = np.full(n, fovy0)
    if spec.camera == "chase":
        look, az = tgt.copy(), np.degrees(psi) + spec.azimuth_deg
    elif spec.camera == "trail":
        look = _keep_in_frame(_follow(tgt, dt, spec.lag_s), tgt,
                              np.full(n, spec.distance * math.tan(math.radians(0.5 * fovy0))))
        az = np.degrees(_follow(psi[:, None], dt, spec.lag_s)[:, 0]) + spec.azimuth_deg
    elif spec.camera == "orbit":
        look = tgt.copy()
        az = math.degrees(psi[0]) + spec.azimuth_deg + spec.orbit_deg_s * t
    else:  # ground: stand beside the anchor point, pan and zoom to track
        if pay >= 0:
            anchor = tgt[int(np.argmin(tgt[:, 2]))]           # lift-off or touchdown
        else:
            anchor = 0.5 * (tgt[0] + tgt[-1])                 # beside the middle of the path
        heading = math.atan2(np.mean(np.sin(psi)), np.mean(np.cos(psi)))
        b = heading + math.radians(spec.azimuth_deg)            # the look direction, as the chase camera's
        e = math.radians(spec.elevation_deg)
        fwd = np.array([math.cos(e) * math.cos(b), math.cos(e) * math.sin(b), math.sin(e)])
        cam_pos = anchor - spec.distance * fwd
        cam_pos[2] = max(cam_pos[2], 2.0)                     # above the ground plane
        d0 = float(np.linalg.norm(anchor - cam_pos))
        d_t = np.maximum(np.linalg.norm(tgt - cam_pos, axis=1), 1.0)
        half = math.tan(math.radians(0.5 * fovy0)) * d0 / d_t
        fovy = np.clip(np.degrees(2.0 * np.arctan(half)), 4.0, 75.0)     # zoom: the anchor's framing kept
        # pan with the trailing camera's lag: a lift-off or a touchdown moves the
        # container in the frame before the camera follows
        look = _keep_in_frame(_follow(tgt, dt, spec.lag_s), tgt, d_t * np.tan(np.radians(0.5 * fovy)))
        rel = look - cam_pos
        dist = np.maximum(np.linalg.norm(rel, axis=1), 1.0)
        az = np.degrees(np.unwrap(np.arctan2(rel[:, 1], rel[:, 0])))
        el = np.degrees(np.arcsin(np.clip(rel[:, 2] / dist, -1.0, 1.0)))
    return CameraPath(look, dist, np.asarray(az, float), el, fovy, tgt)


class SceneRenderer:
    """Offscreen renderer of a vehicle's model with the following camera and turning rotors.

    Parameters
    ----------
    model : mujoco.MjModel
        The simulation's model (copied for the visual settings).
    vehicle : hla_mj.Vehicle
        For the rotor speed and sense of rotation.
    spec : VideoSpec
    """

    def __init__(self, model, vehicle, spec: VideoSpec):
        import mujoco
        self._mj = mujoco
        m = copy.deepcopy(model)
        m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), spec.width)
        m.vis.global_.offheight = max(int(m.vis.global_.offheight), spec.height)
        m.vis.quality.offsamples = spec.antialias
        if m.ntendon:
            m.tendon_width[:] = np.maximum(m.tendon_width, spec.cable_width)
        self.data = mujoco.MjData(m)
        self.hull = m.body("hull").id
        rdir = np.asarray(vehicle.lpu.rotor_direction, dtype=float)
        self.blade_dir = {}
        for i in range(4):
            try:
                self.blade_dir[m.geom(f"lpu{i + 1}_rotor_blade").id] = rdir[i]
            except KeyError:
                pass
        self.omega = _spin_rate(float(vehicle.components["rotor"].omega), spec.speed / spec.fps)
        if spec.camera == "auto" or spec.target == "auto" or spec.distance is None:
            spec = spec.resolved("flight")
        self.model, self.spec = m, spec
        self.fovy0 = float(m.vis.global_.fovy)
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.cam.distance = spec.distance
        self.cam.elevation = spec.elevation_deg
        self.opt = mujoco.MjvOption()
        self.renderer = _make_renderer(m, spec.height, spec.width)

    def image(self, qpos: np.ndarray, t: float, segmentation: bool = False,
              view: tuple | None = None, cables: bool = True) -> np.ndarray:
        """RGB image (H, W, 3) uint8 of positions ``qpos`` at time ``t`` (s), or with
        ``segmentation`` the (H, W, 2) object id and type of each pixel.

        ``view``: the camera, ``(lookat, distance, azimuth_deg, elevation_deg, fovy_deg)``
        (one frame of :func:`camera_path`); by default the spec's camera for this frame
        alone (a ``trail`` or ``ground`` camera needs the whole path: it is then chase).
        ``cables``: draw the sling's tendons (False once it is released: the tendons
        stay in the model, the cables do not)."""
        mj, m, d = self._mj, self.model, self.data
        d.qpos[:] = qpos
        mj.mj_fwdPosition(m, d)
        if view is None:
            one = replace(self.spec, camera="orbit" if self.spec.camera == "orbit" else "chase")
            p = camera_path(m, np.asarray(qpos, float)[None, :], one)
            view = (p.lookat[0], p.distance[0], p.azimuth[0] + (one.orbit_deg_s * t if one.camera == "orbit"
                                                                 else 0.0), p.elevation[0], p.fovy[0])
        self.cam.lookat[:] = view[0]
        self.cam.distance, self.cam.azimuth, self.cam.elevation = float(view[1]), float(view[2]), float(view[3])
        m.vis.global_.fovy = float(view[4])
        self.opt.flags[mj.mjtVisFlag.mjVIS_TENDON] = bool(cables)
        r = self.renderer
        r.update_scene(d, self.cam, self.opt)
        r.scene.flags[mj.mjtRndFlag.mjRND_SHADOW] = self.spec.shadows
        sc = r.scene
        for g in range(sc.ngeom):
            geom = sc.geoms[g]
            if geom.objtype == mj.mjtObj.mjOBJ_GEOM and geom.objid in self.blade_dir:
                a = self.omega * t * self.blade_dir[geom.objid]
                c, s = math.cos(a), math.sin(a)
                Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
                geom.mat[:] = (d.geom_xmat[geom.objid].reshape(3, 3) @ Rz).astype(np.float32)
        if segmentation:
            r.enable_segmentation_rendering()
            try:
                return r.render()
            finally:
                r.disable_segmentation_rendering()
        return r.render()

    def close(self) -> None:
        self.renderer.close()


def set_mediapy_ffmpeg() -> str:
    """Point mediapy at the ffmpeg of imageio-ffmpeg (these machines have no other) and
    return its path.

    mediapy 1.2.7 reads videos with ``-vsync``, an option ffmpeg 8 removed; the
    imageio-ffmpeg wheels before 0.8 bundle ffmpeg 7.0.2, which still has it (hence the
    ``imageio-ffmpeg<0.8`` pin). A newer ffmpeg still writes; reading back then raises
    a clear error (:func:`read_video`)."""
    import imageio_ffmpeg
    import mediapy
    exe = imageio_ffmpeg.get_ffmpeg_exe()
    mediapy.set_ffmpeg(exe)
    return exe


def read_video(path: str | Path) -> np.ndarray:
    """Frames of a video (n, H, W, 3) uint8 through ``mediapy.read_video`` with the
    bundled ffmpeg (:func:`set_mediapy_ffmpeg`)."""
    import mediapy
    exe = set_mediapy_ffmpeg()
    try:
        return mediapy.read_video(str(path))
    except RuntimeError as e:
        if "vsync" in str(e):
            raise RuntimeError(f"mediapy cannot read {path} with the ffmpeg at {exe}: mediapy passes "
                               f"-vsync, which ffmpeg 8 removed; install imageio-ffmpeg<0.8 "
                               f"(ffmpeg 7) or put an ffmpeg 7 first on PATH") from None
        raise


def render_frames(model, vehicle, qpos: np.ndarray, values: np.ndarray, spec: VideoSpec,
                  path: str | Path, title: str = "", progress: bool | None = False,
                  attached: np.ndarray | None = None) -> int:
    """Render positions to an mp4 with a following camera, turning rotors and an overlay.

    Parameters
    ----------
    model : mujoco.MjModel
        The simulation's model (copied for the visual settings).
    vehicle : hla_mj.Vehicle
        For the rotor speed and sense of rotation.
    qpos : array (n_frames, nq)
    values : array (n_frames, 7)
        t_s, airspeed_ft_s, phi_deg, theta_deg, psi_deg, h_ft, hdot_ft_s.
    spec : VideoSpec
    path : path
        Output mp4 (H.264 through the ffmpeg of imageio-ffmpeg).
    title : str
        First overlay line.
    progress : bool, optional
        A bar of the frames rendered with rate and ETA (None: on a terminal).
    attached : array of bool (n_frames,), optional
        The sling hooked on at each frame (default: all): released cables are not drawn.

    Returns
    -------
    int
        Frames written.
    """
    import mediapy

    from hla_mj.core.progress import progress as _progress
    set_mediapy_ffmpeg()
    font = _font(max(10, spec.height // 36))
    n = 0
    sr = SceneRenderer(model, vehicle, spec)
    path_ = camera_path(sr.model, qpos, sr.spec)
    try:
        with mediapy.VideoWriter(str(path), shape=(spec.height, spec.width), fps=spec.fps) as w:
            for j in _progress(range(qpos.shape[0]), f"video {spec.width}x{spec.height}", progress,
                               unit="frame"):
                v = values[j]
                img = sr.image(qpos[j], float(v[0]), view=(path_.lookat[j], path_.distance[j],
                                                           path_.azimuth[j], path_.elevation[j], path_.fovy[j]),
                               cables=True if attached is None else bool(attached[j]))
                if spec.overlay:
                    lines = ([title] if title else []) + [
                        f"t = {v[0]:6.1f} s    V = {v[1]:5.1f} ft/s    h = {v[5]:7.1f} ft    "
                        f"hdot = {v[6]:+5.2f} ft/s",
                        f"phi = {v[2]:+6.2f} deg   theta = {v[3]:+6.2f} deg   psi = {v[4]:+7.2f} deg"]
                    img = _draw_overlay(img, lines, font)
                w.add_image(img)
                n += 1
    finally:
        sr.close()
    return n
