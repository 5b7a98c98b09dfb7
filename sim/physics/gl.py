"""Off-screen OpenGL backend for MuJoCo rendering: EGL (Mesa), OSMesa as the fallback.

MuJoCo reads ``MUJOCO_GL`` when it is first imported, so :func:`configure` must run before
``import mujoco``. A value the user set is kept.
"""

from __future__ import annotations

import ctypes
import os
import sys


class RenderError(RuntimeError):
    """No off-screen OpenGL; the message says what to install."""


def _loadable(*names: str) -> bool:
    for name in names:
        try:
            ctypes.CDLL(name)
            return True
        except OSError:
            continue
    return False


def configure() -> str:
    """Choose MUJOCO_GL (egl, else osmesa) unless set; return the backend in use."""
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        return chosen
    if "mujoco" in sys.modules:  # too late to choose; MuJoCo decided at import
        return os.environ.get("MUJOCO_GL", "default")
    if _loadable("libEGL.so.1", "libEGL.so"):
        chosen = "egl"
    elif _loadable("libOSMesa.so", "libOSMesa.so.8", "libOSMesa.so.6"):
        chosen = "osmesa"
    else:
        chosen = "egl"  # the error comes when a renderer is made
    os.environ["MUJOCO_GL"] = chosen
    os.environ.setdefault("PYOPENGL_PLATFORM", chosen)
    return chosen


BACKENDS = ("egl", "osmesa", "glfw")  # MuJoCo's values on Linux


def check() -> str:
    """The backend in use; RenderError (one line) when MUJOCO_GL names none MuJoCo knows."""
    backend = configure()
    if "MUJOCO_GL" in os.environ and backend.lower() not in BACKENDS:
        raise RenderError(f"MUJOCO_GL: unknown backend {backend!r}; use egl (Mesa, no display "
                          "needed), osmesa (apt-get install libosmesa6) or glfw (a display)")
    return backend


def renderer_error(exc: Exception) -> RenderError:
    backend = os.environ.get("MUJOCO_GL", "unset")
    return RenderError(
        f"video: off-screen rendering with MUJOCO_GL={backend} failed ({type(exc).__name__}: "
        f"{str(exc).splitlines()[0] if str(exc) else 'no detail'}); install Mesa EGL "
        "(apt-get install libegl1 libgl1-mesa-dri) or OSMesa (apt-get install libosmesa6) and "
        "retry, or set MUJOCO_GL=osmesa")
