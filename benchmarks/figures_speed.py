"""The figures' speed target (run: python benchmarks/figures_speed.py): all twelve figures, in a
new process as a teacher runs it, without --check, in under 60 s on 2 cores. With --check
(every panel confirmed by the oracle first) for comparison."""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time


def timed(*flags: str) -> float:
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "lighting_demo.cli", "figures", "-o", folder,
                        *flags], check=True, capture_output=True)
        return time.perf_counter() - start


def main() -> None:
    plain = [timed() for _ in range(3)]
    print(f"lighting-demo figures: median {sorted(plain)[1]:.1f} s of "
          f"{', '.join(f'{t:.1f}' for t in plain)} (target < 60 s)")
    print(f"lighting-demo figures --check: {timed('--check'):.1f} s")


if __name__ == "__main__":
    main()
