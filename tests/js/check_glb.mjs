// Loads GLB files the way users do and prints one JSON line per file:
//   {"file", "errors", "warnings", "messages", "skinnedMeshes", "bones", "vertices", "restError",
//    "boneAxisError", "primitives", "texturedPrimitives", "uvPrimitives", "materials", "clips"}
// and with --motion first, "motion": per clip, the world position of every bone (by name) at
// five evenly spaced times, as three.js's AnimationMixer plays it.
// errors/warnings come from Khronos gltf-validator; the rest from three.js GLTFLoader, parsed in
// Node. skinnedMeshes and vertices count vertex sets: the primitives of one glTF mesh that share
// their attributes (three.js makes one object each) are one mesh to a user.
// Usage: node check_glb.mjs FILE.glb...
import { readFileSync } from 'node:fs';
import { validateBytes } from 'gltf-validator';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { AnimationMixer, Texture, TextureLoader, Vector3 } from 'three';

// Node has no DOM to decode images: a texture loads as a 1×1 stand-in. What is checked is that
// a file's textures resolve and bind to materials, not their pixels (the validator reads those).
globalThis.self ??= globalThis;
TextureLoader.prototype.load = function (url, onLoad) {
  const texture = new Texture();
  texture.image = { width: 1, height: 1 };
  queueMicrotask(() => onLoad?.(texture));
  return texture;
};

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

function motionOf(gltf) {
  const bones = new Map();
  gltf.scene.traverse((o) => {
    if (o.isSkinnedMesh) o.skeleton.bones.forEach((b) => bones.set(b.name, b));
  });
  const motion = {};
  for (const clip of gltf.animations) {
    const mixer = new AnimationMixer(gltf.scene);
    mixer.clipAction(clip).play();
    motion[clip.name] = [0, 1, 2, 3, 4].map((k) => {
      mixer.setTime((clip.duration * k) / 4);
      gltf.scene.updateMatrixWorld(true);
      const frame = {};
      for (const [name, bone] of bones) frame[name] = new Vector3().setFromMatrixPosition(bone.matrixWorld).toArray();
      return frame;
    });
    mixer.stopAllAction();
    mixer.uncacheRoot(gltf.scene);
  }
  return motion;
}

async function loadThree(bytes, withMotion) {
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const gltf = await new GLTFLoader().parseAsync(buffer, '');
  let bones = 0, vertices = 0, restError = 0, boneAxisError = 0;
  let primitives = 0, texturedPrimitives = 0, uvPrimitives = 0;
  const skinnedSets = new Set(), vertexSets = new Set(), materials = new Set();
  gltf.scene.updateMatrixWorld(true);
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    const position = o.geometry.attributes.position;
    if (o.isSkinnedMesh) {
      bones = Math.max(bones, o.skeleton.bones.length);
      if (!skinnedSets.has(position)) {
        const r = restAndAxes(o);
        restError = Math.max(restError, r.restError);
        boneAxisError = Math.max(boneAxisError, r.boneAxisError);
      }
      skinnedSets.add(position);
    }
    if (!vertexSets.has(position)) vertices += position.count;
    vertexSets.add(position);
    primitives += 1;
    if (o.material?.map) texturedPrimitives += 1;
    if (o.geometry.attributes.uv) uvPrimitives += 1;
    if (o.material?.name) materials.add(o.material.name);
  });
  const clips = gltf.animations.map((a) => ({ name: a.name, duration: a.duration, tracks: a.tracks.length }));
  return {
    skinnedMeshes: skinnedSets.size, bones, vertices, restError, boneAxisError,
    primitives, texturedPrimitives, uvPrimitives, materials: [...materials].sort(), clips,
    ...(withMotion ? { motion: motionOf(gltf) } : {}),
  };
}

const args = process.argv.slice(2);
const withMotion = args[0] === '--motion';
for (const file of withMotion ? args.slice(1) : args) {
  const bytes = new Uint8Array(readFileSync(file));
  const report = await validateBytes(bytes, { maxIssues: 50 });
  const messages = report.issues.messages
    .filter((m) => m.severity <= 1)
    .map((m) => `${m.severity === 0 ? 'E' : 'W'} ${m.code} ${m.pointer ?? ''} ${m.message}`);
  let three;
  try {
    three = await loadThree(bytes, withMotion);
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
