"""The command line with a signal sent to itself as a chosen moment begins (for
test_interrupted.py):

    python signal_at.py MOMENT SIGNAL FIRED ARGS...

MOMENT is `import:NAME`, the import of module NAME starting, or `call:MODULE:QUALNAME`, a
call starting of that Python function or builtin (`call:posix:replace` is os.replace).
SIGNAL is a name (SIGINT). FIRED is a file made as the moment comes, so that a test can tell
that the run reached it. MOMENTS are those the tests send signals at.
"""
import os
import signal
import sys
from pathlib import Path

# where a signal once went astray (swallowed by trimesh, a crash in moderngl, a traceback)
MOMENTS = [
    "call:argparse:ArgumentParser.parse_args",
    "import:importlib.metadata",   # the command line's own (--version)
    "import:numpy",
    # a mesh parsed (a cold cache): trimesh's optional imports catch BaseException
    "import:scipy.spatial", "import:scipy.sparse", "import:networkx", "import:shapely",
    "import:rtree", "import:trimesh.path", "import:trimesh.voxel",
    "import:trimesh.exchange.ply",   # a KeyboardInterrupt caught there broke trimesh
    "call:trimesh.graph:connected_component_labels",   # trimesh's code, not an import
    "import:moderngl",
    # ctx.program: moderngl's C code calls these (an exception in them crashed it, SIGSEGV)
    "call:_moderngl:resolve_includes", "call:_moderngl:make_attribute",
    "call:_moderngl:make_uniform",
    "import:PIL.PngImagePlugin",
    "call:lighting_demo.images:_temporary",   # about to make the first temporary file
    "call:os:fdopen",                          # a temporary file made, still empty
    "call:lighting_demo.images:_mode_for",     # a temporary file written whole
]


def arm(moment: str, signal_name: str, fired: str) -> None:
    """Send the signal as `moment` begins, once."""
    kind, _, what = moment.partition(":")

    def send() -> None:
        Path(fired).touch()
        os.kill(os.getpid(), signal.Signals[signal_name])

    class ImportStarts:
        """The first finder asked for a module: told of every import as it begins."""

        @staticmethod
        def find_spec(name, path=None, target=None):
            if name == what:
                sys.meta_path.remove(ImportStarts)
                send()
            return None   # the other finders find it

    def call_starts(frame, event, arg):
        module, _, qualname = what.partition(":")
        if event == "call":
            hit = (frame.f_globals.get("__name__"), frame.f_code.co_qualname) == (module, qualname)
        elif event == "c_call":
            hit = (getattr(arg, "__module__", None), arg.__qualname__) == (module, qualname)
        else:
            return
        if hit:
            sys.setprofile(None)
            send()

    if kind == "import":
        sys.meta_path.insert(0, ImportStarts)
    else:
        sys.setprofile(call_starts)


if __name__ == "__main__":
    moment, signal_name, fired, *argv = sys.argv[1:]
    arm(moment, signal_name, fired)
    from lighting_demo.cli import main  # (the moment may come in this import too)
    sys.exit(main(argv))
