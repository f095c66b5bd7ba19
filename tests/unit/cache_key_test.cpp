// The result key (README, "Cache key"): a fixed job has a fixed key in every process, each field
// that can change the output changes it, and fields that cannot change this bake do not.
#include <gtest/gtest.h>

#include <functional>
#include <set>
#include <string>
#include <vector>

#include "cache/cached_bake.h"
#include "engine/base/digest.h"
#include "engine/pipeline/bake.h"

namespace probebake {
namespace {

using engine::Job;

Job FixedJob() {
  Job job;
  job.irradiance = engine::IrradianceJob{};
  job.sh = engine::ShJob{};
  engine::SpecularJob s;
  s.levels.resize(2);
  s.levels[0].roughness = 0.0;
  s.levels[1].roughness = 0.5;
  s.levels[1].size = 64;
  job.specular = s;
  return job;
}

engine::EngineIdentity FixedIdentity() {
  engine::EngineIdentity id;
  id.engine_version = "0.1.0";
  id.kernel_digest = std::string(64, 'a');
  id.build_options = "-cl-std=CL1.2";
  id.device = "cpu-test";
  id.driver = "1.0";
  return id;
}

engine::ProbeFile File(const std::string& bytes) {
  return {std::make_shared<const std::string>(bytes), engine::Sha256Hex(bytes)};
}

std::string Key(const Job& job, const engine::EngineIdentity& id, const std::string& probe) {
  const engine::ProbeFile files[] = {File(probe)};
  return cache::BakeKey(job, files, id);
}

// The documented encoding of FixedJob() on the probe "probe-bytes"; a change to it changes every
// key, which must be deliberate (bump the "probebake.key/N" line).
constexpr const char* kFixedText =
    "probebake.key/5\n"
    "probe=sha256:9f9e034dee9ac622a438e61962bdc543292ba013cd520703a5a40a9ba3741bff\n"
    "engine=0.1.0\n"
    "kernels=aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\n"
    "build_options=-cl-std=CL1.2\n"
    "device=cpu-test\n"
    "driver=1.0\n"
    "input.layout=auto\n"
    "input.face_size=auto\n"
    "input.rotation_deg=0\n"
    "input.sanitize=clamp\n"
    "input.max_value=1000000000\n"
    "pixel=float\n"
    "irradiance.size=32\n"
    "irradiance.profile=hierarchical\n"
    "irradiance.tolerance=0.001\n"
    "sh.order=3\n"
    "sh.window=none\n"
    "specular.lobe=ggx\n"
    "specular.profile=hierarchical\n"
    "specular.edge_fixup=none\n"
    "specular.size=auto\n"
    "specular.lod_mapping=fitted\n"
    "specular.tolerance=0.001\n"
    "specular.level_count=2\n"
    "specular.levels[0].size=auto\n"
    "specular.levels[0].roughness=0\n"
    "specular.levels[1].size=64\n"
    "specular.levels[1].roughness=0.5\n";

TEST(CacheKey, FixedJobHasTheDocumentedTextAndKey) {
  const std::string probe = "probe-bytes";
  const std::string digest = "sha256:" + engine::Sha256Hex(probe);
  const std::string text = engine::CanonicalKeyText(FixedJob(), digest, FixedIdentity());
  // The literal holds sha256("probe-bytes") as printed by `sha256sum`.
  std::string expected = kFixedText;
  ASSERT_EQ(expected.find(digest), std::string("probebake.key/5\nprobe=").size());
  EXPECT_EQ(text, expected);
  // SHA-256 of the text, computed once with `sha256sum` (a fixed string across runs/processes).
  EXPECT_EQ(Key(FixedJob(), FixedIdentity(), probe),
            "47b0c249550bc33360d9a1379fd08c2bd1cc580d41b23110d2b803fe24fcb516");
}

TEST(CacheKey, EveryFieldThatChangesTheOutputChangesTheKey) {
  const std::string base = Key(FixedJob(), FixedIdentity(), "probe-bytes");
  std::vector<
      std::pair<const char*, std::function<void(Job&, engine::EngineIdentity&, std::string&)>>>
      changes = {
          {"probe", [](Job&, engine::EngineIdentity&, std::string& p) { p = "probe-bytez"; }},
          {"engine",
           [](Job&, engine::EngineIdentity& i, std::string&) { i.engine_version = "0.2"; }},
          {"kernels",
           [](Job&, engine::EngineIdentity& i, std::string&) { i.kernel_digest[0] = 'b'; }},
          {"build_options",
           [](Job&, engine::EngineIdentity& i, std::string&) { i.build_options += " -O0"; }},
          {"device", [](Job&, engine::EngineIdentity& i, std::string&) { i.device = "gpu"; }},
          {"driver", [](Job&, engine::EngineIdentity& i, std::string&) { i.driver = "1.1"; }},
          {"layout", [](Job& j, engine::EngineIdentity&,
                        std::string&) { j.input.layout = engine::Layout::kLatLong; }},
          {"face_size",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.input.face_size = 128; }},
          {"rotation",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.input.rotation_deg = 90; }},
          {"sanitize", [](Job& j, engine::EngineIdentity&,
                          std::string&) { j.input.sanitize = engine::SanitizePolicy::kStrict; }},
          {"max_value",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.input.max_value = 1e4; }},
          {"pixel", [](Job& j, engine::EngineIdentity&,
                       std::string&) { j.pixel = engine::PixelType::kHalf; }},
          {"irradiance",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.irradiance.reset(); }},
          {"irradiance.size",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.irradiance->size = 16; }},
          {"irradiance.profile",
           [](Job& j, engine::EngineIdentity&, std::string&) {
             j.irradiance->profile = engine::Profile::kReference;
           }},
          {"sh", [](Job& j, engine::EngineIdentity&, std::string&) { j.sh.reset(); }},
          {"sh.order", [](Job& j, engine::EngineIdentity&, std::string&) { j.sh->order = 4; }},
          {"sh.window", [](Job& j, engine::EngineIdentity&,
                           std::string&) { j.sh->window = engine::ShWindow::kHanning; }},
          {"irradiance.tolerance",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.irradiance->tolerance = 3e-3; }},
          {"specular.tolerance",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.specular->tolerance = 3e-3; }},
          {"specular", [](Job& j, engine::EngineIdentity&, std::string&) { j.specular.reset(); }},
          {"specular.lobe", [](Job& j, engine::EngineIdentity&,
                               std::string&) { j.specular->lobe = engine::Lobe::kPhong; }},
          {"specular.profile",
           [](Job& j, engine::EngineIdentity&, std::string&) {
             j.specular->profile = engine::Profile::kBruteForce;
           }},
          {"specular.edge_fixup",
           [](Job& j, engine::EngineIdentity&, std::string&) {
             j.specular->edge_fixup = engine::EdgeFixup::kBlend;
           }},
          {"specular.size",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.specular->size = 128; }},
          {"specular.lod_mapping",
           [](Job& j, engine::EngineIdentity&, std::string&) {
             j.specular->lod_mapping = engine::LodMapping::kUe4;
           }},
          {"level count",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.specular->levels.pop_back(); }},
          {"level size",
           [](Job& j, engine::EngineIdentity&, std::string&) { j.specular->levels[0].size = 32; }},
          {"level roughness", [](Job& j, engine::EngineIdentity&,
                                 std::string&) { j.specular->levels[1].roughness = 0.25; }},
      };
  std::set<std::string> keys{base};
  for (auto& [name, change] : changes) {
    Job job = FixedJob();
    engine::EngineIdentity id = FixedIdentity();
    std::string probe = "probe-bytes";
    change(job, id, probe);
    const std::string k = Key(job, id, probe);
    EXPECT_NE(k, base) << name;
    EXPECT_TRUE(keys.insert(k).second) << name << " collides with another change";
  }
}

TEST(CacheKey, FieldsThatCannotChangeTheOutputLeaveTheKey) {
  const std::string base = Key(FixedJob(), FixedIdentity(), "probe-bytes");
  Job job = FixedJob();
  job.sh->window_width = 7.0;  // no window: the width is unused
  EXPECT_EQ(Key(job, FixedIdentity(), "probe-bytes"), base);
  job = FixedJob();
  job.irradiance->profile = engine::Profile::kHierarchical;  // the default on a device, spelled out
  job.specular->profile = engine::Profile::kHierarchical;
  EXPECT_EQ(Key(job, FixedIdentity(), "probe-bytes"), base);
  job = FixedJob();
  job.sh->window = engine::ShWindow::kHanning;
  const std::string windowed = Key(job, FixedIdentity(), "probe-bytes");
  job.sh->window_width = 3.0;  // the default width is the order
  EXPECT_EQ(Key(job, FixedIdentity(), "probe-bytes"), windowed);
  // The budgets spelled out at their defaults; a budget for a profile that has none.
  job = FixedJob();
  job.irradiance->tolerance = engine::kDefaultIrradianceTolerance;
  job.specular->tolerance = engine::kDefaultSpecularTolerance;
  EXPECT_EQ(Key(job, FixedIdentity(), "probe-bytes"), base);
  job = FixedJob();
  job.specular->profile = engine::Profile::kReference;
  const std::string reference = Key(job, FixedIdentity(), "probe-bytes");
  job.specular->tolerance = 0.01;
  EXPECT_EQ(Key(job, FixedIdentity(), "probe-bytes"), reference);
}

TEST(CacheKey, SixFacesAreKeyedAsTheFacesLayout) {
  const engine::ProbeFile f = File("face");
  const engine::ProbeFile files[] = {f, f, f, f, f, f};
  Job auto_job = FixedJob();
  Job faces_job = FixedJob();
  faces_job.input.layout = engine::Layout::kFaces;
  EXPECT_EQ(cache::BakeKey(auto_job, files, FixedIdentity()),
            cache::BakeKey(faces_job, files, FixedIdentity()));
}

}  // namespace
}  // namespace probebake
