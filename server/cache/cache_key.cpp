#include "cache/cache_key.h"

#include "engine/digest.h"

namespace probebake::cache {

std::string ProbeDigestOf(std::span<const std::span<const std::byte>> files) {
  if (files.size() == 1) return "sha256:" + engine::Sha256Hex(files[0]);
  std::string digests;
  for (const auto& f : files) digests += engine::Sha256Hex(f);
  return "sha256:" + engine::Sha256Hex(std::as_bytes(std::span(digests)));
}

std::string ResultKey(engine::Job job, std::span<const std::span<const std::byte>> files,
                      const engine::EngineIdentity& identity) {
  if (files.size() == 6 && job.input.layout == engine::Layout::kAuto)
    job.input.layout = engine::Layout::kFaces;
  return engine::Sha256Hex(engine::CanonicalKeyText(job, ProbeDigestOf(files), identity));
}

}  // namespace probebake::cache
