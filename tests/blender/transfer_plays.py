"""Documented check (not run by tests/run): a GLB written by `armo transfer` imports into Blender 5
with its "transfer" action, and the action moves the bones:

    /tmp/bpyenv/bin/python tests/blender/transfer_plays.py -- OUT.glb

Prints the actions, the action's frame range and how far the bone heads move between its first and middle
frames.
"""
import bpy, sys
path = sys.argv[sys.argv.index("--")+1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
acts = [a.name for a in bpy.data.actions]
act = next(a for a in bpy.data.actions if "transfer" in a.name)
arm.animation_data.action = act
lo, hi = act.frame_range
pos = []
for f in (int(lo), int((lo + hi) / 2)):
    bpy.context.scene.frame_set(f)
    pos.append([ (arm.matrix_world @ b.head).copy() for b in arm.pose.bones])
moved = max((a - b).length for a, b in zip(*pos))
print("actions", acts, "range", (lo, hi), "max bone head move", round(moved, 4))
