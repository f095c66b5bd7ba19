// Decodes probebake's image outputs with three.js's own loaders (an independent reader):
// RGBELoader for Radiance .hdr (RGBE), RGBMLoader (with its bundled UPNG PNG decoder) for RGBM
// PNG. Usage: node check_images.mjs REQUEST.json
// REQUEST.json: {"files": [{"path", "kind": "rgbe"|"rgbm", "range" (rgbm), "out"}]}
// For each file it writes `out`: the decoded pixels as little-endian float32 RGB, rows from the
// top of the image as the file stores them, and prints one JSON line {path, width, height}.
// The test compares the values; this script only fails on a file the loaders refuse.
import { readFileSync, writeFileSync } from 'node:fs';
import { FloatType } from 'three';
import { RGBELoader } from 'three/examples/jsm/loaders/RGBELoader.js';
import { RGBMLoader } from 'three/examples/jsm/loaders/RGBMLoader.js';

const request = JSON.parse(readFileSync(process.argv[2], 'utf8'));
let failures = 0;
for (const f of request.files) {
  try {
    const bytes = readFileSync(f.path);
    const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
    let tex;
    if (f.kind === 'rgbe') {
      tex = new RGBELoader().setDataType(FloatType).parse(buffer);
    } else if (f.kind === 'rgbm') {
      tex = new RGBMLoader().setDataType(FloatType).setMaxRange(f.range).parse(buffer);
    } else {
      throw new Error('unknown kind ' + f.kind);
    }
    const n = tex.width * tex.height;
    const rgb = new Float32Array(3 * n);
    for (let i = 0; i < n; i++) {
      for (let c = 0; c < 3; c++) rgb[3 * i + c] = tex.data[4 * i + c];
    }
    writeFileSync(f.out, Buffer.from(rgb.buffer));
    console.log(JSON.stringify({ path: f.path, width: tex.width, height: tex.height }));
  } catch (e) {
    failures++;
    console.error('FAIL: ' + f.path + ': ' + e.message);
  }
}
process.exit(failures === 0 && request.files.length > 0 ? 0 : 1);
