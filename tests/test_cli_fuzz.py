"""The short round of the command line's fuzzer (fuzz_cli.py: the attacks, and the promises
`judge` holds each run to), and the judge's own tests: each promise broken once, by hand, is
seen."""
from __future__ import annotations

import dataclasses
import signal

import numpy as np
import pytest

from fuzz_cli import KINDS, Case, Outcome, judge, make_case, run_case, snapshot, write_case

SEED = 0
SHORT_ROUND = range(8 * len(KINDS))   # every kind eight times; the long round is 5,000


@pytest.mark.slow
@pytest.mark.parametrize("number", SHORT_ROUND,
                         ids=[f"{n}-{KINDS[n % len(KINDS)]}" for n in SHORT_ROUND])
def test_a_fuzzed_command_line_keeps_every_promise(tmp_path, number):
    case = make_case(SEED, number)
    outcome = run_case(case, tmp_path / "case", tmp_path / "cache")
    assert not outcome.problems, (case.what, case.argv, outcome.problems)


def test_a_case_is_made_from_its_seed_and_number_alone():
    first = [make_case(SEED, n) for n in SHORT_ROUND]
    assert first == [make_case(SEED, n) for n in SHORT_ROUND]
    assert first != [make_case(SEED + 1, n) for n in SHORT_ROUND]
    assert {case.kind for case in first} == set(KINDS)
    assert {case.backend for case in first} == {"egl", "osmesa"}


# --- the judge sees each broken promise -----------------------------------------------------

RENDER = Case(0, "extreme", "by hand", {"scene.toml": b"ambient = 0.2\n"},
              ["render", "scene.toml", "-o", "out.png", "--npy", "out.npy"],
              ["out.png", "out.npy"])


def _judged(tmp_path, status, stderr="", stdout="", run=None, case=RENDER, fired=False):
    """judge's problems with a run that did `run(folder)` and ended so."""
    folder = tmp_path / "case"
    write_case(case, folder)
    before = snapshot(folder)
    if run:
        run(folder)
    outcome = Outcome(case, status, stdout, stderr, fired=fired)
    return judge(outcome, before, snapshot(folder), folder)


def _renders(folder, image=np.zeros((4, 4, 3), np.float32)):
    from PIL import Image
    Image.fromarray(np.zeros((4, 4, 3), np.uint8)).save(folder / "out.png")
    np.save(folder / "out.npy", image)


def test_a_run_that_keeps_every_promise_has_no_problem(tmp_path):
    assert _judged(tmp_path, 0, stdout="wrote out.png", run=_renders) == []
    assert _judged(tmp_path / "2", 2, "lighting-demo: error: scene.toml: ambient: no\n") == []


@pytest.mark.parametrize("status, stderr, run, words", [
    (0, "", lambda f: _renders(f, np.full((4, 4, 3), np.nan, np.float32)), "not finite"),
    (0, "", lambda f: (f / "out.png").write_bytes(b"\x89PNG cut"), "unreadable"),
    (0, "", None, "unreadable"),   # exit 0 and the old outputs still there
    (0, "UserWarning: Glyph 9731 missing\n", _renders, "exit 0 with standard error"),
    (0, "", lambda f: (_renders(f), (f / "scene.toml").write_bytes(b"")), "changed"),
    (0, "", lambda f: (_renders(f), (f / ".out.png.1.x.tmp").write_bytes(b"")), "temporary"),
    (0, "", lambda f: (_renders(f), (f / "other.png").write_bytes(b"")), "not an output"),
    (1, "lighting-demo: internal error: RecursionError\n", None, "exit status 1"),
    (139, "", None, "exit status 139"),
    (-11, "", None, "exit status -11"),   # a crash, as Popen gives it (SIGSEGV)
    (2, "Traceback (most recent call last):\n  ...\nKeyError\n", None, "not one error line"),
    (2, "lighting-demo: error: x\nlighting-demo: error: y\n", None, "not one error line"),
    (2, "lighting-demo: error: " + "z" * 50_000 + "\n", None, "characters"),
    (2, "lighting-demo: error: x\n", _renders, "exit 2 but wrote"),
    ("hung", "", None, "no end"),
])
def test_the_judge_sees_a_broken_promise(tmp_path, status, stderr, run, words):
    problems = _judged(tmp_path, status, stderr, run=run)
    assert any(words in problem for problem in problems), problems


SIGNALLED = Case(0, "signal", "by hand", RENDER.files, RENDER.argv, RENDER.outputs,
                 moment="import:numpy", signum=signal.SIGTERM)


@pytest.mark.parametrize("status, stderr, run, words", [
    (0, "", _renders, "sent SIGTERM, exit status 0"),
    (143, "Traceback (most recent call last):\n", None, "not its one line"),
    (143, "lighting-demo: terminated\n",
     lambda f: (f / "out.png").write_bytes(b"new"), "kept the old 'out.npy'"),
    (143, "lighting-demo: terminated\n", lambda f: (f / "junk.bin").write_bytes(b""),
     "'junk.bin', not an output"),
    (143, "lighting-demo: terminated\n",
     lambda f: [(f / name).write_bytes(b"broken") for name in ("out.png", "out.npy")],
     "unreadable"),
])
def test_the_judge_sees_a_signal_gone_astray(tmp_path, status, stderr, run, words):
    assert _judged(tmp_path, 143, "lighting-demo: terminated\n", case=SIGNALLED,
                   fired=True) == []
    problems = _judged(tmp_path / "2", status, stderr, run=run, case=SIGNALLED, fired=True)
    assert any(words in problem for problem in problems), problems


STEP = Case(0, "output", "by hand", {"scene.toml": b"ambient = 0.2\n"},
            ["step", "scene.toml", "-o", "slides"], ["slides/"], moment="import:numpy",
            signum=signal.SIGTERM)
CHECK = Case(0, "grammar", "by hand", {"scene.toml": b"ambient = 0.2\n"},
             ["check", "scene.toml", "--diff", "diff.png"], ["diff.png"])


def _slides(folder, whole=True):
    (folder / "slides").mkdir()
    (folder / "slides" / "step_1_ambient.png").write_bytes(b"\x89PNG half")
    if whole:
        (folder / "slides" / "steps.html").write_text("<html></html>")


@pytest.mark.parametrize("case, status, stderr, stdout, run, words", [
    # a folder of outputs stopped half-written by a signal
    (STEP, 143, "lighting-demo: terminated\n", "", _slides, "unreadable"),
    (STEP, 143, "lighting-demo: terminated\n", "", lambda f: _slides(f, whole=False),
     "without slides/steps.html"),
    # check's verdict, with its heat map cut short and a stray file beside it
    (CHECK, 1, "", "NOT within the bound\n",
     lambda f: ((f / "diff.png").write_bytes(b"\x89PNG cut"), (f / "junk").write_bytes(b"")),
     "unreadable"),
    (CHECK, 1, "", "NOT within the bound\n", lambda f: (f / "junk").write_bytes(b""),
     "'junk', not an output"),
    # a full standard output after some of step's slides, a stray file among them
    (dataclasses.replace(STEP, moment=None, stdout="full"), 2,
     "lighting-demo: error: cannot write to standard output: No space left on device\n", "",
     lambda f: (_slides(f), (f / "junk").write_bytes(b"")), "'junk', not an output"),
])
def test_the_judge_sees_half_written_outputs_whatever_the_exit(tmp_path, case, status, stderr,
                                                               stdout, run, words):
    problems = _judged(tmp_path, status, stderr, stdout, run=run, case=case,
                       fired=case.moment is not None)
    assert any(words in problem for problem in problems), problems
