"""Writing renders: PNG (8 bits, through the display transform: display.py) and .npy (the
float32 array, linear whatever the display).

Every file is written beside its destination under a temporary name and renamed into place,
so an interrupted run leaves the previous file whole. A stopped run removes its temporary
files; a killed one's are removed by the next run that writes the same file.
"""
from __future__ import annotations

import base64
import contextlib
import io
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import PIL.Image
import PIL.PngImagePlugin

from .display import LINEAR, Display
from .errors import UserError
from .interrupts import deferred


class Image:
    """A float32 (H, W, 3) render that shows itself in a notebook (as its 8-bit PNG, through
    `display`)."""

    def __init__(self, array: np.ndarray, display: Display = LINEAR):
        self.array = np.asarray(array, dtype=np.float32)
        self.display = display

    def png(self) -> bytes:
        return png_bytes(self.array, self.display)

    _repr_png_ = png   # how a notebook shows it

    def __repr__(self) -> str:   # a line, not the array
        height, width = self.array.shape[:2]
        finite = self.array[np.isfinite(self.array)]
        values = f"values in [{finite.min():.4g}, {finite.max():.4g}]" if finite.size else "no value"
        return f"Image({width}x{height}, float32, {values})"

    def __array__(self, dtype=None, copy=None):
        return self.array if dtype is None else self.array.astype(dtype)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.array.shape


class Images(list):
    """Renders that a notebook shows side by side, wrapping into a grid, each under its
    caption: `Images([a, b], ["ambient", "+ diffuse"])`; arrays become Image."""

    def __init__(self, images=(), captions=None):
        super().__init__(i if isinstance(i, Image) else Image(i) for i in images)
        self.captions = list(captions) if captions is not None else [""] * len(self)

    def _repr_html_(self) -> str:
        import html
        cells = "".join(
            f'<figure style="margin: 0"><img src="{data_uri(image.png())}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            for image, caption in zip(self, self.captions))
        return f'<div style="display: flex; flex-wrap: wrap; gap: 8px">{cells}</div>'

    def __repr__(self) -> str:   # a line, not the arrays
        sizes = sorted({f"{i.shape[1]}x{i.shape[0]}" for i in self})
        return f"Images({len(self)}: {', '.join(sizes) or 'none'})"


def data_uri(data: bytes, kind: str = "png") -> str:
    """An image's bytes as a data: URI (image/`kind`), for a page that fetches nothing."""
    return f"data:image/{kind};base64," + base64.b64encode(data).decode("ascii")


def to_8bit(image: np.ndarray, display: Display = LINEAR) -> np.ndarray:
    """Linear intensities → 8-bit values: the display's values in [0, 1], scaled by 255 and
    rounded to nearest. NaN, which no scene within the loader's limits gives, is 0."""
    return np.rint(display.encode(image) * 255.0).astype(np.uint8)


# The sRGB chunk (rendering intent 0, perceptual) with the gAMA and cHRM that the PNG
# specification (11.3.3.5) asks an sRGB encoder to write for decoders that lack sRGB. A linear
# PNG gets no colour chunk: a viewer takes an untagged PNG as sRGB and shows its values as
# they are, the point of "linear"; gAMA 1.0 would have it brighten them (Chromium does).
_SRGB_CHUNKS = ((b"sRGB", bytes([0])), (b"gAMA", (45455).to_bytes(4, "big")),
                (b"cHRM", b"".join(v.to_bytes(4, "big") for v in (
                    31270, 32900, 64000, 33000, 30000, 60000, 15000, 6000))))


def png_bytes(image: np.ndarray, display: Display | None = LINEAR) -> bytes:
    """The 8-bit PNG of a render; its tEXt chunk "Display" names the transform ("display:
    linear"), and an sRGB-encoded one carries the sRGB chunk. display=None: an image that
    is no render (a false-colour map, already the colours to show), with no such chunk."""
    info = PIL.PngImagePlugin.PngInfo()
    if display is not None:
        info.add_text("Display", display.label())
    for name, data in _SRGB_CHUNKS if display and display.encoding == "srgb" else ():
        info.add(name, data)
    buffer = io.BytesIO()
    PIL.Image.fromarray(to_8bit(image, display or LINEAR), mode="RGB").save(
        buffer, format="PNG", pnginfo=info)
    return buffer.getvalue()


def npy_bytes(image: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, np.asarray(image, dtype=np.float32))
    return buffer.getvalue()


def output_file(path, option: str = "-o", suffix: str = ".png", inputs=()) -> Path:
    """An output file's path, checked before any work (a UserError otherwise, so that a long
    render is not lost at the end): named `*suffix`, in a folder that exists, not a folder,
    device or link target such as /dev/null, and none of the `inputs` (the scene, its
    meshes and the files they name) that it would overwrite. A symbolic link is written
    where it points, as the shell's `>` would, and stays a link: the path returned is its
    target's, checked as any output."""
    given = Path(path)
    what = f"{option} {given}"
    try:
        if given.is_dir():
            raise UserError(f"{what}: is a folder; give a file name")
        if given.name.lower() == suffix:   # ".png" is a hidden file with no suffix
            raise UserError(f"{what}: give the file a name before {suffix}")
        if given.suffix.lower() != suffix:   # the name the user gave; a link is theirs
            raise UserError(f"{what}: the file is {suffix[1:].upper()}; name it *{suffix}")
        path = given.resolve() if given.is_symlink() else given
        if path != given:
            what += f" (a link to {path})"
        if not path.parent.is_dir():
            raise UserError(f"{what}: the folder {path.parent} does not exist")
        _require_writable(path.parent, what)
        if path.exists() and not path.is_file():
            raise UserError(f"{what}: is not a regular file (a device or a pipe)")
        if is_one_of(path, inputs):
            raise UserError(f"{what}: is an input of this run; it would be overwritten")
    except (OSError, ValueError, RuntimeError) as exc:   # too long, a NUL byte, a link loop
        reason = getattr(exc, "strerror", None) or exc
        raise UserError(f"{option} {given!s}: not a usable file name ({reason})") from None
    return path


def _require_writable(folder: Path, what: str) -> None:
    """A file can be made in `folder`: tried with an empty temporary file, removed at once
    (permission bits do not tell: root ignores them, and /proc refuses every new file)."""
    try:
        with deferred():   # made and removed together, whatever signal comes
            handle, probe = tempfile.mkstemp(dir=folder, prefix=".lighting-demo-probe.")
            os.close(handle)
            os.unlink(probe)
    except OSError as exc:
        raise UserError(f"{what}: cannot write in the folder {folder} "
                        f"({exc.strerror or exc})") from None


def is_one_of(path: Path, files) -> bool:
    """Whether `path` is one of `files` (links followed)."""
    return any(path.resolve() == Path(f).resolve() for f in files)


def write_atomically(path: str | os.PathLike, data: bytes) -> Path:
    """Write `data` to `path` through a temporary file in the same folder and a rename."""
    write_together({Path(path): data})
    return Path(path)


def write_together(outputs: dict[Path, bytes]) -> None:
    """Every output to a temporary file beside it first, then each renamed into place: a
    write the system refuses (no permission, a full disk) is a UserError and leaves every
    old file as it was, and an interruption leaves each file old or new, whole."""
    for path in outputs:   # what a rename would refuse, refused before anything changes
        if path.exists() and not path.is_file():
            raise UserError(f"cannot write {path}: it is a folder or a device")
        remove_stale_temporaries(path)
    temporaries: dict[Path, str] = {}
    path = None
    try:
        for path, data in outputs.items():
            with deferred():   # made and recorded at once: the cleanup below knows of each
                handle, temporaries[path] = _temporary(path)
            with os.fdopen(handle, "wb") as file:
                file.write(data)
            os.chmod(temporaries[path], _mode_for(path))  # mkstemp's 0600; a new file: umask
        with deferred():   # every output renamed, or (a signal before this) none
            for path, temporary in temporaries.items():
                os.replace(temporary, path)
    except BaseException as exc:
        with deferred():   # a second Ctrl-C does not cut the cleanup short
            for temporary in temporaries.values():
                with contextlib.suppress(FileNotFoundError):   # renamed already
                    os.unlink(temporary)
        if isinstance(exc, OSError):
            raise UserError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise


# A temporary file is named after its output, cut short (the name's 255 bytes must hold the
# rest too), and the process writing it: .NAME.PID.XXXXXXXX.tmp (mkstemp's eight characters).
# The PID tells, after a kill, that no one writes the file any more: no process has that
# PID. (A PID reused meanwhile only keeps a stale file until that process ends; it never
# removes a live writer's. A lock on the file would instead have to be held open from its
# creation to its rename, and another run could take it in the instant between the two.)
def _temporary_prefix(path: Path) -> str:
    return f".{path.name[:32]}."


def _temporary(path: Path) -> tuple[int, str]:
    """A new, empty temporary file beside `path`: its handle and its name."""
    return tempfile.mkstemp(dir=path.parent, prefix=f"{_temporary_prefix(path)}{os.getpid()}.",
                            suffix=".tmp")


def remove_stale_temporaries(path: Path) -> None:
    """Remove the temporary files of `path` that runs since killed left beside it (SIGKILL,
    a power cut: nothing of theirs could clean up)."""
    name = re.compile(re.escape(_temporary_prefix(path)) + r"([1-9][0-9]*)\.[a-z0-9_]{8}\.tmp")
    stale = []   # a folder that cannot be read has none to remove
    with contextlib.suppress(OSError), os.scandir(path.parent) as entries:
        stale = [entry.path for entry in entries
                 if (match := name.fullmatch(entry.name)) and not _running(int(match[1]))]
    for temporary in stale:
        with contextlib.suppress(OSError):   # removed by another run meanwhile
            os.unlink(temporary)


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)   # signal 0: only asks whether the process is there
    except (ProcessLookupError, OverflowError):
        return False
    except PermissionError:   # there, another user's
        pass
    return True


def _mode_for(path: Path) -> int:
    if path.exists():
        return path.stat().st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def output_folder(folder, option: str = "-o") -> Path:
    """`-o DIR`: a folder that exists or can be made (checked before any work, so a mistake
    writes nothing; it is made only when the outputs are ready)."""
    if str(folder) == "":
        raise UserError(f"{option} '': name a folder (. for this one)")
    folder = Path(folder)
    try:
        if folder.exists() and not folder.is_dir():
            raise UserError(f"{option} {folder}: exists and is not a folder")
        existing = next(p for p in (folder.absolute(), *folder.absolute().parents) if p.exists())
        if not existing.is_dir():
            raise UserError(f"{option} {folder}: {existing} is a file, not a folder")
        _require_writable(existing, f"{option} {folder}")   # where the folder would be made
    except (OSError, ValueError) as exc:   # a name too long, a NUL byte, a symlink loop
        reason = getattr(exc, "strerror", None) or exc
        raise UserError(f"{option} {folder!s}: not a usable folder name ({reason})") from None
    return folder


def write_files(folder: Path, outputs: dict[str, bytes], inputs=()) -> None:
    """Every output, encoded before this is called, written together into `folder`; none may
    be one of the run's `inputs` (a scene file or a mesh's texture named like a slide). The
    folders made for them are removed again if the writing fails."""
    paths = {folder / name: data for name, data in outputs.items()}
    for path in paths:
        if is_one_of(path, inputs):
            raise UserError(f"cannot write {path}: it is an input of this run (the scene, a "
                            "mesh or a file a mesh names)")
    made = [f for f in (folder, *folder.parents) if not f.exists()]   # the deepest first
    try:
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"cannot make the folder {folder}: {exc.strerror}") from None
        write_together(paths)
    except BaseException:
        with deferred():   # empty again (write_together leaves nothing behind): removed
            for made_folder in made:
                with contextlib.suppress(OSError):   # not made after all, or filled meanwhile
                    made_folder.rmdir()
        raise
