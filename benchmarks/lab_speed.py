"""The lab's speed target (run: python benchmarks/lab_speed.py): one submission graded by
`lighting-demo lab grade` in a new process, as an autograder runs it, in at most 10 s; a
class of 100 generated submissions by `lab grade-all --jobs 2` in under 10 minutes on 2
cores. The class is seeded: 40 right (the package's own functions), 40 partly right (one to
five exercises left as their stubs), 20 broken (a syntax error in one function)."""
from __future__ import annotations

import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from lighting_demo.apps import lab
from lighting_demo.gl.programs import chunk

CLASS = {"right": 40, "partly": 40, "broken": 20}


def lighting_glsl(kind: str, rng: random.Random) -> str:
    solved = chunk("lighting.glsl")   # the package's own functions
    if kind == "right":
        return solved
    if kind == "partly":
        return lab.stubbed(rng.sample(list(lab.EXERCISES), rng.randint(1, 5)))
    name = rng.choice(list(lab.EXERCISES))
    return lab.with_function(solved, name, lab.packaged_function(name).replace(";", "", 1))


def run(*words: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "lighting_demo.cli", "lab", *words],
                   capture_output=True)   # exit 1 where a point is lost
    return time.perf_counter() - start


def main() -> None:
    rng = random.Random(20261225)
    with tempfile.TemporaryDirectory() as folder:
        teacher, submissions = Path(folder) / "teacher", Path(folder) / "class"
        run("new", str(teacher))
        (teacher / "lighting.glsl").write_text(lighting_glsl("right", rng), encoding="utf-8")
        one = [run("grade", str(teacher)) for _ in range(3)]
        print(f"lighting-demo lab grade (all {len(lab.EXERCISES)} exercises, 3 scenes): median "
              f"{sorted(one)[1]:.1f} s of {', '.join(f'{t:.1f}' for t in one)} (target ≤ 10 s)")
        kinds = [kind for kind, count in CLASS.items() for _ in range(count)]
        for k, kind in enumerate(kinds):
            student = submissions / f"{k:03d}_{kind}"
            student.mkdir(parents=True)
            (student / "lighting.glsl").write_text(lighting_glsl(kind, rng), encoding="utf-8")
        seconds = run("grade-all", str(submissions), "--lab", str(teacher), "--csv",
                      str(Path(folder) / "grades.csv"), "--jobs", "2")
        print(f"lighting-demo lab grade-all --jobs 2, {len(kinds)} submissions: {seconds:.0f} s, "
              f"{seconds / len(kinds):.1f} s each (target < 600 s)")


if __name__ == "__main__":
    main()
