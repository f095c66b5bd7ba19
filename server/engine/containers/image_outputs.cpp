#include "engine/containers/image_outputs.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/base/errors.h"
#include "engine/containers/encoding_error.h"
#include "engine/image/image.h"

namespace probebake::engine {

namespace {

constexpr double kPi = std::numbers::pi;

std::uint8_t Byte(double v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

// Cigolle et al.'s signNotZero: the fold sends a zero coordinate to the + side.
double SignNotZero(double v) { return v >= 0.0 ? 1.0 : -1.0; }

}  // namespace

// RGBM (three.js RGBMLoader decodes (r/255)(a/255) R): the smallest a >= max(rgb) / R on the
// 8-bit grid keeps rgb / (a R) <= 1 and leaves the most levels to the colour.
std::array<std::uint8_t, 4> EncodeRgbm(const float* rgb, double range, std::int64_t& clamped) {
  const double m = std::max(
      {static_cast<double>(rgb[0]), static_cast<double>(rgb[1]), static_cast<double>(rgb[2]), 0.0});
  if (m > range) ++clamped;
  const double a = std::clamp(std::ceil(m / range * 255.0), 1.0, 255.0) / 255.0;
  std::array<std::uint8_t, 4> out{};
  for (int c = 0; c < 3; ++c) out[c] = Byte(static_cast<double>(rgb[c]) / (a * range));
  out[3] = static_cast<std::uint8_t>(std::lround(a * 255.0));
  return out;
}

std::array<float, 3> DecodeRgbm(const std::uint8_t* rgba, double range) {
  const double a = rgba[3] / 255.0;
  std::array<float, 3> out{};
  for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(rgba[c] / 255.0 * a * range);
  return out;
}

// RGBD as the extension's reference runtime packs it (Babylon.js toRGBD / fromRGBD, range 255):
//   m = max(r, g, b); D = clamp(floor(max(255 / m, 1)) / 255, 0, 1);
//   stored = (gamma(rgb * D), D) with gamma(x) = x^(1/2.2), each quantised to 8 bits;
//   decoded = stored_rgb^2.2 / D.
// D is a multiple of 1/255, so it is stored exactly; a value whose m exceeds 255 saturates
// (D = 1/255 and rgb * D > 1 clamps to 1) and is counted.
std::array<std::uint8_t, 4> EncodeRgbd(const float* rgb, std::int64_t& clamped) {
  const double m = std::max({static_cast<double>(rgb[0]), static_cast<double>(rgb[1]),
                             static_cast<double>(rgb[2]), 1e-30});
  const double d = std::clamp(std::floor(std::max(255.0 / m, 1.0)) / 255.0, 1.0 / 255.0, 1.0);
  if (m > 255.0) ++clamped;
  std::array<std::uint8_t, 4> out{};
  for (int c = 0; c < 3; ++c) {
    const double v = std::clamp(static_cast<double>(rgb[c]) * d, 0.0, 1.0);
    out[c] = static_cast<std::uint8_t>(std::lround(std::pow(v, 1.0 / 2.2) * 255.0));
  }
  out[3] = static_cast<std::uint8_t>(std::lround(d * 255.0));
  return out;
}

std::array<float, 3> DecodeRgbd(const std::uint8_t* rgbd) {
  const double d = rgbd[3] / 255.0;
  std::array<float, 3> out{};
  for (int c = 0; c < 3; ++c)
    out[c] = d > 0 ? static_cast<float>(std::pow(rgbd[c] / 255.0, 2.2) / d) : 0.0f;
  return out;
}

std::array<std::uint8_t, 4> EncodeRgbe(const float* rgb, std::int64_t& clamped) {
  double c[3];
  for (int k = 0; k < 3; ++k) c[k] = std::max(0.0, static_cast<double>(rgb[k]));
  double m = std::max({c[0], c[1], c[2]});
  std::array<std::uint8_t, 4> out{0, 0, 0, 0};
  if (m <= 1e-32) return out;
  int e = 0;
  std::frexp(m, &e);  // m = f 2^e, f in [0.5, 1)
  if (e > 127) {
    ++clamped;
    return {255, 255, 255, 255};
  }
  if (e < -127) return out;
  const double scale = std::ldexp(256.0, -e);  // 256 / 2^e: the largest channel maps to [128, 256)
  for (int k = 0; k < 3; ++k)
    out[k] = static_cast<std::uint8_t>(std::min(255.0, std::floor(c[k] * scale)));
  out[3] = static_cast<std::uint8_t>(e + 128);
  return out;
}

std::array<float, 3> DecodeRgbe(const std::uint8_t* rgbe) {
  std::array<float, 3> out{0, 0, 0};
  if (rgbe[3] == 0) return out;
  const double f = std::ldexp(1.0, static_cast<int>(rgbe[3]) - (128 + 8));
  for (int k = 0; k < 3; ++k) out[k] = static_cast<float>((rgbe[k] + 0.5) * f);
  return out;
}

std::string EncodeHdr(int width, int height, std::span<const std::uint8_t> rgbe) {
  std::string s = "#?RADIANCE\n# probebake\nFORMAT=32-bit_rle_rgbe\n\n-Y " +
                  std::to_string(height) + " +X " + std::to_string(width) + "\n";
  const bool rle = width >= 8 && width <= 0x7fff;
  std::vector<std::uint8_t> comp(static_cast<std::size_t>(width));
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* row = rgbe.data() + static_cast<std::size_t>(y) * width * 4;
    if (!rle) {
      s.append(reinterpret_cast<const char*>(row), static_cast<std::size_t>(width) * 4);
      continue;
    }
    s += static_cast<char>(2);
    s += static_cast<char>(2);
    s += static_cast<char>(width >> 8);
    s += static_cast<char>(width & 0xff);
    for (int k = 0; k < 4; ++k) {
      for (int x = 0; x < width; ++x) comp[x] = row[x * 4 + k];
      // Runs of at least 4 equal bytes as (128 + n, value), n <= 127; the bytes between them as
      // (n, n bytes), n <= 128 (Radiance's new-style scanline encoding).
      int x = 0;
      while (x < width) {
        int run = 1;
        while (x + run < width && run < 127 && comp[x + run] == comp[x]) ++run;
        if (run >= 4) {
          s += static_cast<char>(128 + run);
          s += static_cast<char>(comp[x]);
          x += run;
          continue;
        }
        int end = x;  // literal span: up to the next run of 4, at most 128 bytes
        while (end < width && end - x < 128) {
          int r = 1;
          while (end + r < width && r < 4 && comp[end + r] == comp[end]) ++r;
          if (r >= 4) break;
          ++end;
        }
        s += static_cast<char>(end - x);
        s.append(reinterpret_cast<const char*>(comp.data() + x), static_cast<std::size_t>(end - x));
        x = end;
      }
    }
  }
  return s;
}

std::string EncodePngRgba8(const std::string& name, int width, int height,
                           std::span<const std::uint8_t> rgba) {
  OIIO::ImageSpec spec(width, height, 4, OIIO::TypeDesc::UINT8);
  // The alpha channel is a multiplier or divisor, not coverage: no (un)premultiplication.
  spec.attribute("oiio:UnassociatedAlpha", 1);
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  auto out = OIIO::ImageOutput::create("png");
  if (!out || !out->set_ioproxy(&proxy) || !out->open(name, spec) ||
      !out->write_image(OIIO::TypeDesc::UINT8, rgba.data()) || !out->close()) {
    throw EngineError(ErrorCode::kInternal,
                      name + ": PNG encoder: " + (out ? out->geterror() : std::string()));
  }
  return std::string(bytes.begin(), bytes.end());
}

namespace {

// The octahedron point under the image point (x, y) of a w x h octahedral image (docs/layouts.md):
// (u, v) in [-1, 1]^2, +X right, +Z down, +Y at the centre, the outer triangles folded onto the
// lower half (y < 0). Its direction is the point normalised; |p| gives the pixel's solid angle.
glm::dvec3 OctahedronPoint(double x, double y, int w, int h) {
  const double u = 2.0 * (x + 0.5) / w - 1.0;
  const double v = 2.0 * (y + 0.5) / h - 1.0;
  const double py = 1.0 - std::abs(u) - std::abs(v);
  if (py < 0)
    return {(1.0 - std::abs(v)) * SignNotZero(u), py, (1.0 - std::abs(u)) * SignNotZero(v)};
  return {u, py, v};
}

}  // namespace

glm::dvec3 LayoutPixelDirection(ImageLayout layout, double x, double y, int w, int h) {
  if (layout == ImageLayout::kEquirect) {
    // CONVENTIONS.md, "Lat-long": phi = 2 pi (u - 0.5), theta = pi v.
    const double phi = 2.0 * kPi * ((x + 0.5) / w - 0.5);
    const double theta = kPi * (y + 0.5) / h;
    return {std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)};
  }
  const glm::dvec3 p = OctahedronPoint(x, y, w, h);
  const double n = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
  return p / n;
}

std::array<double, 2> LayoutImageCoords(ImageLayout layout, const glm::dvec3& d, int w, int h) {
  if (layout == ImageLayout::kEquirect) {
    const double n = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    const double u = 0.5 + std::atan2(d.x, -d.z) / (2.0 * kPi);
    const double v = std::acos(std::clamp(d.y / n, -1.0, 1.0)) / kPi;
    return {u * w, v * h};
  }
  const double l1 = std::abs(d.x) + std::abs(d.y) + std::abs(d.z);
  double u = d.x / l1, v = d.z / l1;
  if (d.y < 0) {
    const double fu = (1.0 - std::abs(v)) * SignNotZero(u);
    const double fv = (1.0 - std::abs(u)) * SignNotZero(v);
    u = fu;
    v = fv;
  }
  return {(u + 1.0) * 0.5 * w, (v + 1.0) * 0.5 * h};
}

double LayoutPixelSolidAngle(ImageLayout layout, int x, int y, int w, int h) {
  if (layout == ImageLayout::kEquirect) {
    return 2.0 * kPi / w * (std::cos(kPi * y / h) - std::cos(kPi * (y + 1) / h));
  }
  // |p| of the octahedron point under the pixel centre: the direction before normalising.
  const glm::dvec3 p = OctahedronPoint(x, y, w, h);
  const double n = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
  return (2.0 / w) * (2.0 / h) / (n * n * n);
}

std::array<int, 2> LayoutSize(ImageLayout layout, int face_size) {
  if (layout == ImageLayout::kEquirect) return {4 * face_size, 2 * face_size};
  if (layout == ImageLayout::kOctahedral) return {2 * face_size, 2 * face_size};
  return {face_size, face_size};
}

FloatImage CubeToLayout(const CubeMap& cube, ImageLayout layout) {
  const auto [w, h] = LayoutSize(layout, cube.size);
  FloatImage img{w, h, std::vector<float>(static_cast<std::size_t>(w) * h * 3)};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const auto v = SampleCubeSeamless(cube, LayoutPixelDirection(layout, x, y, w, h));
      float* p = img.Pixel(x, y);
      for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(v[c]);
    }
  }
  return img;
}

std::array<double, 3> SampleLayout(const FloatImage& image, ImageLayout layout,
                                   const glm::dvec3& d) {
  const int w = image.width, h = image.height;
  const auto [ix, iy] = LayoutImageCoords(layout, d, w, h);
  const double x = ix - 0.5, y = iy - 0.5;
  const int i0 = static_cast<int>(std::floor(x)), j0 = static_cast<int>(std::floor(y));
  const double fx = x - i0, fy = y - j0;
  // The pixel that continues the image beyond its border.
  const auto fetch = [&](int i, int j) {
    if (layout == ImageLayout::kEquirect) {
      if (j < 0) {  // across the pole: the opposite meridian
        j = -1 - j;
        i += w / 2;
      } else if (j >= h) {
        j = 2 * h - 1 - j;
        i += w / 2;
      }
      i = ((i % w) + w) % w;
    } else {
      if (i < 0) {
        i = -1 - i;
        j = h - 1 - j;
      } else if (i >= w) {
        i = 2 * w - 1 - i;
        j = h - 1 - j;
      }
      if (j < 0) {
        j = -1 - j;
        i = w - 1 - i;
      } else if (j >= h) {
        j = 2 * h - 1 - j;
        i = w - 1 - i;
      }
    }
    return image.Pixel(std::clamp(i, 0, w - 1), std::clamp(j, 0, h - 1));
  };
  std::array<double, 3> out{0, 0, 0};
  for (int dj = 0; dj <= 1; ++dj) {
    for (int di = 0; di <= 1; ++di) {
      const double wt = (di ? fx : 1.0 - fx) * (dj ? fy : 1.0 - fy);
      if (wt == 0.0) continue;
      const float* p = fetch(i0 + di, j0 + dj);
      for (int c = 0; c < 3; ++c) out[c] += wt * p[c];
    }
  }
  return out;
}

CubeMap LayoutToCube(const FloatImage& image, ImageLayout layout, int size) {
  CubeMap cube(size);
  for (int f = 0; f < kFaceCount; ++f) {
    for (int j = 0; j < size; ++j) {
      for (int i = 0; i < size; ++i) {
        const auto v = SampleLayout(image, layout, TexelDirection(f, i, j, size));
        float* t = cube.Texel(f, i, j);
        for (int c = 0; c < 3; ++c) t[c] = static_cast<float>(v[c]);
      }
    }
  }
  return cube;
}

namespace {

constexpr const char* kFaceNames[kFaceCount] = {"px", "nx", "py", "ny", "pz", "nz"};

std::string Extension(ImageEncoding e) {
  switch (e) {
    case ImageEncoding::kRgbm:
      return ".rgbm.png";
    case ImageEncoding::kRgbd:
      return ".rgbd.png";
    case ImageEncoding::kRgbe:
      return ".hdr";
    case ImageEncoding::kExr:
      return ".exr";
  }
  return "";
}

// Encodes `n` RGB float pixels; returns the file bytes and fills `decoded` with what a reader
// of the encoding gets back.
struct Encoded {
  std::string bytes;
  std::vector<float> decoded;
};

Encoded EncodeImage(const std::string& name, ImageEncoding e, double rgbm_range, int w, int h,
                    std::span<const float> rgb, std::int64_t& clamped) {
  const std::size_t n = static_cast<std::size_t>(w) * h;
  Encoded out;
  if (e == ImageEncoding::kExr) {
    out.bytes = EncodeExr(w, h, rgb, PixelType::kFloat);
    out.decoded.assign(rgb.begin(), rgb.end());
    return out;
  }
  std::vector<std::uint8_t> px(n * 4);
  out.decoded.resize(n * 3);
  for (std::size_t t = 0; t < n; ++t) {
    const float* v = rgb.data() + 3 * t;
    std::array<std::uint8_t, 4> q{};
    std::array<float, 3> d{};
    switch (e) {
      case ImageEncoding::kRgbm:
        q = EncodeRgbm(v, rgbm_range, clamped);
        d = DecodeRgbm(q.data(), rgbm_range);
        break;
      case ImageEncoding::kRgbd:
        q = EncodeRgbd(v, clamped);
        d = DecodeRgbd(q.data());
        break;
      case ImageEncoding::kRgbe:
        q = EncodeRgbe(v, clamped);
        d = DecodeRgbe(q.data());
        break;
      case ImageEncoding::kExr:
        break;
    }
    std::copy(q.begin(), q.end(), px.begin() + static_cast<std::ptrdiff_t>(4 * t));
    std::copy(d.begin(), d.end(), out.decoded.begin() + static_cast<std::ptrdiff_t>(3 * t));
  }
  out.bytes = e == ImageEncoding::kRgbe ? EncodeHdr(w, h, px) : EncodePngRgba8(name, w, h, px);
  return out;
}

}  // namespace

nlohmann::json WriteImageOutputs(OutputFiles& out, const OutputsJob& o,
                                 std::span<const ImageSource> sources,
                                 std::vector<std::string>& files) {
  nlohmann::json sets = nlohmann::json::array();
  for (const ImageSource& src : sources) {
    const int s = src.canonical->size;
    for (const ImageLayout layout : o.image_layouts) {
      // The 2-D image in float and its own resampling error, shared by every encoding.
      FloatImage image;
      std::vector<double> weights;
      EncodingError layout_error;
      if (layout != ImageLayout::kCube) {
        image = CubeToLayout(*src.canonical, layout);
        weights.resize(static_cast<std::size_t>(image.width) * image.height);
        for (int y = 0; y < image.height; ++y)
          for (int x = 0; x < image.width; ++x)
            weights[static_cast<std::size_t>(y) * image.width + x] =
                LayoutPixelSolidAngle(layout, x, y, image.width, image.height);
        layout_error = MeasureCubeEncodingError(*src.canonical, LayoutToCube(image, layout, s));
      }
      for (const ImageEncoding enc : o.image_encodings) {
        nlohmann::json e;
        e["output"] = src.level < 0 ? "irradiance" : "specular";
        if (src.level >= 0) e["level"] = src.level;
        e["encoding"] = ImageEncodingName(enc);
        e["layout"] = ImageLayoutName(layout);
        std::int64_t clamped = 0;
        nlohmann::json names = nlohmann::json::array();
        if (layout == ImageLayout::kCube) {
          CubeMap decoded(s);
          const std::size_t face = static_cast<std::size_t>(s) * s * 3;
          const std::vector<double> face_weights = FaceSolidAngles(s);
          nlohmann::json file_errors = nlohmann::json::array();
          for (int f = 0; f < kFaceCount; ++f) {
            const std::string file = src.stem + "_" + kFaceNames[f] + Extension(enc);
            const std::span<const float> texels(src.oriented->texels.data() + f * face, face);
            Encoded x = EncodeImage(file, enc, o.rgbm_range, s, s, texels, clamped);
            file_errors.push_back(
                EncodingErrorJson(MeasureEncodingError(texels, x.decoded, face_weights)));
            std::copy(x.decoded.begin(), x.decoded.end(),
                      decoded.texels.begin() + static_cast<std::ptrdiff_t>(f * face));
            out.Add(file, std::move(x.bytes));
            names.push_back(file);
            files.push_back(file);
          }
          const nlohmann::json q =
              EncodingErrorJson(MeasureCubeEncodingError(*src.oriented, decoded));
          e["width"] = s;
          e["height"] = s;
          e["orientation"] = OrientationName(o.orientation);
          e["mirror"] = MirrorAxisName(o.mirror);
          e["quantisation_error"] = q;
          e["error"] = q;
          e["file_errors"] = file_errors;
        } else {
          const std::string file =
              src.stem + "_" + std::string(ImageLayoutName(layout)) + Extension(enc);
          Encoded x =
              EncodeImage(file, enc, o.rgbm_range, image.width, image.height, image.rgb, clamped);
          FloatImage decoded{image.width, image.height, std::move(x.decoded)};
          out.Add(file, std::move(x.bytes));
          names.push_back(file);
          files.push_back(file);
          e["width"] = image.width;
          e["height"] = image.height;
          e["orientation"] = "canonical";
          e["quantisation_error"] =
              EncodingErrorJson(MeasureEncodingError(image.rgb, decoded.rgb, weights));
          e["layout_error"] = EncodingErrorJson(layout_error);
          e["error"] = EncodingErrorJson(
              MeasureCubeEncodingError(*src.canonical, LayoutToCube(decoded, layout, s)));
        }
        e["files"] = names;
        if (enc == ImageEncoding::kRgbm) e["range"] = o.rgbm_range;
        if (enc == ImageEncoding::kRgbd) e["range"] = 255.0;
        e["clamped"] = clamped;
        sets.push_back(e);
      }
    }
  }
  nlohmann::json j;
  nlohmann::json encs = nlohmann::json::array(), lays = nlohmann::json::array();
  for (const ImageEncoding e : o.image_encodings) encs.push_back(ImageEncodingName(e));
  for (const ImageLayout l : o.image_layouts) lays.push_back(ImageLayoutName(l));
  j["encodings"] = encs;
  j["layouts"] = lays;
  j["sets"] = sets;
  return j;
}

}  // namespace probebake::engine
