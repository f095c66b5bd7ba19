// OpenCL kernel sources embedded at build time from kernels/*.cl and *.clh (cmake/EmbedKernels).
#pragma once

#include <span>
#include <string_view>

namespace probebake::engine {

struct KernelSource {
  std::string_view name;    // file name, e.g. "ggx_filter.cl"
  std::string_view text;    // the file's text
  std::string_view sha256;  // hex SHA-256 of the file
};

std::span<const KernelSource> EmbeddedKernelSources();
// SHA-256 over "name:sha256\n" of every file in order: part of every cache key.
std::string_view EmbeddedKernelSetDigest();

}  // namespace probebake::engine
