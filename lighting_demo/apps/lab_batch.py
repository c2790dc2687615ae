"""`lighting-demo lab grade-all`: a class's submissions, one folder each, each graded by
`lab grade` in a process of its own with a time and a memory limit, so that a shader that
loops forever (llvmpipe would hang), one that crashes the compiler or one that takes all
the memory costs its own line of the CSV and never the batch.
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from ..errors import UserError, clipped
from ..images import output_file, write_atomically
from .lab import LAB_FILE, Lab, read_lab

TIME_LIMIT_S = 120            # a submission's grading, at most (one takes ~5 s)
MEMORY_LIMIT = 2 << 30        # bytes of address space (one takes < 1 GiB)
COLUMNS = ("submission", "score", "max_score", "outcome", "detail")
DETAIL = 300                  # characters of the detail column, at most
# the child: `lab grade` with its address space limited (set in the child itself: a
# preexec_fn is not safe in a process with threads)
_CHILD = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, ({0}, {0})); "
          "from lighting_demo.cli import main; sys.exit(main(sys.argv[1:]))")


@dataclass(frozen=True)
class Row:
    submission: str
    score: float | None
    max_score: float | None
    outcome: str      # graded, timed out, crashed, refused
    detail: str       # the first point lost, or what stopped the grading


class Children:
    """The grading processes running now, so that a stopped batch ends every one: a child is
    started and recorded under one lock, and none is started once stop() has begun (else a
    worker thread between the two would leave its child to run to its time limit)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._running: set[subprocess.Popen] = set()
        self._stopped = False

    def start(self, command: list[str], **options) -> subprocess.Popen:
        with self._lock:
            if self._stopped:
                raise Stopping()
            process = subprocess.Popen(command, start_new_session=True, **options)
            self._running.add(process)
            return process

    def done(self, process: subprocess.Popen) -> None:
        with self._lock:
            self._running.discard(process)

    def stop(self) -> None:
        """Kill every child (its whole group: llvmpipe's threads), and start none again."""
        with self._lock:
            self._stopped = True
            for process in self._running:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(process.pid, signal.SIGKILL)


class Stopping(Exception):
    """The batch is stopping: a submission not yet started is not graded."""


def grade_one(folder: Path, lab_folder: Path | None, max_score: float | None,
              time_limit: float = TIME_LIMIT_S, memory: int = MEMORY_LIMIT,
              children: Children | None = None) -> Row:
    """One submission graded in a child process (one of `children` while it runs, so that
    the batch, stopped, can end it)."""
    name = folder.name
    children = Children() if children is None else children
    with tempfile.TemporaryDirectory(prefix="lighting-demo-lab.") as scratch:
        results = Path(scratch) / "results.json"
        command = [sys.executable, "-c", _CHILD.format(memory), "lab", "grade", str(folder),
                   "--json", str(results)] + (["--lab", str(lab_folder)] if lab_folder else [])
        process = children.start(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                 cwd=scratch)
        try:
            _, err = process.communicate(timeout=time_limit)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)   # its whole group: llvmpipe's threads
            process.communicate()
            return Row(name, 0.0, max_score, "timed out",
                       f"stopped after {time_limit:g} s (a loop that never ends?)")
        finally:
            children.done(process)
            if process.poll() is None:   # this thread stopped: no child left behind
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(process.pid, signal.SIGKILL)
                process.wait()
        last = (err.decode("utf-8", "replace").strip().splitlines() or [""])[-1]
        if process.returncode < 0:
            why = signal.Signals(-process.returncode).name
            return Row(name, 0.0, max_score, "crashed",
                       f"the grading process died of {why} (the shader compiler crashed, or "
                       f"the submission took more than {memory >> 20} MiB)")
        if not results.is_file() and process.returncode == 2:   # the command or lab refused
            return Row(name, None, max_score, "refused", clipped(last.removeprefix(
                "lighting-demo: error: "), DETAIL))
        if not results.is_file():   # an internal error, a MemoryError under the limit
            return Row(name, 0.0, max_score, "crashed", clipped(
                f"the grading process ended with status {process.returncode}: {last}", DETAIL))
        data = json.loads(results.read_text(encoding="utf-8"))
    lost = next((t for t in data["tests"] if t["score"] < t["max_score"]), None)
    detail = "" if lost is None else \
        f"{lost['name']}: {(lost['output'].splitlines() or [''])[0]}"
    return Row(name, data["score"], sum(t["max_score"] for t in data["tests"]), "graded",
               clipped(detail, DETAIL))


def _max_score(lab: Lab) -> float:
    """The points a submission can earn, by the teacher's lab."""
    return sum(lab.exercises.values()) + lab.scene_points * len(lab.scenes)


def csv_text(rows: list[Row]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow([row.submission, "" if row.score is None else f"{row.score:g}",
                         "" if row.max_score is None else f"{row.max_score:g}", row.outcome,
                         row.detail])
    return out.getvalue()


def grade_all(submissions, *, csv_out, lab_folder, jobs: int = 1,
              time_limit: float = TIME_LIMIT_S, progress: bool = True, say=print) -> bool:
    """Grade every folder in `submissions` (in name order), `jobs` at a time, each by the
    teacher's lab in `lab_folder` (never by a submission's own lab.toml, which the student
    can change)."""
    from tqdm import tqdm
    submissions = Path(submissions)
    if not submissions.is_dir():
        raise UserError(f"lab grade-all {submissions}: " + (
            "is not a folder" if submissions.exists() else "no such folder"))
    if jobs < 1:
        raise UserError(f"--jobs {jobs}: must be at least 1")
    if not 0 < time_limit < float("inf"):
        raise UserError(f"--time-limit {time_limit:g}: must be a number of seconds above 0")
    csv_path = output_file(csv_out, "--csv", ".csv")
    lab = read_lab(lab_folder, "--lab")   # checked first
    folders = sorted(p for p in submissions.iterdir() if p.is_dir())
    if not folders:
        raise UserError(f"lab grade-all {submissions}: holds no folder (one per submission)")
    lab_path = Path(lab_folder).absolute()
    children = Children()   # the processes grading now
    with ThreadPoolExecutor(jobs) as pool:
        futures = [pool.submit(grade_one, folder.absolute(), lab_path, _max_score(lab),
                               time_limit, MEMORY_LIMIT, children) for folder in folders]
        # progress on a terminal only (disable=None), as figures' is
        bar = tqdm(total=len(futures), desc="lab grade-all", unit="submission",
                   disable=None if progress else True)
        rows = []
        try:
            for future in futures:
                rows.append(future.result())
                bar.update()
        except BaseException:   # Ctrl-C, SIGTERM: the children end now, not at their limit
            for future in futures:
                future.cancel()
            children.stop()
            raise
        finally:
            bar.close()
    write_atomically(csv_path, csv_text(rows).encode("utf-8"))
    graded = sum(row.outcome == "graded" for row in rows)
    full = sum(row.outcome == "graded" and row.score == row.max_score for row in rows)
    say(f"wrote {csv_path}: {len(rows)} submissions, {graded} graded ({full} full marks), "
        f"{len(rows) - graded} not ({LAB_FILE} of {lab_path or 'each submission'})")
    return graded == len(rows)
