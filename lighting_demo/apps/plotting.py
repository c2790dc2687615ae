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


LANGUAGES = ("zh", "en")   # of the captions of step and figures


def require_language(lang: str) -> None:
    """--lang LANG: one of LANGUAGES, and for zh an installed font with Chinese glyphs (a
    UserError otherwise, before any work: the captions would be empty boxes)."""
    from ..errors import UserError
    if lang not in LANGUAGES:
        raise UserError(f"--lang {lang}: allowed {', '.join(LANGUAGES)}")
    if lang == "zh" and cjk_font_file() is None:
        raise UserError("--lang zh: no font with Chinese glyphs is installed (looked for "
                        f"{', '.join(CJK_FONT_FILES)}); install Debian's fonts-wqy-microhei, "
                        "or use --lang en")


@lru_cache(maxsize=1)
def font_families() -> tuple[str, ...]:
    """The font families: the CJK font first where one is installed (for step's captions, and
    a teacher's Chinese titles in figures), its file added to matplotlib's fonts once."""
    path = cjk_font_file()
    if path is None:
        return ("DejaVu Sans",)
    from matplotlib import font_manager
    font_manager.fontManager.addfont(path)
    return (font_manager.FontProperties(fname=path).get_name(), "DejaVu Sans")


@lru_cache(maxsize=1)
def _drawable() -> frozenset[int]:
    """The code points that one of the font families has a glyph for."""
    from matplotlib import font_manager
    from matplotlib.ft2font import FT2Font
    points = set()
    for family in font_families():
        path = font_manager.findfont(font_manager.FontProperties(family=family),
                                     fallback_to_default=False)
        points.update(FT2Font(path).get_charmap())
    return frozenset(points)


def missing_glyph(text: str) -> str | None:
    """The first character of `text` that none of the font families has, or None: matplotlib
    would draw an empty box for it, and warn on stderr. Spaces and line breaks draw nothing."""
    drawable = _drawable()
    return next((c for c in text if not c.isspace() and ord(c) not in drawable), None)


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display), with the fonts above."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot as plt
    # the families themselves, not as font.sans-serif: matplotlib falls back from one font to
    # the next for a missing glyph only along font.family (sans-serif is its first font alone)
    plt.rcParams["font.family"] = list(font_families())
    plt.rcParams["axes.unicode_minus"] = False
    return plt


def png_bytes_of(figure, dpi: int = 100) -> bytes:
    """The figure as PNG bytes, then closed. No Software tag, so that the same figure gives
    the same bytes whatever matplotlib's version."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    pyplot().close(figure)
    return buffer.getvalue()


@lru_cache(maxsize=64)
def formula_svg(tex: str, color: str = "#eeeeee") -> bytes:
    """A formula in mathtext ($…$ typeset, text between as it is) as an SVG picture: its
    glyphs are paths, so a page showing it needs no font and fetches nothing. The same text
    gives the same bytes (no date; a glyph's id is its font's name and code point)."""
    plt = pyplot()
    figure = plt.figure()
    figure.text(0, 0, tex, fontsize=20, color=color)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="svg", bbox_inches="tight", pad_inches=0.02,
                   transparent=True, metadata={"Date": None, "Creator": None})
    plt.close(figure)
    return buffer.getvalue()
