"""Meshes: any file trimesh reads, as float32 positions, unit vertex normals and CCW faces.

A loaded mesh is kept twice: in memory for the process, and as arrays in the cache folder
(~/.cache/lighting_demo/meshes), so that the next process draws it without importing trimesh
and its SciPy (0.8 s of a cold `render`). The memory's is keyed by the file's stamp and the
options. The folder holds one file per mesh file and options, which records what it was made
from (the stamps of the file and of its side files, this module's own text and trimesh's
version): an edited mesh replaces its arrays there, and the folder grows only with the meshes
ever drawn. Anything else in a cache file's place (a folder, a pipe) is a miss, never a wait.

A mesh's side files are the files it names (a glTF's buffers and images, an OBJ's .mtl and
the map_Kd textures in it, a PLY's texture): trimesh reads them only through _SideFiles, which
checks each as the mesh itself is checked and records it (MeshData.side_files), so that no
output of a run may overwrite one.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.metadata
import importlib.resources
import logging
import os
import re
import stat
import tempfile
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lighting_demo.errors import SceneError, clipped
from lighting_demo.interrupts import deferred

FLOAT32_MAX = float(np.finfo(np.float32).max)
BUNDLED = ("sphere", "sphere_lowpoly", "plane", "plane_fine", "cube", "cylinder", "torus")


@dataclass(frozen=True)
class MeshData:
    positions: np.ndarray  # (V, 3) float32, model space
    normals: np.ndarray    # (V, 3) float32, unit vertex normals
    faces: np.ndarray      # (F, 3) uint32, counter-clockwise seen from outside
    closed: bool = False   # watertight with outward winding: from outside, back faces are hidden
    convex: bool = False   # closed, and trimesh's is_convex (one body, every edge convex): a
                           # line crosses it at most twice, so it is at most two layers deep
    side_files: tuple[Path, ...] = ()   # the other files it was read from (_SideFiles)

    @functools.cached_property
    def box_corners(self) -> np.ndarray:
        """The 8 corners of the axis-aligned bounding box, (8, 3) float64, model space."""
        low, high = self.positions.min(axis=0), self.positions.max(axis=0)
        return np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                         for z in (low[2], high[2])], dtype=np.float64)


def bundled_path(name: str) -> Path:
    """The PLY file of a bundled mesh (made by scripts/make_models.py)."""
    if name not in BUNDLED:
        raise ValueError(f"no bundled mesh {name!r}; there are {', '.join(BUNDLED)}")
    return Path(str(importlib.resources.files("lighting_demo.model_files") / f"{name}.ply"))


def bundled_models() -> dict[str, Path]:
    """Every bundled mesh: {name: its PLY file}."""
    return {name: bundled_path(name) for name in BUNDLED}


# each mesh file's side files, as its latest load in this process found them
_SIDE_FILES: dict[Path, tuple[Path, ...]] = {}


def file_stamp(path: Path) -> tuple[int, ...]:
    """What tells one version of a mesh file from the next without reading it, as git's index
    does: its modification and change times, size and inode. The change time catches a copy
    that keeps the modification time (`cp -p`), which no user can set back. The files it
    names (a glTF's buffers hold its vertices), as its latest load found them, are part of it:
    an edited one makes a new mesh."""
    return _stamps(Path(path), *_SIDE_FILES.get(Path(path), ()))


def _stamps(*files: Path) -> tuple[int, ...]:
    return sum((_stamp(os.stat(file)) for file in files), ())


def _stamp(status: os.stat_result) -> tuple[int, int, int, int]:
    return status.st_mtime_ns, status.st_ctime_ns, status.st_size, status.st_ino


def _open_file(path: Path):
    """`path` opened for reading if it is a regular file; an OSError saying why not otherwise
    (a folder, or a pipe or device, which is never opened in a way that could wait)."""
    kind = os.stat(path).st_mode
    if stat.S_ISREG(kind):   # O_NONBLOCK: a pipe put in its place since does not wait either
        file = open(path, "rb", opener=lambda name, flags: os.open(name, flags | os.O_NONBLOCK))
        if stat.S_ISREG(os.fstat(file.fileno()).st_mode):
            return file
        file.close()
    raise OSError(0, "it is a folder" if stat.S_ISDIR(kind) else
                  "it is a pipe, socket or device, not a file", str(path))


def load_mesh(path: Path, smooth: bool = True, fit: bool = False) -> MeshData:
    """Load a mesh, once per (file, its file_stamp, options): every part of the file with
    its own transform, triangulated. Normals: the file's where it has them; otherwise (and for
    a zero normal) trimesh's smooth, angle-weighted ones, after merging the duplicate
    vertices that would split the smoothing. `smooth=False`: faceted, each face its own
    vertices with its face normal. `fit=True`: centred, its largest side scaled to 2."""
    path = Path(path).resolve()
    try:
        stamp = file_stamp(path)
    except OSError as exc:
        other = exc.filename is not None and Path(exc.filename) != path   # a side file
        raise SceneError(str(path), "mesh", f"cannot read {Path(exc.filename).name!r}, a file "
                         f"it refers to ({exc.strerror})" if other else
                         f"cannot read the file ({exc.strerror})") from None
    return _load(path, stamp, smooth, fit)


def object_mesh(obj) -> MeshData:
    """The mesh of a scene object, with its options."""
    return load_mesh(obj.mesh_path, smooth=obj.smooth, fit=obj.fit)


def mesh_key(obj) -> tuple:
    """What decides an object's mesh data: its file, the file's stamp (an edited file is a
    new mesh, as in load_mesh's cache) and the options."""
    try:
        stamp = file_stamp(obj.mesh_path)
    except OSError:
        stamp = None   # object_mesh says why
    return (obj.mesh_path, stamp, obj.smooth, obj.fit)


def _require_finite(vertices: np.ndarray, path: Path) -> None:
    """Finite in float32, as the GPU will hold them."""
    if not (np.isfinite(vertices).all() and np.abs(vertices).max(initial=0.0) <= FLOAT32_MAX):
        raise SceneError(str(path), "mesh", "has a vertex that is NaN or infinite (in float32)")


def _weld_digits(vertices: np.ndarray) -> int:
    """The decimal digits at which trimesh welds coincident vertices: its default 8 (10⁻⁸) for
    a mesh of size 1, scaled with the mesh's size, so that a tiny mesh is not welded into a
    point, and capped so that its grid (coordinate · 10^digits, as int64) cannot overflow."""
    side = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 0.0
    largest = float(np.abs(vertices).max(initial=0.0))
    if side == 0.0:
        return 8
    digits = min(8 - int(np.floor(np.log10(side))), 18 - int(np.ceil(np.log10(largest))))
    return min(digits, 300)   # 10^digits stays a finite float (a mesh of denormal size)


def cache_folder(name: str) -> Path:
    """~/.cache/lighting_demo/NAME (XDG_CACHE_HOME if set), made if need be."""
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    folder = root / "lighting_demo" / name
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@functools.lru_cache(maxsize=1)
def _loader_version() -> str:
    """What made the cached arrays: this module's text and trimesh's version."""
    return hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:16] + \
        importlib.metadata.version("trimesh")


@functools.lru_cache(maxsize=64)
def _load(path: Path, stamp: tuple, smooth: bool = True, fit: bool = False) -> MeshData:
    name = hashlib.sha256(repr((str(path), smooth, fit)).encode("utf-8")).hexdigest()[:32]
    own = stamp[:4]   # the rest: its side files as an earlier load found them, if one did
    try:
        cached = cache_folder("meshes") / f"{name}.npz"
    except (OSError, RuntimeError):   # a read-only home, or none: parse in every process
        cached = None
    mesh = _read_cached(cached, own) if cached else None
    if mesh is None:
        mesh, side_stamps = _parse(path, smooth, fit)
        if cached:
            _write_cached(cached, mesh, _made_from(own + side_stamps))
    _SIDE_FILES[path] = mesh.side_files
    for array in (mesh.positions, mesh.normals, mesh.faces):
        array.flags.writeable = False  # shared by every caller through the cache
    return mesh


def _made_from(stamps: tuple) -> str:
    """What cached arrays were made from: the stamps of the mesh and its side files, and the
    loader."""
    return repr((stamps, _loader_version()))


def _read_cached(cached: Path, own: tuple) -> MeshData | None:
    """The arrays kept in `cached`, if they were made from this version of the file (`own`,
    its stamp) and of its side files by this loader; None if not, or if they are not there,
    damaged, or something other than a file is in their place (a folder, a pipe)."""
    try:
        with _open_file(cached) as file:
            arrays = np.load(file)
            if not isinstance(arrays, np.lib.npyio.NpzFile):   # one array, not those written
                return None
            with arrays:
                side_files = tuple(Path(name) for name in arrays["side_files"])
                if str(arrays["made_from"]) != _made_from(own + _stamps(*side_files)):
                    return None   # an older version of the file or of one of its side files
                return MeshData(arrays["positions"], arrays["normals"], arrays["faces"],
                                closed=bool(arrays["closed"]), convex=bool(arrays["convex"]),
                                side_files=side_files)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):   # EOF: empty
        return None


def _write_cached(cached: Path, mesh: MeshData, made_from: str) -> None:
    try:   # a new file of its own: never one (or a pipe) that is there already
        handle, temporary = tempfile.mkstemp(dir=cached.parent, prefix=f"{cached.stem}.",
                                             suffix=".tmp.npz")
    except OSError:
        return
    try:
        with os.fdopen(handle, "wb") as file:
            np.savez(file, positions=mesh.positions, normals=mesh.normals, faces=mesh.faces,
                     closed=mesh.closed, convex=mesh.convex, made_from=np.array(made_from),
                     side_files=np.array([str(f) for f in mesh.side_files], dtype=str))
        os.replace(temporary, cached)   # whole or not at all, for a process beside this one
    except BaseException as exc:   # a full disk (the next process parses it again), a folder
        Path(temporary).unlink(missing_ok=True)   # in its place, Ctrl-C
        if not isinstance(exc, OSError):
            raise


class _SideFiles:
    """How trimesh reads the files a mesh names (its resolver: `get`). Each name is looked up
    as trimesh's own FilePathResolver does (in the mesh's folder: the name, then without a
    leading /, then its last part), read only if it is a regular file with something in it
    (as the mesh itself: never a pipe, which would wait for ever), and recorded with its stamp
    in `read`. trimesh's loaders catch what a resolver raises and go on without the material
    or the texture, so the first refusal is kept and raised once trimesh is done: `refused`,
    a file that is there and is not one to read, always; `missing`, a name found nowhere, only
    where trimesh could not do without it (a glTF's buffer): an OBJ's `mtllib` or `map_Kd`
    names files that draw nothing here, and trimesh finds `mtllib` even in a comment."""

    def __init__(self, mesh: Path):
        self.mesh, self.folder = mesh, mesh.parent
        self.read: dict[Path, tuple[int, ...]] = {}
        self.refused: SceneError | None = None
        self.missing: SceneError | None = None

    def get(self, name: str) -> bytes:
        try:
            path = self._find(name)
            with _open_file(path) as file:
                data, status = file.read(), os.fstat(file.fileno())
            if not data:
                raise OSError(0, "it is empty")
        except _NotThere as exc:
            self.missing = self.missing or self._error(name, exc.strerror)
            raise self.missing from None
        except (OSError, ValueError, RuntimeError) as exc:   # a NUL byte; a link loop
            reason = exc.strerror if isinstance(exc, OSError) else \
                "a link loop" if isinstance(exc, RuntimeError) else f"not a usable name: {exc}"
            self.refused = self.refused or self._error(name, reason)
            raise self.refused from None
        self.read[path] = _stamp(status)
        return data

    def _error(self, name: str, reason: str) -> SceneError:
        return SceneError(str(self.mesh), "mesh",
                          f"cannot read {clipped(name)!r}, a file it refers to ({reason})")

    __getitem__ = get

    def _find(self, name: str) -> Path:
        """The file `name` names in the mesh's folder. The name may not lead out of it (`..`,
        an absolute path); a link in the folder is the user's own and is followed, to a file
        checked as any (a link to /dev/zero is refused, not passed over as missing)."""
        for candidate in (name.strip(), name.strip().lstrip("/"), os.path.split(name)[-1]):
            path = Path(os.path.normpath(self.folder / candidate))   # links not followed
            where = path.resolve()   # (a NUL byte in the name: ValueError, refused)
            if candidate and path.is_relative_to(self.folder) and where.exists():
                return where
        raise _NotThere(0, f"there is no such file in {self.folder}, the mesh's folder")


class _NotThere(OSError):
    """A side file's name that names no file in the mesh's folder."""


@deferred()   # trimesh catches BaseException in its imports and code: a signal waits for it
def _parse(path: Path, smooth: bool, fit: bool) -> tuple[MeshData, tuple[int, ...]]:
    """The mesh read by trimesh, and the stamps of its side files as they were read."""
    side_files = _SideFiles(path)
    with _quietly():
        mesh = _parse_with(side_files, path, smooth, fit)
    return mesh, sum(side_files.read.values(), ())


@contextlib.contextmanager
def _quietly():
    """What NumPy warns of and trimesh logs while reading a hostile file (a NaN transform's
    determinant, a texture that is not an image, with its traceback) is not for the user: the
    checks say what is wrong with the file, in one line, or it loads without a word."""
    log, mute = logging.getLogger("trimesh"), logging.NullHandler()
    propagate = log.propagate
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log.addHandler(mute)   # its modules' loggers (trimesh.*) stop here, not at stderr
        log.propagate = False
        try:
            yield
        finally:
            log.removeHandler(mute)
            log.propagate = propagate


def _parse_with(side_files: _SideFiles, path: Path, smooth: bool, fit: bool) -> MeshData:
    import trimesh
    try:
        with _open_file(path) as file:   # readable, not only present (trimesh says less)
            if not file.read(1):
                raise SceneError(str(path), "mesh", "the file is empty")
            if path.suffix.lower() == ".obj":
                file.seek(0)
                _require_obj_numbering(file.read(), path)
    except OSError as exc:
        raise SceneError(str(path), "mesh", f"cannot read the file ({exc.strerror})") from None
    try:
        scene = trimesh.load_scene(path, process=False, resolver=side_files)
    except Exception as exc:
        if side_files.refused or side_files.missing:
            raise side_files.refused or side_files.missing from None
        past = _PAST_THE_END.fullmatch(str(exc)) if isinstance(exc, IndexError) else None
        if past and path.suffix.lower() == ".obj":   # counted from 0: the file's own numbers
            index, size = int(past[1]), int(past[2])
            raise SceneError(str(path), "mesh", f"a face refers to vertex (or texture "
                             f"coordinate, normal) {index + 1 if index >= 0 else index}, but "
                             f"the file has {size} (numbered from 1)") from None
        raise SceneError(str(path), "mesh", f"trimesh cannot read it ({exc})") from None
    if side_files.refused:
        raise side_files.refused
    # Not trimesh.load(force="mesh"): it bakes the scene with copies that drop the vertex normals
    # read from the file (trimesh 5.2). copy(include_cache=True) keeps them, apply_transform
    # turns them, and concatenate keeps them (but a lone mesh it copies without them).
    parts = []
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geometry = scene.geometry[name]
        if isinstance(geometry, trimesh.Trimesh) and len(geometry.faces):
            if geometry.vertices.ndim != 2 or geometry.vertices.shape[1] != 3:
                raise SceneError(str(path), "mesh", "its vertices must have 3 coordinates, "
                                 f"these have {geometry.vertices.shape[-1]}")
            faces, count = geometry.faces, len(geometry.vertices)
            missing = faces[(faces < 0) | (faces >= count)]
            if missing.size:
                raise SceneError(str(path), "mesh", f"a face refers to vertex {int(missing[0])}, "
                                 f"but the file has {count} vertices (numbered from 0)")
            _require_finite(geometry.vertices, path)   # before welding, which would cast them
            part = geometry.copy(include_cache=True)
            # a vertex no face uses draws nothing, and must not count in the mesh's size (fit,
            # the welding grid): dropped, the file's normals of the others kept
            part.remove_unreferenced_vertices()
            if "vertex_normals" not in part._cache:
                # no normals in the file: weld what would split the smoothing (an STL has
                # every triangle on its own vertices); the normals are then computed
                part.merge_vertices(digits_vertex=_weld_digits(part.vertices))
            parts.append(part.apply_transform(transform))
    if not parts:
        raise SceneError(str(path), "mesh", "the file has no triangles")
    mesh = parts[0] if len(parts) == 1 else trimesh.util.concatenate(parts)
    _require_finite(mesh.vertices, path)   # a part's transform may overflow
    original = np.asarray(mesh.vertices, dtype=np.float64)
    low, high = original.min(axis=0), original.max(axis=0)
    side = float(np.max(high - low))
    if fit and side == 0.0:
        raise SceneError(str(path), "mesh", "fit = true scales its largest side to 2, but "
                         "every vertex is the same point")
    if side > 0.0:
        # normals are computed on the mesh fitted to size 2 (a translation and a uniform scale,
        # which keep normals), where trimesh's thresholds for a degenerate triangle hold
        # whatever the mesh's own size; normals read from the file are kept as they are
        read = mesh._cache["vertex_normals"] if "vertex_normals" in mesh._cache else None
        mesh = trimesh.Trimesh((original - (low + high) / 2) * (2.0 / side), mesh.faces,
                               vertex_normals=read, process=False)
    if not smooth:
        corners = mesh.faces.reshape(-1)
        original = original[corners]
        mesh = trimesh.Trimesh(mesh.vertices[corners], np.arange(len(corners)).reshape(-1, 3),
                               vertex_normals=np.repeat(mesh.face_normals, 3, axis=0),
                               process=False)
    positions = mesh.vertices if fit else original

    normals = np.array(mesh.vertex_normals, dtype=np.float64)   # a copy: trimesh's is read-only
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    # guard: a zero (or non-finite) normal in the file has no direction; the vertex takes the
    # normal of its own triangles (area-weighted, as trimesh computes it when a file has none)
    broken = ~(np.isfinite(length[:, 0]) & (length[:, 0] > 1e-6))
    if broken.any():
        own = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).vertex_normals
        normals[broken], length[broken] = own[broken], 1.0
    rescale = (length > 0) & (np.abs(length - 1.0) > 1e-6)
    normals = np.divide(normals, length, out=normals.copy(), where=rescale)
    welded = _welded(mesh)
    closed = _closed(welded)
    return MeshData(positions.astype(np.float32), normals.astype(np.float32),
                    np.asarray(mesh.faces, dtype=np.uint32), closed=closed,
                    convex=closed and welded.is_convex, side_files=tuple(side_files.read))


# a 0 as a face corner's v, vt or vn, anywhere on an `f` line
_OBJ_ZERO_INDEX = re.compile(rb"^[ \t]*f(?=[ \t])[^\r\n]*?[ \t/]-?0+(?=[ \t/\r\n]|$)",
                             re.MULTILINE)
# numpy's words for trimesh's faces past the vertices: "index 6 is out of bounds for axis 0
# with size 6"
_PAST_THE_END = re.compile(r"index (-?\d+) is out of bounds for axis 0 with size (\d+)")


def _require_obj_numbering(data: bytes, path: Path) -> None:
    """OBJ numbers vertices (texture coordinates, normals) from 1, and a negative index counts
    back from the last one. trimesh quietly reads a 0, written by someone counting from 0,
    as some other vertex (past the end, it raises an IndexError: _parse words it)."""
    zero = _OBJ_ZERO_INDEX.search(data)
    if zero:
        line = data.count(b"\n", 0, zero.start()) + 1
        raise SceneError(str(path), "mesh", f"line {line}: a face refers to index 0, but OBJ "
                         "numbers vertices (texture coordinates, normals) from 1")


def _welded(mesh):
    """The mesh with its vertices welded by position, so that split normals open no seams."""
    import trimesh
    welded = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    welded.merge_vertices(digits_vertex=_weld_digits(welded.vertices))
    return welded


def _closed(welded) -> bool:
    """Watertight (`welded`: by position), its winding consistent, and every connected part
    facing outward (a positive volume each: a box turned inside out beside a right one shows
    its inside, which culling would remove; a cavity, inside out within its shell, is taken
    as open too, which costs only speed)."""
    import trimesh
    if not (welded.is_watertight and welded.is_winding_consistent):
        return False
    part = trimesh.graph.connected_component_labels(welded.face_adjacency,
                                                    node_count=len(welded.faces))
    corners = welded.vertices[welded.faces]   # each part's volume: Σ p0 · (p1 × p2) / 6
    with np.errstate(all="ignore"):
        volume = np.einsum("ij,ij->i", corners[:, 0], np.cross(corners[:, 1], corners[:, 2]))
        return bool((np.bincount(part, weights=volume) > 0).all())
