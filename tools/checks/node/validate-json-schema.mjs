// SPDX-License-Identifier: Apache-2.0
// Validates a JSON file against a JSON Schema (draft 2020-12) with Ajv.
// Usage (from tools/checks/node so modules resolve): node validate-json-schema.mjs SCHEMA.json DATA.json
// Exit 0 valid, 1 invalid (errors on stderr), 2 usage/IO.
import fs from "node:fs";
import { createRequire } from "node:module";
const require = createRequire(process.cwd() + "/");
const Ajv2020 = require("ajv/dist/2020").default;
const [schemaPath, dataPath] = process.argv.slice(2);
if (!schemaPath || !dataPath) {
  console.error("usage: validate-json-schema.mjs SCHEMA.json DATA.json");
  process.exit(2);
}
let schema, data;
try {
  schema = JSON.parse(fs.readFileSync(schemaPath, "utf8"));
  data = JSON.parse(fs.readFileSync(dataPath, "utf8"));
} catch (e) {
  console.error(String(e));
  process.exit(2);
}
const ajv = new Ajv2020({ allErrors: true, strict: false });
const validate = ajv.compile(schema);
if (validate(data)) {
  console.log("valid");
  process.exit(0);
}
console.error(JSON.stringify(validate.errors, null, 2));
process.exit(1);
