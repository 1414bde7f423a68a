#!/usr/bin/env node
// SPDX-License-Identifier: Apache-2.0
// meshpost's independent Draco check: decode a .drc with Google's npm draco3d (WASM)
// and print a JSON summary {geometry, points, faces, attributes, bboxMin, bboxMax}.
// Usage (cwd = tools/checks/node so that draco3d resolves): node draco-decode.mjs FILE.drc
// Exit: 0 ok, 1 decode failure, 2 usage/IO or draco3d missing (run tools/setup.sh).
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(path.join(process.cwd(), 'noop.js'));
let draco3d;
try { draco3d = require('draco3d'); } catch {
  console.error('cannot load draco3d from ' + process.cwd() + ': run tools/setup.sh'); process.exit(2);
}
const file = process.argv[2];
if (!file) { console.error('usage: draco-decode.mjs FILE.drc'); process.exit(2); }
let data;
try { data = fs.readFileSync(file); } catch (e) { console.error(e.message); process.exit(2); }

const M = await draco3d.createDecoderModule({});
const dec = new M.Decoder();
const buf = new M.DecoderBuffer();
buf.Init(new Int8Array(data.buffer, data.byteOffset, data.byteLength), data.byteLength);
const type = dec.GetEncodedGeometryType(buf);
let geom, status;
if (type === M.TRIANGULAR_MESH) { geom = new M.Mesh(); status = dec.DecodeBufferToMesh(buf, geom); }
else if (type === M.POINT_CLOUD) { geom = new M.PointCloud(); status = dec.DecodeBufferToPointCloud(buf, geom); }
else { console.error(`${file}: not a Draco bitstream`); process.exit(1); }
M.destroy(buf);
if (!status.ok() || geom.ptr === 0) { console.error(`${file}: decode failed: ${status.error_msg()}`); process.exit(1); }

const names = {};
for (const n of ['POSITION', 'NORMAL', 'COLOR', 'TEX_COORD', 'GENERIC']) names[M[n]] = n;
const nPoints = geom.num_points();
const nFaces = type === M.TRIANGULAR_MESH ? geom.num_faces() : 0;
const attributes = [];
for (let i = 0; i < geom.num_attributes(); i++) {
  const a = dec.GetAttribute(geom, i);
  attributes.push({ type: names[a.attribute_type()] ?? a.attribute_type(), components: a.num_components() });
}
const pa = dec.GetAttribute(geom, dec.GetAttributeId(geom, M.POSITION));
const fa = new M.DracoFloat32Array();
dec.GetAttributeFloatForAllPoints(geom, pa, fa);
const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
for (let i = 0; i < nPoints; i++)
  for (let k = 0; k < 3; k++) { const v = fa.GetValue(3 * i + k); if (v < min[k]) min[k] = v; if (v > max[k]) max[k] = v; }
M.destroy(fa);
console.log(JSON.stringify({ file, geometry: type === M.TRIANGULAR_MESH ? 'mesh' : 'point_cloud',
  points: nPoints, faces: nFaces, attributes, bboxMin: min, bboxMax: max }));
M.destroy(geom); M.destroy(dec);
