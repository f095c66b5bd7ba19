#include "engine/containers/containers.h"

#include <Imath/half.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include "engine/base/errors.h"
#include "engine/containers/image_outputs.h"
#include "engine/containers/orientation.h"
#include "engine/image/image.h"

namespace probebake::engine {

void CheckMipChain(const std::string& path, std::span<const CubeMap> mips, const char* container) {
  if (mips.empty()) throw EngineError(ErrorCode::kInvalidSpec, path + ": no mips to write");
  const int s0 = mips[0].size;
  for (std::size_t i = 0; i < mips.size(); ++i) {
    if (mips[i].size != std::max(1, s0 >> i)) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        path + ": mip " + std::to_string(i) + " has face size " +
                            std::to_string(mips[i].size) + ", a " + container + " chain needs " +
                            std::to_string(std::max(1, s0 >> i)));
    }
  }
}

std::string OutputsKeyText(const std::optional<OutputsJob>& outputs) {
  if (!outputs) return "";
  std::string t;
  std::string list;
  for (Container c : outputs->containers)
    list += (list.empty() ? "" : ",") + std::string(ContainerName(c));
  t += "outputs.containers=" + list + "\n";
  if (outputs->Has(Container::kKtx2)) {
    t += "outputs.ktx2_format=" + std::string(Ktx2FormatName(outputs->ktx2_format)) + "\n";
    t += "outputs.ktx2_supercompression=" +
         std::string(Ktx2SupercompressionName(outputs->ktx2_supercompression)) + "\n";
  }
  if (outputs->Has(Container::kDds))
    t += "outputs.dds_format=" + std::string(Ktx2FormatName(outputs->dds_format)) + "\n";
  t += "outputs.mip_chain=" + std::string(MipChainName(outputs->mip_chain)) + "\n";
  // The image outputs and the orientation: lines only where they differ from the defaults, so
  // the keys of specs without them stay what they were.
  if (!outputs->image_encodings.empty()) {
    std::string encs, lays;
    for (ImageEncoding e : outputs->image_encodings)
      encs += (encs.empty() ? "" : ",") + std::string(ImageEncodingName(e));
    for (ImageLayout l : outputs->image_layouts)
      lays += (lays.empty() ? "" : ",") + std::string(ImageLayoutName(l));
    t += "outputs.image_encodings=" + encs + "\n";
    t += "outputs.image_layouts=" + lays + "\n";
    char range[32];
    std::snprintf(range, sizeof range, "%.17g", outputs->rgbm_range);
    t += "outputs.rgbm_range=" + std::string(range) + "\n";
  }
  if (outputs->orientation != Orientation::kCanonical)
    t += "outputs.orientation=" + std::string(OrientationName(outputs->orientation)) + "\n";
  if (outputs->mirror != MirrorAxis::kNone)
    t += "outputs.mirror=" + std::string(MirrorAxisName(outputs->mirror)) + "\n";
  return t;
}

CubeMap ResampleCube(const CubeMap& src, int size) {
  if (size == src.size) return src;
  if (size < src.size && src.size % size == 0) return ReduceTo(src, size);
  return GatherNearestTexels(src, size, [](const glm::dvec3& d) { return d; });
}

std::vector<CubeMap> BuildMipChain(std::span<const CubeMap* const> levels, const std::string& field,
                                   std::vector<ChainMip>* info) {
  std::vector<CubeMap> chain;
  if (levels.empty()) return chain;
  const int s0 = levels[0]->size;
  int max_mips = 1;
  while ((s0 >> max_mips) >= 1) ++max_mips;
  if (static_cast<int>(levels.size()) > max_mips) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      field + ": " + std::to_string(levels.size()) +
                          " specular levels do not fit in one mip chain from face size " +
                          std::to_string(s0) + " (at most " + std::to_string(max_mips) +
                          " mips); use \"per_level\" or a larger level 0");
  }
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const int size = std::max(1, s0 >> i);
    chain.push_back(ResampleCube(*levels[i], size));
    if (info) {
      info->push_back({static_cast<int>(i), size, levels[i]->size, size != levels[i]->size});
    }
  }
  return chain;
}

std::uint16_t ToHalfClamped(float v, std::int64_t& clamped) {
  return Imath::half(ClampToHalfRange(v, clamped)).bits();
}

void WriteShJson(OutputFiles& out, const std::string& name, const ShCoefficients& radiance) {
  const auto triples = [](const ShCoefficients& sh) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& c : sh.c) a.push_back({c[0], c[1], c[2]});
    return a;
  };
  nlohmann::json j;
  j["schema"] = "probebake.sh/1";
  j["order"] = radiance.order;
  j["count"] = radiance.c.size();
  j["basis"] =
      "real orthonormal, no Condon-Shortley phase, index l(l+1)+m; Y1-1 ~ y, Y10 ~ z, Y11 ~ x";
  j["radiance"] = {{"meaning", "L_lm = integral of L(w) Y_lm(w) dw"},
                   {"coefficients", triples(radiance)}};
  j["irradiance"] = {
      {"meaning", "E_lm / pi = A_l / pi * L_lm (a white Lambertian surface's exit radiance)"},
      {"coefficients", triples(ShIrradianceForm(radiance))}};
  out.Add(name, j.dump(2) + "\n");
}

namespace {

nlohmann::json MipsJson(std::span<const ChainMip> info) {
  nlohmann::json a = nlohmann::json::array();
  for (const ChainMip& m : info) {
    a.push_back({{"level", m.level},
                 {"size", m.size},
                 {"source_size", m.source_size},
                 {"resampled", m.resampled}});
  }
  return a;
}

bool IsPowerOfTwo(int v) { return v > 0 && (v & (v - 1)) == 0; }

// A cube file's manifest entry: the half clamp count (when `half`) and, for the KTX2 and DDS
// writers, the file's byte size and the encoding error of what it holds, for the file and per
// mip.
void AddFileStats(nlohmann::json& e, std::int64_t clamped, bool half) {
  if (half) e["half_clamped"] = clamped;
}
void AddFileStats(nlohmann::json& e, const CubeFileStats& s, bool half) {
  if (half) e["half_clamped"] = s.half_clamped;
  e["bytes"] = s.bytes;
  e["encoding_error"] = EncodingErrorJson(s.error);
  if (e.contains("mips")) {
    for (std::size_t i = 0; i < s.mip_errors.size() && i < e["mips"].size(); ++i)
      e["mips"][i]["encoding_error"] = EncodingErrorJson(s.mip_errors[i]);
  }
}

// One container's cube files: the specular chain (or one file per level) and the irradiance map,
// named `stem` + ext, `stem`_<level> + ext and `irradiance_stem` + ext. `write` writes one cube
// file and returns its half clamp count (or its CubeFileStats); `half` says whether that count
// belongs in the manifest.
template <typename WriteFn>
nlohmann::json WriteCubeFiles(const BakeResult& result, OutputFiles& out, const std::string& stem,
                              const std::string& irradiance_stem, const std::string& ext,
                              bool per_level, bool half, const std::vector<CubeMap>& chain,
                              const std::vector<ChainMip>& info, std::vector<std::string>& files,
                              WriteFn write) {
  nlohmann::json j = nlohmann::json::object();
  if (!result.specular.empty()) {
    nlohmann::json list = nlohmann::json::array();
    const auto add = [&](const std::string& file, std::span<const CubeMap> mips,
                         std::span<const ChainMip> mi) {
      const auto stats = write(out, file, mips);
      nlohmann::json e = {{"file", file}, {"size", mips[0].size}, {"mips", MipsJson(mi)}};
      AddFileStats(e, stats, half);
      list.push_back(e);
      files.push_back(file);
    };
    if (per_level) {
      for (std::size_t i = 0; i < result.specular.size(); ++i) {
        const CubeMap& cube = result.specular[i].cube;
        const ChainMip m{static_cast<int>(i), cube.size, cube.size, false};
        add(stem + "_" + std::to_string(i) + ext, std::span<const CubeMap>(&cube, 1),
            std::span<const ChainMip>(&m, 1));
      }
    } else {
      add(stem + ext, chain, info);
    }
    j["specular"] = {{"mip_chain", per_level ? "per_level" : "resample"}, {"files", list}};
  }
  if (result.irradiance) {
    const std::string file = irradiance_stem + ext;
    const auto stats = write(out, file, std::span<const CubeMap>(&*result.irradiance, 1));
    j["irradiance"] = {{"file", file}, {"size", result.irradiance->size}};
    AddFileStats(j["irradiance"], stats, half);
    files.push_back(file);
  }
  return j;
}

}  // namespace

nlohmann::json WriteContainers(const BakeResult& result, OutputFiles& out) {
  nlohmann::json c = nlohmann::json::object();
  if (!result.job.outputs) return c;
  const OutputsJob& o = *result.job.outputs;
  std::vector<std::string> files;

  std::vector<const CubeMap*> levels;
  for (const SpecularLevelResult& l : result.specular) levels.push_back(&l.cube);
  const bool per_level = o.mip_chain == MipChain::kPerLevel;
  // Only the cube containers hold a mip chain (the image outputs write each level at its size).
  const bool chain_files =
      o.Has(Container::kKtx2) || o.Has(Container::kDds) || o.Has(Container::kExrMip);
  const bool need_chain =
      !levels.empty() && ((chain_files && !per_level) || o.Has(Container::kGltf));
  std::vector<ChainMip> info;
  std::vector<CubeMap> chain;
  if (need_chain) chain = BuildMipChain(levels, "outputs.mip_chain", &info);
  c["mip_chain"] = MipChainName(o.mip_chain);

  // The orientation preset and mirror (docs/orientation.md), applied once to the cubes of the
  // cube containers (KTX2, DDS, cube-layout images). The OpenEXR envmap and glTF keep the
  // orientation their specifications define; the 2-D image layouts are in CONVENTIONS' frame.
  const SignedPermutation orient = FileToCanonical(o.orientation, o.mirror);
  BakeResult oriented_view;
  std::vector<CubeMap> oriented_chain;
  if (!orient.IsIdentity()) {
    oriented_view.job = result.job;
    for (const SpecularLevelResult& l : result.specular)
      oriented_view.specular.push_back({OrientCube(l.cube, orient), l.kernel, std::nullopt});
    if (result.irradiance) oriented_view.irradiance = OrientCube(*result.irradiance, orient);
    for (const CubeMap& m : chain) oriented_chain.push_back(OrientCube(m, orient));
  }
  const BakeResult& cubes = orient.IsIdentity() ? result : oriented_view;
  const std::vector<CubeMap>& cube_chain = orient.IsIdentity() ? chain : oriented_chain;
  c["orientation"] = {{"preset", OrientationName(o.orientation)},
                      {"mirror", MirrorAxisName(o.mirror)},
                      {"description", OrientationDescription(o.orientation)},
                      {"file_to_canonical", {{"axis", orient.axis}, {"sign", orient.sign}}},
                      {"applies_to", {"ktx2", "dds", "images with layout cube"}}};

  if (o.Has(Container::kExrMip) && !per_level && !levels.empty() &&
      !IsPowerOfTwo(levels[0]->size)) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "outputs.containers: \"exr_mip\" with mip_chain \"resample\" needs a "
                      "power-of-two level 0 face size (got " +
                          std::to_string(levels[0]->size) + "); use \"per_level\"");
  }
  if (o.Has(Container::kGltf) && !levels.empty() && !IsPowerOfTwo(levels[0]->size)) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "outputs.containers: \"gltf\" needs a power-of-two level 0 face size (got " +
                          std::to_string(levels[0]->size) + "; EXT_lights_image_based)");
  }

  // BC6H in DDS needs a top level whose sides are multiples of 4 (docs/containers.md, "BC6H"):
  // the sizes CheckOutputsNeeds could not see (derived by Resolve) are checked here.
  if (o.Has(Container::kDds) && o.dds_format == Ktx2Format::kBc6h) {
    const auto check = [](const std::string& what, int size) {
      if (size % 4 != 0) {
        throw EngineError(ErrorCode::kInvalidSpec,
                          "outputs.dds_format: \"bc6h\" needs top levels whose size is a multiple "
                          "of 4, and " +
                              what + " is " + std::to_string(size));
      }
    };
    if (result.irradiance) check("the irradiance map", result.irradiance->size);
    for (std::size_t i = 0; i < levels.size() && (per_level || i == 0); ++i)
      check("specular level " + std::to_string(i), levels[i]->size);
  }

  using Clock = std::chrono::steady_clock;
  const auto ms_since = [](Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  };
  // KTX2 and DDS in one format write the same encoded mips (docs/containers.md, "Cost"): each
  // file is encoded once, the KTX2 writer keeps it and the DDS writer takes it.
  const bool share =
      o.Has(Container::kKtx2) && o.Has(Container::kDds) && o.ktx2_format == o.dds_format;
  std::map<const CubeMap*, EncodedCube> shared;
  if (o.Has(Container::kKtx2)) {
    const Clock::time_point t0 = Clock::now();
    const Ktx2Format fmt = o.ktx2_format;
    const Ktx2Supercompression sc = o.ktx2_supercompression;
    nlohmann::json j = WriteCubeFiles(
        cubes, out, "specular", "irradiance", ".ktx2", per_level, fmt != Ktx2Format::kRgba32f,
        cube_chain, info, files,
        [&](OutputFiles& sink, const std::string& name, std::span<const CubeMap> mips) {
          EncodedCube e = EncodeCubeFile(name, mips, fmt, "KTX2");
          CubeFileStats stats = WriteKtx2Cube(sink, name, e, sc);
          if (share) shared.emplace(mips.data(), std::move(e));
          return stats;
        });
    j["format"] = Ktx2FormatName(fmt);
    j["vk_format"] = FormatInfo(fmt).vk_name;
    j["supercompression"] = Ktx2SupercompressionName(sc);
    j["write_ms"] = ms_since(t0);
    c["ktx2"] = j;
  }
  if (o.Has(Container::kDds)) {
    const Clock::time_point t0 = Clock::now();
    const Ktx2Format fmt = o.dds_format;
    nlohmann::json j = WriteCubeFiles(
        cubes, out, "specular", "irradiance", ".dds", per_level, fmt != Ktx2Format::kRgba32f,
        cube_chain, info, files,
        [&](OutputFiles& sink, const std::string& name, std::span<const CubeMap> mips) {
          auto node = shared.extract(mips.data());
          if (node) return WriteDdsCube(sink, name, node.mapped());
          return WriteDdsCube(sink, name, EncodeCubeFile(name, mips, fmt, "DDS"));
        });
    j["format"] = Ktx2FormatName(fmt);
    j["dxgi_format"] = FormatInfo(fmt).dxgi_name;
    j["write_ms"] = ms_since(t0);
    c["dds"] = j;
  }
  if (o.Has(Container::kExrMip)) {
    const PixelType pixel = result.job.pixel;
    nlohmann::json j = WriteCubeFiles(
        result, out, "specular_envmap", "irradiance_envmap", ".exr", per_level,
        pixel == PixelType::kHalf, chain, info, files,
        [pixel](OutputFiles& sink, const std::string& name, std::span<const CubeMap> mips) {
          return WriteExrEnvmapCube(sink, name, mips, pixel);
        });
    j["pixel"] = PixelTypeName(pixel);
    j["orientation"] = "OpenEXR cube envmap (ImfEnvmap.h), converted from the canonical faces";
    c["exr_mip"] = j;
  }
  if (o.Has(Container::kGltf)) {
    nlohmann::json j = WriteGltfIbl(out, "probe", chain, info, *result.sh);
    files.push_back(j["file"].get<std::string>());
    for (const auto& img : j["images"]) files.push_back(img.get<std::string>());
    c["gltf"] = j;
  }
  if (o.Has(Container::kShJson)) {
    WriteShJson(out, "sh.json", *result.sh);
    c["sh_json"] = {{"file", "sh.json"}};
    files.push_back("sh.json");
  }
  if (!o.image_encodings.empty()) {
    std::vector<ImageSource> sources;
    for (std::size_t i = 0; i < result.specular.size(); ++i) {
      sources.push_back({"specular_" + std::to_string(i), static_cast<int>(i),
                         &result.specular[i].cube, &cubes.specular[i].cube});
    }
    if (result.irradiance) {
      sources.push_back({"irradiance", -1, &*result.irradiance, &*cubes.irradiance});
    }
    nlohmann::json j = WriteImageOutputs(out, o, sources, files);
    if (std::find(o.image_encodings.begin(), o.image_encodings.end(), ImageEncoding::kRgbm) !=
        o.image_encodings.end())
      j["rgbm_range"] = o.rgbm_range;
    c["images"] = j;
  }
  c["files"] = files;
  return c;
}

}  // namespace probebake::engine
