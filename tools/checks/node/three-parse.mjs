// SPDX-License-Identifier: Apache-2.0
// Parses a VRML97 file with three.js's VRMLLoader in plain Node and prints
// {"meshes", "triangles", "vertices", "bboxMin", "bboxMax"} as JSON.
// Run from tools/checks/node (modules resolve from the working directory):
//   node three-parse.mjs FILE.wrl        exit 0 parsed, 1 parse error or empty, 2 usage
import fs from "node:fs";
import path from "node:path";
import { pathToFileURL } from "node:url";
import { createRequire } from "node:module";

const require = createRequire(path.join(process.cwd(), "noop.js"));
const threeDir = path.resolve(path.dirname(require.resolve("three")), "..");
const THREE = await import(pathToFileURL(path.join(threeDir, "build/three.module.js")));
const { VRMLLoader } = await import(pathToFileURL(path.join(threeDir, "examples/jsm/loaders/VRMLLoader.js")));
const file = process.argv[2];
if (!file) {
  console.error("usage: three-parse.mjs FILE.wrl");
  process.exit(2);
}
try {
  const scene = new VRMLLoader().parse(fs.readFileSync(file, "utf8"), path.dirname(path.resolve(file)) + "/");
  let meshes = 0, triangles = 0, vertices = 0;
  scene.updateMatrixWorld(true);
  const box = new THREE.Box3();
  scene.traverse((o) => {
    if (!o.isMesh || !o.geometry || !o.geometry.attributes.position) return;
    meshes++;
    const g = o.geometry;
    vertices += g.attributes.position.count;
    triangles += (g.index ? g.index.count : g.attributes.position.count) / 3;
    box.expandByObject(o);
  });
  console.log(JSON.stringify({ meshes, triangles, vertices, bboxMin: box.min.toArray(), bboxMax: box.max.toArray() }));
  process.exit(meshes > 0 ? 0 : 1);
} catch (e) {
  console.error(String(e && e.stack ? e.stack : e));
  process.exit(1);
}
