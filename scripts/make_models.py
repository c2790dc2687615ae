"""Generate the bundled meshes in models/ as binary PLY files with vertex normals.

Run from anywhere:  python scripts/make_models.py

Every mesh is built here from its formula, so the output is deterministic (same bytes on every
run). Positions and normals are rounded to float32 before export, the type PLY stores, so that
trimesh reads back exactly what was written. All faces are wound counter-clockwise seen from
outside; the script checks that, unit normals, no degenerate triangles and the round trip.
"""

from pathlib import Path

import numpy as np
import trimesh

MODELS = Path(__file__).parent.parent / "models"


def _normalised(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _mesh(positions, normals, faces):
    """A trimesh with float32-exact positions and unit normals, exactly as PLY will store them."""
    positions = np.asarray(positions, dtype=np.float32).astype(np.float64)
    normals = _normalised(normals).astype(np.float32).astype(np.float64)
    return trimesh.Trimesh(positions, np.asarray(faces, dtype=np.int64),
                           vertex_normals=normals, process=False)


def _sphere(subdivisions):
    ico = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    positions = np.asarray(ico.vertices, dtype=np.float32)
    return _mesh(positions, positions, ico.faces)  # normals: the normalised stored positions


def sphere():
    """Smooth unit sphere: icosphere, 5 subdivisions, 20480 triangles."""
    return _sphere(5)


def sphere_lowpoly():
    """Unit icosphere with 1 subdivision (80 triangles): Gouraud's highlight shows the facets."""
    return _sphere(1)


def _grid_plane(n):
    """The square x, z in [-1, 1] in y = 0, cut into n x n quads, normal +y."""
    t = np.linspace(-1.0, 1.0, n + 1)
    x, z = np.meshgrid(t, t, indexing="ij")  # vertex (i, j) at x = t[i], z = t[j]
    positions = np.column_stack([x.ravel(), np.zeros(x.size), z.ravel()])
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = (i * (n + 1) + j).ravel()   # (x0, z0)
    b, c, d = a + 1, a + n + 2, a + n + 1  # (x0, z1), (x1, z1), (x1, z0)
    # (a, b, c): cross((0, 0, dz), (dx, 0, dz)) = (0, dx dz, 0), so +y
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return _mesh(positions, np.tile([0.0, 1.0, 0.0], (len(positions), 1)), faces)


def plane():
    """Square of side 2 in y = 0, 2 triangles, normal +y."""
    return _grid_plane(1)


def plane_fine():
    """The same square as a 64 x 64 grid of quads (8192 triangles)."""
    return _grid_plane(64)


def cube():
    """Cube of side 2 centred at the origin: 4 vertices per face with its own flat normal."""
    positions, normals, faces = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.roll(n, 1)   # a unit vector perpendicular to n
            v = np.cross(n, u)  # so u x v = u x (n x u) = n
            base = len(positions)
            positions += [n + a * u + b * v for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            normals += [n] * 4
            # cross(p1 - p0, p2 - p0) = cross(2u, 2u + 2v) = 4 u x v = 4n: outward
            faces += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return _mesh(positions, normals, faces)


def cylinder(segments=64):
    """Radius 1, y in [-1, 1]: smooth side, flat caps with their own vertices at the rim."""
    theta = 2.0 * np.pi * np.arange(segments) / segments
    ring = np.column_stack([np.cos(theta), np.zeros(segments), np.sin(theta)])
    up = np.array([0.0, 1.0, 0.0])
    k = np.arange(segments)
    k1 = (k + 1) % segments
    # side: bottom ring 0..s-1, top ring s..2s-1; cross(up, d/dtheta) points outward
    side_p = np.concatenate([ring - up, ring + up])
    side_f = np.concatenate([np.column_stack([k, k + segments, k1]),
                             np.column_stack([k1, k + segments, k1 + segments])])
    positions, normals, faces = [side_p], [np.concatenate([ring, ring])], [side_f]
    # caps: centre then rim; (c, r_k, r_k+1) faces -y (the bottom), the reverse +y (the top)
    for y in (1.0, -1.0):
        base = sum(len(p) for p in positions)
        positions.append(np.vstack([y * up, ring + y * up]))
        normals.append(np.tile(y * up, (segments + 1, 1)))
        rim, rim1 = base + 1 + k, base + 1 + k1
        centre = np.full(segments, base)
        faces.append(np.column_stack([centre, rim1, rim] if y > 0 else [centre, rim, rim1]))
    return _mesh(np.vstack(positions), np.vstack(normals), np.vstack(faces))


def torus(major=0.7, minor=0.3, around=64, tube=32):
    """Torus about the y axis in the xz-plane, exact smooth normals."""
    u = 2.0 * np.pi * np.arange(around) / around
    v = 2.0 * np.pi * np.arange(tube) / tube
    u, v = np.meshgrid(u, v, indexing="ij")  # vertex (i, j) at index i * tube + j
    radial = np.stack([np.cos(u), np.zeros_like(u), np.sin(u)], axis=-1)
    normals = np.cos(v)[..., None] * radial + np.sin(v)[..., None] * np.array([0.0, 1.0, 0.0])
    positions = major * radial + minor * normals
    i, j = np.meshgrid(np.arange(around), np.arange(tube), indexing="ij")
    i1, j1 = (i + 1) % around, (j + 1) % tube
    a, b, c, d = (i * tube + j), (i * tube + j1), (i1 * tube + j), (i1 * tube + j1)
    # (p_ij, p_i,j+1, p_i+1,j): cross(d/dv, d/du) points outward
    faces = np.concatenate([np.column_stack([a.ravel(), b.ravel(), c.ravel()]),
                            np.column_stack([c.ravel(), b.ravel(), d.ravel()])])
    return _mesh(positions.reshape(-1, 3), normals.reshape(-1, 3), faces)


MESHES = (sphere, sphere_lowpoly, plane, plane_fine, cube, cylinder, torus)


def check(name, mesh):
    """CCW seen from outside, unit normals, no degenerate triangles."""
    n = mesh.vertex_normals
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6), f"{name}: normals not unit"
    assert np.all(mesh.area_faces > 1e-9), f"{name}: degenerate triangle"
    p = mesh.vertices[mesh.faces]
    geometric = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    for corner in range(3):
        dots = np.einsum("ij,ij->i", geometric, n[mesh.faces[:, corner]])
        assert np.all(dots > 0), f"{name}: face wound against its normals"


def check_round_trip(name, mesh, path):
    # trimesh.load(force="mesh") would drop the file's normals (trimesh 5.2): read the one mesh
    back = trimesh.load(path, process=False)
    assert "vertex_normals" in back._cache, f"{name}: normals not read back from the file"
    assert np.array_equal(back.vertices, mesh.vertices), f"{name}: vertices changed"
    assert np.array_equal(back.faces, mesh.faces), f"{name}: faces changed"
    assert np.array_equal(back.vertex_normals, mesh.vertex_normals), f"{name}: normals changed"


def main():
    MODELS.mkdir(exist_ok=True)
    for make in MESHES:
        name, mesh = make.__name__, make()
        check(name, mesh)
        path = MODELS / f"{name}.ply"
        path.write_bytes(mesh.export(file_type="ply", encoding="binary", vertex_normal=True))
        check_round_trip(name, mesh, path)
        print(f"{path.name:20} {len(mesh.vertices):6} vertices {len(mesh.faces):6} triangles "
              f"{path.stat().st_size / 1024:7.1f} KiB")


if __name__ == "__main__":
    main()
