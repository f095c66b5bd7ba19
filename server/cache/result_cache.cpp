#include "cache/result_cache.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "cache/tiered_cache.h"
#include "contract/user_paths.h"
#include "engine/base/errors.h"

namespace probebake::cache {

ResultCache::ResultCache(const std::string& dir, std::int64_t max_bytes)
    : dir_(dir),
      disk_(dir + "/cas", max_bytes, &counters_),
      verified_(disk_, counters_),
      actions_(dir + "/ac", counters_) {}

std::optional<std::vector<CachedFile>> ResultCache::Lookup(const std::string& key) {
  const std::optional<ActionEntry> entry = actions_.Get(key);
  if (!entry) {
    if (auto shared = LookupShared(key)) return shared;
    counters_.misses.fetch_add(1);
    return std::nullopt;
  }
  std::vector<CachedFile> files;
  for (const OutputRef& o : entry->outputs) {
    BlobBytes bytes = verified_.Get(o.digest);
    if (!bytes) {
      // Evicted or corrupt: the entry cannot be served any more.
      actions_.Remove(key);
      if (auto shared = LookupShared(key)) return shared;
      counters_.misses.fetch_add(1);
      return std::nullopt;
    }
    files.push_back({o.path, o.digest, std::move(bytes)});
  }
  counters_.hits.fetch_add(1);
  return files;
}

std::optional<std::vector<CachedFile>> ResultCache::LookupShared(const std::string& key) {
  if (shared_ == nullptr) return std::nullopt;
  std::optional<std::vector<CachedFile>> files = shared_->Fetch(key);
  if (!files) return std::nullopt;
  // Read-through: the next lookup is local. Not offered back to the shared tier, which has it.
  try {
    StoreLocal(key, *files);
  } catch (const engine::EngineError&) {
    // Counted in store_errors; the verified result is still served.
  }
  counters_.shared_hits.fetch_add(1);
  counters_.hits.fetch_add(1);
  return files;
}

PutOutcome ResultCache::Store(const std::string& key, const std::vector<CachedFile>& files,
                              bool shared_now) {
  if (shared_now && shared_ != nullptr) {
    // The daemons waiting on this key's lease read it from the shared tier as soon as it is there.
    shared_->StoreNow(key, files);
    return StoreLocal(key, files);
  }
  const PutOutcome outcome = StoreLocal(key, files);
  // Write-behind: only a result new here (a rebake of a present key, or of a nondeterministic
  // one, is not written again).
  if (shared_ != nullptr && outcome == PutOutcome::kStored) shared_->Offer(key, files);
  return outcome;
}

PutOutcome ResultCache::StoreLocal(const std::string& key, const std::vector<CachedFile>& files) {
  std::int64_t total = 0;
  for (const CachedFile& f : files) total += f.digest.size_bytes;
  if (disk_.max_bytes() > 0 && total > disk_.max_bytes()) {
    counters_.store_errors.fetch_add(1);
    throw engine::EngineError(engine::ErrorCode::kLimitExceeded,
                              "result " + key + ": " + std::to_string(total) +
                                  " bytes exceed the cache's byte cap of " +
                                  std::to_string(disk_.max_bytes()) + " bytes");
  }
  ActionEntry entry;
  try {
    for (const CachedFile& f : files) {
      verified_.Put(f.digest, f.bytes);
      entry.outputs.push_back({f.path, f.digest});
    }
    return actions_.Put(key, entry);
  } catch (...) {
    counters_.store_errors.fetch_add(1);
    throw;
  }
}

namespace {

std::map<std::string, std::uint64_t> ReadCounts(const std::string& path) {
  std::map<std::string, std::uint64_t> counts;
  std::ifstream in(path);
  std::string name;
  std::uint64_t value = 0;
  while (in >> name >> value) counts[name] = value;
  return counts;
}

}  // namespace

ResultCache::~ResultCache() {
  // Best effort, under an exclusive lock so concurrent processes add up.
  const std::map<std::string, std::uint64_t> mine = {
      {"hits", counters_.hits.load()},
      {"misses", counters_.misses.load()},
      {"evictions", counters_.evictions.load()},
      {"corrupt", counters_.corrupt.load()},
      {"nondeterministic", counters_.nondeterministic.load()},
      {"store_errors", counters_.store_errors.load()},
      {"shared_errors", counters_.shared_errors.load()},
      {"shared_hits", counters_.shared_hits.load()},
      {"shared_stored", counters_.shared_stored.load()},
      {"shared_dropped", counters_.shared_dropped.load()},
      {"shared_skipped", counters_.shared_skipped.load()}};
  bool any = false;
  for (const auto& [name, v] : mine) any |= v != 0;
  if (!any) return;
  const std::string lock_path = dir_ + "/counters.lock";
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return;
  if (::flock(fd, LOCK_EX) == 0) {
    std::map<std::string, std::uint64_t> total = ReadCounts(dir_ + "/counters.txt");
    for (const auto& [name, v] : mine) total[name] += v;
    std::string text;
    for (const auto& [name, v] : total) text += name + " " + std::to_string(v) + "\n";
    try {
      WriteFileAtomic(dir_ + "/counters.txt", text, 0);
    } catch (const engine::EngineError&) {
    }
  }
  ::close(fd);
}

std::map<std::string, std::uint64_t> TotalCounts(const std::string& dir) {
  return ReadCounts(dir + "/counters.txt");
}

std::string DefaultCacheDir() { return contract::DefaultCacheDir(); }

}  // namespace probebake::cache
