"""`lighting-demo info`: which OpenGL this machine gives us."""
from __future__ import annotations

from ..gl.context import create_context
from ..gl.programs import package_folder


def info(backend=None, say=print) -> None:
    gl = create_context(backend)
    try:
        say(f"backend:     {gl.backend}")
        say(f"GL_RENDERER: {gl.renderer}")
        say(f"GL_VERSION:  {gl.version}")
        say(f"shaders:     {package_folder()}")
    finally:
        gl.release()
