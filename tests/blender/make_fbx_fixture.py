"""Makes the FBX reader's fixture (not run by tests/run): the CC0 example dino (examples/,
Quaternius), decimated to a quarter, with a 32×32 checker texture as base colour, a second
material on the top of the head, and a 24-frame clip "swing" on twelve bones, exported from
Blender 5 both as FBX (texture embedded) and as GLB, so a test can check that armo reads the FBX
as it reads the glTF:

    /tmp/bpyenv/bin/python tests/blender/make_fbx_fixture.py -- examples/dino_gt.glb \
        crates/armo-io/tests/data/dino_swing.fbx crates/armo-io/tests/data/dino_swing.glb /tmp/checker.png
"""
import bpy, sys, math
src, out, out_glb, tex = sys.argv[sys.argv.index("--")+1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=src)
arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
mesh = max(meshes, key=lambda o: len(o.data.vertices))
for o in list(bpy.data.objects):
    if o.type == "MESH" and o != mesh:  # the importer's bone-shape icosphere
        bpy.data.objects.remove(o)
# Fewer triangles keep the fixture small (the modifier keeps the vertex groups).
bpy.context.view_layer.objects.active = mesh
dec = mesh.modifiers.new("decimate", "DECIMATE")
dec.ratio = 0.25
bpy.ops.object.modifier_move_to_index(modifier="decimate", index=0)
bpy.ops.object.modifier_apply(modifier="decimate")
# A small checker texture as the base colour.
img = bpy.data.images.new("checker", 32, 32)
px = []
for y in range(32):
    for x in range(32):
        c = 0.9 if (x // 8 + y // 8) % 2 else 0.2
        px += [c, 0.5 * c, 0.3, 1.0]
img.pixels = px
img.filepath_raw = tex
img.file_format = "PNG"
img.save()
mat = bpy.data.materials.new("dino_skin")
mat.use_nodes = True
bsdf = mat.node_tree.nodes["Principled BSDF"]
node = mat.node_tree.nodes.new("ShaderNodeTexImage")
node.image = bpy.data.images.load(tex)
mat.node_tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
mat2 = bpy.data.materials.new("dino_eyes")
mat2.use_nodes = True
mat2.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.1, 0.6, 0.9, 1.0)
mesh.data.materials.clear()
mesh.data.materials.append(mat)
mesh.data.materials.append(mat2)
for i, poly in enumerate(mesh.data.polygons):
    poly.material_index = 1 if poly.center.z > 2.7 else 0
# A clip: a few bones swing over 24 frames.
bpy.context.scene.frame_start, bpy.context.scene.frame_end = 1, 24
bpy.context.view_layer.objects.active = arm
bpy.ops.object.mode_set(mode="POSE")
bones = [b for b in arm.pose.bones if b.parent is not None][:12]
for f in (1, 12, 24):
    for k, b in enumerate(bones):
        b.rotation_mode = "XYZ"
        b.rotation_euler = (0.4 * math.sin(f / 4 + k), 0.0, 0.3 * math.cos(f / 5 + k))
        b.keyframe_insert("rotation_euler", frame=f)
arm.animation_data.action.name = "swing"
for action in list(bpy.data.actions):  # the source's own clips: only "swing" is exported
    if action.name != "swing":
        bpy.data.actions.remove(action)
bpy.ops.object.mode_set(mode="OBJECT")
bpy.ops.export_scene.fbx(filepath=out, path_mode="COPY", embed_textures=True, add_leaf_bones=False,
                         bake_anim=True, bake_anim_use_all_actions=False, bake_anim_use_nla_strips=False)
bpy.ops.export_scene.gltf(filepath=out_glb, export_format="GLB", export_animations=True)
print("materials", [m.name for m in mesh.data.materials], "polys", len(mesh.data.polygons),
      "mat1", sum(1 for p in mesh.data.polygons if p.material_index == 1))
