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
  return f == Ktx2Format::kRgba32f ? "rgba32f" : "rgba16f";
}

}  // namespace probebake::engine
