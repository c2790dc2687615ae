"""The time pyrender's OffscreenRenderer takes for the bench scene (run in its own process:
PyOpenGL must be told its platform, EGL, before it is first imported).

    python -m lighting_demo.apps.pyrender_speed MESH WIDTH HEIGHT LIGHTS FRAMES → milliseconds
"""
from __future__ import annotations

import statistics
import sys
import time


def main() -> None:
    import numpy as np
    import trimesh

    from ..pyrender_bridge import import_pyrender
    pyrender = import_pyrender()

    mesh_path, width, height, lights, frames = sys.argv[1], *map(int, sys.argv[2:6])
    mesh = trimesh.load(mesh_path, force="mesh")
    scene = pyrender.Scene(ambient_light=[0.1, 0.1, 0.1])
    material = pyrender.MetallicRoughnessMaterial(baseColorFactor=[0.8, 0.2, 0.2, 1.0])
    scene.add(pyrender.Mesh.from_trimesh(mesh, material=material))
    for a in np.linspace(0.0, 2 * np.pi, lights, endpoint=False) + 0.4:   # as bench_scene
        pose = np.eye(4)
        pose[:3, 3] = [3.0 * np.cos(a), 2.0 * np.sin(2 * a), 3.0 + np.sin(a)]
        scene.add(pyrender.PointLight(color=[1.0, 1.0, 1.0], intensity=10.0), pose=pose)
    camera = np.eye(4)
    camera[2, 3] = 3.0
    scene.add(pyrender.PerspectiveCamera(yfov=np.radians(45.0), aspectRatio=width / height),
              pose=camera)
    renderer = pyrender.OffscreenRenderer(width, height)
    for _ in range(3):
        renderer.render(scene)
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        renderer.render(scene)   # returns the colour and depth images: the readback is in it
        times.append(time.perf_counter() - start)
    renderer.delete()
    print(statistics.median(times) * 1e3)


if __name__ == "__main__":
    main()
