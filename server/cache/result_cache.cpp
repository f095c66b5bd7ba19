#include "cache/result_cache.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

#include "engine/errors.h"

namespace probebake::cache {

ResultCache::ResultCache(const std::string& dir, std::int64_t max_bytes)
    : dir_(dir),
      disk_(dir + "/cas", max_bytes, &counters_),
      verified_(disk_, counters_),
      actions_(dir + "/ac", counters_) {}

std::optional<std::vector<CachedFile>> ResultCache::Lookup(const std::string& key) {
  const std::optional<ActionEntry> entry = actions_.Get(key);
  if (!entry) {
    counters_.misses.fetch_add(1);
    return std::nullopt;
  }
  std::vector<CachedFile> files;
  for (const OutputRef& o : entry->outputs) {
    BlobBytes bytes = verified_.Get(o.digest);
    if (!bytes) {
      // Evicted or corrupt: the entry cannot be served any more.
      actions_.Remove(key);
      counters_.misses.fetch_add(1);
      return std::nullopt;
    }
    files.push_back({o.path, o.digest, std::move(bytes)});
  }
  counters_.hits.fetch_add(1);
  return files;
}

PutOutcome ResultCache::Store(const std::string& key, const std::vector<CachedFile>& files) {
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
      {"shared_errors", counters_.shared_errors.load()}};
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

std::string DefaultCacheDir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/probebake";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/probebake";
  return "/tmp/probebake-cache";
}

}  // namespace probebake::cache
