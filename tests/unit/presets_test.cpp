// The spec presets of both command lines (examples/presets/*.json, contract/presets.h) through the
// server's own checks, the default preset baked on probes of any face size, and the exit-code
// table the help texts and man pages are made from.
#include "contract/presets.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "contract/exit_codes.h"
#include "engine/base/executor.h"
#include "engine/image/probe.h"
#include "engine/job/job.h"
#include "engine/pipeline/bake.h"
#include "service/spec_convert.h"

namespace probebake {
namespace {

// Every preset file is a valid spec for the server (the strict parse of PresetSpec, then every
// range and name check of ToEngineJob) and resolves for a 1024 x 512 lat-long probe's face size
// (256, as tests/data/sunset.exr), with and without an OpenCL device; each has a line in the
// listing.
TEST(Presets, EveryPresetIsAValidSpec) {
  const std::vector<contract::Preset> presets = contract::Presets();
  ASSERT_FALSE(presets.empty());
  std::set<std::string> names;
  for (const contract::Preset& p : presets) {
    SCOPED_TRACE(std::string(p.name));
    names.insert(std::string(p.name));
    EXPECT_FALSE(p.description.empty()) << "presets.cpp Describe() has no line for it";
    const v1::BakeSpec spec = contract::PresetSpec(p.name);
    for (const bool opencl : {true, false}) {
      engine::Job job = service::ToEngineJob(spec);
      EXPECT_NO_THROW(engine::Resolve(job, 256, opencl));
      EXPECT_GT(engine::StageCount(job), 0);
    }
  }
  EXPECT_EQ(names.size(), presets.size());
  EXPECT_TRUE(names.count(std::string(contract::kDefaultPreset)));
  EXPECT_EQ(contract::FindPreset("no-such-preset"), nullptr);
  EXPECT_THROW(contract::PresetSpec("no-such-preset"), contract::BadInputError);
}

// The files are the embedded texts, byte for byte (the embedding drops nothing).
TEST(Presets, EmbeddedTextIsTheFile) {
  for (const contract::PresetText& p : contract::EmbeddedPresetTexts()) {
    std::ifstream in(std::string(PROBEBAKE_TEST_DATA) + "/../../examples/presets/" +
                     std::string(p.name) + ".json");
    ASSERT_TRUE(in) << p.name;
    std::ostringstream s;
    s << in.rdbuf();
    EXPECT_EQ(s.str(), p.json) << p.name;
  }
}

// The chain a bake without a spec runs fits any probe: its sizes derive from the probe (no level
// has a size that must divide the face size), so it bakes on a small power-of-two cube and on
// one of face size 24.
TEST(Presets, DefaultBakesOnAnyFaceSize) {
  for (const int n : {16, 24}) {
    SCOPED_TRACE(n);
    engine::Probe probe;
    probe.cube = engine::CubeMap(n);
    for (std::size_t t = 0; t < probe.cube.TexelCount(); ++t)
      for (int c = 0; c < 3; ++c) probe.cube.texels[3 * t + c] = 0.5f + 0.1f * static_cast<float>((t + c) % 5);
    probe.layout = engine::Layout::kCubeStack;
    probe.width = n;
    probe.height = 6 * n;
    probe.digest = "sha256:test";
    engine::Executor executor(2);
    engine::NullJobControl control;
    engine::EngineContext context{executor, engine::EngineIdentity{}, nullptr};
    const engine::BakeResult r =
        engine::Bake(probe, service::ToEngineJob(contract::PresetSpec(contract::kDefaultPreset)),
                     context, control);
    ASSERT_EQ(r.specular.size(), 5u);
    EXPECT_EQ(r.specular[0].cube.size, n);  // the mirror level: the probe itself
    EXPECT_TRUE(r.irradiance);
    EXPECT_TRUE(r.sh);
  }
}

// The exit-code table: codes 0..9 in order, each with a distinct name and a meaning, and
// ExitCodeName finds each (and names a code outside the table "internal"). That both `--help`
// texts list every row is tested on the programs (tests/integration/cli_test.cpp), the README
// tables in exit_codes_docs_test.cpp.
TEST(ExitCodeTable, EveryCodeOnceInOrder) {
  const auto table = contract::ExitCodeTable();
  ASSERT_EQ(table.size(), 10u);
  std::set<std::string_view> names;
  for (std::size_t i = 0; i < table.size(); ++i) {
    EXPECT_EQ(static_cast<int>(table[i].code), static_cast<int>(i));
    EXPECT_FALSE(table[i].meaning.empty());
    EXPECT_TRUE(names.insert(table[i].name).second) << table[i].name;
    EXPECT_EQ(contract::ExitCodeName(static_cast<int>(i)), table[i].name);
  }
  EXPECT_EQ(contract::ExitCodeName(42), "internal");
}

}  // namespace
}  // namespace probebake
