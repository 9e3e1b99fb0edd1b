"""glTF export through Debian 12's Blender 3.4 (headless): its own glTF importer loads `mamm convert`
outputs (the bundled sample Y-up, and turned Z-up) as an armature with one action, and the bone
heads match our forward kinematics (mamm_fk_json) within 1e-4 of the skeleton's height on every
frame.

Run by CTest (io_gltf_blender) as
    blender -b --factory-startup --python-exit-code 1 --python gltf_blender.py -- MAMM FK_JSON DATA OUT
Blender 3.4's importer fails with Debian's numpy 1.24 on any mesh under its default
import_shading="NORMALS" (it calls np.bool), so it is run with import_shading="FLAT", as a user
picks "Shading: Flat" in the import dialog (docs/gltf.md).
"""
import json
import os
import subprocess
import sys

import bpy
from mathutils import Vector

mamm, fk_tool, data, out = sys.argv[sys.argv.index("--") + 1:]
os.makedirs(out, exist_ok=True)
sample = os.path.join(data, "cmu_01_01_30fps.bvh")
z_up = os.path.join(out, "blender_z_up.bvh")
subprocess.run([fk_tool, "--z-up", sample, z_up], check=True)

# Blender's axes from glTF's: (x, y, z) -> (x, -z, y). glTF's from the file's: write_gltf.hpp.
TO_GLTF = {"+y": lambda x, y, z: (x, y, z), "+z": lambda x, y, z: (x, z, -y)}

for name, bvh in (("y_up", sample), ("z_up", z_up)):
    glb = os.path.join(out, f"blender_{name}.glb")
    subprocess.run([mamm, "convert", bvh, glb], check=True, stdout=subprocess.DEVNULL)
    fk = json.loads(subprocess.run([fk_tool, bvh], check=True, capture_output=True).stdout)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = round(fk["fps"])  # the importer keys at time * scene fps
    assert abs(scene.render.fps - fk["fps"]) < 1e-9, fk["fps"]
    bpy.ops.import_scene.gltf(filepath=glb, import_shading="FLAT")
    arms = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    assert len(arms) == 1, arms
    arm = arms[0]
    names = fk["joints"]
    assert len(arm.data.bones) == len(names) + len(fk["end_sites"]), len(arm.data.bones)
    for n in names:
        assert n in arm.pose.bones, n
    action = arm.animation_data.action
    assert tuple(action.frame_range) == (0.0, fk["frames"] - 1.0), tuple(action.frame_range)
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    assert len(meshes) == 1 and meshes[0].find_armature() == arm, meshes
    s = fk["gltf_scale"]
    height = fk["rest_extent"] * s
    convert = TO_GLTF[fk["up"]]
    worst = 0.0
    for f in range(fk["frames"]):
        scene.frame_set(f)
        row = fk["positions"][f]
        for j, n in enumerate(names):
            head = arm.matrix_world @ arm.pose.bones[n].head
            gx, gy, gz = convert(*row[3 * j:3 * j + 3])
            expected = Vector((gx * s, -gz * s, gy * s))
            err = (head - expected).length / height
            worst = max(worst, err)
            if not err <= 1e-4:
                raise AssertionError(f"{glb}: frame {f}, {n}: Blender {tuple(head)} vs FK "
                                     f"{tuple(expected)} ({err:.2e} of the height)")
    print(f"gltf_blender {name}: {fk['frames']} frames, {len(names)} joints, worst {worst:.2e} "
          "of the height")
