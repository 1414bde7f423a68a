#!/usr/bin/env node
// SPDX-License-Identifier: Apache-2.0
// Loads a plain (not Draco-compressed) .glb with three.js's GLTFLoader in plain Node,
// plays every animation clip to time T (AnimationMixer) and prints
//   {"meshes", "skinnedMeshes", "animations", "cameras", "morphTargets", "bboxMin", "bboxMax"}
// as JSON, the box over every mesh vertex as three.js poses it (skinning and morph
// targets applied, then the world matrix). Textures are not decoded (no DOM): the loader
// reports them and goes on.
// Run from tools/checks/node (modules resolve from the working directory):
//   node three-gltf-pose.mjs FILE.glb [T=1] [W]     exit 0 loaded, 1 load error, 2 usage
// W: every morph target influence set to W after the animations (e.g. 1: the targets
// in full), instead of the mesh's weights.
import fs from "node:fs";
import path from "node:path";
import { pathToFileURL } from "node:url";
import { createRequire } from "node:module";

const require = createRequire(path.join(process.cwd(), "noop.js"));
const threeDir = path.resolve(path.dirname(require.resolve("three")), "..");
const THREE = await import(pathToFileURL(path.join(threeDir, "build/three.module.js")));
const { GLTFLoader } = await import(pathToFileURL(path.join(threeDir, "examples/jsm/loaders/GLTFLoader.js")));
const file = process.argv[2];
const t = process.argv[3] === undefined ? 1 : Number(process.argv[3]);
const w = process.argv[4] === undefined ? undefined : Number(process.argv[4]);
if (!file || !Number.isFinite(t) || (w !== undefined && !Number.isFinite(w))) {
  console.error("usage: three-gltf-pose.mjs FILE.glb [T] [W]");
  process.exit(2);
}
globalThis.self ??= globalThis;  // GLTFLoader's image path looks for a browser global
console.warn = () => {};  // "Couldn't load texture" and the like: no DOM here
console.error = ((e) => (...a) => { if (!String(a[0]).includes("texture")) e(...a); })(console.error);
const data = fs.readFileSync(file);
const buffer = data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
try {
  const gltf = await new Promise((resolve, reject) =>
    new GLTFLoader().parse(buffer, path.dirname(path.resolve(file)) + "/", resolve, reject));
  const scene = gltf.scene;
  const mixer = new THREE.AnimationMixer(scene);
  for (const clip of gltf.animations) mixer.clipAction(clip).play();
  mixer.update(t);
  if (w !== undefined)
    scene.traverse((o) => { if (o.morphTargetInfluences) o.morphTargetInfluences.fill(w); });
  scene.updateMatrixWorld(true);
  let meshes = 0, skinned = 0, morphTargets = 0;
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  scene.traverse((o) => {
    if (!o.isMesh || !o.geometry || !o.geometry.attributes.position) return;
    meshes++;
    if (o.isSkinnedMesh) skinned++;
    morphTargets += (o.geometry.morphAttributes.position ?? []).length;
    const n = o.geometry.attributes.position.count;
    for (let i = 0; i < n; i++) {
      // Morph targets, then (SkinnedMesh.applyBoneTransform) the bones' world matrices,
      // giving mesh space as the shader's bindMatrixInverse does; then the world matrix.
      o.getVertexPosition(i, v).applyMatrix4(o.matrixWorld);
      box.expandByPoint(v);
    }
  });
  console.log(JSON.stringify({ meshes, skinnedMeshes: skinned, animations: gltf.animations.length,
    cameras: gltf.cameras.length, morphTargets, bboxMin: box.min.toArray(), bboxMax: box.max.toArray() }));
  process.exit(meshes > 0 ? 0 : 1);
} catch (e) {
  console.log(JSON.stringify({ error: String(e && e.stack ? e.stack : e) }));
  process.exit(1);
}
