// Validates a glTF file with the Khronos glTF-Validator (npm gltf-validator), loading every image
// it references, and checks its EXT_lights_image_based light against what the test expects.
// Usage: node check_gltf.mjs FILE.gltf EXPECTED.json
// EXPECTED.json: {"mips": N, "size": S0, "irradiance_coefficients": [[r, g, b] x 9],
//                 "tolerance_rel": t}
import { readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import validator from 'gltf-validator';

const file = process.argv[2];
const expected = JSON.parse(readFileSync(process.argv[3], 'utf8'));
const bytes = new Uint8Array(readFileSync(file));
let failures = 0;
let checks = 0;
function check(ok, what) {
  checks++;
  if (!ok) {
    failures++;
    console.error('FAIL: ' + what);
  }
}

const report = await validator.validateBytes(bytes, {
  uri: file,
  externalResourceFunction: (uri) =>
    new Promise((resolve, reject) => {
      try {
        resolve(new Uint8Array(readFileSync(join(dirname(file), decodeURIComponent(uri)))));
      } catch (e) {
        reject(e.toString());
      }
    }),
});
const issues = report.issues;
for (const m of issues.messages) {
  console.log(`validator: severity ${m.severity} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
}
check(issues.numErrors === 0, `gltf-validator reports ${issues.numErrors} errors`);
check(issues.numWarnings === 0, `gltf-validator reports ${issues.numWarnings} warnings`);
const images = report.info?.resources?.filter((r) => r.storage === 'external' && r.mimeType === 'image/png') ?? [];
check(images.length === 6 * expected.mips, `validator loaded ${images.length} PNG images, expected ${6 * expected.mips}`);
for (const r of images) {
  const s = r.image?.width;
  check(r.image && r.image.width === r.image.height && r.image.format === 'rgba',
        `${r.uri}: ${JSON.stringify(r.image)} is not a square 4-channel (RGBD) image`);
  if (s === undefined) continue;
}

const g = JSON.parse(new TextDecoder().decode(bytes));
check(g.extensionsUsed?.includes('EXT_lights_image_based'), 'extensionsUsed lacks EXT_lights_image_based');
const light = g.extensions?.EXT_lights_image_based?.lights?.[0];
check(light !== undefined, 'no EXT_lights_image_based light');
if (light) {
  check(g.scenes[g.scene].extensions.EXT_lights_image_based.light === 0, 'scene does not use light 0');
  check(light.specularImageSize === expected.size, `specularImageSize ${light.specularImageSize}`);
  check(light.specularImages.length === expected.mips, `${light.specularImages.length} mips`);
  light.specularImages.forEach((faces, m) => {
    check(faces.length === 6, `mip ${m} has ${faces.length} faces`);
    for (const index of faces) {
      const uri = g.images[index].uri;
      const res = images.find((r) => r.uri === uri);
      check(res && res.image.width === Math.max(1, expected.size >> m),
            `mip ${m} image ${uri} is ${res?.image?.width} wide, expected ${expected.size >> m}`);
    }
  });
  check(light.irradianceCoefficients.length === 9, 'irradianceCoefficients is not 9 x 3');
  light.irradianceCoefficients.forEach((c, k) => {
    for (let ch = 0; ch < 3; ch++) {
      const e = expected.irradiance_coefficients[k][ch];
      check(c.length === 3 && Math.abs(c[ch] - e) <= expected.tolerance_rel * Math.abs(e) + 1e-300,
            `irradianceCoefficients[${k}][${ch}] ${c[ch]} vs ${e}`);
    }
  });
}
console.log(`check_gltf: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ` +
            `${issues.numInfos} infos, ${issues.numHints} hints; ${images.length} images; ` +
            `${checks - failures} checks ok, ${failures} failing`);
process.exit(failures === 0 && checks > 0 ? 0 : 1);
