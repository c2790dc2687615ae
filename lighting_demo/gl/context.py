"""A headless OpenGL 3.3 core context: EGL first, OSMesa second.

`LIGHTING_DEMO_BACKEND=egl|osmesa` forces one. Where neither works the user gets one line
naming the Debian packages to install.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os

import moderngl

from ..errors import ContextError
from ..interrupts import deferred

BACKENDS = ("egl", "osmesa")
ENV_VAR = "LIGHTING_DEMO_BACKEND"
PACKAGES = {"egl": "libegl1 libgl1-mesa-dri", "osmesa": "libosmesa6"}

# OSMesa constants (GL/osmesa.h)
_OSMESA_FORMAT, _OSMESA_RGBA = 0x22, 0x1908
_OSMESA_DEPTH_BITS, _OSMESA_PROFILE, _OSMESA_CORE_PROFILE = 0x30, 0x33, 0x34
_OSMESA_MAJOR, _OSMESA_MINOR = 0x36, 0x37
_GL_UNSIGNED_BYTE = 0x1401


class OSMesaLoader:
    """What moderngl.create_context(context=...) needs: GL functions from OSMesaGetProcAddress.

    The context is made current on a 1×1 buffer that is never drawn to: every render goes to
    framebuffer objects, so the OSMesa buffer only has to exist.
    """

    def __init__(self) -> None:
        name = ctypes.util.find_library("OSMesa") or "libOSMesa.so.8"
        lib = ctypes.CDLL(name)
        lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
        lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
        lib.OSMesaMakeCurrent.restype = ctypes.c_ubyte
        lib.OSMesaMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint,
                                          ctypes.c_int, ctypes.c_int]
        lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
        lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
        lib.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]
        attribs = (ctypes.c_int * 11)(_OSMESA_FORMAT, _OSMESA_RGBA, _OSMESA_DEPTH_BITS, 24,
                                      _OSMESA_PROFILE, _OSMESA_CORE_PROFILE,
                                      _OSMESA_MAJOR, 3, _OSMESA_MINOR, 3, 0)
        self._lib = lib
        self._handle = lib.OSMesaCreateContextAttribs(attribs, None)
        if not self._handle:
            raise RuntimeError("OSMesaCreateContextAttribs gave no 3.3 core context")
        self._buffer = (ctypes.c_ubyte * 4)()
        self.make_current()

    def make_current(self) -> None:
        _release_current_egl()  # else EGL, still "current", skips its next make-current
        if not self._lib.OSMesaMakeCurrent(self._handle, self._buffer, _GL_UNSIGNED_BYTE, 1, 1):
            raise RuntimeError("OSMesaMakeCurrent failed")

    def load_opengl_function(self, name: str) -> int:
        return self._lib.OSMesaGetProcAddress(name.encode()) or 0

    def release(self) -> None:
        if self._handle:
            self._lib.OSMesaDestroyContext(self._handle)
            self._handle = None

    def __enter__(self):  # `with ctx:` in moderngl makes the context current through this
        self.make_current()
        return self

    def __exit__(self, *exc) -> None:
        pass


@functools.lru_cache(maxsize=1)
def _egl_library():
    """libEGL with the three calls we make, or None where it is not installed (loaded once)."""
    try:
        egl = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
    except OSError:
        return None
    egl.eglGetCurrentDisplay.restype = ctypes.c_void_p
    egl.eglGetCurrentContext.restype = ctypes.c_void_p
    egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
    return egl


def _release_current_egl() -> None:
    egl = _egl_library()
    if egl is not None and egl.eglGetCurrentContext():
        egl.eglMakeCurrent(egl.eglGetCurrentDisplay(), None, None, None)


class GLContext:
    """A moderngl context and the backend that made it."""

    def __init__(self, ctx: moderngl.Context, backend: str, loader: OSMesaLoader | None = None):
        self.ctx, self.backend, self._loader = ctx, backend, loader

    @property
    def renderer(self) -> str:
        return self.ctx.info["GL_RENDERER"]

    @property
    def version(self) -> str:
        return self.ctx.info["GL_VERSION"]

    def release(self) -> None:
        if self.ctx is not None:
            self.ctx.release()
            self.ctx = None
        if self._loader is not None:
            self._loader.release()
            self._loader = None


@deferred()   # moderngl's C code calls Python here (glcontext, the loader): a signal waits
def _create(backend: str) -> GLContext:
    if backend == "egl":
        return GLContext(moderngl.create_standalone_context(backend="egl", require=330), "egl")
    loader = OSMesaLoader()
    try:
        return GLContext(moderngl.create_context(context=loader, require=330), "osmesa", loader)
    except Exception:
        loader.release()
        raise


def create_context(backend: str | None = None) -> GLContext:
    """The first backend that gives an OpenGL ≥ 3.3 core context, or a ContextError."""
    backend = backend or os.environ.get(ENV_VAR) or None
    if backend is not None and backend not in BACKENDS:
        raise ContextError(f"{ENV_VAR}={backend!r}: allowed values are {', '.join(BACKENDS)}")
    failures = []
    for name in [backend] if backend else BACKENDS:
        try:
            return _create(name)
        except Exception as exc:  # each backend fails in its own way (OSError, moderngl.Error…)
            failures.append(f"{name}: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}")
    install = " or ".join(PACKAGES[name] for name in ([backend] if backend else BACKENDS))
    raise ContextError("no OpenGL 3.3 core context (" + "; ".join(failures) +
                       f"); install the Debian packages {install}")
