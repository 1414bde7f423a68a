#!/usr/bin/env node
// SPDX-License-Identifier: Apache-2.0
// meshpost's glTF check: validate one .gltf/.glb with the Khronos glTF-Validator
// (npm gltf-validator) and print a one-line JSON summary
//   {file, errors, warnings, infos, hints, generator, extensionsUsed, triangles, vertices, messages}
// where messages lists the errors and warnings (code, pointer, message).
// Usage (cwd = tools/checks/node so that gltf-validator resolves): node validate-gltf.mjs FILE
// Exit: 0 no errors, 1 errors, 2 usage/IO or gltf-validator missing (run tools/setup.sh).
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(path.join(process.cwd(), 'noop.js'));
let validator;
try { validator = require('gltf-validator'); } catch {
  console.error('cannot load gltf-validator from ' + process.cwd() + ': run tools/setup.sh'); process.exit(2);
}
const file = process.argv[2];
if (!file) { console.error('usage: validate-gltf.mjs FILE'); process.exit(2); }
let bytes;
try { bytes = new Uint8Array(fs.readFileSync(file)); } catch (e) { console.error(e.message); process.exit(2); }
const dir = path.dirname(path.resolve(file));
let report;
try {
  report = await validator.validateBytes(bytes, {
    uri: path.basename(file), maxIssues: 0, writeTimestamp: false,
    externalResourceFunction: (uri) => new Promise((resolve, reject) =>
      fs.readFile(path.resolve(dir, decodeURIComponent(uri)), (err, data) =>
        err ? reject(err.toString()) : resolve(new Uint8Array(data)))),
  });
} catch (e) { console.error(`${file}: validator rejected input: ${e}`); process.exit(2); }
const is = report.issues, info = report.info || {};
console.log(JSON.stringify({
  file, errors: is.numErrors, warnings: is.numWarnings, infos: is.numInfos, hints: is.numHints,
  generator: info.generator ?? null, extensionsUsed: info.extensionsUsed ?? [],
  triangles: info.totalTriangleCount ?? null, vertices: info.totalVertexCount ?? null,
  messages: is.messages.filter((m) => m.severity <= 1)
    .map((m) => ({ code: m.code, severity: m.severity, pointer: m.pointer ?? '', message: m.message })),
}));
process.exit(is.numErrors > 0 ? 1 : 0);
