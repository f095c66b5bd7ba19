// Checks Kubernetes manifests offline against the Kubernetes API schemas, with two independent
// readers of the same OpenAPI definitions (npm kubernetes-models, pinned in package-lock.json):
//   1. the JSON-schema validator of every object's kind (kubernetes-models' Model.validate(): types,
//      required fields, enums, int32/int64 formats, ...);
//   2. unknown fields, which those schemas allow (the API server rejects them under strict field
//      validation, which kubectl asks for by default): every object is type-checked as an
//      object literal of its kind's TypeScript interface (kubernetes-models' .d.ts) by the
//      TypeScript compiler, whose excess-property check names any field the kind does not have.
// Also: YAML syntax and duplicate keys (yaml), and that every apiVersion/kind is a built-in kind.
// Usage: node check_k8s.mjs FILE_OR_DIR...   (a directory: its *.yaml and *.yml files)
// Exit 0 when every object passes; else 1, with one line per problem naming file, object and path.
import { readFileSync, readdirSync, statSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseAllDocuments } from 'yaml';
import ts from 'typescript';

const here = dirname(fileURLToPath(import.meta.url));
const inputs = process.argv.slice(2);
if (inputs.length === 0) {
  console.error('usage: node check_k8s.mjs FILE_OR_DIR...');
  process.exit(2);
}
const files = [];
for (const a of inputs) {
  if (statSync(a).isDirectory()) {
    for (const f of readdirSync(a).sort()) if (/\.ya?ml$/.test(f)) files.push(join(a, f));
  } else {
    files.push(a);
  }
}

let failures = 0;
function fail(what) {
  failures++;
  console.error('FAIL: ' + what);
}

// apiVersion "apps/v1" -> module "kubernetes-models/apps/v1"; "v1" -> "kubernetes-models/v1".
const moduleOf = (apiVersion) => 'kubernetes-models/' + apiVersion;

const objects = [];  // {file, index, name, kind, apiVersion, data}
for (const file of files) {
  const docs = parseAllDocuments(readFileSync(file, 'utf8'), { uniqueKeys: true, prettyErrors: true });
  docs.forEach((doc, index) => {
    for (const e of doc.errors) fail(`${file}: document ${index}: YAML: ${e.message}`);
    if (doc.errors.length) return;
    const data = doc.toJS({ maxAliasCount: 0 });
    if (data === null || data === undefined) return;  // an empty document (a trailing ---)
    const name = `${data.kind ?? '?'} ${data.metadata?.namespace ?? ''}/${data.metadata?.name ?? '?'}`;
    if (typeof data.apiVersion !== 'string' || typeof data.kind !== 'string') {
      fail(`${file}: document ${index}: no apiVersion or kind`);
      return;
    }
    objects.push({ file, index, name, kind: data.kind, apiVersion: data.apiVersion, data });
  });
}

// 1. JSON schema of the kind.
for (const o of objects) {
  let mod;
  try {
    mod = await import(moduleOf(o.apiVersion));
  } catch {
    fail(`${o.file}: ${o.name}: apiVersion ${o.apiVersion} is not a built-in Kubernetes API group/version`);
    o.unknown = true;
    continue;
  }
  const Model = mod[o.kind];
  if (typeof Model !== 'function' || Model.kind !== o.kind) {
    fail(`${o.file}: ${o.name}: kind ${o.kind} is not in ${o.apiVersion}`);
    o.unknown = true;
    continue;
  }
  try {
    new Model(o.data).validate();
  } catch (e) {
    const details = (e.errors ?? []).map((x) => `${x.instancePath || '/'} ${x.message ?? x.keyword}`);
    fail(`${o.file}: ${o.name}: schema: ${details.length ? details.join('; ') : e.message}`);
  }
}

// 2. Unknown fields: one virtual TypeScript file with one typed constant per object.
const known = objects.filter((o) => !o.unknown);
const lines = [];
const starts = [];  // first line (0-based) of each object's literal
known.forEach((o, i) => {
  lines.push(`import type { I${o.kind} as T${i} } from "${moduleOf(o.apiVersion)}/${o.kind}";`);
});
known.forEach((o, i) => {
  starts.push(lines.length);
  lines.push(...`export const o${i}: T${i} = ${JSON.stringify(o.data, null, 2)};`.split('\n'));
});
const virtualPath = resolve(here, '__k8s_manifests__.ts');
const source = lines.join('\n') + '\n';
const options = {
  strict: true,
  noEmit: true,
  skipLibCheck: true,
  target: ts.ScriptTarget.ES2020,
  module: ts.ModuleKind.ESNext,
  moduleResolution: ts.ModuleResolutionKind.Bundler,
  types: [],
};
const host = ts.createCompilerHost(options);
const getSourceFile = host.getSourceFile.bind(host);
host.getSourceFile = (f, lang, ...rest) =>
  resolve(f) === virtualPath ? ts.createSourceFile(f, source, lang) : getSourceFile(f, lang, ...rest);
const fileExists = host.fileExists.bind(host);
host.fileExists = (f) => resolve(f) === virtualPath || fileExists(f);
const readFile = host.readFile.bind(host);
host.readFile = (f) => (resolve(f) === virtualPath ? source : readFile(f));
if (known.length) {
  const program = ts.createProgram([virtualPath], options, host);
  const diagnostics = ts.getPreEmitDiagnostics(program);
  for (const d of diagnostics) {
    const text = ts.flattenDiagnosticMessageText(d.messageText, '\n  ');
    if (!d.file || resolve(d.file.fileName) !== virtualPath) {
      fail(`TypeScript: ${text}`);
      continue;
    }
    const { line } = d.file.getLineAndCharacterOfPosition(d.start ?? 0);
    let i = starts.length - 1;
    while (i > 0 && starts[i] > line) i--;
    const o = known[i];
    if (line < starts[0]) {
      fail(`TypeScript (types of ${lines[line]}): ${text}`);
      continue;
    }
    const at = lines[line].trim().replace(/,$/, '');
    fail(`${o.file}: ${o.name}: field check: ${text} (at ${at})`);
  }
}

console.log(`check_k8s: ${objects.length} objects in ${files.length} files, ${failures} problems`);
process.exit(failures ? 1 : 0);
