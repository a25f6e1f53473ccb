"""hla_mj: flight dynamics of heavy-lift hybrid airships on MuJoCo.

A reproduction of the NASA/STI nonlinear multibody simulation of
"Heavy-Lift Airship Dynamics" (J. Aircraft, 1983), with the example buoyant
quad-rotor built in::

    import hla_mj
    ship = hla_mj.Airship(config="unloaded")   # the paper's Table 1 vehicle
    ship.step(40)                              # 1 s of flight (0.025-s steps)

The package is cut by stage, each importing only the stages below it
(checked by the import-linter contract in ``pyproject.toml``)::

    core  <  forces | atmosphere  <  vehicle  <  simulation  <  control
          <  analysis  <  experiments  <  paper  <  cli

The names below are the public entry points; the rest lives in the stage
subpackages.
"""
import os as _os
import sys as _sys

# A Linux machine without a display cannot open MuJoCo's default GL context (GLFW);
# EGL renders offscreen there, and imports in ~30 ms against GLFW's 100-150 ms. Only
# when the user has not chosen, and before anything here imports mujoco.
if _sys.platform.startswith("linux") and not (_os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY")):
    _os.environ.setdefault("MUJOCO_GL", "egl")

# Opt-in (HLA_MJ_NUMBA_LIGHT_LOAD=1): numba's cached code loaded without numba's compiler
# registries (12 MB less resident memory: hla_mj.core.numba_cache_load); before anything here
# loads a cached function. By default numba's own loader.
from hla_mj.core.numba_cache_load import install as _install_cache_load  # noqa: E402

_install_cache_load()

from hla_mj.atmosphere.wind import WindField  # noqa: E402
from hla_mj.core import units  # noqa: E402
from hla_mj.core.validation import ParameterError  # noqa: E402
from hla_mj.vehicle.definition import CONFIGURATIONS, Vehicle, load_vehicle  # noqa: E402

__version__ = "0.1.0"

__all__ = ["Airship", "CONFIGURATIONS", "Experiment", "ParameterError", "TrimCondition", "Vehicle",
           "WindField", "linearize", "load_campaign", "load_experiment", "load_vehicle", "run_campaign",
           "run_experiment", "trim", "units", "vehicle_info", "__version__"]

# The simulator pulls in MuJoCo and every force model: these import on first use.
_LAZY = {
    "Airship": "hla_mj.simulation.airship",
    "vehicle_info": "hla_mj.analysis.info",
    "trim": "hla_mj.analysis.trim",
    "TrimCondition": "hla_mj.analysis.trim",
    "linearize": "hla_mj.analysis.linearize",
    "Experiment": "hla_mj.experiments.experiment",
    "load_experiment": "hla_mj.experiments.experiment",
    "run_experiment": "hla_mj.experiments.runner",
    "load_campaign": "hla_mj.experiments.campaign",
    "run_campaign": "hla_mj.experiments.campaign",
}


def __getattr__(name):
    mod = _LAZY.get(name)
    if mod is None:
        raise AttributeError(f"module 'hla_mj' has no attribute {name!r}")
    import importlib
    return getattr(importlib.import_module(mod), name)
