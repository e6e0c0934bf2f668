// Validates api/openapi.yaml with a maintained OpenAPI validator and compiles every schema in it.
//   node validate_openapi.mjs --openapi api/openapi.yaml --modules <dir with node_modules of package.json>
// 1. @apidevtools/swagger-parser validate: the document against the OpenAPI 3.1 schema, every $ref
//    (job.schema.json included) resolved.
// 2. Ajv (JSON Schema 2020-12, the dialect of OpenAPI 3.1) in strict mode compiles every request, parameter
//    and response schema of the dereferenced document: unknown keywords, wrong types of keywords and
//    impossible combinations are errors.
// 3. The validator itself: a copy of the document with a response lacking its description must be refused,
//    so that a validator that accepts everything fails this test.
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1]]);
  return acc;
}, []));
const openapi = path.resolve(args.openapi);
const require = createRequire(path.join(path.resolve(args.modules), 'node_modules', 'x.js'));
const SwaggerParser = require('@apidevtools/swagger-parser');
const Ajv2020 = require('ajv/dist/2020').default;
const yaml = require('js-yaml');

let failures = 0;
const fail = (msg) => { failures += 1; console.error(`FAIL ${msg}`); };

// 1. structure and references
try {
  const api = await SwaggerParser.validate(openapi);
  console.log(`ok: ${path.basename(openapi)} is a valid OpenAPI ${api.openapi} document ` +
              `(${Object.keys(api.paths).length} paths, swagger-parser)`);
} catch (e) {
  fail(`swagger-parser: ${e.message}`);
}

// 2. every schema compiles under Ajv strict
const deref = await SwaggerParser.dereference(openapi);
const ajv = new Ajv2020({ strict: true, strictRequired: false, allErrors: true, validateFormats: false });
// OpenAPI 3.1 adds `example` to the schema object; x-… are extensions (x-presets in job.schema.json).
const extensions = new Set(['example']);
// The job schema is inlined wherever it is referenced: its $id would name several schemas at once.
const walk = (node) => {
  if (Array.isArray(node)) return node.forEach(walk);
  if (node === null || typeof node !== 'object') return;
  for (const key of Object.keys(node)) {
    if (key.startsWith('x-')) extensions.add(key);
    if ((key === '$id' || key === '$schema') && typeof node[key] === 'string') delete node[key];
    else walk(node[key]);
  }
};
walk(deref);
for (const k of extensions) ajv.addKeyword(k);
let compiled = 0;
const compile = (where, schema) => {
  try {
    ajv.compile(schema);
    compiled += 1;
  } catch (e) {
    fail(`${where}: ${e.message}`);
  }
};
let jsonResponses = 0;
for (const [p, item] of Object.entries(deref.paths)) {
  for (const [method, op] of Object.entries(item)) {
    if (typeof op !== 'object' || !op.responses) continue;
    for (const prm of op.parameters || []) if (prm.schema) compile(`${method} ${p} parameter ${prm.name}`, prm.schema);
    const body = op.requestBody?.content?.['application/json']?.schema;
    if (body) compile(`${method} ${p} request body`, body);
    for (const [status, r] of Object.entries(op.responses)) {
      const schema = r.content?.['application/json']?.schema;
      if (schema) {
        compile(`${method} ${p} ${status}`, schema);
        jsonResponses += 1;
      }
    }
  }
}
console.log(`ok: ${compiled} schemas compiled by Ajv 2020-12 strict (${jsonResponses} JSON responses)`);

// 3. the validator refuses a broken copy
const doc = yaml.load(fs.readFileSync(openapi, 'utf8'));
delete doc.paths['/healthz'].get.responses['200'].description;
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'grainflow-openapi-'));
fs.copyFileSync(path.join(path.dirname(openapi), 'job.schema.json'), path.join(dir, 'job.schema.json'));
const broken = path.join(dir, 'openapi.yaml');
fs.writeFileSync(broken, yaml.dump(doc));
try {
  await SwaggerParser.validate(broken);
  fail('swagger-parser accepted a response without its required description');
} catch (e) {
  console.log('ok: a broken copy (a response without description) is refused');
} finally {
  fs.rmSync(dir, { recursive: true, force: true });
}

if (failures) {
  console.error(`${failures} failure(s)`);
  process.exit(1);
}
