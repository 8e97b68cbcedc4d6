#!/usr/bin/env node
// Validates glTF 2.0 files (.gltf / .glb) with the Khronos glTF Validator installed by
// tools/install-gltf-validator.sh (in ${GIM_NPM_CACHE:-$HOME/.cache/gim-npm}).
// Prints "<path>: N errors, M warnings" per file, then each error (and warning) message.
// Exit status: 0 all valid, 1 some file has errors, 2 usage or unreadable file,
// 77 the validator is not installed (ctest's SKIP_RETURN_CODE).
import { createRequire } from 'node:module';
import { readFileSync, existsSync } from 'node:fs';
import { homedir } from 'node:os';
import { join, resolve, dirname } from 'node:path';

const files = process.argv.slice(2);
if (files.length === 0 || files.includes('--help')) {
  console.error('usage: node tools/gltf-validate.mjs FILE.glb|FILE.gltf ...');
  process.exit(files.length === 0 ? 2 : 0);
}
const cache = process.env.GIM_NPM_CACHE || join(homedir(), '.cache', 'gim-npm');
const packageJson = join(cache, 'node_modules', 'gltf-validator', 'package.json');
if (!existsSync(packageJson)) {
  console.error(`gltf-validate: gltf-validator is not installed in ${cache} (run tools/install-gltf-validator.sh)`);
  process.exit(77);
}
const validator = createRequire(packageJson)('gltf-validator');

let status = 0;
for (const file of files) {
  let bytes;
  try {
    bytes = new Uint8Array(readFileSync(file));
  } catch (e) {
    console.error(`${file}: cannot read (${e.code || e.message})`);
    status = Math.max(status, 2);
    continue;
  }
  const full = resolve(file);
  let report;
  try {
    report = await validator.validateBytes(bytes, {
      uri: file,
      maxIssues: 0,
      writeTimestamp: false,
      externalResourceFunction: (uri) => new Promise((ok, fail) => {
        try { ok(new Uint8Array(readFileSync(resolve(dirname(full), decodeURIComponent(uri))))); }
        catch (e) { fail(e.toString()); }
      }),
    });
  } catch (e) {
    console.log(`${file}: not a glTF asset (${e})`);
    status = Math.max(status, 1);
    continue;
  }
  const issues = report.issues;
  console.log(`${file}: ${issues.numErrors} errors, ${issues.numWarnings} warnings`);
  for (const m of issues.messages) {
    if (m.severity > 1) continue;  // 0 error, 1 warning, 2 information, 3 hint
    console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code} at ${m.pointer || '/'}: ${m.message}`);
  }
  if (issues.numErrors > 0) status = Math.max(status, 1);
}
process.exit(status);
