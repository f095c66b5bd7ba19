#include "commands/cache_command.h"

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>

#include "cache/result_cache.h"
#include "engine/base/errors.h"
#include "service/exit_codes.h"

namespace probebake::commands {

namespace {

std::int64_t EntryBytes(const cache::ActionEntry& e) {
  std::int64_t n = 0;
  for (const cache::OutputRef& o : e.outputs) n += o.digest.size_bytes;
  return n;
}

// After the blobs were trimmed to the cap: removes every entry that lost a blob, with its
// remaining blobs that no kept entry names (an entry goes with its blobs, so the next `gc` finds
// nothing damaged). Adds the blobs removed to `evicted`; returns the entries removed.
int RemoveEntriesMissingBlobs(cache::ResultCache& c, int& evicted) {
  std::vector<cache::ActionEntry> removed;
  std::set<std::string> kept_blobs;
  for (const std::string& key : c.actions().Keys()) {
    auto e = c.actions().Get(key);
    if (!e) continue;
    std::vector<cache::BlobDigest> ds;
    for (const cache::OutputRef& o : e->outputs) ds.push_back(o.digest);
    if (c.disk_blobs().FindMissing(ds).empty()) {
      for (const cache::BlobDigest& d : ds) kept_blobs.insert(d.ToString());
      continue;
    }
    c.actions().Remove(key);
    removed.push_back(std::move(*e));
  }
  for (const cache::ActionEntry& e : removed) {
    for (const cache::OutputRef& o : e.outputs) {
      if (!kept_blobs.contains(o.digest.ToString()) && c.disk_blobs().Remove(o.digest)) ++evicted;
    }
  }
  return static_cast<int>(removed.size());
}

}  // namespace

int RunCacheCommand(const CacheCommandOptions& options) {
  try {
    const std::string dir =
        options.cache_dir.empty() ? cache::DefaultCacheDir() : options.cache_dir;
    cache::ResultCache c(dir, 0);
    if (options.action == "stats") {
      nlohmann::json j;
      j["dir"] = dir;
      j["entries"] = c.actions().Keys().size();
      j["blobs"] = c.disk_blobs().List().size();
      j["bytes"] = c.disk_blobs().bytes_held();
      j["recovered_files"] = c.disk_blobs().recovered_files();
      for (const auto& [name, v] : cache::TotalCounts(dir)) j[name] = v;
      if (options.json) {
        std::printf("%s\n", j.dump().c_str());
      } else {
        for (const auto& [k, v] : j.items()) std::printf("%-18s %s\n", k.c_str(), v.dump().c_str());
      }
      return service::kExitOk;
    }
    if (options.action == "ls") {
      for (const std::string& key : c.actions().Keys()) {
        const auto e = c.actions().Get(key);
        if (!e) continue;
        if (options.json) {
          nlohmann::json j{{"key", key}, {"bytes", EntryBytes(*e)}};
          for (const cache::OutputRef& o : e->outputs)
            j["files"].push_back({{"path", o.path}, {"digest", o.digest.ToString()}});
          std::printf("%s\n", j.dump().c_str());
        } else {
          std::printf("%s %zu files %lld bytes\n", key.c_str(), e->outputs.size(),
                      static_cast<long long>(EntryBytes(*e)));
        }
      }
      return service::kExitOk;
    }
    if (options.action == "verify" || options.action == "gc") {
      const bool verify = options.action == "verify";
      int bad_blobs = 0;
      if (verify) {
        // Every blob, entries or not (uploaded probes too).
        for (const cache::BlobDigest& d : c.disk_blobs().List())
          if (!c.blobs().Get(d)) ++bad_blobs;
      }
      int bad_entries = 0;
      int entries = 0;
      for (const std::string& key : c.actions().Keys()) {
        ++entries;
        const auto e = c.actions().Get(key);
        bool ok = e.has_value();
        if (ok) {
          std::vector<cache::BlobDigest> ds;
          for (const cache::OutputRef& o : e->outputs) ds.push_back(o.digest);
          ok = c.disk_blobs().FindMissing(ds).empty();
        }
        if (!ok) {
          c.actions().Remove(key);
          ++bad_entries;
        }
      }
      int evicted = 0;
      int evicted_entries = 0;
      if (!verify && options.max_bytes >= 0) {
        evicted = c.disk_blobs().TrimTo(options.max_bytes);
        evicted_entries = RemoveEntriesMissingBlobs(c, evicted);
      }
      std::printf(
          "%s: %d entries, %d removed (damaged or missing blobs)%s%s\n", options.action.c_str(),
          entries, bad_entries,
          verify ? (", " + std::to_string(bad_blobs) + " corrupt blobs deleted").c_str() : "",
          verify ? ""
                 : (", " + std::to_string(evicted_entries) + " entries and " +
                    std::to_string(evicted) + " blobs evicted")
                       .c_str());
      return verify && (bad_blobs > 0 || bad_entries > 0) ? 1 : service::kExitOk;
    }
    std::fprintf(stderr, "probebaked cache: unknown action \"%s\" (stats, ls, verify, gc)\n",
                 options.action.c_str());
    return service::kExitUsage;
  } catch (const engine::EngineError& e) {
    std::fprintf(stderr, "probebaked cache: error [%s]: %s\n",
                 std::string(engine::ErrorCodeName(e.code())).c_str(), e.what());
    return service::ExitCodeFor(e.code());
  }
}

}  // namespace probebake::commands
