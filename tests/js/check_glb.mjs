// Loads GLB files the way users do and prints one JSON line per file:
//   {"file", "errors", "warnings", "messages", "skinnedMeshes", "bones", "vertices", "restError",
//    "boneAxisError"}
// errors/warnings come from Khronos gltf-validator; skinnedMeshes/bones/vertices from three.js
// GLTFLoader (parsed in Node: armo's GLBs carry no textures, so no DOM is needed).
// Usage: node check_glb.mjs FILE.glb...
import { readFileSync } from 'node:fs';
import { validateBytes } from 'gltf-validator';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { Vector3 } from 'three';

// restError: the largest distance, relative to the mesh's size, between a vertex as three.js
// skins it in the bind pose and as stored: 0 when the inverse bind matrices match the joints.
// boneAxisError: the largest angle (radians) between a joint's world +Y axis and the direction
// to its child that heads the most bones (Blender reads a bone's direction from +Y).
function restAndAxes(mesh) {
  const position = mesh.geometry.attributes.position;
  mesh.geometry.computeBoundingBox();
  const size = mesh.geometry.boundingBox.getSize(new Vector3()).length() || 1;
  let restError = 0;
  const v = new Vector3(), skinned = new Vector3();
  for (let i = 0; i < position.count; i++) {
    v.fromBufferAttribute(position, i);
    mesh.applyBoneTransform(i, skinned.copy(v));
    restError = Math.max(restError, skinned.distanceTo(v) / size);
  }
  const bones = mesh.skeleton.bones;
  const heads = (b) => 1 + b.children.filter((c) => c.isBone).reduce((n, c) => n + heads(c), 0);
  let boneAxisError = 0;
  for (const bone of bones) {
    const kids = bone.children.filter((c) => c.isBone);
    if (kids.length === 0) continue;
    // Largest subtree first; ties go to the first child, as armo chooses.
    const main = kids.reduce((best, c) => (heads(c) > heads(best) ? c : best));
    const from = new Vector3().setFromMatrixPosition(bone.matrixWorld);
    const to = new Vector3().setFromMatrixPosition(main.matrixWorld);
    if (to.distanceTo(from) < 1e-9) continue;
    const axis = new Vector3().setFromMatrixColumn(bone.matrixWorld, 1).normalize();
    boneAxisError = Math.max(boneAxisError, axis.angleTo(to.sub(from).normalize()));
  }
  return { restError, boneAxisError };
}

async function loadThree(bytes) {
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const gltf = await new GLTFLoader().parseAsync(buffer, '');
  let skinnedMeshes = 0, bones = 0, vertices = 0, restError = 0, boneAxisError = 0;
  gltf.scene.updateMatrixWorld(true);
  gltf.scene.traverse((o) => {
    if (o.isSkinnedMesh) {
      skinnedMeshes += 1;
      bones = Math.max(bones, o.skeleton.bones.length);
      const r = restAndAxes(o);
      restError = Math.max(restError, r.restError);
      boneAxisError = Math.max(boneAxisError, r.boneAxisError);
    }
    if (o.isMesh) vertices += o.geometry.attributes.position.count;
  });
  return { skinnedMeshes, bones, vertices, restError, boneAxisError };
}

for (const file of process.argv.slice(2)) {
  const bytes = new Uint8Array(readFileSync(file));
  const report = await validateBytes(bytes, { maxIssues: 50 });
  const messages = report.issues.messages
    .filter((m) => m.severity <= 1)
    .map((m) => `${m.severity === 0 ? 'E' : 'W'} ${m.code} ${m.pointer ?? ''} ${m.message}`);
  let three;
  try {
    three = await loadThree(bytes);
  } catch (e) {
    three = { error: String(e) };
  }
  console.log(JSON.stringify({
    file,
    errors: report.issues.numErrors,
    warnings: report.issues.numWarnings,
    messages,
    ...three,
  }));
}
