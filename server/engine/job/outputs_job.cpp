#include "engine/job/outputs_job.h"

namespace probebake::engine {

std::string_view ContainerName(Container c) {
  switch (c) {
    case Container::kKtx2:
      return "ktx2";
    case Container::kDds:
      return "dds";
    case Container::kExrMip:
      return "exr_mip";
    case Container::kGltf:
      return "gltf";
    case Container::kShJson:
      return "sh_json";
  }
  return "?";
}

std::string_view MipChainName(MipChain m) {
  return m == MipChain::kPerLevel ? "per_level" : "resample";
}

std::string_view Ktx2FormatName(Ktx2Format f) {
  switch (f) {
    case Ktx2Format::kRgba16f:
      return "rgba16f";
    case Ktx2Format::kRgba32f:
      return "rgba32f";
    case Ktx2Format::kBc6h:
      return "bc6h";
    case Ktx2Format::kAstc4x4Hdr:
      return "astc_4x4_hdr";
  }
  return "?";
}

std::string_view Ktx2SupercompressionName(Ktx2Supercompression s) {
  return s == Ktx2Supercompression::kZstd ? "zstd" : "none";
}

}  // namespace probebake::engine
