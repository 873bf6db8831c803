// Runs the Khronos glTF validator (npm gltf-validator) on each file given and prints one line per
// file: its numbers of errors, warnings, infos and hints, then every error and warning.
// usage: node validate_gltf.js VALIDATOR_MODULE_DIR FILE...
// Exit code: 0 when no file has an error or a warning, 1 otherwise, 2 on a usage problem.
'use strict';
const fs = require('fs');
const path = require('path');

const [moduleDir, ...files] = process.argv.slice(2);
if (!moduleDir || files.length === 0) {
  console.error('usage: node validate_gltf.js VALIDATOR_MODULE_DIR FILE...');
  process.exit(2);
}
const validator = require(path.resolve(moduleDir));

(async () => {
  let bad = 0;
  for (const file of files) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      maxIssues: 0,
      writeTimestamp: false,
      // resources must be embedded: any external reference is reported as missing
      externalResourceFunction: (uri) => Promise.reject(new Error('external resource ' + uri)),
    });
    const i = report.issues;
    console.log(`${path.basename(file)}: ${i.numErrors} errors, ${i.numWarnings} warnings, ` +
                `${i.numInfos} infos, ${i.numHints} hints`);
    for (const m of i.messages)
      if (m.severity <= 1)
        console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code} at ${m.pointer || m.offset}: ${m.message}`);
    if (i.numErrors > 0 || i.numWarnings > 0) bad += 1;
  }
  process.exit(bad ? 1 : 0);
})().catch((e) => {
  console.error('validate_gltf.js: ' + e);
  process.exit(1);
});
