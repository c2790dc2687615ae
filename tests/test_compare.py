"""`lighting-demo compare` (issue 9): lighting_demo and pyrender side by side, both present."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
from PIL import Image


def test_compare_writes_both_renders_side_by_side(tmp_path):
    out = tmp_path / "compare.png"
    result = subprocess.run([sys.executable, "-m", "lighting_demo.cli", "compare", "-o", str(out),
                             "--size", "96x96"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "lighting_demo" in result.stdout and "pyrender" in result.stdout
    picture = np.asarray(Image.open(out).convert("L"), dtype=float)
    left, right = picture[:, : picture.shape[1] // 2], picture[:, picture.shape[1] // 2:]
    for half in (left, right):
        assert (half < 100).mean() > 0.1 and half.std() > 20, "a render, not a blank panel"
