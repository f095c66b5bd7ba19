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

std::string_view ImageEncodingName(ImageEncoding e) {
  switch (e) {
    case ImageEncoding::kRgbm:
      return "rgbm";
    case ImageEncoding::kRgbd:
      return "rgbd";
    case ImageEncoding::kRgbe:
      return "rgbe";
    case ImageEncoding::kExr:
      return "exr";
  }
  return "?";
}

std::string_view ImageLayoutName(ImageLayout l) {
  switch (l) {
    case ImageLayout::kCube:
      return "cube";
    case ImageLayout::kEquirect:
      return "equirect";
    case ImageLayout::kOctahedral:
      return "octahedral";
  }
  return "?";
}

std::string_view OrientationName(Orientation o) {
  switch (o) {
    case Orientation::kCanonical:
      return "canonical";
    case Orientation::kFilament:
      return "filament";
    case Orientation::kGodot:
      return "godot";
    case Orientation::kThreejs:
      return "threejs";
    case Orientation::kUnity:
      return "unity";
    case Orientation::kUnreal:
      return "unreal";
  }
  return "?";
}

std::string_view MirrorAxisName(MirrorAxis m) {
  switch (m) {
    case MirrorAxis::kNone:
      return "none";
    case MirrorAxis::kX:
      return "x";
    case MirrorAxis::kY:
      return "y";
    case MirrorAxis::kZ:
      return "z";
  }
  return "?";
}

}  // namespace probebake::engine
