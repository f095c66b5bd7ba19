// `probebaked cache stats|ls|verify|gc [--cache DIR]`: the local result cache offline.
//   stats   entries, blobs, bytes, and the hit/miss/eviction/corrupt counts of every process
//           that used the folder
//   ls      one line per entry: key, files, bytes (--json: one JSON object per line)
//   verify  re-hashes every blob and checks every entry; corrupt blobs and entries whose blobs
//           are missing or corrupt are deleted. Exit 0 if everything was intact, 1 otherwise
//   gc      drops entries whose blobs are gone, then evicts least recently used blobs down to
//           --max-bytes, and with them the entries that named them (each with its other blobs
//           that no kept entry names): no entry is left without its blobs
#pragma once

#include <cstdint>
#include <string>

namespace probebake::commands {

struct CacheCommandOptions {
  std::string action;     // stats, ls, verify, gc
  std::string cache_dir;  // empty: cache::DefaultCacheDir()
  bool json = false;
  std::int64_t max_bytes = -1;  // gc: target size (-1: only drop dangling entries)
};

int RunCacheCommand(const CacheCommandOptions& options);

}  // namespace probebake::commands
