#!/usr/bin/env node
// SPDX-License-Identifier: Apache-2.0
// meshpost's glTF census (issue #21): what a .gltf/.glb holds, counted from its JSON and
// its buffers, so that an input and its refined output can be compared part by part.
// Prints one line of JSON:
//   {file, meshes, primitives, nodes, skins, animations, channels, morphTargets, cameras,
//    images, textures, samplers, materials, textureSlots, extensionsUsed, triangles,
//    vertices, distinctTuples, unindexed, dracoPrimitives, acmr}
// vertices sums each primitive's vertex count (POSITION accessor count, or the decoded
// point count of a KHR_draco_mesh_compression payload, decoded with npm draco3d);
// distinctTuples sums per primitive the number of distinct vertices, a vertex being the
// bytes of all its attributes and morph-target deltas (a welded mesh has
// vertices == distinctTuples); textureSlots counts every textureInfo ({"index": n} under a
// key ending in "Texture") in materials, extensions included; acmr is the average cache
// miss ratio (misses per triangle) of a 16-entry FIFO vertex cache over the plain indexed
// TRIANGLES primitives (0.5 is ideal, 3 a triangle soup).
// Usage (cwd = tools/checks/node so that draco3d resolves): node gltf-census.mjs FILE
// Exit: 0 ok, 1 unreadable document, 2 usage/IO or draco3d missing (run tools/setup.sh).
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(path.join(process.cwd(), 'noop.js'));
let draco3d;
try { draco3d = require('draco3d'); } catch {
  console.error('cannot load draco3d from ' + process.cwd() + ': run tools/setup.sh'); process.exit(2);
}
const file = process.argv[2];
if (!file) { console.error('usage: gltf-census.mjs FILE'); process.exit(2); }
let bytes;
try { bytes = fs.readFileSync(file); } catch (e) { console.error(e.message); process.exit(2); }
const dir = path.dirname(path.resolve(file));

function fail(msg) { console.error(`${file}: ${msg}`); process.exit(1); }

// The document and its buffers.
let doc, glbBin = null;
if (bytes.length >= 12 && bytes.readUInt32LE(0) === 0x46546c67) {
  let pos = 12, json = null;
  while (pos + 8 <= bytes.length) {
    const len = bytes.readUInt32LE(pos), type = bytes.readUInt32LE(pos + 4);
    const data = bytes.subarray(pos + 8, pos + 8 + len);
    if (type === 0x4e4f534a) json = data.toString('utf8');
    else if (type === 0x004e4942) glbBin = data;
    pos += 8 + len;
  }
  if (json === null) fail('GLB without a JSON chunk');
  doc = JSON.parse(json);
} else {
  doc = JSON.parse(bytes.toString('utf8'));
}
const buffers = (doc.buffers ?? []).map((b, i) => {
  if (b.uri === undefined) {
    if (i !== 0 || glbBin === null) fail(`buffer ${i} has no uri and no GLB BIN chunk`);
    return glbBin;
  }
  const m = /^data:[^,]*;base64,(.*)$/.exec(b.uri);
  if (m) return Buffer.from(m[1], 'base64');
  return fs.readFileSync(path.resolve(dir, decodeURIComponent(b.uri)));
});

const compSize = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
const typeComps = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };

// Element i of accessor a as raw bytes (sparse accessors are applied).
function accessorElements(a) {
  const acc = doc.accessors[a];
  const es = compSize[acc.componentType] * typeComps[acc.type];
  const out = new Array(acc.count);
  if (acc.bufferView === undefined) {
    for (let i = 0; i < acc.count; i++) out[i] = Buffer.alloc(es);
  } else {
    const bv = doc.bufferViews[acc.bufferView];
    const buf = buffers[bv.buffer];
    const stride = bv.byteStride ?? es;
    const base = (bv.byteOffset ?? 0) + (acc.byteOffset ?? 0);
    for (let i = 0; i < acc.count; i++) out[i] = buf.subarray(base + i * stride, base + i * stride + es);
  }
  if (acc.sparse) {
    const s = acc.sparse;
    const ib = doc.bufferViews[s.indices.bufferView], vb = doc.bufferViews[s.values.bufferView];
    const isz = compSize[s.indices.componentType];
    for (let k = 0; k < s.count; k++) {
      const p = (ib.byteOffset ?? 0) + (s.indices.byteOffset ?? 0) + k * isz;
      const b = buffers[ib.buffer];
      const idx = isz === 1 ? b.readUInt8(p) : isz === 2 ? b.readUInt16LE(p) : b.readUInt32LE(p);
      const q = (vb.byteOffset ?? 0) + (s.values.byteOffset ?? 0) + k * es;
      out[idx] = buffers[vb.buffer].subarray(q, q + es);
    }
  }
  return out;
}

function indexCount(prim, vertices) {
  if (prim.indices === undefined) return vertices;
  return doc.accessors[prim.indices].count;
}

let decoderModule = null;
async function dracoPrimitive(prim) {
  const ext = prim.extensions.KHR_draco_mesh_compression;
  if (decoderModule === null) decoderModule = await draco3d.createDecoderModule({});
  const M = decoderModule;
  const bv = doc.bufferViews[ext.bufferView];
  const data = buffers[bv.buffer].subarray(bv.byteOffset ?? 0, (bv.byteOffset ?? 0) + bv.byteLength);
  const dec = new M.Decoder();
  const db = new M.DecoderBuffer();
  db.Init(new Int8Array(data.buffer, data.byteOffset, data.byteLength), data.byteLength);
  const mesh = new M.Mesh();
  const status = dec.DecodeBufferToMesh(db, mesh);
  M.destroy(db);
  if (!status.ok() || mesh.ptr === 0) fail(`Draco payload of bufferView ${ext.bufferView}: ${status.error_msg()}`);
  const points = mesh.num_points(), faces = mesh.num_faces();
  const columns = [];
  for (const id of Object.values(ext.attributes)) {
    const att = dec.GetAttributeByUniqueId(mesh, id);
    const fa = new M.DracoFloat32Array();
    dec.GetAttributeFloatForAllPoints(mesh, att, fa);
    const n = att.num_components(), col = new Float32Array(points * n);
    for (let i = 0; i < points * n; i++) col[i] = fa.GetValue(i);
    M.destroy(fa);
    columns.push({ n, col });
  }
  const keys = new Set();
  for (let i = 0; i < points; i++) {
    let k = '';
    for (const { n, col } of columns) for (let c = 0; c < n; c++) k += col[i * n + c] + ',';
    keys.add(k);
  }
  // Morph targets of a Draco primitive stay plain accessors.
  let distinct = keys.size;
  if ((prim.targets ?? []).length > 0) distinct = points;  // cannot join them to Draco's point order
  M.destroy(mesh); M.destroy(dec);
  return { vertices: points, distinct, triangles: faces };
}

function plainPrimitive(prim) {
  const attrs = Object.keys(prim.attributes).sort();
  const columns = attrs.map((n) => accessorElements(prim.attributes[n]));
  for (const t of prim.targets ?? [])
    for (const n of Object.keys(t).sort()) columns.push(accessorElements(t[n]));
  const vertices = doc.accessors[prim.attributes.POSITION].count;
  const keys = new Set();
  for (let i = 0; i < vertices; i++) keys.add(Buffer.concat(columns.map((c) => c[i])).toString('latin1'));
  const mode = prim.mode ?? 4;
  const corners = indexCount(prim, vertices);
  let misses = 0;
  if (mode === 4 && prim.indices !== undefined) {
    const fifo = [], inCache = new Set();
    for (const e of accessorElements(prim.indices)) {
      const i = e.length === 1 ? e.readUInt8(0) : e.length === 2 ? e.readUInt16LE(0) : e.readUInt32LE(0);
      if (inCache.has(i)) continue;
      misses++;
      fifo.push(i); inCache.add(i);
      if (fifo.length > 16) inCache.delete(fifo.shift());
    }
  }
  return { vertices, distinct: keys.size, triangles: mode === 4 ? corners / 3 : 0,
           misses, cached: mode === 4 && prim.indices !== undefined ? corners / 3 : 0 };
}

function countTextureSlots(v, key) {
  if (Array.isArray(v)) return v.reduce((s, x) => s + countTextureSlots(x, key), 0);
  if (v === null || typeof v !== 'object') return 0;
  let s = key !== undefined && /Texture$/.test(key) && typeof v.index === 'number' ? 1 : 0;
  for (const [k, x] of Object.entries(v)) s += countTextureSlots(x, k);
  return s;
}

let primitives = 0, morphTargets = 0, vertices = 0, distinctTuples = 0, triangles = 0;
let unindexed = 0, dracoPrimitives = 0, misses = 0, cachedTriangles = 0;
for (const mesh of doc.meshes ?? []) {
  for (const prim of mesh.primitives ?? []) {
    primitives++;
    morphTargets += (prim.targets ?? []).length;
    if (prim.indices === undefined && !prim.extensions?.KHR_draco_mesh_compression) unindexed++;
    const r = prim.extensions?.KHR_draco_mesh_compression ? (dracoPrimitives++, await dracoPrimitive(prim))
                                                           : plainPrimitive(prim);
    vertices += r.vertices; distinctTuples += r.distinct; triangles += r.triangles;
    misses += r.misses ?? 0; cachedTriangles += r.cached ?? 0;
  }
}
const len = (k) => (doc[k] ?? []).length;
console.log(JSON.stringify({
  file, meshes: len('meshes'), primitives, nodes: len('nodes'), skins: len('skins'),
  animations: len('animations'),
  channels: (doc.animations ?? []).reduce((s, a) => s + (a.channels ?? []).length, 0),
  morphTargets, cameras: len('cameras'), images: len('images'), textures: len('textures'),
  samplers: len('samplers'), materials: len('materials'),
  textureSlots: countTextureSlots(doc.materials ?? []),
  extensionsUsed: doc.extensionsUsed ?? [], triangles, vertices, distinctTuples, unindexed,
  dracoPrimitives,
  acmr: cachedTriangles > 0 ? Math.round((misses / cachedTriangles) * 1000) / 1000 : null,
}));
