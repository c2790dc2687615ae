"""The command line: argument parsing only; the work is in lighting_demo.apps."""
from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
import traceback
import warnings

from .errors import UserError, clipped
from .interrupts import Stopped, stopping_on_signals

PROG = "lighting-demo"


class _Parser(argparse.ArgumentParser):
    """argparse, but a mistake is one line like every other error here, with the same prefix
    (a command's parser would begin it with its prog, `lighting-demo render`); the usage is
    what `--help` is for, and the line names the command's."""

    def error(self, message: str):
        self.exit(2, f"{PROG}: error: {message} (see {self.prog} --help)\n")

    def _print_message(self, message: str, file=None) -> None:
        """As argparse's, but --help or --version refused by standard output (a full disk) is
        an error, not passed over in silence."""
        if message and file is sys.stdout:
            with _standard_output():
                file.write(message)
        elif message:
            (file or sys.stderr).write(message)


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT, e.g. 512x512") from None
    if not (1 <= width <= 16384 and 1 <= height <= 16384):
        raise argparse.ArgumentTypeError(f"{text!r}: each side must be in [1, 16384]")
    return width, height


def _exposure(text: str) -> float:
    from .display import MAX_EXPOSURE
    try:
        stops = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of stops, e.g. 1 or "
                                         "-0.5") from None
    if not -MAX_EXPOSURE <= stops <= MAX_EXPOSURE:   # NaN too
        raise argparse.ArgumentTypeError(f"{text!r}: must be in [{-MAX_EXPOSURE:g}, "
                                         f"{MAX_EXPOSURE:g}] stops")
    return stops


def _attach_negative_sizes(argv: list[str]) -> list[str]:
    """`--size -1x5` as `--size=-1x5`: argparse takes a value that starts with '-' and is not
    a plain number for an option ("expected one argument"), where _size says what is wrong."""
    attached = []
    for arg in argv:
        if attached and attached[-1] == "--size" and arg[:1] == "-" and arg[1:2].isdigit():
            attached[-1] = f"--size={arg}"
        else:
            attached.append(arg)
    return attached


def _stages(text: str) -> tuple[str, ...]:
    from .features import parse_stages
    try:
        return parse_stages(text)
    except UserError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--stages: ")) from None


def _scene(path):
    from .scene import default_scene, load_scene
    return load_scene(path) if path else default_scene()


def _render(args) -> None:
    from .apps.render import render
    png = "render.png" if args.output is None and args.npy is None else args.output
    render(_scene(args.scene), png=png, npy=args.npy, size=args.size, shading=args.shading,
           specular=args.specular, viewer=args.viewer, stages=args.stages, msaa=args.msaa,
           explain=args.explain, shaders=args.shaders, **_display_of(args), say=_say)


def _check(args) -> int:
    from .apps.check import check
    passed = check(_scene(args.scene), size=args.size, shading=args.shading,
                   specular=args.specular, viewer=args.viewer, stages=args.stages,
                   diff=args.diff, shaders=args.shaders, say=_say)
    return 0 if passed else 1


def _explain(args) -> None:
    from .apps.explain import explain
    column, row = args.pixel
    explain(_scene(args.scene), column, row, size=args.size, shading=args.shading,
            specular=args.specular, viewer=args.viewer, stages=args.stages, shaders=args.shaders,
            say=_say)


def _step(args) -> None:
    from .apps.step import step
    step(_scene(args.scene), args.output, lang=args.lang, size=args.size, shading=args.shading,
         specular=args.specular, viewer=args.viewer, shaders=args.shaders,
         **_display_of(args), say=_say)


def _view(args) -> None:
    from .apps.view import view
    view(_scene(args.scene), size=args.size, shading=args.shading, specular=args.specular,
         viewer=args.viewer, stages=args.stages, **_display_of(args), say=_say)


def _figures(args) -> None:
    from .apps.figures import figures
    figures(args.output, check=args.check, paths=args.files or None, lang=args.lang,
            **_display_of(args), say=_say)


def _bench(args) -> None:
    from .apps.bench import bench
    bench(args.output, quick=args.quick, say=_say)


def _compare(args) -> None:
    from .apps.compare import compare_with_pyrender
    compare_with_pyrender(_scene(args.scene), args.output, size=args.size, say=_say)


def _lab_new(args) -> None:
    from .apps.lab import new
    new(args.folder, exercises=args.exercises, lang=args.lang, say=_say)


def _lab_grade(args) -> int:
    from .apps.lab import grade
    passed = grade(args.folder, lab_folder=args.lab, json_out=args.json, html_out=args.html,
                   scenes=args.scenes, say=_say)
    return 0 if passed else 1


def _lab_grade_all(args) -> int:
    from .apps.lab_batch import grade_all
    limit = {} if args.time_limit is None else {"time_limit": args.time_limit}
    done = grade_all(args.folder, csv_out=args.csv, jobs=args.jobs, lab_folder=args.lab,
                     say=_say, **limit)
    return 0 if done else 1


def _exercises(text: str) -> tuple[str, ...]:
    from .apps.lab import parse_exercises
    try:
        return parse_exercises(text)
    except UserError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--exercises ")) from None


def _info(args) -> None:
    from .apps.info import info
    info(say=_say)


def build_parser() -> argparse.ArgumentParser:
    import importlib.metadata   # here, not at the top: imported only once Ctrl-C is handled
    from .apps.plotting import LANGUAGES   # (matplotlib itself only when a command draws)
    parser = _Parser(prog=PROG, description=(
        "The lighting-model lecture rendered with OpenGL, one formula per switchable stage."))
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    parser.add_argument("--version", action="version",
                        version=f"{PROG} {importlib.metadata.version('lighting_demo')}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    info = commands.add_parser("info", help="the OpenGL backend, GL_RENDERER, GL_VERSION and "
                                            "the package's shader folder")
    info.set_defaults(run=_info)

    render = commands.add_parser("render", help="render a scene to PNG and/or .npy")
    render.add_argument("scene", nargs="?", help="a scene file (TOML); default: the built-in scene")
    render.add_argument("-o", "--output", metavar="OUT.png",
                        help="8-bit PNG, through the display transform (default render.png "
                             "unless --npy)")
    render.add_argument("--npy", metavar="OUT.npy", help="the float32 (H, W, 3) linear image")
    _choices(render)
    _display_options(render)
    render.add_argument("--msaa", type=int, default=0, metavar="N", help="N samples per pixel")
    render.add_argument("--explain", action="store_true",
                        help="print the features chosen for the program variant, and why")
    render.set_defaults(run=_render)

    check = commands.add_parser("check", help=(
        "render on the GPU and in the NumPy oracle and compare every pixel (exit 1 if not "
        "within the bound)"))
    check.add_argument("scene", nargs="?", help="a scene file (TOML); default: the built-in scene")
    _choices(check)
    check.add_argument("--diff", metavar="OUT.png", help="write a heat map of error/bound")
    check.set_defaults(run=_check)

    explain = commands.add_parser("explain", help=(
        "every quantity of the lecture at one pixel, from the oracle, beside the GPU's value"))
    explain.add_argument("scene", nargs="?", help="a scene file (TOML); default: the built-in scene")
    explain.add_argument("--pixel", type=int, nargs=2, required=True, metavar=("X", "Y"),
                         help="column and row (row 0 is the top)")
    _choices(explain)
    explain.set_defaults(run=_explain)

    step = commands.add_parser("step", help=(
        "the stages one at a time in lecture order: an HTML page of slides and a contact sheet"))
    step.add_argument("scene", nargs="?", help="a scene file (TOML); default: the built-in scene")
    step.add_argument("-o", "--output", required=True, metavar="DIR", help="the folder to write")
    step.add_argument("--lang", choices=LANGUAGES, default="zh",
                      help="captions in the lecture's Chinese terms or in English")
    _choices(step, stages=False)   # step chooses the stages itself, one at a time
    _display_options(step)
    step.set_defaults(run=_step)

    view = commands.add_parser("view", help=(
        "a live window: keys 1-7 toggle the stages, F/G/P the shading, B Phong/Blinn, I the "
        "viewer; the mouse orbits"))
    view.add_argument("scene", nargs="?", help="a scene file (TOML); default: the built-in scene")
    _choices(view)
    _display_options(view)
    view.set_defaults(run=_view)

    figures = commands.add_parser("figures", help=(
        "the lecture's twelve figures from the shipped scene files, with an index"))
    figures.add_argument("files", nargs="*", metavar="FIGURE.toml", help=(
        "figure files of your own (a copy of a shipped one, changed); default: the shipped "
        "twelve"))
    figures.add_argument("-o", "--output", required=True, metavar="DIR", help="the folder to write")
    figures.add_argument("--lang", choices=LANGUAGES, default="en", help=(
        "titles, captions and labels in English or in the lecture's Chinese terms"))
    figures.add_argument("--check", action="store_true",
                         help="first check every panel against the oracle (slower)")
    _display_options(figures)
    figures.set_defaults(run=_figures)

    bench = commands.add_parser("bench", help=(
        "what accuracy costs in time: frame times and errors of each trade-off, a table and plots"))
    bench.add_argument("-o", "--output", default="bench", metavar="DIR",
                       help="the folder to write (default: bench)")
    bench.add_argument("--quick", action="store_true", help="a small grid, in under a minute")
    bench.set_defaults(run=_bench)

    compare = commands.add_parser("compare", help=(
        "the scene by lighting_demo and by pyrender (PBR), side by side with frame times"))
    compare.add_argument("scene", nargs="?", help="a scene file (TOML); default: the built-in scene")
    compare.add_argument("-o", "--output", required=True, metavar="OUT.png")
    compare.add_argument("--size", type=_size, metavar="WxH", help="override [render] width, height")
    compare.set_defaults(run=_compare)
    lab = commands.add_parser("lab", help=(
        "students write the lecture's formulas, the oracle grades them: lab new, lab grade"))
    lab_commands = lab.add_subparsers(dest="lab_command", required=True, metavar="COMMAND")
    lab_new = lab_commands.add_parser("new", help=(
        "write a lab: lighting.glsl with the exercises' functions stubbed, README.md, lab.toml "
        "and its scenes"))
    lab_new.add_argument("folder", metavar="DIR", help="a new or empty folder")
    lab_new.add_argument("--exercises", type=_exercises, metavar="NAMES", help=(
        "comma-separated functions of lighting.glsl to stub (default: every lecture formula)"))
    lab_new.add_argument("--lang", choices=LANGUAGES, default="zh",
                         help="the exercise sheet in the lecture's Chinese or in English")
    lab_new.set_defaults(run=_lab_new)
    lab_grade = lab_commands.add_parser("grade", help=(
        "grade a submission: each exercise against its NumPy twin, then the lab's scenes "
        "against the oracle (exit 1 if a point is lost)"))
    lab_grade.add_argument("folder", metavar="DIR", help="the submission: a lab's folder")
    lab_grade.add_argument("--json", metavar="OUT.json",
                           help="the results in Gradescope's results.json format")
    lab_grade.add_argument("--html", metavar="OUT.html",
                           help="a report with a difference image of each failing render")
    lab_grade.add_argument("--scenes", nargs="+", default=(), metavar="FILE", help=(
        "scene files graded beside lab.toml's (the teacher's, unseen by students)"))
    lab_grade_all = lab_commands.add_parser("grade-all", help=(
        "grade a class, one folder per submission, each in its own process: a CSV of scores "
        "(exit 1 if one could not be graded)"))
    lab_grade_all.add_argument("folder", metavar="SUBMISSIONS", help="a folder of submissions")
    lab_grade_all.add_argument("--csv", required=True, metavar="OUT.csv",
                               help="one line per submission")
    lab_grade_all.add_argument("--jobs", type=int, default=1, metavar="N",
                               help="submissions graded at once (default 1)")
    lab_grade_all.add_argument("--time-limit", type=float, metavar="S",
                               help="seconds one submission may take (default 120)")
    lab_grade.add_argument("--lab", metavar="LAB", help=(
        "the lab folder whose lab.toml and scenes grade (the teacher's copy; default: "
        "DIR's own)"))
    lab_grade_all.add_argument("--lab", metavar="LAB", required=True, help=(
        "the teacher's lab folder, whose lab.toml and scenes grade every submission (a "
        "submission's own lab.toml is the student's to change)"))
    lab_grade.set_defaults(run=_lab_grade)
    lab_grade_all.set_defaults(run=_lab_grade_all)
    for command in (render, check, explain, step):
        command.add_argument("--shaders", metavar="DIR", help=(
            "a folder of shader files that replace the package's of the same name (the "
            "others are the package's); `info` says where the package's are"))
    # `render --debug` too (and `lab grade --debug`); absent, the top's stands
    for command in (*commands.choices.values(), lab_new, lab_grade, lab_grade_all):
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                             help="show tracebacks of internal errors")
    return parser


def _choices(command, stages: bool = True) -> None:
    """The options that choose what is rendered, shared by the commands that render."""
    from .scene import SHADINGS, SPECULAR_MODELS, VIEWERS
    command.add_argument("--size", type=_size, metavar="WxH", help="override [render] width, height")
    command.add_argument("--shading", choices=SHADINGS)
    command.add_argument("--specular", choices=SPECULAR_MODELS, help="phong (V·R) or blinn (N·H)")
    command.add_argument("--viewer", choices=VIEWERS, help="local V, or the fixed V = (0, 0, 1)")
    if stages:
        command.add_argument("--stages", type=_stages, metavar="LIST",
                             help="comma-separated: ambient,diffuse,specular,radial,angular,... ('' for none)")


def _display_options(command) -> None:
    """How the commands that show a render encode it (display.py); .npy stays linear."""
    from .display import ENCODINGS
    command.add_argument("--display", choices=ENCODINGS, help=(
        "override [render] display: linear (the values as they are) or srgb (encoded for "
        "the screen)"))
    command.add_argument("--exposure", type=_exposure, metavar="EV", help=(
        "override [render] exposure: intensities × 2^EV before the encoding"))


def _display_of(args) -> dict:
    return {"encoding": args.display, "exposure": args.exposure}


def _one_line(text: str) -> str:
    """The message with control characters (a newline in a file name) escaped, so that it
    stays one line."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in text)


class _OutputFailed(UserError):
    """Standard output took no more (a full disk, /dev/full): the lines are lost, and the
    files written so far stay written, each whole."""

    def __init__(self, exc: OSError):
        super().__init__(f"cannot write to standard output: {exc.strerror or exc}")


@contextlib.contextmanager
def _standard_output():
    """Writing to standard output: what it refuses (a full disk, /dev/full) is _OutputFailed;
    a reader gone stays a BrokenPipeError (_main stops quietly)."""
    try:
        yield
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise _OutputFailed(exc) from None


def _say(line: str) -> None:
    """A command's line of output, kept one line (a file name may hold a newline)."""
    with _standard_output():
        print(_one_line(line))


def _note_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A library's warning (matplotlib's, NumPy's) as one note among the command's lines, cut
    short as any message is: standard error is for errors."""
    _say(f"note: {category.__name__}: {clipped(str(message))}")


class _LoggedNotes(logging.Handler):
    """A library's logged warning (matplotlib's "building the font cache" on a first run) as a
    note among the command's lines, as its warnings are: with no handler of its own, Python
    would print it on standard error."""

    def __init__(self):
        super().__init__(logging.WARNING)

    def emit(self, record: logging.LogRecord) -> None:
        with contextlib.suppress(OSError, UserError):   # a full stdout: said at the last flush
            _say(f"note: {record.name}: {clipped(record.getMessage())}")


def main(argv=None) -> int:
    # The handlers first, before any slow import (this module makes none): Ctrl-C, SIGTERM or
    # SIGHUP at any moment from here on, the parsing of the command line too, is one line
    # and the shell's status for it (130, 143, 129); what was being written is removed.
    with stopping_on_signals():
        try:
            return _main(argv)
        except KeyboardInterrupt as exc:   # Stopped, or raised by code as Ctrl-C would be
            stopped = exc if isinstance(exc, Stopped) else Stopped()
            with contextlib.suppress(OSError):   # SIGHUP: the terminal may be gone
                print(f"{PROG}: {stopped.word}", file=sys.stderr)
            return stopped.exit_status


def _main(argv) -> int:
    if sys.stdout is None:   # started with `>&-`: descriptor 1 would be the next file opened
        print(f"{PROG}: error: standard output is closed; give the command one (>/dev/null "
              "to discard its lines)", file=sys.stderr)
        return 2
    argv = sys.argv[1:] if argv is None else list(argv)
    args = None
    notes = _LoggedNotes()
    logging.getLogger().addHandler(notes)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _note_warning
            try:
                # no command at all: the help, as a newcomer typing the name alone wants
                args = build_parser().parse_args(_attach_negative_sizes(argv) or ["--help"])
            except SystemExit as exit_:   # --help, --version, or argparse's refusal
                status = exit_.code
            else:
                status = args.run(args)
        with _standard_output():   # inside the try: a reader gone at the last line too
            sys.stdout.flush()
    except BrokenPipeError:
        # the reader went away (`| head`): stop quietly, with the status of a tool that
        # SIGPIPE ended (128 + 13), not "internal error", nor check's 1
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except UserError as exc:
        print(f"{PROG}: error: {_one_line(str(exc))}", file=sys.stderr)
        return exc.exit_status
    except Exception as exc:  # not the user's fault: say so in one line unless --debug
        if args is not None and args.debug:
            traceback.print_exc()
        else:
            print(f"{PROG}: internal error: {type(exc).__name__}: {_one_line(str(exc))} "
                  "(--debug shows the traceback)", file=sys.stderr)
        return 1
    finally:
        logging.getLogger().removeHandler(notes)
    return status or 0


if __name__ == "__main__":
    sys.exit(main())
