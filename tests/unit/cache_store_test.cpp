// The local cache tier: verified reads, LRU eviction under a byte cap, recovery after a crash,
// and the non-determinism check of a second put.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cache/result_cache.h"
#include "commands/cache_command.h"
#include "engine/base/errors.h"

namespace probebake {
namespace {

namespace fs = std::filesystem;

class CacheStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("probebake-cache-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static cache::CachedFile File(const std::string& path, const std::string& bytes) {
    auto b = std::make_shared<const std::string>(bytes);
    return {path, cache::DigestOf(*b), b};
  }
  fs::path BlobPath(const cache::BlobDigest& d) const {
    return dir_ / "cas" / "blobs" / d.hash.substr(0, 2) /
           (d.hash + "-" + std::to_string(d.size_bytes));
  }
  static std::string Key(char c) { return std::string(64, c); }

  fs::path dir_;
};

TEST_F(CacheStoreTest, StoredResultIsServed) {
  cache::ResultCache c(dir_.string(), 0);
  ASSERT_EQ(c.Store(Key('a'), {File("a.exr", "AAAA"), File("manifest.json", "{}")}),
            cache::PutOutcome::kStored);
  const auto hit = c.Lookup(Key('a'));
  ASSERT_TRUE(hit);
  ASSERT_EQ(hit->size(), 2u);
  EXPECT_EQ(*(*hit)[0].bytes, "AAAA");
  EXPECT_FALSE(c.Lookup(Key('b')));
  EXPECT_EQ(c.counters().hits, 1u);
  EXPECT_EQ(c.counters().misses, 1u);
}

TEST_F(CacheStoreTest, IdenticalOutputsOfTwoKeysAreStoredOnce) {
  cache::ResultCache c(dir_.string(), 0);
  c.Store(Key('a'), {File("a.exr", "same bytes"), File("manifest.json", "{1}")});
  c.Store(Key('b'), {File("a.exr", "same bytes"), File("manifest.json", "{2}")});
  EXPECT_EQ(c.disk_blobs().List().size(), 3u);  // one output blob, two manifests
}

TEST_F(CacheStoreTest, FlippedByteInABlobIsAMissAndIsDeleted) {
  cache::ResultCache c(dir_.string(), 0);
  const cache::CachedFile f = File("a.exr", "0123456789");
  c.Store(Key('a'), {f, File("manifest.json", "{}")});
  {
    std::fstream io(BlobPath(f.digest), std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(3);
    io.put('X');
  }
  EXPECT_FALSE(c.Lookup(Key('a')));
  EXPECT_EQ(c.counters().corrupt, 1u);
  EXPECT_FALSE(fs::exists(BlobPath(f.digest)));
  // The dangling entry is dropped: the next lookup is a plain miss.
  EXPECT_FALSE(c.actions().Get(Key('a')));
}

TEST_F(CacheStoreTest, FlippedByteInAnEntryIsAMissAndIsDeleted) {
  cache::ResultCache c(dir_.string(), 0);
  c.Store(Key('a'), {File("a.exr", "0123456789")});
  const fs::path entry = dir_ / "ac" / "aa" / Key('a');
  {
    std::fstream io(entry, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(30);
    const char ch = static_cast<char>(io.peek());
    io.seekp(30);
    io.put(ch == '0' ? '1' : '0');
  }
  EXPECT_FALSE(c.Lookup(Key('a')));
  EXPECT_EQ(c.counters().corrupt, 1u);
  EXPECT_FALSE(fs::exists(entry));
}

TEST_F(CacheStoreTest, EvictsLeastRecentlyUsedUnderASmallCap) {
  // Blobs of 100 bytes under a 300-byte cap: three fit.
  cache::ResultCache c(dir_.string(), 300);
  for (char k : {'a', 'b', 'c'}) c.Store(Key(k), {File("x.exr", std::string(100, k))});
  ASSERT_TRUE(c.Lookup(Key('a')));  // touch a: b is now the least recently used
  c.Store(Key('d'), {File("x.exr", std::string(100, 'd'))});
  EXPECT_EQ(c.counters().evictions, 1u);
  EXPECT_LE(c.disk_blobs().bytes_held(), 300);
  EXPECT_TRUE(c.Lookup(Key('a')));
  EXPECT_FALSE(c.Lookup(Key('b')));
  EXPECT_TRUE(c.Lookup(Key('c')));
  EXPECT_TRUE(c.Lookup(Key('d')));
}

TEST_F(CacheStoreTest, LruOrderSurvivesARestart) {
  {
    cache::ResultCache c(dir_.string(), 300);
    for (char k : {'a', 'b', 'c'}) {
      c.Store(Key(k), {File("x.exr", std::string(100, k))});
      ::usleep(20000);  // distinct modification times
    }
    ASSERT_TRUE(c.Lookup(Key('a')));
  }
  cache::ResultCache c(dir_.string(), 300);
  EXPECT_EQ(c.disk_blobs().bytes_held(), 300);
  c.Store(Key('d'), {File("x.exr", std::string(100, 'd'))});
  EXPECT_TRUE(c.Lookup(Key('a')));
  EXPECT_FALSE(c.Lookup(Key('b')));
}

TEST_F(CacheStoreTest, AResultLargerThanTheCapIsAClearError) {
  cache::ResultCache c(dir_.string(), 100);
  try {
    c.Store(Key('a'), {File("x.exr", std::string(60, 'x')), File("y.exr", std::string(60, 'y'))});
    FAIL() << "no error";
  } catch (const engine::EngineError& e) {
    EXPECT_EQ(e.code(), engine::ErrorCode::kLimitExceeded);
    EXPECT_NE(std::string(e.what()).find("byte cap of 100 bytes"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(c.Lookup(Key('a')));
}

TEST_F(CacheStoreTest, SecondPutWithOtherBytesIsCountedAndKeepsTheFirst) {
  cache::ResultCache c(dir_.string(), 0);
  c.Store(Key('a'), {File("x.exr", "first"), File("manifest.json", "{t:1}")});
  // Same outputs, other manifest (its timings differ between bakes): not non-determinism.
  EXPECT_EQ(c.Store(Key('a'), {File("x.exr", "first"), File("manifest.json", "{t:2}")}),
            cache::PutOutcome::kSame);
  EXPECT_EQ(c.Store(Key('a'), {File("x.exr", "other"), File("manifest.json", "{t:3}")}),
            cache::PutOutcome::kNondeterministic);
  EXPECT_EQ(c.counters().nondeterministic, 1u);
  const auto hit = c.Lookup(Key('a'));
  ASSERT_TRUE(hit);
  EXPECT_EQ(*(*hit)[1].bytes, "first");  // sorted: manifest.json, x.exr
}

TEST_F(CacheStoreTest, RecoveryRemovesIncompleteFilesAndRebuildsTheIndex) {
  cache::BlobDigest kept;
  {
    cache::ResultCache c(dir_.string(), 0);
    const cache::CachedFile f = File("x.exr", "complete");
    kept = f.digest;
    c.Store(Key('a'), {f});
  }
  const fs::path shard = BlobPath(kept).parent_path();
  std::ofstream(shard / ".tmp-half-written-1-0") << "half";
  const cache::BlobDigest truncated = cache::DigestOf("truncated blob");
  fs::create_directories(BlobPath(truncated).parent_path());
  std::ofstream(BlobPath(truncated)) << "trunc";
  std::ofstream(dir_ / "ac" / "aa" / ".tmp-entry-1-0") << "probebake.action/1\n";
  cache::ResultCache c(dir_.string(), 0);
  EXPECT_EQ(c.disk_blobs().recovered_files(), 2);
  EXPECT_FALSE(fs::exists(shard / ".tmp-half-written-1-0"));
  EXPECT_FALSE(fs::exists(BlobPath(truncated)));
  EXPECT_FALSE(fs::exists(dir_ / "ac" / "aa" / ".tmp-entry-1-0"));
  EXPECT_EQ(c.disk_blobs().bytes_held(), kept.size_bytes);
  EXPECT_TRUE(c.Lookup(Key('a')));
}

// `probebaked cache gc --max-bytes N` evicts whole entries: an entry that lost a blob to the cap
// goes with its other blobs (those no kept entry shares), so no entry is left naming a blob that
// is gone, and a `verify` after it finds nothing damaged.
TEST_F(CacheStoreTest, GcWithMaxBytesRemovesAnEntryWithItsBlobs) {
  const std::string big(600, 'x');
  {
    cache::ResultCache c(dir_.string(), 0);
    c.Store(Key('a'),
            {File("a.exr", big + "a"), File("shared.exr", "shared"), File("manifest.json", "{a}")});
    c.Store(Key('b'),
            {File("b.exr", big + "b"), File("shared.exr", "shared"), File("manifest.json", "{b}")});
    ASSERT_TRUE(c.Lookup(Key('b')));  // b is the most recently used
  }
  commands::CacheCommandOptions gc;
  gc.action = "gc";
  gc.cache_dir = dir_.string();
  gc.max_bytes = 1000;  // room for one entry: 601 + 6 + 3 bytes
  ASSERT_EQ(RunCacheCommand(gc), 0);
  {
    cache::ResultCache c(dir_.string(), 0);
    EXPECT_EQ(c.actions().Keys(), std::vector<std::string>{Key('b')});
    EXPECT_TRUE(c.Lookup(Key('b')));
    // a's own blobs went with it; the blob it shared with b stays.
    EXPECT_EQ(c.disk_blobs().List().size(), 3u);
    EXPECT_LE(c.disk_blobs().bytes_held(), 1000);
  }
  commands::CacheCommandOptions verify;
  verify.action = "verify";
  verify.cache_dir = dir_.string();
  EXPECT_EQ(RunCacheCommand(verify), 0) << "an entry was left without its blobs";
  // A cap below every entry empties the cache of entries, and leaves none damaged either.
  gc.max_bytes = 10;
  ASSERT_EQ(RunCacheCommand(gc), 0);
  EXPECT_EQ(RunCacheCommand(verify), 0);
  cache::ResultCache c(dir_.string(), 0);
  EXPECT_TRUE(c.actions().Keys().empty());
}

}  // namespace
}  // namespace probebake
