#include "cache/action_cache.h"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <sstream>
#include <system_error>

#include "cache/disk_blob_store.h"
#include "engine/base/digest.h"
#include "engine/base/errors.h"

namespace probebake::cache {

namespace fs = std::filesystem;
using engine::EngineError;
using engine::ErrorCode;

namespace {

constexpr const char* kManifest = "manifest.json";

bool ValidPath(const std::string& p) {
  return !p.empty() && p.find_first_of(" \n/\\") == std::string::npos && p != "." && p != "..";
}

}  // namespace

std::string SerializeEntry(const std::string& key, const ActionEntry& entry) {
  std::string t = "probebake.action/1\nkey " + key + "\n";
  for (const OutputRef& o : entry.outputs) {
    t += "file " + o.path + " " + o.digest.hash + " " + std::to_string(o.digest.size_bytes) + "\n";
  }
  return t + "check " + engine::Sha256Hex(t) + "\n";
}

std::optional<ActionEntry> ParseEntry(const std::string& key, const std::string& text) {
  const std::size_t check = text.rfind("check ");
  if (check == std::string::npos || text.size() != check + 6 + 64 + 1 || text.back() != '\n' ||
      text.compare(check + 6, 64, engine::Sha256Hex(std::string_view(text).substr(0, check))) !=
          0) {
    return std::nullopt;
  }
  std::istringstream in(text.substr(0, check));
  std::string line;
  if (!std::getline(in, line) || line != "probebake.action/1") return std::nullopt;
  if (!std::getline(in, line) || line != "key " + key) return std::nullopt;
  ActionEntry entry;
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::string word;
    OutputRef o;
    if (!(l >> word >> o.path >> o.digest.hash >> o.digest.size_bytes) || word != "file" ||
        !ValidPath(o.path) || !IsValidHash(o.digest.hash) || o.digest.size_bytes < 0) {
      return std::nullopt;
    }
    entry.outputs.push_back(std::move(o));
  }
  if (entry.outputs.empty()) return std::nullopt;
  return entry;
}

DiskActionCache::DiskActionCache(const std::string& dir, CacheCounters& counters)
    : root_(fs::absolute(dir)), counters_(counters) {
  std::error_code ec;
  fs::create_directories(root_, ec);
  if (ec) throw EngineError(ErrorCode::kIo, root_.string() + ": cannot create: " + ec.message());
  for (const auto& shard : fs::directory_iterator(root_, ec)) {
    if (!shard.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(shard.path(), ec)) {
      std::error_code rec;
      if (IsTemporaryName(f.path().filename().string())) fs::remove(f.path(), rec);
    }
  }
}

fs::path DiskActionCache::PathOf(const std::string& key) const {
  return root_ / key.substr(0, 2) / key;
}

std::optional<ActionEntry> DiskActionCache::Get(const std::string& key) {
  if (!IsValidHash(key)) return std::nullopt;
  std::ifstream in(PathOf(key), std::ios::binary);
  if (!in) return std::nullopt;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::optional<ActionEntry> entry = ParseEntry(key, text);
  if (!entry) {
    Remove(key);
    counters_.corrupt.fetch_add(1);
  }
  return entry;
}

PutOutcome DiskActionCache::Put(const std::string& key, const ActionEntry& entry) {
  if (!IsValidHash(key)) throw EngineError(ErrorCode::kInternal, "action cache: bad key " + key);
  if (const std::optional<ActionEntry> old = Get(key)) {
    const auto without_manifest = [](const ActionEntry& e) {
      std::vector<OutputRef> v;
      for (const OutputRef& o : e.outputs)
        if (o.path != kManifest) v.push_back(o);
      return v;
    };
    if (without_manifest(*old) == without_manifest(entry)) return PutOutcome::kSame;
    counters_.nondeterministic.fetch_add(1);
    return PutOutcome::kNondeterministic;
  }
  ActionEntry sorted = entry;
  std::sort(sorted.outputs.begin(), sorted.outputs.end(),
            [](const OutputRef& a, const OutputRef& b) { return a.path < b.path; });
  WriteFileAtomic(PathOf(key), SerializeEntry(key, sorted), tmp_counter_.fetch_add(1));
  return PutOutcome::kStored;
}

void DiskActionCache::Remove(const std::string& key) {
  if (!IsValidHash(key)) return;
  std::error_code ec;
  fs::remove(PathOf(key), ec);
}

std::vector<std::string> DiskActionCache::Keys() const {
  std::vector<std::string> keys;
  std::error_code ec;
  for (const auto& shard : fs::directory_iterator(root_, ec)) {
    if (!shard.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(shard.path(), ec)) {
      const std::string name = f.path().filename().string();
      if (IsValidHash(name)) keys.push_back(name);
    }
  }
  std::sort(keys.begin(), keys.end());
  return keys;
}

}  // namespace probebake::cache
