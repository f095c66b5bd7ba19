#include "engine/image/probe.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>

#include "engine/base/digest.h"
#include "engine/base/errors.h"

namespace probebake::engine {

namespace {
constexpr double kPi = std::numbers::pi;

std::string PixelName(const std::string& name, int x, int y) {
  return name + ": pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")";
}
}  // namespace

SanitizeStats Sanitize(Image& image, SanitizePolicy policy, double max_value,
                       const std::string& name) {
  SanitizeStats stats;
  const float ceiling = static_cast<float>(std::min(max_value, 3.4028234663852886e38));
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      float* p = image.Pixel(x, y);
      bool nan = false, inf = false, neg = false, over = false;
      for (int c = 0; c < 3; ++c) {
        const float v = p[c];
        if (std::isnan(v)) {
          nan = true;
        } else if (std::isinf(v)) {
          if (v < 0)
            neg = true;
          else
            inf = true;
        } else if (v < 0) {
          neg = true;
        } else if (v > ceiling) {
          over = true;
        }
      }
      if (!(nan || inf || neg || over)) continue;
      if (policy == SanitizePolicy::kStrict) {
        const char* what = nan   ? "NaN"
                           : inf ? "+Inf"
                           : neg ? "a negative value"
                                 : "a value above max_value";
        throw EngineError(ErrorCode::kBadTexels,
                          PixelName(name, x, y) + " holds " + what +
                              " (input.sanitize is \"strict\"; \"clamp\" would repair it)");
      }
      stats.nan += nan;
      stats.inf += inf;
      stats.negative += neg;
      stats.clamped += over;
      for (int c = 0; c < 3; ++c) {
        float& v = p[c];
        if (std::isnan(v) || v < 0)
          v = 0.0f;
        else if (v > ceiling)
          v = ceiling;  // +Inf too
      }
    }
  }
  return stats;
}

Layout DetectLayout(int width, int height, const std::string& name) {
  if (width == 2 * height) return Layout::kLatLong;
  if (height == 6 * width) return Layout::kCubeStack;
  if (3 * width == 4 * height && width % 4 == 0) return Layout::kCrossH;
  if (4 * width == 3 * height && width % 3 == 0) return Layout::kCrossV;
  throw EngineError(ErrorCode::kUnsupportedFormat,
                    name + ": cannot detect the layout of a " + std::to_string(width) + "x" +
                        std::to_string(height) +
                        " image (expected 2:1 latlong, 1:6 cube_stack, 4:3 cross_h or 3:4 "
                        "cross_v); set input.layout");
}

int DefaultLatLongFaceSize(int width) {
  const double target = std::max(1.0, width / 4.0);
  int size = 1;
  while (size * 2 <= target) size *= 2;
  // nearest power of two: compare on a log scale
  if (target / size > (2.0 * size) / target) size *= 2;
  return std::min(size, kMaxFaceSize);
}

glm::dvec3 LatLongDirection(double x, double y, int width, int height) {
  const double phi = 2.0 * kPi * ((x + 0.5) / width - 0.5);
  const double theta = kPi * (y + 0.5) / height;
  return {std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)};
}

void DirectionToLatLong(const glm::dvec3& d, double* u, double* v) {
  const double phi = std::atan2(d.x, -d.z);
  *u = 0.5 + phi / (2.0 * kPi);
  *v = std::acos(std::clamp(d.y, -1.0, 1.0)) / kPi;
}

std::array<float, 3> SampleLatLongBilinear(const Image& img, const glm::dvec3& d) {
  double u, v;
  DirectionToLatLong(d, &u, &v);
  const double fx = u * img.width - 0.5, fy = v * img.height - 0.5;
  const double x0f = std::floor(fx), y0f = std::floor(fy);
  const double tx = fx - x0f, ty = fy - y0f;
  int x0 = static_cast<int>(x0f) % img.width;
  if (x0 < 0) x0 += img.width;
  const int x1 = (x0 + 1) % img.width;
  const int y0 = std::clamp(static_cast<int>(y0f), 0, img.height - 1);
  const int y1 = std::clamp(static_cast<int>(y0f) + 1, 0, img.height - 1);
  const float *a = img.Pixel(x0, y0), *b = img.Pixel(x1, y0), *c = img.Pixel(x0, y1),
              *e = img.Pixel(x1, y1);
  std::array<float, 3> out;
  for (int k = 0; k < 3; ++k) {
    const double top = a[k] + (b[k] - a[k]) * tx;
    const double bot = c[k] + (e[k] - c[k]) * tx;
    out[k] = static_cast<float>(top + (bot - top) * ty);
  }
  return out;
}

std::array<float, 3> SampleCubeBilinear(const CubeMap& cube, const glm::dvec3& d) {
  const FaceCoords fc = VectorToFaceCoords(d);
  const int s = cube.size;
  const double fx = std::clamp((fc.sc + 1.0) * 0.5 * s - 0.5, 0.0, s - 1.0);
  const double fy = std::clamp((fc.tc + 1.0) * 0.5 * s - 0.5, 0.0, s - 1.0);
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const int x1 = std::min(x0 + 1, s - 1), y1 = std::min(y0 + 1, s - 1);
  const double tx = fx - x0, ty = fy - y0;
  const float *a = cube.Texel(fc.face, x0, y0), *b = cube.Texel(fc.face, x1, y0),
              *c = cube.Texel(fc.face, x0, y1), *e = cube.Texel(fc.face, x1, y1);
  std::array<float, 3> out;
  for (int k = 0; k < 3; ++k) {
    const double top = a[k] + (b[k] - a[k]) * tx;
    const double bot = c[k] + (e[k] - c[k]) * tx;
    out[k] = static_cast<float>(top + (bot - top) * ty);
  }
  return out;
}

namespace {

// Integral over t in [a, b] (t = u W - 0.5, pixel centres at integers, longitude wrapping) of the
// linear interpolant of row y, summed segment by segment (no running totals, so no cancellation
// and no negative results for non-negative rows).
double RowIntegral(const Image& img, int y, int channel, double a, double b) {
  const int w = img.width;
  double sum = 0;
  for (double x0 = std::floor(a); x0 < b; x0 += 1.0) {
    const double s0 = std::max(a, x0), s1 = std::min(b, x0 + 1.0);
    if (s1 <= s0) continue;
    int x = static_cast<int>(x0) % w;
    if (x < 0) x += w;
    const double l0 = img.Pixel(x, y)[channel], l1 = img.Pixel((x + 1) % w, y)[channel];
    sum += (s1 - s0) * (l0 + (l1 - l0) * (0.5 * (s0 + s1) - x0));
  }
  return sum;
}

// A lat-long tap whose longitude footprint matches the sample it stands for: `footprint` is the
// sample's angular width in radians. Where that spans more than one pixel in longitude (towards
// the poles, where a pixel's width is 2 pi sin(theta) / W), each of the two rows is averaged over
// the footprint instead of being read at one point, so a narrow pixel (a sun near the zenith) is
// neither skipped nor counted many times over. Elsewhere this is the plain bilinear tap.
std::array<float, 3> SampleLatLongFootprint(const Image& img, const glm::dvec3& d,
                                            double footprint) {
  const double sin_theta = std::sqrt(std::max(0.0, 1.0 - d.y * d.y));
  const double width_px = sin_theta > 0.0 ? footprint / sin_theta * img.width / (2.0 * kPi)
                                          : static_cast<double>(img.width);
  if (width_px <= 1.0) return SampleLatLongBilinear(img, d);
  const double half = 0.5 * std::min(width_px, static_cast<double>(img.width));
  double u, v;
  DirectionToLatLong(d, &u, &v);
  const double fx = u * img.width - 0.5, fy = v * img.height - 0.5;
  const double y0f = std::floor(fy), ty = fy - y0f;
  const int y0 = std::clamp(static_cast<int>(y0f), 0, img.height - 1);
  const int y1 = std::clamp(static_cast<int>(y0f) + 1, 0, img.height - 1);
  std::array<float, 3> out;
  for (int k = 0; k < 3; ++k) {
    const double top = RowIntegral(img, y0, k, fx - half, fx + half) / (2.0 * half);
    const double bot = RowIntegral(img, y1, k, fx - half, fx + half) / (2.0 * half);
    out[k] = static_cast<float>(top + (bot - top) * ty);
  }
  return out;
}

}  // namespace

CubeMap LatLongToCube(const Image& latlong, int size, double rotation_deg, Executor* executor) {
  // Sample spacing: a cube texel spans at most 2/S radians (face centre); a lat-long pixel spans
  // pi/H in latitude. k sub-samples per axis keep the spacing under half a source pixel in
  // latitude; in longitude each tap averages over the sample's own width (SampleLatLongFootprint).
  // k is not capped: k ~ 4H / (pi S) on 6 S^2 texels costs ~10 H^2 taps whatever the face size.
  const double texel_angle = 2.0 / size;
  const double pixel_angle = kPi / latlong.height;
  const int k = std::max(2, static_cast<int>(std::ceil(2.0 * texel_angle / pixel_angle)));
  const double rot = rotation_deg * kPi / 180.0;
  const double cr = std::cos(rot), sr = std::sin(rot);
  CubeMap cube(size);
  const int n = size * k;  // sub-texel grid per face
  // Sub-sample solid angles from the k + 1 rows of corner terms of one texel row (memory O(k n),
  // not O(n^2)):
  // Omega = A(x0,y0) - A(x0,y1) - A(x1,y0) + A(x1,y1), A(x,y) = atan2(xy, sqrt(x^2+y^2+1)).
  const auto corner = [](double x, double y) {
    return std::atan2(x * y, std::sqrt(x * x + y * y + 1.0));
  };
  // One texel row j of all six faces per item: rows are independent, so the result does not
  // depend on how they are spread over threads. The sub-sample solid angles are the same on every
  // face, so the row's corner terms (k + 1 rows of n + 1) are computed once for the six faces.
  const auto rows = [&](std::size_t begin, std::size_t end) {
    std::vector<double> corners(static_cast<std::size_t>(k + 1) * (n + 1));
    for (std::size_t item = begin; item < end; ++item) {
      const int j = static_cast<int>(item);
      for (int r = 0; r <= k; ++r) {
        const double y = -1.0 + 2.0 * (j * k + r) / n;
        double* row = &corners[static_cast<std::size_t>(r) * (n + 1)];
        for (int gx = 0; gx <= n; ++gx) row[gx] = corner(-1.0 + 2.0 * gx / n, y);
      }
      for (int f = 0; f < kFaceCount; ++f) {
        for (int i = 0; i < size; ++i) {
          double acc[3] = {0, 0, 0}, wsum = 0;
          for (int sj = 0; sj < k; ++sj) {
            const double* a_top = &corners[static_cast<std::size_t>(sj) * (n + 1) + i * k];
            const double* a_bottom = a_top + (n + 1);
            for (int si = 0; si < k; ++si) {
              const int gi = i * k + si, gj = j * k + sj;
              glm::dvec3 d = TexelDirection(f, gi, gj, n);
              // The probe turned by +rot about +Y (+Z towards +X): look up the source at the
              // inverse rotation R(-rot) d.
              d = {cr * d.x - sr * d.z, d.y, sr * d.x + cr * d.z};
              const double w = a_top[si] - a_bottom[si] - a_top[si + 1] + a_bottom[si + 1];
              const auto s = SampleLatLongFootprint(latlong, d, std::sqrt(w));
              for (int c = 0; c < 3; ++c) acc[c] += w * s[c];
              wsum += w;
            }
          }
          float* o = cube.Texel(f, i, j);
          for (int c = 0; c < 3; ++c) o[c] = static_cast<float>(acc[c] / wsum);
        }
      }
    }
  };
  const std::size_t row_count = static_cast<std::size_t>(size);
  if (executor) {
    // About 2^17 sub-samples a chunk (2 rows of six faces at face size 2048, k = 2): a few ms
    // each, so a cancel checked by the executor between chunks takes effect at once.
    const std::size_t grain = std::max<std::size_t>(
        1, (1u << 17) / (static_cast<std::size_t>(kFaceCount) * size * k * k));
    executor->ParallelFor(row_count, grain, rows);
  } else {
    rows(0, row_count);
  }
  return cube;
}

Image CubeToLatLong(const CubeMap& cube, int width, int height) {
  Image img;
  img.width = width;
  img.height = height;
  img.rgb.assign(static_cast<std::size_t>(width) * height * 3, 0.0f);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      double acc[3] = {0, 0, 0};
      for (int sy = 0; sy < 2; ++sy)
        for (int sx = 0; sx < 2; ++sx) {
          const glm::dvec3 d =
              LatLongDirection(x - 0.25 + 0.5 * sx, y - 0.25 + 0.5 * sy, width, height);
          const auto s = SampleCubeBilinear(cube, d);
          for (int c = 0; c < 3; ++c) acc[c] += 0.25 * s[c];
        }
      float* p = img.Pixel(x, y);
      for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(acc[c]);
    }
  }
  return img;
}

namespace {

// Copies a face-sized square of `img` at (x0, y0) into cube face `face`, rotated by 180 degrees
// when `flip` (the -Z face of a vertical cross).
void CopyFace(const Image& img, int x0, int y0, bool flip, int face, CubeMap& cube) {
  const int s = cube.size;
  for (int j = 0; j < s; ++j)
    for (int i = 0; i < s; ++i) {
      const int sx = flip ? x0 + s - 1 - i : x0 + i;
      const int sy = flip ? y0 + s - 1 - j : y0 + j;
      const float* p = img.Pixel(sx, sy);
      float* o = cube.Texel(face, i, j);
      o[0] = p[0];
      o[1] = p[1];
      o[2] = p[2];
    }
}

CubeMap ApplyRotationToCube(const CubeMap& cube, double rotation_deg) {
  if (rotation_deg == 0.0) return cube;
  const double rot = rotation_deg * kPi / 180.0, cr = std::cos(rot), sr = std::sin(rot);
  CubeMap out(cube.size);
  constexpr int k = 2;
  const int n = cube.size * k;
  const std::vector<double> sub_omega = FaceSolidAngles(n);
  for (int f = 0; f < kFaceCount; ++f)
    for (int j = 0; j < cube.size; ++j)
      for (int i = 0; i < cube.size; ++i) {
        double acc[3] = {0, 0, 0}, wsum = 0;
        for (int sj = 0; sj < k; ++sj)
          for (int si = 0; si < k; ++si) {
            glm::dvec3 d = TexelDirection(f, i * k + si, j * k + sj, n);
            d = {cr * d.x - sr * d.z, d.y, sr * d.x + cr * d.z};  // R(-rot) d, as in LatLongToCube
            const auto s = SampleCubeBilinear(cube, d);
            const double w = sub_omega[static_cast<std::size_t>(j * k + sj) * n + i * k + si];
            for (int c = 0; c < 3; ++c) acc[c] += w * s[c];
            wsum += w;
          }
        float* o = out.Texel(f, i, j);
        for (int c = 0; c < 3; ++c) o[c] = static_cast<float>(acc[c] / wsum);
      }
  return out;
}

// Brings a cube input to the requested face size: reduce when it divides, else refuse.
CubeMap FitCubeSize(CubeMap cube, const InputOptions& options, const std::string& name) {
  if (!options.face_size || *options.face_size == cube.size) return cube;
  const int want = *options.face_size;
  if (want > cube.size || cube.size % want != 0) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "input.face_size: " + std::to_string(want) + " must divide the face size " +
                          std::to_string(cube.size) + " of the cube input " + name);
  }
  return ReduceTo(cube, want);
}

}  // namespace

namespace {

Probe LoadOne(std::span<const std::byte> bytes, const InputOptions& options,
              const LoadLimits& limits, const std::string& name, std::string digest,
              Executor* executor = nullptr) {
  if (options.layout == Layout::kFaces) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "input.layout: \"faces\" needs six face files, " + name + " is one file");
  }
  Image img = DecodeImage(bytes, limits, name);
  Probe probe;
  probe.digest = std::move(digest);
  probe.width = img.width;
  probe.height = img.height;
  probe.sanitized = Sanitize(img, options.sanitize, options.max_value, name);
  probe.layout =
      options.layout == Layout::kAuto ? DetectLayout(img.width, img.height, name) : options.layout;
  const auto shape_error = [&](const char* expected) {
    return EngineError(ErrorCode::kUnsupportedFormat,
                       name + ": a " + std::to_string(img.width) + "x" +
                           std::to_string(img.height) + " image is not " + expected +
                           " (input.layout \"" + std::string(LayoutName(probe.layout)) + "\")");
  };
  switch (probe.layout) {
    case Layout::kLatLong: {
      if (img.width != 2 * img.height) throw shape_error("2:1");
      const int size = options.face_size.value_or(DefaultLatLongFaceSize(img.width));
      probe.cube = LatLongToCube(img, size, options.rotation_deg, executor);
      return probe;
    }
    case Layout::kCubeStack: {
      if (img.height != 6 * img.width) throw shape_error("1:6");
      probe.cube = CubeMap(img.width);
      std::copy(img.rgb.begin(), img.rgb.end(), probe.cube.texels.begin());
      break;
    }
    case Layout::kCrossH: {
      if (3 * img.width != 4 * img.height || img.width % 4 != 0) throw shape_error("4:3");
      const int s = img.width / 4;
      probe.cube = CubeMap(s);
      CopyFace(img, 2 * s, s, false, kPosX, probe.cube);
      CopyFace(img, 0, s, false, kNegX, probe.cube);
      CopyFace(img, s, 0, false, kPosY, probe.cube);
      CopyFace(img, s, 2 * s, false, kNegY, probe.cube);
      CopyFace(img, s, s, false, kPosZ, probe.cube);
      CopyFace(img, 3 * s, s, false, kNegZ, probe.cube);
      break;
    }
    case Layout::kCrossV: {
      if (4 * img.width != 3 * img.height || img.width % 3 != 0) throw shape_error("3:4");
      const int s = img.width / 3;
      probe.cube = CubeMap(s);
      CopyFace(img, 2 * s, s, false, kPosX, probe.cube);
      CopyFace(img, 0, s, false, kNegX, probe.cube);
      CopyFace(img, s, 0, false, kPosY, probe.cube);
      CopyFace(img, s, 2 * s, false, kNegY, probe.cube);
      CopyFace(img, s, s, false, kPosZ, probe.cube);
      CopyFace(img, s, 3 * s, true, kNegZ, probe.cube);
      break;
    }
    default:
      throw EngineError(ErrorCode::kInternal, "unhandled layout");
  }
  probe.cube = FitCubeSize(ApplyRotationToCube(probe.cube, options.rotation_deg), options, name);
  return probe;
}

Probe LoadFaces(const std::array<std::span<const std::byte>, 6>& faces, const InputOptions& options,
                const LoadLimits& limits, const std::string& name, std::string digest) {
  static constexpr const char* kFaceNames[6] = {"+X", "-X", "+Y", "-Y", "+Z", "-Z"};
  Probe probe;
  probe.layout = Layout::kFaces;
  for (int f = 0; f < 6; ++f) {
    const std::string face_name = name + " (face " + kFaceNames[f] + ")";
    Image img = DecodeImage(faces[f], limits, face_name);
    if (img.width != img.height) {
      throw EngineError(ErrorCode::kUnsupportedFormat, face_name + ": a face must be square, got " +
                                                           std::to_string(img.width) + "x" +
                                                           std::to_string(img.height));
    }
    if (f == 0) {
      probe.cube = CubeMap(img.width);
      probe.width = img.width;
      probe.height = img.height;
    } else if (img.width != probe.cube.size) {
      throw EngineError(ErrorCode::kUnsupportedFormat,
                        face_name + ": face size " + std::to_string(img.width) +
                            " differs from the +X face's " + std::to_string(probe.cube.size));
    }
    const SanitizeStats s = Sanitize(img, options.sanitize, options.max_value, face_name);
    probe.sanitized.nan += s.nan;
    probe.sanitized.inf += s.inf;
    probe.sanitized.negative += s.negative;
    probe.sanitized.clamped += s.clamped;
    std::copy(img.rgb.begin(), img.rgb.end(),
              probe.cube.texels.begin() + static_cast<std::ptrdiff_t>(probe.cube.Index(f, 0, 0)));
  }
  probe.digest = std::move(digest);
  probe.cube = FitCubeSize(ApplyRotationToCube(probe.cube, options.rotation_deg), options, name);
  return probe;
}

std::span<const std::byte> BytesOf(const std::string& s) {
  return std::as_bytes(std::span(s.data(), s.size()));
}

}  // namespace

Probe LoadProbe(std::span<const std::byte> bytes, const InputOptions& options,
                const LoadLimits& limits, const std::string& name) {
  return LoadOne(bytes, options, limits, name, "sha256:" + Sha256Hex(bytes));
}

Probe LoadProbeFaces(const std::array<std::vector<std::byte>, 6>& faces,
                     const InputOptions& options, const LoadLimits& limits,
                     const std::string& name) {
  std::array<std::span<const std::byte>, 6> spans;
  std::string digests;
  for (int f = 0; f < 6; ++f) {
    spans[f] = faces[f];
    digests += Sha256Hex(faces[f]);
  }
  return LoadFaces(spans, options, limits, name, "sha256:" + Sha256Hex(std::string_view(digests)));
}

std::string ProbeDigest(std::span<const ProbeFile> files) {
  if (files.size() == 1) return "sha256:" + files[0].sha256;
  std::string digests;
  for (const ProbeFile& f : files) digests += f.sha256;
  return "sha256:" + Sha256Hex(std::string_view(digests));
}

void ResolveProbeLayout(InputOptions& options, std::size_t file_count, const std::string& name) {
  if (file_count == 6) {
    if (options.layout != Layout::kAuto && options.layout != Layout::kFaces) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        "input.layout: \"" + std::string(LayoutName(options.layout)) +
                            "\" needs one file, but " + name + " is six face files");
    }
    options.layout = Layout::kFaces;
    return;
  }
  if (file_count != 1) {
    throw EngineError(
        ErrorCode::kInvalidSpec,
        name + ": a probe is one file or six face files, not " + std::to_string(file_count));
  }
  if (options.layout == Layout::kFaces) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "input.layout: \"faces\" needs six face files, but " + name + " is one file");
  }
}

Probe LoadProbeFiles(std::span<const ProbeFile> files, InputOptions& options,
                     const LoadLimits& limits, const std::string& name, Executor* executor) {
  ResolveProbeLayout(options, files.size(), name);
  if (files.size() == 6) {
    std::array<std::span<const std::byte>, 6> spans;
    for (int f = 0; f < 6; ++f) spans[f] = BytesOf(*files[f].bytes);
    return LoadFaces(spans, options, limits, name, ProbeDigest(files));
  }
  return LoadOne(BytesOf(*files[0].bytes), options, limits, name, ProbeDigest(files), executor);
}

ProbeShape ReadProbeShape(std::span<const ProbeFile> files, InputOptions options,
                          const LoadLimits& limits, const std::string& name) {
  ResolveProbeLayout(options, files.size(), name);
  if (files.empty()) throw EngineError(ErrorCode::kInvalidSpec, name + ": no probe file");
  const ImageHeader h = ReadImageHeader(BytesOf(*files[0].bytes), limits, name);
  ProbeShape shape;
  shape.width = h.width;
  shape.height = h.height;
  shape.channels = h.channels;
  shape.files = static_cast<int>(files.size());
  shape.layout =
      options.layout == Layout::kAuto ? DetectLayout(h.width, h.height, name) : options.layout;
  switch (shape.layout) {
    case Layout::kLatLong:
      shape.native_face = DefaultLatLongFaceSize(h.width);
      break;
    case Layout::kCrossH:
      shape.native_face = h.width / 4;
      break;
    case Layout::kCrossV:
      shape.native_face = h.width / 3;
      break;
    default:  // cube_stack and faces: a face is as wide as the image
      shape.native_face = h.width;
      break;
  }
  shape.native_face = std::max(shape.native_face, 1);
  shape.face_size = options.face_size.value_or(shape.native_face);
  return shape;
}

}  // namespace probebake::engine
