// Loads GLB files the way users do and prints one JSON line per file:
//   {"file", "errors", "warnings", "messages", "skinnedMeshes", "bones", "vertices"}
// errors/warnings come from Khronos gltf-validator; skinnedMeshes/bones/vertices from three.js
// GLTFLoader (parsed in Node: armo's GLBs carry no textures, so no DOM is needed).
// Usage: node check_glb.mjs FILE.glb...
import { readFileSync } from 'node:fs';
import { validateBytes } from 'gltf-validator';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

async function loadThree(bytes) {
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const gltf = await new GLTFLoader().parseAsync(buffer, '');
  let skinnedMeshes = 0, bones = 0, vertices = 0;
  gltf.scene.traverse((o) => {
    if (o.isSkinnedMesh) {
      skinnedMeshes += 1;
      bones = Math.max(bones, o.skeleton.bones.length);
    }
    if (o.isMesh) vertices += o.geometry.attributes.position.count;
  });
  return { skinnedMeshes, bones, vertices };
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
