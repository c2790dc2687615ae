"""The command line with a signal sent to itself as a chosen moment begins (for
test_interrupted.py):

    python signal_at.py MOMENT SIGNAL FIRED ARGS...

MOMENT is `import:NAME`, the import of module NAME starting, or `call:MODULE:QUALNAME`, a
call starting of that Python function or builtin (`call:posix:replace` is os.replace).
SIGNAL is a name (SIGINT). FIRED is a file made as the moment comes, so that a test can tell
that the run reached it.
"""
import os
import signal
import sys
from pathlib import Path

moment, signal_name, fired, *argv = sys.argv[1:]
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
from lighting_demo.cli import main  # noqa: E402  (the moment may come in this import too)

sys.exit(main(argv))
