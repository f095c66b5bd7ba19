// Checks RGBA32F DDS cubes with parse-dds (an independent DDS reader; it reads DX10 cubes of
// DXGI_FORMAT_R32G32B32A32_FLOAT only) against what the test expects.
// Usage: node check_dds.mjs EXPECTED.json
// EXPECTED.json: {"files": [{"path", "size", "levels",
//                 "samples": [{"level", "face", "x", "y", "rgb": [r, g, b]}]}]}
// parse-dds lists a cube's images face by face, log2(size) + 1 per face whatever the mip count
// (the images past the file's mip count repeat the last offset), so image (face, level) is
// images[face * (log2(size) + 1) + level].
import { readFileSync } from 'node:fs';
import parseDds from 'parse-dds';

const expected = JSON.parse(readFileSync(process.argv[2], 'utf8'));
let failures = 0;
let checks = 0;
function check(ok, what) {
  checks++;
  if (!ok) {
    failures++;
    console.error('FAIL: ' + what);
  }
}

for (const f of expected.files) {
  const buf = readFileSync(f.path);
  const ab = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
  const name = f.path.split('/').pop();
  const dds = parseDds(ab);
  check(dds.format === 'rgba32f', `${name}: format ${dds.format}`);
  check(dds.cubemap === true, `${name}: not a cube map`);
  check(dds.shape[0] === f.size && dds.shape[1] === f.size, `${name}: shape ${dds.shape}`);
  const perFace = Math.log2(f.size) + 1;
  check(dds.images.length === 6 * perFace, `${name}: ${dds.images.length} images`);
  const header = new DataView(ab, 0, 148);
  check(header.getUint32(28, true) === f.levels, `${name}: dwMipMapCount ${header.getUint32(28, true)}`);
  const last = dds.images[5 * perFace + f.levels - 1];
  check(last.offset + last.length === ab.byteLength, `${name}: the last face's last mip does not end the file`);
  for (const s of f.samples) {
    const img = dds.images[s.face * perFace + s.level];
    const size = Math.max(1, f.size >> s.level);
    check(img.shape[0] === size, `${name}: face ${s.face} level ${s.level} is ${img.shape[0]} wide`);
    const dv = new DataView(ab, img.offset, img.length);
    const at = (s.y * size + s.x) * 16;
    for (let c = 0; c < 3; c++) {
      const got = dv.getFloat32(at + 4 * c, true);
      check(got === s.rgb[c], `${name}: face ${s.face} level ${s.level} (${s.x}, ${s.y}) c${c}: ${got} vs ${s.rgb[c]}`);
    }
    check(dv.getFloat32(at + 12, true) === 1, `${name}: alpha`);
  }
  console.log(`${name}: ${dds.shape[0]}x${dds.shape[1]} cube, ${f.levels} mips, ${f.samples.length} texels compared`);
}
console.log(`check_dds: ${checks - failures} checks ok, ${failures} failing`);
process.exit(failures === 0 && checks > 0 ? 0 : 1);
