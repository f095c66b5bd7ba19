// SIGKILL in the middle of cache writes: a writer process (tools/cache_writer.cpp) stores results
// in a loop and is killed after a random delay, 200 times; after each kill the cache is re-opened
// the way a restarted daemon opens it (start-up recovery) and checked: no temporary file
// survives recovery, every entry is intact (never a corrupt or half-written read), and every entry
// that was readable after an earlier kill still is.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <set>
#include <thread>

#include "cache/result_cache.h"
#include "harness.h"
#include "tools/cache_writer_data.h"

namespace probebake::it {
namespace {

namespace fs = std::filesystem;

// Checks result `key` fully: every file is r<i>_<j> of the i whose key it is, with the bytes the
// writer stores.
::testing::AssertionResult Intact(cache::ResultCache& c, const std::string& key) {
  const auto hit = c.Lookup(key);
  if (!hit) return ::testing::AssertionFailure() << key << ": entry present but not readable";
  if (hit->size() != 3)
    return ::testing::AssertionFailure() << key << ": " << hit->size() << " files";
  long i = -1;
  for (const cache::CachedFile& f : *hit) {
    long fi = 0;
    int j = 0;
    if (std::sscanf(f.path.c_str(), "r%ld_%d", &fi, &j) != 2 || (i >= 0 && fi != i))
      return ::testing::AssertionFailure() << key << ": unexpected file " << f.path;
    i = fi;
    if (*f.bytes != ExpectedBytes(i, j))
      return ::testing::AssertionFailure() << key << ": wrong bytes in " << f.path;
  }
  if (WriterKey(i) != key) return ::testing::AssertionFailure() << key << ": not result " << i;
  return ::testing::AssertionSuccess();
}

int TemporaryFiles(const std::string& dir) {
  int n = 0;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec))
    if (cache::IsTemporaryName(e.path().filename().string())) ++n;
  return n;
}

// Complete action entries on disk (what a restarted cache would find), without opening it.
std::size_t EntryFiles(const std::string& dir) {
  std::size_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir + "/ac", ec))
    if (cache::IsValidHash(e.path().filename().string())) ++n;
  return n;
}

TEST(CacheCrash, SigkillDuringWritesNeverServesACorruptEntry) {
  TempDir dir;
  const std::string cache_dir = dir / "cache";
  constexpr int kKills = 200;
  const unsigned seed = 20261213;  // fixed: a failure reproduces
  std::mt19937 rng(seed);
  // Each round lets the writer store one new entry (so every round writes, however slow the
  // disk's fsync is), then kills it up to 20 ms later: inside or between the following writes
  // (entries of up to ~290 KiB, eight fsyncs each).
  std::uniform_int_distribution<int> delay_us(0, 20000);
  std::set<std::string> readable;
  int kills_with_partial_writes = 0;
  for (int round = 0; round < kKills; ++round) {
    {
      Process writer({PROBEBAKE_CACHE_WRITER_BIN, cache_dir, std::to_string(round * 100000L)}, {},
                     dir / "w.out", dir / "w.err");
      const std::size_t before = readable.size();
      ASSERT_TRUE(WaitFor([&] { return EntryFiles(cache_dir) > before; }, std::chrono::seconds(20)))
          << "round " << round << ": the writer stored nothing: " << writer.Stderr();
      std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
      writer.Signal(SIGKILL);
      const auto rc = writer.Wait(std::chrono::seconds(10));
      ASSERT_TRUE(rc.has_value());
      ASSERT_EQ(*rc, 128 + SIGKILL) << "the writer ended before the kill: " << writer.Stderr();
    }
    if (TemporaryFiles(cache_dir) > 0) ++kills_with_partial_writes;
    cache::ResultCache c(cache_dir, 0);  // the restart: recovery
    ASSERT_EQ(TemporaryFiles(cache_dir), 0) << "round " << round;
    for (const std::string& key : c.actions().Keys()) {
      if (readable.contains(key)) {
        // Still there (cheap check; fully re-read once at the end).
        const auto entry = c.actions().Get(key);
        ASSERT_TRUE(entry) << "round " << round << ": lost " << key;
        std::vector<cache::BlobDigest> ds;
        for (const auto& o : entry->outputs) ds.push_back(o.digest);
        ASSERT_TRUE(c.disk_blobs().FindMissing(ds).empty()) << "round " << round << ": " << key;
      } else {
        ASSERT_TRUE(Intact(c, key)) << "round " << round;
        readable.insert(key);
      }
    }
    ASSERT_EQ(c.counters().corrupt.load(), 0u) << "round " << round;
  }
  cache::ResultCache c(cache_dir, 0);
  for (const std::string& key : readable) ASSERT_TRUE(Intact(c, key));
  EXPECT_EQ(c.actions().Keys().size(), readable.size());
  EXPECT_EQ(c.counters().corrupt.load(), 0u);
  // The kills must have landed inside writes often enough for the test to mean something.
  EXPECT_GT(kills_with_partial_writes, kKills / 20);
  EXPECT_GE(readable.size(), static_cast<std::size_t>(kKills));
  RecordProperty("kills", kKills);
  RecordProperty("kills_with_partial_writes", kills_with_partial_writes);
  RecordProperty("entries", static_cast<int>(readable.size()));
  std::printf("crash test: %d kills, %d left partial writes behind, %zu intact entries\n", kKills,
              kills_with_partial_writes, readable.size());
}

}  // namespace
}  // namespace probebake::it
