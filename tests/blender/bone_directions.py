"""Documented check (not run by tests/run): import GLBs in Blender 5 with the default glTF
importer and report, per file, how many bones point at their main child (the child heading the
most bones), as issue #17 asks. Blender 5 is `bpy` on PyPI:

    python3 -m venv /tmp/bpyenv && /tmp/bpyenv/bin/pip install bpy==5.0.1
    /tmp/bpyenv/bin/python tests/blender/bone_directions.py dino_rigged.glb [more.glb ...]

Prints one line per file: `FILE: N/M bones point at their main child, names: ...`; exits 1
if any bone with a child points elsewhere (angle above 1 degree).
"""
import math
import sys

import bpy


def heads(bone):
    return 1 + sum(heads(c) for c in bone.children)


failed = False
for path in sys.argv[1:]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    armature = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    good = total = 0
    for bone in armature.data.bones:
        if not bone.children:
            continue
        main = max(bone.children, key=heads)  # ties: the first, as armo chooses
        to_child = main.head_local - bone.head_local
        if to_child.length < 1e-9:
            continue
        total += 1
        angle = (bone.tail_local - bone.head_local).angle(to_child)
        good += angle < math.radians(1.0)
    names = [b.name for b in armature.data.bones]
    print(f"{path}: {good}/{total} bones point at their main child; names: {' '.join(names)}")
    failed |= good != total
sys.exit(1 if failed else 0)
