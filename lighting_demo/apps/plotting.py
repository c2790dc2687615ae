"""matplotlib for the commands that draw (step, figures, bench, compare): the Agg backend, the
fonts, and a figure's PNG bytes.

The Chinese captions need a font with Chinese glyphs. It is found by its file on disk, not in
matplotlib's font cache: the cache is made once, and one made before the font was installed
never lists it, so every caption would come out as empty boxes.
"""
from __future__ import annotations

import io
from functools import lru_cache
from pathlib import Path

# Fonts with Chinese glyphs, by file name, the first found wins: Debian's fonts-wqy-microhei,
# fonts-wqy-zenhei, fonts-noto-cjk, fonts-droid-fallback.
CJK_FONT_FILES = ("wqy-microhei.ttc", "wqy-zenhei.ttc", "NotoSansCJK-Regular.ttc",
                  "DroidSansFallbackFull.ttf")


@lru_cache(maxsize=1)
def cjk_font_file() -> str | None:
    """The path of a font with Chinese glyphs, looked up in the font folders and through
    fontconfig (matplotlib's findSystemFonts), or None."""
    from matplotlib import font_manager
    found = {Path(path).name: path for path in font_manager.findSystemFonts()}
    return next((found[name] for name in CJK_FONT_FILES if name in found), None)


@lru_cache(maxsize=1)
def _sans_serif() -> tuple[str, ...]:
    """The font families: the CJK font first where one is installed (for step's captions, and
    a teacher's Chinese titles in figures), its file added to matplotlib's fonts once."""
    path = cjk_font_file()
    if path is None:
        return ("DejaVu Sans",)
    from matplotlib import font_manager
    font_manager.fontManager.addfont(path)
    return (font_manager.FontProperties(fname=path).get_name(), "DejaVu Sans")


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display), with the fonts above."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot as plt
    plt.rcParams["font.sans-serif"] = list(_sans_serif())
    plt.rcParams["axes.unicode_minus"] = False
    return plt


def png_bytes_of(figure, dpi: int = 100) -> bytes:
    """The figure as PNG bytes, then closed. No Software tag, so that the same figure gives
    the same bytes whatever matplotlib's version."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    pyplot().close(figure)
    return buffer.getvalue()
