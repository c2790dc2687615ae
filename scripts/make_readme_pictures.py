"""Make the pictures of the README's tour into docs/images/, with the commands the tour shows.

    .venv/bin/python scripts/make_readme_pictures.py          # view's needs a display: under
    xvfb-run -a .venv/bin/python scripts/make_readme_pictures.py   # Xvfb on a headless machine

Each picture is the output of a real `lighting-demo` command, at the small sizes the tour
uses, so that the README's pictures stay a few hundred KB in all. Run it again after a change
to what the commands draw, and commit the PNGs it writes.
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

from matplotlib import font_manager
from PIL import Image, ImageDraw, ImageFont

from lighting_demo.cli import main

ROOT = Path(__file__).resolve().parents[1]
IMAGES = ROOT / "docs" / "images"
FIGURE = ROOT / "lighting_demo" / "figures" / "11_gouraud_vs_phong.toml"
STEP_SIZE = "160x160"   # the tour's size for step and check: small, and check still passes

# The window of `lighting-demo view` as it opens, at 960×540 with its overlay; then small,
# the overlay off (H), as it opens and after `G` (Gouraud) and `3` (no specular): the
# window's pixels and its title, printed one per line.
VIEW_DRIVER = textwrap.dedent("""
    import sys
    import numpy as np
    from pyglet.window import key
    from lighting_demo import default_scene
    from lighting_demo.apps.view import Viewer
    viewer = Viewer(default_scene(), 960, 540)
    viewer.draw()   # the first frame compiles the variant; its time is not a frame's
    viewer.draw()
    np.save(sys.argv[2], viewer.pixels())
    viewer.close()
    viewer = Viewer(default_scene(), 320, 180)
    viewer.draw()
    shots = []
    for symbol in (key.H, key.G, key._3):
        if symbol is not None:
            viewer.window.dispatch_event("on_key_press", symbol, 0)
            viewer.window.dispatch_pending_events()
        viewer.draw()
        viewer.draw()   # the title shows the time of a frame of a compiled variant
        shots.append(viewer.pixels())
        print(viewer.window.caption, flush=True)
    np.save(sys.argv[1], np.stack(shots))
    viewer.close()
""")


def run(*argv: str) -> None:
    print("$ lighting-demo " + " ".join(argv), flush=True)
    status = main(list(argv))
    if status != 0:
        sys.exit(f"lighting-demo {argv[0]} exited with status {status}")


def font(size: int) -> ImageFont.FreeTypeFont:
    return ImageFont.truetype(font_manager.findfont("DejaVu Sans"), size)


def save(image: Image.Image, name: str) -> None:
    image.convert("RGB").save(IMAGES / name, optimize=True)
    print(f"  wrote docs/images/{name} ({(IMAGES / name).stat().st_size // 1024} KB)")


def labelled_row(images: list[Image.Image], labels: list[str], gap: int = 4) -> Image.Image:
    """The images side by side on white, each with its label above."""
    width, height = images[0].size
    band = 22
    sheet = Image.new("RGB", (len(images) * (width + gap) - gap, height + band), "white")
    draw = ImageDraw.Draw(sheet)
    for k, (image, label) in enumerate(zip(images, labels)):
        x = k * (width + gap)
        sheet.paste(image.convert("RGB"), (x, band))
        draw.text((x + width / 2, band / 2), label, fill="black", font=font(13), anchor="mm")
    return sheet


def steps_strip(folder: Path) -> None:
    """The top picture: `step`'s renders, one per stage, in lecture order."""
    run("step", "--size", STEP_SIZE, "--lang", "en", "-o", str(folder))
    renders = sorted(folder.glob("step_*_*.png"), key=lambda p: int(p.name.split("_")[1]))
    labels = [f"+ {p.stem.split('_', 2)[2]}" for p in renders]
    labels[0] = labels[0].removeprefix("+ ")
    save(labelled_row([Image.open(p) for p in renders], labels), "steps.png")
    # one row of the contact sheet, the step that adds the highlight: the whole sheet is
    # five times its size
    sheet = Image.open(folder / "contact_sheet.png")
    row = sheet.height / len(renders)
    specular = next(k for k, p in enumerate(renders) if p.stem.endswith("specular"))
    save(sheet.crop((0, round(specular * row), sheet.width, round((specular + 1) * row))),
         "step_specular.png")


def wrapped(text: str, width: int, face: ImageFont.FreeTypeFont) -> list[str]:
    """`text` in lines at most `width` pixels wide, broken between words."""
    lines = [""]
    for word in text.split(" "):
        line = f"{lines[-1]} {word}".strip()
        if lines[-1] and face.getlength(line) > width:
            lines.append(word)
        else:
            lines[-1] = line
    return lines


def window(shot, caption: str) -> Image.Image:
    """A window's pixels under its title, the title's parts one per line."""
    size, pad = 11, 3
    lines = [line for part in caption.split(" | ")
             for line in wrapped(part, shot.shape[1] - 2 * pad, font(size))]
    band = len(lines) * (size + pad) + pad
    image = Image.new("RGB", (shot.shape[1], shot.shape[0] + band), (230, 230, 230))
    draw = ImageDraw.Draw(image)
    for k, line in enumerate(lines):
        draw.text((pad, pad + k * (size + pad)), line, fill="black", font=font(size))
    image.paste(Image.fromarray(shot), (0, band))
    return image


def view_windows(folder: Path) -> None:
    import numpy as np
    shots, overlay = folder / "view.npy", folder / "view_overlay.npy"
    print("$ lighting-demo view   # then H, G, 3", flush=True)
    result = subprocess.run([sys.executable, "-c", VIEW_DRIVER, str(shots), str(overlay)],
                            text=True, capture_output=True, timeout=120)
    if result.returncode != 0:
        sys.exit(f"the view window did not open (run this under xvfb-run -a):\n{result.stderr}")
    captions = result.stdout.splitlines()
    windows = [window(shot, caption) for shot, caption in zip(np.load(shots), captions)]
    save(labelled_row(windows, ["H: no overlay", "G: Gouraud", "3: specular off"], gap=8),
         "view.png")
    save(Image.fromarray(np.load(overlay)), "view_overlay.png")


def main_pictures() -> None:
    IMAGES.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(temporary)
        steps_strip(folder / "slides")
        run("render", "--size", "256x256", "-o", str(folder / "default.png"))
        save(Image.open(folder / "default.png"), "render.png")
        run("check", "--size", STEP_SIZE, "--diff", str(folder / "diff.png"))
        save(Image.open(folder / "diff.png"), "check_diff.png")
        run("figures", str(FIGURE), "-o", str(folder / "figs"))
        save(Image.open(folder / "figs" / f"{FIGURE.stem}.png"), "figure_11.png")
        view_windows(folder)


if __name__ == "__main__":
    main_pictures()
