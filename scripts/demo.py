# SPDX-License-Identifier: GPL-3.0-or-later
"""Pickball's main job, headless: build a sample scene, pick a few pixels, print the JSON.

    python scripts/demo.py [--out DIR]          (Blender as a Python module; scripts/demo.sh sets it up)

It builds a scene like the lecture's (a "piece" and a sphere, each with its own world transform,
a camera and a light), saves DIR/demo.blend (default: ./pickball-demo), then runs scripts/pick.py
on it, as a user would, for the pixels where the objects' centres land, a corner pixel that
misses, and one world-space ray, and prints each command and its JSON answer.
"""

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def build_scene(path):
    import bpy
    from bpy_extras.object_utils import world_to_camera_view

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_monkey_add(location=(-1.2, 0.3, 0.6), rotation=(0.3, 0.0, 0.5), scale=(1.0, 0.8, 1.2))
    bpy.context.object.name = "Piece"
    bpy.context.object.modifiers.new("Subdivision", "SUBSURF").levels = 1
    bpy.ops.mesh.primitive_uv_sphere_add(location=(1.6, -0.4, 0.7), radius=0.8)
    bpy.context.object.name = "Sphere"
    bpy.ops.mesh.primitive_plane_add(size=12)
    bpy.context.object.name = "Ground"
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location = (0.4, -8.0, 3.2)
    cam.rotation_euler = (1.2, 0.0, 0.05)
    scene.camera = cam
    light = bpy.data.objects.new("Light", bpy.data.lights.new("Light", "SUN"))
    scene.collection.objects.link(light)
    light.rotation_euler = (0.6, 0.2, 0.4)
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 640, 360, 100
    bpy.context.view_layer.update()
    pixels = []
    for name in ("Piece", "Sphere"):  # where each object's origin lands in the image (Blender's own)
        u, v, _ = world_to_camera_view(scene, cam, bpy.data.objects[name].matrix_world.translation)
        pixels.append((round(u * 640, 2), round((1 - v) * 360, 2)))
    pixels.append((0.5, 0.5))  # the top-left pixel's centre: sky, a miss
    path.parent.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return pixels


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="pickball-demo", help="folder for demo.blend (default: %(default)s)")
    args = parser.parse_args()
    blend = Path(args.out).resolve() / "demo.blend"
    try:
        import bpy  # noqa: F401
    except ImportError:
        sys.exit("demo.py: error: needs Blender as a Python module (bpy): run scripts/demo.sh")
    pixels = build_scene(blend)
    print(f"demo: saved {blend}")
    cmd = [sys.executable, str(HERE / "pick.py"), "--blend", str(blend)]
    for x, y in pixels:
        cmd += ["--pixel", str(x), str(y)]
    cmd += ["--ray", "1.6", "-5", "0.7", "0", "1", "0"]
    print("demo: $ python scripts/pick.py --blend " + " ".join(a for a in cmd[3:]).replace(str(blend), "demo.blend", 1))
    result = subprocess.run(cmd, capture_output=True, text=True)
    sys.stdout.write(result.stdout)
    if result.returncode:
        sys.stderr.write(result.stderr)
    return result.returncode


if __name__ == "__main__":
    sys.exit(main())
