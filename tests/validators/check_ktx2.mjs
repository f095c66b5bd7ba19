// Checks KTX2 files with ktx-parse (an independent KTX 2.0 reader) against what the test expects.
// Usage: node check_ktx2.mjs EXPECTED.json
// EXPECTED.json: {"files": [{"path", "format": "rgba16f"|"rgba32f", "size", "levels",
//                 "samples": [{"level", "face", "x", "y", "rgb": [r, g, b], "tolerance_rel"}]}]}
// Besides ktx-parse's view (format, sizes, faces, levels, DFD, texel values) the raw level index
// is read to check the layout rules ktx-parse does not enforce: mip data stored smallest mip
// first, every level's byteOffset a multiple of lcm(texel block size, 4), mipPadding shorter than
// that alignment, and the data ending the file.
import { readFileSync } from 'node:fs';
import { read, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_R32G32B32A32_SFLOAT } from 'ktx-parse';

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

function halfToFloat(h) {
  const s = h & 0x8000 ? -1 : 1;
  const e = (h >> 10) & 0x1f;
  const m = h & 0x3ff;
  if (e === 0) return s * m * 2 ** -24;
  if (e === 31) return m ? NaN : s * Infinity;
  return s * (1 + m / 1024) * 2 ** (e - 15);
}

for (const f of expected.files) {
  const bytes = new Uint8Array(readFileSync(f.path));
  const k = read(bytes);
  const half = f.format === 'rgba16f';
  const texelBytes = half ? 8 : 16;
  const align = half ? 8 : 16;  // lcm(texel block size, 4)
  const name = f.path.split('/').pop();
  check(k.vkFormat === (half ? VK_FORMAT_R16G16B16A16_SFLOAT : VK_FORMAT_R32G32B32A32_SFLOAT),
        `${name}: vkFormat ${k.vkFormat}`);
  check(k.typeSize === (half ? 2 : 4), `${name}: typeSize ${k.typeSize}`);
  check(k.pixelWidth === f.size && k.pixelHeight === f.size,
        `${name}: ${k.pixelWidth}x${k.pixelHeight}, expected ${f.size}`);
  check(k.pixelDepth === 0 && k.layerCount === 0, `${name}: depth ${k.pixelDepth} layers ${k.layerCount}`);
  check(k.faceCount === 6, `${name}: faceCount ${k.faceCount}`);
  check(k.supercompressionScheme === 0, `${name}: supercompression ${k.supercompressionScheme}`);
  check(k.levels.length === f.levels, `${name}: ${k.levels.length} levels, expected ${f.levels}`);
  const dfd = k.dataFormatDescriptor[0];
  check(dfd.colorModel === 1 && dfd.colorPrimaries === 1 && dfd.transferFunction === 1,
        `${name}: DFD model/primaries/transfer ${dfd.colorModel}/${dfd.colorPrimaries}/${dfd.transferFunction}`);
  check(dfd.bytesPlane[0] === texelBytes, `${name}: bytesPlane0 ${dfd.bytesPlane[0]}`);
  check(dfd.samples.length === 4, `${name}: ${dfd.samples.length} DFD samples`);
  const ids = [0, 1, 2, 15];
  dfd.samples.forEach((s, i) => {
    check((s.channelType & 0x0f) === ids[i] && (s.channelType & 0xc0) === 0xc0,
          `${name}: sample ${i} channelType 0x${s.channelType.toString(16)}`);
    check(s.bitOffset === i * texelBytes * 2 && s.bitLength === texelBytes * 2 - 1,
          `${name}: sample ${i} bits ${s.bitOffset}+${s.bitLength}`);
  });
  check(k.keyValue.KTXwriter !== undefined, `${name}: no KTXwriter key`);

  // The raw level index: 80 bytes of identifier + header + index, then 24 bytes per level.
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const raw = [];
  for (let l = 0; l < k.levels.length; l++) {
    const at = 80 + 24 * l;
    raw.push({
      offset: Number(view.getBigUint64(at, true)),
      length: Number(view.getBigUint64(at + 8, true)),
      uncompressed: Number(view.getBigUint64(at + 16, true)),
    });
  }
  raw.forEach((r, l) => {
    const s = Math.max(1, f.size >> l);
    check(r.offset % align === 0, `${name}: level ${l} offset ${r.offset} not a multiple of ${align}`);
    check(r.length === 6 * s * s * texelBytes && r.uncompressed === r.length,
          `${name}: level ${l} length ${r.length}, expected ${6 * s * s * texelBytes}`);
    check(k.levels[l].levelData.byteLength === r.length, `${name}: ktx-parse level ${l} length`);
    if (l + 1 < raw.length) {
      const next = raw[l + 1];  // the next smaller mip is stored before this one
      check(next.offset + next.length <= r.offset && r.offset - (next.offset + next.length) < align,
            `${name}: level ${l + 1} does not directly precede level ${l} (mipPadding)`);
    }
  });
  if (raw.length > 0) {
    check(raw[0].offset + raw[0].length === bytes.byteLength, `${name}: level 0 does not end the file`);
  }

  for (const smp of f.samples) {
    const s = Math.max(1, f.size >> smp.level);
    const data = k.levels[smp.level].levelData;
    const dv = new DataView(data.buffer, data.byteOffset, data.byteLength);
    const texel = ((smp.face * s + smp.y) * s + smp.x) * texelBytes;
    const got = [];
    for (let c = 0; c < 4; c++) {
      got.push(half ? halfToFloat(dv.getUint16(texel + 2 * c, true)) : dv.getFloat32(texel + 4 * c, true));
    }
    for (let c = 0; c < 3; c++) {
      const e = smp.rgb[c];
      check(Math.abs(got[c] - e) <= smp.tolerance_rel * Math.abs(e) + 1e-30,
            `${name}: level ${smp.level} face ${smp.face} (${smp.x}, ${smp.y}) channel ${c}: ${got[c]} vs ${e}`);
    }
    check(got[3] === 1, `${name}: alpha ${got[3]}`);
  }
  console.log(`${name}: ${k.pixelWidth}x${k.pixelHeight} x6 faces, ${k.levels.length} levels, ` +
              `offsets ${raw.map((r) => r.offset).join(',')}, ${f.samples.length} texels compared`);
}
console.log(`check_ktx2: ${checks - failures} checks ok, ${failures} failing`);
process.exit(failures === 0 && checks > 0 ? 0 : 1);
