"""pyrender's OffscreenRenderer beside our Phong variant on the bench scene, frame by frame in
turn in one process (run as its own process: PyOpenGL must be told its platform, EGL, before
it is first imported, and the bench has imported moderngl's by then).

    python -m lighting_demo.apps.pyrender_speed MESH WIDTH HEIGHT LIGHTS FRAMES
    → three numbers: our milliseconds, ours at 4× MSAA, and pyrender's

pyrender always draws into a 4× multisampled buffer (its renderer fixes the sample count), so
our Phong is timed both as the issue names it (no MSAA) and at the same 4× MSAA.
"""
from __future__ import annotations

import sys
from pathlib import Path

PYRENDER_SAMPLES = 4   # pyrender's renderer.py: glRenderbufferStorageMultisample(..., 4, ...)


def main() -> None:
    import numpy as np
    import trimesh

    from ..pyrender_bridge import import_pyrender
    pyrender = import_pyrender()
    from ..features import Features
    from ..gl.renderer import Renderer
    from .bench import bench_scene
    from .timing import side_by_side

    mesh_path, width, height, lights, frames = sys.argv[1], *map(int, sys.argv[2:6])
    ours = bench_scene(Path(mesh_path), lights)
    features = Features.from_scene(ours, None, "phong", "phong", "local")
    mesh = trimesh.load(mesh_path, force="mesh")
    scene = pyrender.Scene(ambient_light=[0.1, 0.1, 0.1])
    material = pyrender.MetallicRoughnessMaterial(baseColorFactor=[0.8, 0.2, 0.2, 1.0])
    scene.add(pyrender.Mesh.from_trimesh(mesh, material=material))
    for light in ours.lights:   # the same positions as bench_scene's
        pose = np.eye(4)
        pose[:3, 3] = light.position
        scene.add(pyrender.PointLight(color=[1.0, 1.0, 1.0], intensity=10.0), pose=pose)
    camera = np.eye(4)
    camera[:3, 3] = ours.camera.eye
    scene.add(pyrender.PerspectiveCamera(yfov=np.radians(ours.camera.fov_y),
                                         aspectRatio=width / height), pose=camera)
    offscreen = pyrender.OffscreenRenderer(width, height)
    try:
        with Renderer(width, height) as renderer, \
                Renderer(width, height, msaa=PYRENDER_SAMPLES) as multisampled:
            ms = side_by_side({
                "ours": lambda: (renderer.render_features(ours, features), renderer.finish()),
                "ours, 4× MSAA": lambda: (multisampled.render_features(ours, features),
                                          multisampled.finish()),
                # it returns the colour and depth images: the readback is in it
                "pyrender": lambda: offscreen.render(scene)}, frames)
    finally:
        offscreen.delete()
    print(ms["ours"], ms["ours, 4× MSAA"], ms["pyrender"])


if __name__ == "__main__":
    main()
