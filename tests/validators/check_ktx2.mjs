// Checks KTX2 files with ktx-parse (an independent KTX 2.0 reader) against what the test expects.
// Usage: node check_ktx2.mjs EXPECTED.json
// EXPECTED.json: {"files": [{"path", "format": "rgba16f"|"rgba32f"|"bc6h"|"astc_4x4_hdr",
//                 "supercompression": "none"|"zstd" (default none), "size", "levels",
//                 "samples": [{"level", "face", "x", "y", "rgb": [r, g, b], "tolerance_rel"}],
//                 "same_levels_as": path of a file whose (inflated) level bytes must be equal,
//                 "blocks_dump": path to write the inflated level bytes to (JSON of base64)}]}
// Besides ktx-parse's view (format, sizes, faces, levels, DFD, texel values) the raw level index
// is read to check the layout rules ktx-parse does not enforce: mip data stored smallest mip
// first, every level's byteOffset a multiple of lcm(texel block size, 4) (1 when supercompressed),
// mipPadding shorter than that alignment, and the data ending the file. Zstandard levels are
// inflated with fzstd (an independent zstd decoder) and must give uncompressedByteLength bytes.
import { readFileSync, writeFileSync } from 'node:fs';
import { decompress } from 'fzstd';
import {
  read, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_BC6H_UFLOAT_BLOCK,
  VK_FORMAT_ASTC_4x4_SFLOAT_BLOCK_EXT, KHR_SUPERCOMPRESSION_ZSTD, KHR_SUPERCOMPRESSION_NONE,
  KHR_DF_MODEL_ASTC,
} from 'ktx-parse';

const KHR_DF_MODEL_BC6H = 131;  // Khronos Data Format spec (ktx-parse 2.0 exports no name for it)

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

// The level bytes of a KTX2 file, inflated when supercompressed.
function levelBytes(k) {
  return k.levels.map((l) =>
    k.supercompressionScheme === KHR_SUPERCOMPRESSION_ZSTD ? decompress(l.levelData) : l.levelData);
}

const kFormats = {
  rgba16f: { vk: VK_FORMAT_R16G16B16A16_SFLOAT, typeSize: 2, block: 0, bytes: 8 },
  rgba32f: { vk: VK_FORMAT_R32G32B32A32_SFLOAT, typeSize: 4, block: 0, bytes: 16 },
  bc6h: { vk: VK_FORMAT_BC6H_UFLOAT_BLOCK, typeSize: 1, block: 4, bytes: 16, model: KHR_DF_MODEL_BC6H,
          qualifiers: 0x80, lower: 0 },
  astc_4x4_hdr: { vk: VK_FORMAT_ASTC_4x4_SFLOAT_BLOCK_EXT, typeSize: 1, block: 4, bytes: 16,
                  model: KHR_DF_MODEL_ASTC, qualifiers: 0xc0, lower: 0xbf800000 },
};

for (const f of expected.files) {
  const bytes = new Uint8Array(readFileSync(f.path));
  const k = read(bytes);
  const fmt = kFormats[f.format];
  const zstd = f.supercompression === 'zstd';
  const half = f.format === 'rgba16f';
  const texelBytes = fmt.bytes;
  const align = zstd ? 1 : fmt.bytes;  // lcm(texel block size, 4); 1 when supercompressed
  const name = f.path.split('/').pop();
  // Bytes of one face of face size s.
  const faceBytes = (s) => fmt.block ? Math.ceil(s / 4) ** 2 * 16 : s * s * texelBytes;
  check(k.vkFormat === fmt.vk, `${name}: vkFormat ${k.vkFormat}`);
  check(k.typeSize === fmt.typeSize, `${name}: typeSize ${k.typeSize}`);
  check(k.pixelWidth === f.size && k.pixelHeight === f.size,
        `${name}: ${k.pixelWidth}x${k.pixelHeight}, expected ${f.size}`);
  check(k.pixelDepth === 0 && k.layerCount === 0, `${name}: depth ${k.pixelDepth} layers ${k.layerCount}`);
  check(k.faceCount === 6, `${name}: faceCount ${k.faceCount}`);
  check(k.supercompressionScheme === (zstd ? KHR_SUPERCOMPRESSION_ZSTD : KHR_SUPERCOMPRESSION_NONE),
        `${name}: supercompression ${k.supercompressionScheme}`);
  check(k.globalData === null || k.globalData === undefined, `${name}: supercompression global data present`);
  check(k.levels.length === f.levels, `${name}: ${k.levels.length} levels, expected ${f.levels}`);
  const dfd = k.dataFormatDescriptor[0];
  check(dfd.colorPrimaries === 1 && dfd.transferFunction === 1,
        `${name}: DFD primaries/transfer ${dfd.colorPrimaries}/${dfd.transferFunction}`);
  check(dfd.bytesPlane[0] === texelBytes, `${name}: bytesPlane0 ${dfd.bytesPlane[0]}`);
  if (fmt.block) {
    check(dfd.colorModel === fmt.model, `${name}: DFD colorModel ${dfd.colorModel}`);
    check(dfd.texelBlockDimension.join(',') === '3,3,0,0',
          `${name}: texelBlockDimension ${dfd.texelBlockDimension}`);
    check(dfd.samples.length === 1, `${name}: ${dfd.samples.length} DFD samples`);
    const s = dfd.samples[0];
    check(s.channelType === fmt.qualifiers && s.bitOffset === 0 && s.bitLength === 127,
          `${name}: sample channelType 0x${s.channelType.toString(16)} bits ${s.bitOffset}+${s.bitLength}`);
    // ktx-parse reads the range as Int32 for SIGNED samples: compare the bit patterns.
    check((s.sampleLower >>> 0) === fmt.lower && (s.sampleUpper >>> 0) === 0x3f800000,
          `${name}: sample range ${s.sampleLower}..${s.sampleUpper}`);
  } else {
    check(dfd.colorModel === 1, `${name}: DFD colorModel ${dfd.colorModel}`);
    check(dfd.samples.length === 4, `${name}: ${dfd.samples.length} DFD samples`);
    const ids = [0, 1, 2, 15];
    dfd.samples.forEach((s, i) => {
      check((s.channelType & 0x0f) === ids[i] && (s.channelType & 0xc0) === 0xc0,
            `${name}: sample ${i} channelType 0x${s.channelType.toString(16)}`);
      check(s.bitOffset === i * texelBytes * 2 && s.bitLength === texelBytes * 2 - 1,
            `${name}: sample ${i} bits ${s.bitOffset}+${s.bitLength}`);
    });
  }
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
  const levels = levelBytes(k);
  raw.forEach((r, l) => {
    const s = Math.max(1, f.size >> l);
    const want = 6 * faceBytes(s);
    check(r.offset % align === 0, `${name}: level ${l} offset ${r.offset} not a multiple of ${align}`);
    check(r.uncompressed === want, `${name}: level ${l} uncompressedByteLength ${r.uncompressed}, expected ${want}`);
    check(zstd || r.length === want, `${name}: level ${l} length ${r.length}, expected ${want}`);
    check(levels[l].byteLength === want, `${name}: level ${l} inflates to ${levels[l].byteLength} bytes`);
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
  if (f.same_levels_as) {
    const other = levelBytes(read(new Uint8Array(readFileSync(f.same_levels_as))));
    check(other.length === levels.length, `${name}: level count differs from ${f.same_levels_as}`);
    levels.forEach((l, i) => {
      const o = other[i];
      check(o !== undefined && o.byteLength === l.byteLength && o.every((b, j) => b === l[j]),
            `${name}: level ${i} bytes differ from ${f.same_levels_as}`);
    });
  }
  if (f.blocks_dump) {
    writeFileSync(f.blocks_dump, JSON.stringify(levels.map((l) => Buffer.from(l).toString('base64'))));
  }

  for (const smp of f.samples || []) {
    const s = Math.max(1, f.size >> smp.level);
    const data = levels[smp.level];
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
              `${f.format}${zstd ? ' zstd' : ''}, offsets ${raw.map((r) => r.offset).join(',')}, ` +
              `${(f.samples || []).length} texels compared`);
}
console.log(`check_ktx2: ${checks - failures} checks ok, ${failures} failing`);
process.exit(failures === 0 && checks > 0 ? 0 : 1);
