"""simgen: a headless MuJoCo towel simulator that labels visible corners and approach angles.

The public entry point is :class:`simgen.sampler.TowelSampler`; see docs/simgen.md.

Importing simgen picks an off-screen GL backend for MuJoCo when ``MUJOCO_GL`` is unset:
EGL when libEGL loads, else OSMesa (software) when libOSMesa loads. It must run before
mujoco is first imported, which is why it lives here; an explicit ``MUJOCO_GL`` always wins.
"""

from __future__ import annotations

import ctypes.util
import os


def _default_gl_backend() -> str | None:
    for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(library):
            return backend
    return None


if "MUJOCO_GL" not in os.environ and (_backend := _default_gl_backend()):
    os.environ["MUJOCO_GL"] = _backend
    if _backend == "osmesa":
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

from simgen.version import GENERATOR_VERSION  # noqa: E402

__all__ = ["GENERATOR_VERSION"]
