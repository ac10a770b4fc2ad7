// node validate_glb.mjs FILE.glb — the Khronos glTF validator; exits 1 on any error.
import fs from 'node:fs';
import validator from 'gltf-validator';

const file = process.argv[2];
const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)));
const { numErrors, numWarnings, messages } = report.issues;
for (const m of messages.slice(0, 20)) console.log(`${m.severity === 0 ? 'error' : 'note'} ${m.code}: ${m.message} (${m.pointer || ''})`);
console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings (Khronos glTF validator ${report.validatorVersion})`);
process.exit(numErrors === 0 ? 0 : 1);
