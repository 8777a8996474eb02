// Validate glTF/GLB files with Khronos' glTF-Validator (npm gltf-validator).
// Usage: node validate.cjs FILE...   Prints one JSON line per file with the
// issue counts; exits 1 if any file has errors.
const fs = require("fs");
const path = require("path");
const validator = require("gltf-validator");

async function check(file) {
  const data = new Uint8Array(fs.readFileSync(file));
  const dir = path.dirname(file);
  const report = await validator.validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 100,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        try {
          resolve(new Uint8Array(fs.readFileSync(path.join(dir, decodeURIComponent(uri)))));
        } catch (e) {
          reject(e.toString());
        }
      }),
  });
  const errors = report.issues.messages.filter((m) => m.severity === 0);
  console.log(JSON.stringify({
    file,
    errors: report.issues.numErrors,
    warnings: report.issues.numWarnings,
    infos: report.issues.numInfos,
    messages: errors.concat(report.issues.messages.filter((m) => m.severity === 1)).slice(0, 20),
  }));
  return report.issues.numErrors;
}

(async () => {
  let failed = 0;
  for (const f of process.argv.slice(2)) {
    if ((await check(f)) > 0) failed++;
  }
  process.exit(failed ? 1 : 0);
})();
