// The cached bake (cache/cached_bake.h), the one flow behind every bake: a miss bakes and stores,
// the same request is then a hit with the same bytes and never opens the engine, `use_cache`
// false neither looks up nor stores, a bake cancelled at its last check stores nothing, and the
// key known before opening equals the live key. On the CPU reference (no OpenCL), small sizes.
#include "cache/cached_bake.h"

#include <atomic>
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>

#include "cache/memory_blob_store.h"
#include "engine/base/digest.h"
#include "engine/base/errors.h"
#include "engine/image/image.h"
#include "engine/result/bake_result.h"
#include "support/test_files.h"

namespace probebake {
namespace {

// A CPU-only engine that counts how often it is opened.
class CountingEngine final : public cache::BakeEngine {
 public:
  explicit CountingEngine(bool known) : known_(known) {}
  std::optional<engine::EngineIdentity> KnownIdentity() override {
    if (!known_) return std::nullopt;
    return context_.identity;
  }
  engine::EngineContext& Open() override {
    ++opened;
    return context_;
  }
  int opened = 0;

 private:
  bool known_;
  engine::Executor executor_{2};
  engine::EngineContext context_{executor_, engine::IdentityFor(nullptr), nullptr};
};

class NoControl final : public engine::JobControl {
 public:
  void Progress(std::string_view, int, int, double) override {}
  void Check() override {
    if (++checks == fail_at) throw engine::EngineError(engine::ErrorCode::kCancelled, "cancelled");
  }
  std::atomic<int> checks = 0;
  int fail_at = -1;
};

engine::ProbeFile SmallProbe() {
  std::vector<float> rgb(16 * 8 * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = 0.1f + 0.01f * static_cast<float>(i % 37);
  auto bytes =
      std::make_shared<const std::string>(engine::EncodeExr(16, 8, rgb, engine::PixelType::kFloat));
  return {bytes, engine::Sha256Hex(std::string_view(*bytes))};
}

cache::CachedBakeRequest Request() {
  cache::CachedBakeRequest r;
  r.job.input.face_size = 4;
  r.job.irradiance = engine::IrradianceJob{4, engine::Profile::kDefault, {}};
  r.job.sh = engine::ShJob{};
  r.probe = {SmallProbe()};
  r.probe_name = "small.exr";
  return r;
}

std::string Bytes(const cache::CachedBakeResult& r, const std::string& name) {
  for (const cache::CachedFile& f : r.outputs)
    if (f.path == name) return *f.bytes;
  ADD_FAILURE() << name << " is not among the outputs";
  return {};
}

TEST(CachedBake, MissBakesAndStoresThenTheSameRequestIsAHitWithoutOpening) {
  testing::ScratchDir dir("cached_bake_hit");
  cache::ResultCache results(dir.File("cache"), 0);
  cache::CachedBake bake(&results, nullptr);
  NoControl control;
  CountingEngine first_engine(true);
  const cache::CachedBakeResult first = bake.Run(Request(), first_engine, control);
  EXPECT_FALSE(first.cache_hit);
  EXPECT_EQ(first_engine.opened, 1);
  ASSERT_FALSE(first.manifest_json.empty());
  EXPECT_EQ(nlohmann::json::parse(first.manifest_json).at("key"), first.key);
  EXPECT_TRUE(first.seconds.count("load"));
  for (const cache::CachedFile& f : first.outputs) {
    EXPECT_EQ(f.digest.hash, engine::Sha256Hex(std::string_view(*f.bytes))) << f.path;
    EXPECT_EQ(f.digest.size_bytes, static_cast<std::int64_t>(f.bytes->size())) << f.path;
  }

  CountingEngine second_engine(true);
  const cache::CachedBakeResult second = bake.Run(Request(), second_engine, control);
  EXPECT_TRUE(second.cache_hit);
  EXPECT_EQ(second_engine.opened, 0);  // a hit with a known identity never opens the engine
  EXPECT_EQ(second.key, first.key);
  EXPECT_EQ(Bytes(second, "irradiance.exr"), Bytes(first, "irradiance.exr"));
  EXPECT_EQ(second.manifest_json, first.manifest_json);

  // Without a known identity the engine is opened first, and the live key finds the same entry.
  CountingEngine third_engine(false);
  const cache::CachedBakeResult third = bake.Run(Request(), third_engine, control);
  EXPECT_TRUE(third.cache_hit);
  EXPECT_EQ(third_engine.opened, 1);
}

TEST(CachedBake, UseCacheFalseNeitherLooksUpNorStores) {
  testing::ScratchDir dir("cached_bake_skip");
  cache::ResultCache results(dir.File("cache"), 0);
  cache::MemoryBlobStore blobs(std::int64_t{64} << 20);
  cache::CachedBake bake(&results, &blobs);
  NoControl control;
  CountingEngine engine(true);
  cache::CachedBakeRequest skip = Request();
  skip.use_cache = false;
  const cache::CachedBakeResult r = bake.Run(std::move(skip), engine, control);
  EXPECT_FALSE(r.cache_hit);
  EXPECT_FALSE(results.Lookup(r.key).has_value());
  // The outputs are still kept for fetching.
  for (const cache::CachedFile& f : r.outputs) EXPECT_NE(blobs.Get(f.digest), nullptr) << f.path;
}

TEST(CachedBake, CancelledAtTheLastCheckStoresNothing) {
  testing::ScratchDir dir("cached_bake_cancel");
  cache::ResultCache results(dir.File("cache"), 0);
  cache::MemoryBlobStore blobs(std::int64_t{64} << 20);
  cache::CachedBake bake(&results, &blobs);
  // Count the checks of a full run, then fail the last one (the one before storing).
  NoControl counting;
  {
    testing::ScratchDir other("cached_bake_cancel_count");
    cache::ResultCache scratch(other.File("cache"), 0);
    CountingEngine engine(true);
    cache::CachedBake(&scratch, nullptr).Run(Request(), engine, counting);
  }
  NoControl control;
  control.fail_at = counting.checks;
  CountingEngine engine(true);
  cache::CachedBakeRequest request = Request();
  const std::string key = cache::BakeKey(request.job, request.probe, engine.Open().identity);
  EXPECT_THROW(bake.Run(std::move(request), engine, control), engine::EngineError);
  EXPECT_EQ(control.checks, counting.checks);
  EXPECT_FALSE(results.Lookup(key).has_value());
}

// A hit whose outputs the fetch store cannot take still answers, and says so beside the
// manifest's own warnings.
TEST(CachedBake, HitThatTheFetchStoreRefusesKeepsEveryWarning) {
  testing::ScratchDir dir("cached_bake_refused");
  cache::ResultCache results(dir.File("cache"), 0);
  NoControl control;
  CountingEngine engine(true);
  const cache::CachedBakeResult first =
      cache::CachedBake(&results, nullptr).Run(Request(), engine, control);
  cache::MemoryBlobStore tiny(16);  // smaller than any output
  const cache::CachedBakeResult hit =
      cache::CachedBake(&results, &tiny).Run(Request(), engine, control);
  EXPECT_TRUE(hit.cache_hit);
  ASSERT_EQ(hit.warnings.size(), first.warnings.size() + 1);
  EXPECT_NE(hit.warnings.back().find("not kept for fetching"), std::string::npos);
}

TEST(CachedBake, ManifestWarningsAreReturned) {
  const auto warnings = [](const char* text) {
    return cache::ManifestWarnings(nlohmann::json::parse(text, nullptr, false));
  };
  EXPECT_EQ(warnings(R"({"warnings": ["a", "b"]})"), (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(warnings(R"({"key": "x"})").empty());
  EXPECT_TRUE(warnings("not json").empty());
}

}  // namespace
}  // namespace probebake
