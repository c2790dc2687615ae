"""The display transform: how a render's linear intensities become the values a screen shows.

    exposure    I · 2^exposure (in stops: +1 doubles every intensity)
    clamp       to [0, 1]
    encoding    linear: the value as it is (the lecture's I, written straight to the screen,
                as fixed-function OpenGL did); srgb: the sRGB transfer function (IEC 61966-2-1),
                12.92 x for x ≤ 0.0031308, else 1.055 x^(1/2.4) − 0.055

The default scene's floor under ambient alone, I = k_a I_a = 0.075, is the 8-bit value 19
in linear, nearly black on a projector; sRGB shows it as 77. Only what is shown changes: `.npy` outputs, `check` and the oracle stay in
linear intensities. This module is the transform's home on the CPU; shaders/display.frag is
its twin for the live window.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ENCODINGS = ("linear", "srgb")
MAX_EXPOSURE = 16.0   # stops either way: 2^16 brings 10⁻⁵ to 0.66; beyond, nothing is left to see

_WORDS = {"en": {"linear": "linear", "srgb": "sRGB", "display": "display: ",
                 "exposure": ", exposure "},
          "zh": {"linear": "线性", "srgb": "sRGB 编码", "display": "显示：",
                 "exposure": "，曝光 "}}


@dataclass(frozen=True)
class Display:
    encoding: str = "linear"   # linear | srgb
    exposure: float = 0.0      # stops

    def encode(self, image) -> np.ndarray:
        """The shown values in [0, 1], (H, W, 3) like `image`. Linear at exposure 0 is the
        clamped image itself in its own float32 (a Python float keeps it float32, and 1.0 is
        exact), so the 8-bit values of linear renders are what they always were."""
        with np.errstate(over="ignore"):   # a value beyond float32 shown as white, as it is
            shown = np.clip(np.nan_to_num(image, nan=0.0) * 2.0 ** self.exposure, 0.0, 1.0)
        if self.encoding == "srgb":
            x = shown.astype(np.float64)
            shown = np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)
        return shown

    def label(self, lang: str = "en") -> str:
        """What a caption says: 'display: sRGB, exposure +1 EV'."""
        words = _WORDS[lang]
        text = words["display"] + words[self.encoding]
        if self.exposure:
            text += f"{words['exposure']}{self.exposure:+g} EV"
        return text

    @classmethod
    def of(cls, settings, encoding: str | None = None,
           exposure: float | None = None) -> Display:
        """The display a command uses: its options where given, else the scene's [render]
        display and exposure."""
        return cls(encoding or settings.display,
                   settings.exposure if exposure is None else exposure)


LINEAR = Display()
