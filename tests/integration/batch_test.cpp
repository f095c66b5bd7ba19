// Batches against a real daemon (README, "Batches"): the bundled probes plus one corrupt probe.
// The corrupt one fails alone with its reason, the others complete, each probe is its own Bake
// (a second run is a cache hit per probe), and `probebaked bake --batch` does the same in process.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "harness.h"

namespace probebake::it {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A scene spec small enough for the integration suite: 16-texel faces, CPU reference.
constexpr const char* kBatchSpec = R"({"input": {"face_size": 16}, "scene": {"materials": [
    {"name": "Floor", "lobe": "ggx", "roughness": [0.6]},
    {"name": "Chrome", "lobe": "ggx", "roughness": [0.0]}],
    "diffuse": "sh", "error_budget": 0.05}})";

std::string Batch(const TempDir& work) {
  const std::string data = PROBEBAKE_TEST_DATA;
  return json{{"spec_file", "spec.json"},
              {"probes",
               {{{"name", "studio"},
                 {"file", data + "/studio.exr"},
                 {"position", {0, 1, 0}},
                 {"influence_box", {{"min", {-5, 0, -5}}, {"max", {5, 3, 5}}}},
                 {"blend_zone", 0.5}},
                {{"name", "broken"}, {"file", work / "corrupt.exr"}, {"position", {10, 1, 0}}},
                {{"name", "sunset"}, {"file", data + "/sunset.exr"}, {"position", {20, 1, 0}}}}}}
      .dump();
}

void CheckReport(const json& report, const TempDir& work, const std::string& out, bool hits) {
  ASSERT_EQ(report.at("probes").size(), 3u);
  EXPECT_EQ(report.at("succeeded"), 2);
  EXPECT_EQ(report.at("failed"), 1);
  const json& studio = report["probes"][0];
  const json& broken = report["probes"][1];
  const json& sunset = report["probes"][2];
  EXPECT_EQ(studio.at("status"), "ok");
  EXPECT_EQ(sunset.at("status"), "ok");
  EXPECT_EQ(broken.at("status"), "failed");
  EXPECT_FALSE(broken.at("error").at("message").get<std::string>().empty());
  EXPECT_EQ(studio.at("cache_hit"), hits);
  EXPECT_EQ(sunset.at("cache_hit"), hits);
  EXPECT_NE(studio.at("key"), sunset.at("key"));
  EXPECT_EQ(studio.at("position"), json({0, 1, 0}));
  EXPECT_EQ(studio.at("influence_box").at("max"), json({5, 3, 5}));
  EXPECT_EQ(studio.at("blend_zone"), 0.5);
  for (const char* name : {"studio", "sunset"}) {
    const json m = json::parse(ReadFile(out + "/" + name + "/manifest.json"));
    EXPECT_TRUE(m.contains("scene")) << name;
    EXPECT_EQ(m.at("key"), report["probes"][std::string(name) == "studio" ? 0 : 2].at("key"));
  }
  EXPECT_FALSE(fs::exists(out + "/broken"));
  (void)work;
}

TEST(Batch, OneCorruptProbeFailsAloneThroughTheDaemon) {
  TempDir work;
  WriteFile(work / "spec.json", kBatchSpec);
  WriteFile(work / "corrupt.exr", std::string("\x76\x2f\x31\x01", 4) + std::string(200, 'x'));
  WriteFile(work / "batch.json", Batch(work));
  Daemon d({"127.0.0.1:0"}, {"--cache", work / "daemon_cache"});
  for (bool hits : {false, true}) {
    const ProcessResult r =
        RunProcess({PROBEBAKE_BIN, "bake", "--batch", work / "batch.json", "--out", work / "out",
                    "--server", d.addresses()[0], "--json"});
    EXPECT_EQ(r.exit_code, 8) << r.err;  // a partial batch (README, "Exit codes")
    // Per-probe events: each probe starts, and ends done or failed.
    int started = 0, done = 0, failed = 0;
    std::istringstream lines(r.out);
    std::string line;
    while (std::getline(lines, line)) {
      if (line.empty()) continue;
      const json e = json::parse(line);
      if (!e.contains("event")) continue;
      started += e["event"] == "probe_started";
      done += e["event"] == "probe_done";
      failed += e["event"] == "probe_failed";
    }
    EXPECT_EQ(started, 3);
    EXPECT_EQ(done, 2);
    EXPECT_EQ(failed, 1);
    // The last line is the exit event of the partial batch (client/cli/README.md, "--json").
    const json last = json::parse(r.out.substr(r.out.rfind('\n', r.out.size() - 2) + 1));
    EXPECT_EQ(last.at("exit").at("code"), 8) << r.out;
    EXPECT_EQ(last.at("exit").at("name"), "partial_batch") << r.out;
    EXPECT_NE(last.at("exit").at("message").get<std::string>().find("1 of 3 probes failed"),
              std::string::npos)
        << r.out;
    CheckReport(json::parse(ReadFile(work / "out/batch.json")), work, work / "out", hits);
  }
  EXPECT_EQ(d.Stop(), 0);
}

TEST(Batch, InProcessBatch) {
  TempDir work;
  WriteFile(work / "spec.json", kBatchSpec);
  WriteFile(work / "corrupt.exr", std::string("\x76\x2f\x31\x01", 4) + std::string(200, 'x'));
  WriteFile(work / "batch.json", Batch(work));
  for (bool hits : {false, true}) {
    const ProcessResult r =
        RunProcess({PROBEBAKED_BIN, "bake", "--batch", work / "batch.json", "--out", work / "out",
                    "--no-opencl", "--cache", work / "cache"});
    EXPECT_EQ(r.exit_code, 8) << r.err;
    CheckReport(json::parse(ReadFile(work / "out/batch.json")), work, work / "out", hits);
  }
  // A bad batch file names the field.
  WriteFile(work / "bad.json",
            R"({"spec_file": "spec.json", "probes": [{"name": "../x", "file": "a.exr"}]})");
  const ProcessResult bad =
      RunProcess({PROBEBAKED_BIN, "bake", "--batch", work / "bad.json", "--out", work / "o2"});
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("probes[0].name"), std::string::npos) << bad.err;
}

TEST(Plan, CliPrintsThePlan) {
  TempDir work;
  WriteFile(work / "spec.json", kBatchSpec);
  const ProcessResult r = RunProcess({PROBEBAKE_BIN, "plan", work / "spec.json", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json p = json::parse(r.out);
  ASSERT_EQ(p.at("levels").size(), 2u);
  EXPECT_EQ(p["levels"][0].at("family"), "mirror");
  EXPECT_EQ(p["levels"][0].at("size"), 16);
  EXPECT_EQ(p.at("materials").at("Floor").at("values")[0].at("level"), 1);
  const ProcessResult text = RunProcess({PROBEBAKE_BIN, "plan", work / "spec.json"});
  EXPECT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("total: 2 levels"), std::string::npos) << text.out;
}

}  // namespace
}  // namespace probebake::it
