"""Offscreen videos of a run: MuJoCo's Renderer (EGL), mediapy, a following camera.

During a run :class:`FrameCapture` keeps the MuJoCo positions and the
overlay values at the video's frame times (cheap: a copy of ``qpos`` per
frame); after the run :meth:`FrameCapture.write` renders them offscreen
and streams them into an mp4, so a run that stops early still gets its
video up to the stop. Rendering uses a private ``MjData`` and a copy of
the model with visual settings only (wider cables so they show at report
scale, a large enough offscreen buffer): the physics model is untouched,
no degree of freedom is added.

* Camera: a free camera looking at the vehicle c.g. every frame, at a
  fixed distance, elevation and azimuth relative to the vehicle's heading
  (a chase view from behind and to the left by default).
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
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from hla_mj.core import units
from hla_mj.core.validation import ParameterError, check_keys, get_bool, get_float, get_int, get_str

__all__ = ["VideoSpec", "VIDEO_PRESETS", "FrameCapture", "SceneRenderer", "render_frames"]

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
    distance : float
        Camera distance from the c.g., m (default 400 ft).
    azimuth_deg : float
        Camera direction relative to the vehicle heading, deg (0 = looking
        along the nose from behind, positive = camera to the vehicle's right).
    elevation_deg : float
        deg, negative = looking down.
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
    distance: float = 400.0 * units.FT
    azimuth_deg: float = 30.0
    elevation_deg: float = -12.0
    overlay: bool = True
    cable_width: float = 0.35
    shadows: bool = False
    antialias: int = 0

    @classmethod
    def from_table(cls, t: Mapping, path: str = "video") -> "VideoSpec":
        """From an experiment file's ``[video]`` table (paper units)."""
        allowed = {"enabled", "preset", "width", "height", "fps", "speed", "distance_ft", "azimuth_deg",
                   "elevation_deg", "overlay", "cable_width_ft", "shadows", "antialias"}
        check_keys(t, allowed, path)
        d = cls.preset(get_str(t, "preset", path, tuple(VIDEO_PRESETS), default="quick"))
        return cls(width=get_int(t, "width", path, 16, 4096, default=d.width),
                   height=get_int(t, "height", path, 16, 4096, default=d.height),
                   fps=get_float(t, "fps", path, 1.0, 240.0, default=d.fps),
                   speed=get_float(t, "speed", path, 0.01, 100.0, default=d.speed),
                   distance=get_float(t, "distance_ft", path, 10.0, 1e5, unit="ft",
                                      default=d.distance / units.FT) * units.FT,
                   azimuth_deg=get_float(t, "azimuth_deg", path, -360.0, 360.0, default=d.azimuth_deg),
                   elevation_deg=get_float(t, "elevation_deg", path, -89.0, 89.0, default=d.elevation_deg),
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


#: Named video settings: ``quick`` (the default; a minute of flight renders in under a
#: minute on two cores) and ``hd`` (report quality, about eight times the cost).
VIDEO_PRESETS = {"quick": {"width": 640, "height": 360, "fps": 15.0, "antialias": 0},
                 "hd": {"width": 1280, "height": 720, "fps": 30.0, "antialias": 2}}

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
    """

    def __init__(self, ship, spec: VideoSpec, duration: float, title: str = ""):
        self.ship, self.spec, self.title = ship, spec, title
        self.n = spec.n_frames(duration)
        self.times = np.arange(self.n) * (spec.speed / spec.fps)
        self.qpos = np.zeros((self.n, ship.model.nq))
        self.values = np.zeros((self.n, len(_OVERLAY_KEYS)))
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
            self.count += 1

    def write(self, path: str | Path, progress: bool | None = None) -> int:
        """Render the captured frames into an mp4; returns the number of frames.

        ``progress``: a bar of the frames rendered, with their rate and ETA (default:
        on a terminal)."""
        if self.count == 0:
            raise RuntimeError("no frame was captured")
        return render_frames(self.ship.model, self.ship.vehicle, self.qpos[:self.count],
                             self.values[:self.count], self.spec, path, title=self.title,
                             progress=progress)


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
        self.model, self.spec = m, spec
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
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.cam.distance = spec.distance
        self.cam.elevation = spec.elevation_deg
        self.opt = mujoco.MjvOption()
        self._cg_local = None
        self.renderer = _make_renderer(m, spec.height, spec.width)

    def image(self, qpos: np.ndarray, t: float, segmentation: bool = False) -> np.ndarray:
        """RGB image (H, W, 3) uint8 of positions ``qpos`` at time ``t`` (s), or with
        ``segmentation`` the (H, W, 2) object id and type of each pixel."""
        mj, m, d = self._mj, self.model, self.data
        d.qpos[:] = qpos
        mj.mj_fwdPosition(m, d)
        R = d.xmat[self.hull].reshape(3, 3)
        if self._cg_local is None:
            self._cg_local = R.T @ (d.subtree_com[self.hull] - d.xpos[self.hull])
        self.cam.lookat[:] = d.xpos[self.hull] + R @ self._cg_local
        self.cam.azimuth = math.degrees(math.atan2(R[1, 0], R[0, 0])) + self.spec.azimuth_deg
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


def render_frames(model, vehicle, qpos: np.ndarray, values: np.ndarray, spec: VideoSpec,
                  path: str | Path, title: str = "", progress: bool | None = False) -> int:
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

    Returns
    -------
    int
        Frames written.
    """
    import imageio_ffmpeg
    import mediapy

    from hla_mj.core.progress import progress as _progress
    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    font = _font(max(10, spec.height // 36))
    n = 0
    sr = SceneRenderer(model, vehicle, spec)
    try:
        with mediapy.VideoWriter(str(path), shape=(spec.height, spec.width), fps=spec.fps) as w:
            for j in _progress(range(qpos.shape[0]), f"video {spec.width}x{spec.height}", progress,
                               unit="frame"):
                v = values[j]
                img = sr.image(qpos[j], float(v[0]))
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
