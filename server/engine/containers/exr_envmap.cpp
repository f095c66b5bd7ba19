// The OpenEXR cube environment map (OpenEXR's ImfEnvmap.h): a w x 6w image, faces stacked in the
// order +X, -X, +Y, -Y, +Z, -Z, with the `envmap` attribute ENVMAP_CUBE. OpenEXR orients each face
// its own way (CONVENTIONS.md: mirrored relative to GL / D3D), so every texel is placed with
// OpenEXR's own addressing functions (Imf::CubeMap::direction, pixelPosition): the in-face pixel
// (px, py) shows the direction OpenEXR gives it at the centre of that pixel's cell, which is the
// centre of exactly one canonical texel of the same face.
#include <Imath/ImathBox.h>
#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfEnvmap.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfTileDescription.h>
#include <OpenEXR/ImfTiledOutputFile.h>

#include <algorithm>
#include <exception>

#include "engine/base/errors.h"
#include "engine/containers/containers.h"
#include "engine/image/image.h"

namespace probebake::engine {

TexelAddress ExrFaceTexelToCubeTexel(int face, int px, int py, int s) {
  if (s == 1) return {face, 0, 0};
  const Imath::Box2i dw(Imath::V2i(0, 0), Imath::V2i(s - 1, 6 * s - 1));
  // OpenEXR maps in-face positions 0 .. s-1 linearly onto face coordinates -1 .. 1; the centre of
  // pixel cell (px, py), at face coordinate 2 (px + 0.5) / s - 1, is position (px + 0.5)(s-1)/s.
  const float k = static_cast<float>(s - 1) / static_cast<float>(s);
  const Imath::V3f d = Imf::CubeMap::direction(
      static_cast<Imf::CubeMapFace>(face), dw,
      Imath::V2f((static_cast<float>(px) + 0.5f) * k, (static_cast<float>(py) + 0.5f) * k));
  return VectorToTexel(glm::dvec3(d.x, d.y, d.z), s);
}

namespace {

// One level of the file as RGB floats, width w, height h.
struct Plane {
  int w = 0;
  int h = 0;
  std::vector<float> rgb;
};

Plane CubeToExrPlane(const CubeMap& cube) {
  const int s = cube.size;
  Plane p{s, 6 * s, std::vector<float>(static_cast<std::size_t>(s) * 6 * s * 3)};
  const Imath::Box2i dw(Imath::V2i(0, 0), Imath::V2i(s - 1, 6 * s - 1));
  for (int f = 0; f < kFaceCount; ++f) {
    for (int py = 0; py < s; ++py) {
      for (int px = 0; px < s; ++px) {
        const TexelAddress a = ExrFaceTexelToCubeTexel(f, px, py, s);
        const Imath::V2f pos =
            Imf::CubeMap::pixelPosition(static_cast<Imf::CubeMapFace>(f), dw,
                                        Imath::V2f(static_cast<float>(px), static_cast<float>(py)));
        const int x = static_cast<int>(pos.x + 0.5f);
        const int y = static_cast<int>(pos.y + 0.5f);
        const float* src = cube.Texel(a.face, a.i, a.j);
        float* dst = &p.rgb[(static_cast<std::size_t>(y) * s + x) * 3];
        dst[0] = src[0];
        dst[1] = src[1];
        dst[2] = src[2];
      }
    }
  }
  return p;
}

// Below face size 1 OpenEXR's chain goes on (1 x 3, 1 x 1); those levels are no cube: each row
// is the mean of rows 2y and 2y + 1 of the level above (ROUND_DOWN drops a last odd row).
Plane HalveRows(const Plane& a) {
  Plane p{1, std::max(1, a.h / 2), {}};
  p.rgb.assign(static_cast<std::size_t>(p.h) * 3, 0.0f);
  for (int y = 0; y < p.h; ++y) {
    for (int c = 0; c < 3; ++c) {
      const float v0 = a.rgb[static_cast<std::size_t>(2 * y) * 3 + c];
      const float v1 = 2 * y + 1 < a.h ? a.rgb[static_cast<std::size_t>(2 * y + 1) * 3 + c] : v0;
      p.rgb[static_cast<std::size_t>(y) * 3 + c] = 0.5f * (v0 + v1);
    }
  }
  return p;
}

}  // namespace

std::int64_t WriteExrEnvmapCube(OutputFiles& files, const std::string& path,
                                std::span<const CubeMap> mips, PixelType pixel) {
  if (mips.empty()) throw EngineError(ErrorCode::kInvalidSpec, path + ": no mips to write");
  const int s0 = mips[0].size;
  const bool chain = mips.size() > 1;
  // The planes of every level OpenEXR's chain has: the given mips, then solid-angle reductions of
  // the last one down to face size 1, then the row halvings.
  std::vector<Plane> planes;
  if (!chain) {
    planes.push_back(CubeToExrPlane(mips[0]));
  } else {
    if ((s0 & (s0 - 1)) != 0) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        path + ": a mipmapped cube envmap needs a power-of-two face size, got " +
                            std::to_string(s0));
    }
    CubeMap last;
    for (std::size_t i = 0; i < mips.size(); ++i) {
      if (mips[i].size != std::max(1, s0 >> i)) {
        throw EngineError(
            ErrorCode::kInvalidSpec,
            path + ": mip " + std::to_string(i) + " has face size " + std::to_string(mips[i].size));
      }
      planes.push_back(CubeToExrPlane(mips[i]));
    }
    last = mips.back();
    while (last.size > 1) {
      last = DownsampleSolidAngle(last);
      planes.push_back(CubeToExrPlane(last));
    }
    while (planes.back().h > 1) planes.push_back(HalveRows(planes.back()));
  }

  const bool half = pixel == PixelType::kHalf;
  const Imf::PixelType type = half ? Imf::HALF : Imf::FLOAT;
  Imf::Header header(s0, 6 * s0);
  header.compression() = Imf::ZIP_COMPRESSION;
  for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(type));
  Imf::addEnvmap(header, Imf::ENVMAP_CUBE);
  const int tile = std::min(s0, 64);
  header.setTileDescription(
      Imf::TileDescription(static_cast<unsigned>(tile), static_cast<unsigned>(tile),
                           chain ? Imf::MIPMAP_LEVELS : Imf::ONE_LEVEL, Imf::ROUND_DOWN));
  std::int64_t clamped = 0;
  // Encoded in memory: OpenEXR's own string stream, the same bytes as its file stream.
  Imf::StdOSStream stream;
  try {
    Imf::TiledOutputFile out(stream, header, 1);
    if (out.numLevels() != static_cast<int>(planes.size())) {
      throw EngineError(ErrorCode::kInternal, path + ": OpenEXR expects " +
                                                  std::to_string(out.numLevels()) +
                                                  " levels, have " + std::to_string(planes.size()));
    }
    for (int l = 0; l < out.numLevels(); ++l) {
      const Plane& p = planes[static_cast<std::size_t>(l)];
      if (out.levelWidth(l) != p.w || out.levelHeight(l) != p.h) {
        throw EngineError(ErrorCode::kInternal,
                          path + ": level " + std::to_string(l) + " size mismatch");
      }
      Imf::FrameBuffer fb;
      std::vector<Imath::half> hbuf;
      const std::size_t xs = (half ? sizeof(Imath::half) : sizeof(float)) * 3;
      char* base;
      if (half) {
        hbuf.resize(p.rgb.size());
        for (std::size_t k = 0; k < p.rgb.size(); ++k) {
          float v = p.rgb[k];
          if (v > kHalfMax) {
            v = kHalfMax;
            ++clamped;
          }
          hbuf[k] = Imath::half(v);
        }
        base = reinterpret_cast<char*>(hbuf.data());
      } else {
        base = reinterpret_cast<char*>(const_cast<float*>(p.rgb.data()));
      }
      const std::size_t cs = half ? sizeof(Imath::half) : sizeof(float);
      fb.insert("R", Imf::Slice(type, base + 0 * cs, xs, xs * static_cast<std::size_t>(p.w)));
      fb.insert("G", Imf::Slice(type, base + 1 * cs, xs, xs * static_cast<std::size_t>(p.w)));
      fb.insert("B", Imf::Slice(type, base + 2 * cs, xs, xs * static_cast<std::size_t>(p.w)));
      out.setFrameBuffer(fb);
      out.writeTiles(0, out.numXTiles(l) - 1, 0, out.numYTiles(l) - 1, l);
    }
  } catch (const EngineError&) {
    throw;
  } catch (const std::exception& e) {
    throw EngineError(ErrorCode::kInternal, path + ": " + e.what());
  }
  files.Add(path, stream.str());
  return clamped;
}

}  // namespace probebake::engine
