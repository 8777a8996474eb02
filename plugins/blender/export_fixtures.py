"""Write meshes exactly as Blender's glTF exporter writes them.

Flat-shaded primitives (split vertices at every face, as the exporter does
for flat shading), each with a camera and a point light, exported with the
stock exporter. Run with a Python that has bpy:

    PYTHON plugins/blender/export_fixtures.py fixtures/blender
"""
import math
import os
import sys

import bpy


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def add_camera_and_light(target=(0.0, 0.0, 0.0)):
    bpy.ops.object.camera_add(location=(4.0, -4.5, 3.2))
    cam = bpy.context.object
    direction = [t - c for t, c in zip(target, cam.location)]
    # Point the camera at the target: -Z looks along `direction`.
    from mathutils import Vector

    cam.rotation_euler = Vector(direction).to_track_quat("-Z", "Y").to_euler()
    cam.data.angle = math.radians(40)
    bpy.context.scene.camera = cam
    bpy.ops.object.light_add(type="POINT", location=(3.0, -2.0, 5.0))
    bpy.context.object.data.energy = 1000.0


def flat(obj):
    for poly in obj.data.polygons:
        poly.use_smooth = False


def export(path):
    bpy.ops.export_scene.gltf(
        filepath=path,
        export_format="GLB",
        export_cameras=True,
        export_lights=True,
        export_apply=True,
    )


def main(out):
    os.makedirs(out, exist_ok=True)
    cases = {
        "blender_cube": lambda: bpy.ops.mesh.primitive_cube_add(size=2.0),
        "blender_cylinder": lambda: bpy.ops.mesh.primitive_cylinder_add(vertices=32, radius=1.0, depth=2.0),
        "blender_monkey": lambda: bpy.ops.mesh.primitive_monkey_add(size=2.0),
        "blender_torus": lambda: bpy.ops.mesh.primitive_torus_add(major_segments=24, minor_segments=8),
        "blender_ico": lambda: bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=1, radius=1.0),
    }
    for name, make in cases.items():
        reset()
        make()
        obj = bpy.context.object
        obj.name = name
        obj.data.name = name
        flat(obj)
        add_camera_and_light()
        path = os.path.join(out, name + ".glb")
        export(path)
        print("wrote", path)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "fixtures/blender")
