"""The GPU's image against the oracle's: per pixel and channel, inside the derived bound?

A pixel is compared unless its centre lies within one pixel of a silhouette or a depth
discontinuity in either image (there the two may legitimately see different surfaces), or
the oracle marks it ambiguous (within a sub-pixel unit of an edge across which the shading
jumps, or where two objects' depths tie within the depth buffer's precision). Excluded pixels
are counted: a check fails when more than a tenth of the covered pixels are excluded, when
nothing is covered, when coverage differs anywhere else, or when any compared value lies
outside the oracle's interval [lo, hi] (error.py derives it from float32 rounding).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .oracle import OracleImage
from .oracle.error import DEPTH_PRECISION
from .oracle.raster import depth_ties, edges

# The most of the covered pixels that may go uncompared, so that nothing passes by being all
# silhouette. The band along a silhouette is about 1.25 pixels deep on the covered side, so a
# lone sphere of radius r pixels has about 2.5 / r of its pixels excluded: a tenth lets an
# object of radius 25 pixels or more be checked (docs/scene-files.md's sphere at 512²: 2 %).
MAX_EXCLUDED = 0.10

@dataclass
class Comparison:
    label: str
    gpu: np.ndarray          # (H, W, 3) float32, the readback
    expected: OracleImage
    error: np.ndarray        # (H, W, 3) |GPU − oracle|
    bound: np.ndarray        # (H, W, 3) the allowed |GPU − oracle| on the GPU's side
    excluded: np.ndarray     # (H, W) bool
    outside: np.ndarray      # (H, W) bool: compared, and some channel outside [lo, hi]
    coverage_mismatch: np.ndarray  # (H, W) bool: compared, one image covers it and the other not
    covered: np.ndarray      # (H, W) bool: covered in either image
    finite: bool
    ambiguous: np.ndarray | None = None   # (H, W) bool: excluded as the oracle's doubt (a
                                          # depth tie, an edge within a sub-pixel unit)
    gpu_depth: np.ndarray | None = None   # (H, W) the readback's depth buffer

    @property
    def compared(self) -> np.ndarray:
        return ~self.excluded

    @property
    def excluded_covered(self) -> int:
        """Covered pixels not compared (the band outside a silhouette, over the background, is
        excluded too but not counted: it covers nothing)."""
        return int(np.count_nonzero(self.excluded & self.covered))

    @property
    def open_bounds(self) -> int:
        """Compared pixels with a channel whose bound is open (inf: pow's error past float32's
        range, an n_s or a_l beyond about 2.7·10⁸): there that side checks nothing."""
        lo, hi = self.expected.lo, self.expected.hi
        return int(np.count_nonzero(self.compared & (np.isinf(lo) | np.isinf(hi)).any(axis=2)))

    @property
    def excluded_share(self) -> float:
        """The share of the covered pixels that are not compared."""
        return self.excluded_covered / max(int(np.count_nonzero(self.covered)), 1)

    @property
    def too_few_compared(self) -> bool:
        """Nothing covered, or more of it excluded than MAX_EXCLUDED: a pass would say nothing."""
        return not self.covered.any() or self.excluded_share > MAX_EXCLUDED

    @property
    def passed(self) -> bool:
        return (self.finite and not self.too_few_compared
                and not self.outside.any() and not self.coverage_mismatch.any())

    def _compared_errors(self) -> np.ndarray:
        return self.error[self.compared]

    @property
    def max_error(self) -> float:
        errors = self._compared_errors()
        return float(errors.max()) if errors.size else 0.0

    @property
    def mean_error(self) -> float:
        errors = self._compared_errors()
        return float(errors.mean()) if errors.size else 0.0

    @property
    def ratio(self) -> np.ndarray:
        """(H, W) the largest error/bound over the channels (inf where the bound is 0 and the
        error is not)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(self.error == 0, 0.0, self.error / self.bound)
        return r.max(axis=2)

    @property
    def median_ratio(self) -> float:
        """The median error/bound over the compared pixels: how much of its bound a typical
        pixel's error uses (beside the worst, it shows a bound much wider than the error)."""
        ratio = self.ratio[self.compared & ~self.coverage_mismatch]
        return float(np.median(ratio)) if ratio.size else 0.0

    @property
    def worst(self) -> tuple[int, int]:
        """(column, row) of the compared pixel with the largest error/bound."""
        ratio = np.where(self.compared, self.ratio, -1.0)
        row, column = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        return int(column), int(row)

    def problems(self) -> list[str]:
        out = []
        if not self.finite:
            out.append("NaN or Inf in the GPU image")
        if not self.covered.any():
            out.append("nothing is covered: there is nothing to compare")
        elif self.excluded_share > MAX_EXCLUDED:
            out.append(f"{self.excluded_share:.1%} of the covered pixels are excluded, at "
                       f"most {MAX_EXCLUDED:.0%} may be: {self._why_excluded()}")
        if self.coverage_mismatch.any():
            out.append(f"coverage differs at {np.count_nonzero(self.coverage_mismatch)} pixels "
                       "away from any silhouette")
        if self.outside.any():
            out.append(f"{np.count_nonzero(self.outside)} pixels outside the bound")
        return out

    def _why_excluded(self) -> str:
        """What most of the excluded covered pixels are: silhouettes and depth steps, or the
        oracle's doubts (coincident surfaces, edges within a sub-pixel unit)."""
        doubted = np.zeros_like(self.covered) if self.ambiguous is None else \
            self.ambiguous & self.covered
        doubts = np.count_nonzero(doubted)
        # the front surface, or a transparent one behind it (with no opaque one behind)
        layers = [self.expected.fragments] + [s.fragments for s in self.expected.surfaces]
        far = np.logical_or.reduce([f.covered & (f.depth >= 1.0 - DEPTH_PRECISION)
                                    for f in layers])
        at_far = np.count_nonzero(doubted & far)
        if 2 * at_far > self.excluded_covered:   # a tie with the cleared depth, 1.0
            return ("most lie at the far plane, within the depth buffer's precision of it, "
                    "where the GPU may or may not draw them (set camera.far farther)")
        if 2 * doubts > self.excluded_covered:
            return ("most where the GPU may show either of two values (surfaces whose depths "
                    "tie within the depth buffer's precision, as coincident ones do, an "
                    "edge within a sub-pixel unit of the centre, or a normal too short in "
                    "float32 to be sure of its direction)")
        return "the objects are too small at this size to be checked (render larger)"

    def summary(self) -> str:
        """One line: the errors, the worst error as a share of its bound, the pixel counts."""
        column, row = self.worst
        status = "ok" if self.passed else "FAIL: " + "; ".join(self.problems())
        open_bounds = self.open_bounds
        return (f"{self.label:<40} max {self.max_error:.1e}  mean {self.mean_error:.1e}  "
                f"error/bound median {ratio_text(self.median_ratio)} "
                f"worst {ratio_text(self.ratio[row, column])} at ({column}, {row})  "
                f"compared {np.count_nonzero(self.compared & ~self.coverage_mismatch)}"
                f"{f' ({open_bounds} with an open bound)' if open_bounds else ''}  "
                f"excluded {np.count_nonzero(self.excluded)} "
                f"({self.excluded_covered} covered: "
                f"{self.excluded_share:.1%})  "
                f"{status}")


def compare_with_oracle(gpu: np.ndarray, gpu_depth: np.ndarray, expected: OracleImage,
                        label: str = "") -> Comparison:
    """`gpu` the (H, W, 3) float32 readback, `gpu_depth` its (H, W) depth buffer."""
    fragments = expected.fragments
    gpu_covered = gpu_depth < 1.0
    # the oracle's own doubts, the edges of the surfaces it sees (also those seen through a
    # transparent one), and the GPU's edges of coverage and depth
    excluded = expected.ambiguous | expected.edges
    excluded |= edges(fragments, gpu_covered, gpu_depth.astype(np.float64))

    value = gpu.astype(np.float64)
    error = np.abs(value - expected.image)
    bound = np.where(value >= expected.image, expected.hi - expected.image,
                     expected.image - expected.lo)
    finite = bool(np.isfinite(gpu).all())
    inside = (value >= expected.lo) & (value <= expected.hi)
    mismatch = ~excluded & (gpu_covered != fragments.covered)
    outside = ~excluded & ~mismatch & ~inside.all(axis=2)
    covered = gpu_covered | fragments.covered
    return Comparison(label, gpu, expected, error, bound, excluded, outside, mismatch, covered,
                      finite, expected.ambiguous | depth_ties(fragments), gpu_depth)


# A readback laid out wrongly, and how to undo it: (what it is, the undoing of an (H, W, …)
# array, the line of pixels the undoing brings in from the opposite side, left unjudged: a
# shifted readback has nothing of the image there). A shift names where the image moved.
LAYOUTS = (
    ("upside down (GL's bottom row first)", lambda a: a[::-1], None),
    ("mirrored left to right", lambda a: a[:, ::-1], None),
    ("turned half round", lambda a: a[::-1, ::-1], None),
    ("shifted one pixel right", lambda a: np.roll(a, -1, axis=1), (slice(None), -1)),
    ("shifted one pixel left", lambda a: np.roll(a, 1, axis=1), (slice(None), 0)),
    ("shifted one pixel down", lambda a: np.roll(a, -1, axis=0), (-1, slice(None))),
    ("shifted one pixel up", lambda a: np.roll(a, 1, axis=0), (0, slice(None))),
)
BGR = ("in BGR order", lambda a: a[..., ::-1], None)


def readback_layout(comparison: Comparison) -> str | None:
    """What is wrong with the readback's layout, if one mistake of it accounts for every
    difference: the colour image, the depth buffer or both flipped, mirrored or shifted by a
    pixel, or the colour's channels in BGR order, undone, agree with the oracle everywhere
    (judged from the colour image against the oracle's bound and from the depth against its
    coverage, as any comparison is). None if no such mistake does."""
    gpu, depth, expected = comparison.gpu, comparison.gpu_depth, comparison.expected
    if depth is None or comparison.passed:
        return None
    trials = [(f"the colour image is {name}", undo, None, line) for name, undo, line
              in LAYOUTS + (BGR,)]
    trials += [(f"the depth buffer is {name}", None, undo, line) for name, undo, line in LAYOUTS]
    trials += [(f"the colour image and the depth buffer are {name}", undo, undo, line)
               for name, undo, line in LAYOUTS]
    for name, undo_colour, undo_depth, line in trials:
        trial = compare_with_oracle(gpu if undo_colour is None else undo_colour(gpu),
                                    depth if undo_depth is None else undo_depth(depth),
                                    expected)
        wrong = trial.outside | trial.coverage_mismatch
        if line is not None:
            wrong[line] = False
        if trial.finite and not trial.too_few_compared and not wrong.any():
            return name
    return None


def ratio_text(ratio: float) -> str:
    """An error/bound for a line of text: 0.24, 13.08, 1.1e+37 (not 38 digits), or 5.7e-05
    (not 0.00: a median far below the bound shows how much wider than the error it is)."""
    return f"{ratio:.2f}" if 0.01 <= ratio < 1e4 or ratio == 0 else f"{ratio:.1e}"
