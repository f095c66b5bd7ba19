// The action cache (Bazel's AC): result key -> the list of output files and their blob digests.
// The bytes live in the content-addressed blob store, so identical outputs of different jobs are
// stored once. One file per entry at ac/<first two hex digits>/<key>, written atomically
// (WriteFileAtomic). An entry is canonical text that ends with the SHA-256 of everything before
// it, so a torn or damaged entry is detected, deleted and counted as corrupt.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cache/blob_store.h"
#include "cache/cache_counters.h"

namespace probebake::cache {

struct OutputRef {
  std::string path;  // relative to the output folder, e.g. "specular_0.exr", "manifest.json"
  BlobDigest digest;
  bool operator==(const OutputRef&) const = default;
};

struct ActionEntry {
  std::vector<OutputRef> outputs;  // sorted by path
};

// The entry's canonical text (with its check line) and back; Parse returns nullopt for anything
// that is not a complete, intact entry of `key`.
std::string SerializeEntry(const std::string& key, const ActionEntry& entry);
std::optional<ActionEntry> ParseEntry(const std::string& key, const std::string& text);

enum class PutOutcome {
  kStored,            // new entry
  kSame,              // the key was present with the same outputs
  kNondeterministic,  // present with other output bytes: the old entry is kept
};

class DiskActionCache {
 public:
  // Creates `dir` if needed, deletes temporary files a crash left. Throws EngineError(kIo).
  DiskActionCache(const std::string& dir, CacheCounters& counters);

  // The entry, or nullopt. A damaged entry is deleted and counted in `corrupt`.
  std::optional<ActionEntry> Get(const std::string& key);
  // Stores `entry` unless the key is present. Outputs are compared without manifest.json (its
  // timings differ between bakes of the same key); other bytes differing count as
  // `nondeterministic` and keep the first entry. Throws EngineError(kIo).
  PutOutcome Put(const std::string& key, const ActionEntry& entry);
  void Remove(const std::string& key);
  // Every key held.
  std::vector<std::string> Keys() const;

 private:
  std::filesystem::path PathOf(const std::string& key) const;

  const std::filesystem::path root_;
  CacheCounters& counters_;
  std::atomic<std::uint64_t> tmp_counter_{0};
};

}  // namespace probebake::cache
