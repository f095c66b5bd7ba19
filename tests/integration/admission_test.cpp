// Admission by cost and bounded cancellation (README, "Limits"): a job over the daemon's cost
// limits is refused before it is queued, with the field and the limit named; the estimate bounds
// the memory a bake really takes; and the largest job the default limits admit stops within a
// bounded time of a cancel or of the end of the shutdown grace period.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

#include "harness.h"

namespace probebake::it {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string RealProbePath() { return std::string(PROBEBAKE_TEST_DATA) + "/sunset.exr"; }

// The largest job the default limits admit on the 1024x512 test probe: the probe resampled to
// 2048-texel faces (the next power of two, 4096, needs an estimated 11.6 GiB, over the 4 GiB
// default) and a GGX level over the whole OpenCL moment pyramid. About 12 s on two cores.
constexpr const char* kLargestSpec =
    R"({"input": {"face_size": 2048}, "specular": {"lobe": "ggx", "levels": [{"roughness": 0.5}]}})";

// The cost report of `probebaked validate PROBE --spec SPEC --json`.
nlohmann::json ValidateCost(const std::string& probe, const std::string& spec_path,
                            const std::vector<std::string>& flags = {}) {
  std::vector<std::string> argv = {PROBEBAKED_BIN, "validate", probe, "--spec", spec_path, "--json"};
  argv.insert(argv.end(), flags.begin(), flags.end());
  const ProcessResult r = RunProcess(argv);
  const nlohmann::json report = nlohmann::json::parse(r.out);
  return report;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

TEST(Admission, OverTheCostLimitsIsRefusedBeforeItIsQueued) {
  TempDir sock, work;
  Daemon d({"unix:" + (sock / "d.sock")});
  auto stub = d.Stub();
  const std::string probe = ReadFile(RealProbePath());
  ASSERT_TRUE(Upload(*stub, probe).ok());
  {
    grpc::ClientContext ctx;
    v1::ServerInfoRequest request;
    v1::ServerInfoResponse info;
    ASSERT_TRUE(stub->ServerInfo(&ctx, request, &info).ok());
    EXPECT_EQ(info.limits().max_job_bytes(), std::int64_t{4} << 30);
    EXPECT_EQ(info.limits().max_job_work_seconds(), 300.0);
    EXPECT_EQ(info.limits().max_job_seconds(), 900.0);
  }
  struct Case {
    const char* spec;
    const char* field;
    const char* limit;
  };
  // Each was accepted and ran for minutes (or past the machine's memory) without admission.
  const Case cases[] = {
      {R"({"input": {"face_size": 8192}, "specular": {"lobe": "ggx", "levels": [{"roughness": 0.5}]}})",
       "input.face_size", "max_job_bytes"},
      {R"({"specular": {"lobe": "ggx", "size": 8192, "levels": [{"roughness": 0.01, "size": 8192}]}})",
       "specular.levels[0].size", "max_job_bytes"},
      {R"({"irradiance": {"size": 512, "profile": "reference"}})", "irradiance.size",
       "max_job_work_seconds"},
      {R"({"specular": {"lobe": "ggx", "profile": "reference", "size": 512, "levels": [{"roughness": 0.5, "size": 512}]}})",
       "specular.levels[0].size", "max_job_work_seconds"},
      {R"({"scene": {"materials": [{"name": "m", "lobe": "ggx", "roughness_range": {"min": 0, "max": 1}}],
           "error_budget": 0.005, "profile": "reference"}})",
       "scene: ", "max_job_work_seconds"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.spec);
    const StreamOutcome r = BakeStream(*stub, MakeRequest(probe, c.spec), 30s);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
        << r.status.error_message();
    EXPECT_NE(r.status.error_message().find(c.field), std::string::npos)
        << r.status.error_message();
    EXPECT_NE(r.status.error_message().find(c.limit), std::string::npos)
        << r.status.error_message();
    // Refused on submission: no job was created.
    EXPECT_TRUE(r.job_id.empty());
    // The one-shot bake applies the same limits, with the same exit code as any other limit.
    WriteFile(work / "spec.json", c.spec);
    const ProcessResult local =
        RunProcess({PROBEBAKED_BIN, "bake", RealProbePath(), "--spec", work / "spec.json", "--out",
                    work / "out", "--no-cache", "--quiet"});
    EXPECT_EQ(local.exit_code, 6) << local.err;
    EXPECT_NE(local.err.find(c.field), std::string::npos) << local.err;
    EXPECT_NE(local.err.find(c.limit), std::string::npos) << local.err;
  }
  // The limits are the operator's: the default spec is admitted, and refused under a lower limit
  // (validate runs the same admission without baking).
  const std::string default_spec = std::string(PROBEBAKE_TEST_DATA) + "/../../examples/default.json";
  EXPECT_EQ(
      RunProcess({PROBEBAKED_BIN, "validate", RealProbePath(), "--spec", default_spec}).exit_code,
      0);
  const ProcessResult low = RunProcess({PROBEBAKED_BIN, "validate", RealProbePath(), "--spec",
                                        default_spec, "--max-job-bytes", "1000000"});
  EXPECT_EQ(low.exit_code, 6) << low.err;
  EXPECT_NE(low.err.find("max_job_bytes"), std::string::npos) << low.err;
  const ProcessResult low_bake =
      RunProcess({PROBEBAKED_BIN, "bake", RealProbePath(), "--spec", default_spec, "--out",
                  work / "low", "--no-cache", "--quiet", "--max-job-work-seconds", "0.001"});
  EXPECT_EQ(low_bake.exit_code, 6) << low_bake.err;
  EXPECT_NE(low_bake.err.find("max_job_work_seconds"), std::string::npos) << low_bake.err;
  EXPECT_FALSE(std::filesystem::exists(work / "low"));
  EXPECT_EQ(d.Stop(), 0);
}

// The estimate is an upper bound of what a bake takes, and not a loose one: for jobs whose
// memory goes to each term of the model (source cube, OpenCL pyramid, float64 reference texels,
// output cubes, gather plans, irradiance moments, containers, a scene), the peak resident set of
// `probebaked bake` is at most the engine's base plus the estimate, and the estimate plus the base
// is at most twice the measured peak.
TEST(Admission, EstimateBoundsTheMeasuredPeakMemory) {
  TempDir work;
  const char* const specs[] = {
      R"({"sh": {"order": 1}})",
      R"({"input": {"face_size": 1024}, "specular": {"lobe": "ggx", "levels": [{"roughness": 0.5, "size": 64}]}})",
      R"({"input": {"face_size": 1024}, "specular": {"lobe": "ggx", "levels": [{"roughness": 0}]}})",
      R"({"specular": {"lobe": "ggx", "size": 1024, "levels": [{"roughness": 0.1}]}})",
      R"({"irradiance": {"size": 256}})",
      R"({"irradiance": {"size": 32, "profile": "reference"}, "sh": {"order": 3}})",
      R"({"specular": {"lobe": "ggx", "size": 256, "levels": [{"roughness": 0.5, "size": 256}]},
          "outputs": {"containers": ["ktx2", "dds"]}})",
      R"({"scene": {"materials": [{"name": "m", "lobe": "ggx", "roughness_range": {"min": 0, "max": 1}}],
          "diffuse": "irradiance"}})",
      kLargestSpec,
  };
  constexpr double kBase = 256.0 * (1 << 20);  // engine/pipeline/cost.h kEngineBaseBytes
  constexpr double kMiB = 1 << 20;
  for (const char* spec : specs) {
    SCOPED_TRACE(spec);
    WriteFile(work / "spec.json", spec);
    const nlohmann::json report = ValidateCost(RealProbePath(), work / "spec.json");
    ASSERT_TRUE(report.contains("cost")) << report.dump();
    const double estimate = report["cost"]["peak_bytes"].get<double>();
    const ProcessResult r =
        RunProcess({PROBEBAKED_BIN, "bake", RealProbePath(), "--spec", work / "spec.json", "--out",
                    work / "out", "--no-cache", "--quiet"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const double measured = static_cast<double>(r.max_rss_bytes);
    std::printf("[ cost ] estimate %7.0f MiB + base %3.0f MiB, measured peak %7.0f MiB  %s\n",
                estimate / kMiB, kBase / kMiB, measured / kMiB, spec);
    EXPECT_LE(measured, kBase + estimate);
    EXPECT_LE(kBase + estimate, 2.0 * measured);
    std::filesystem::remove_all(work / "out");
  }
}

// A job that is running its longest phase when the request comes. `when` is after Started.
struct CancelOutcome {
  double latency_seconds = -1;  // from the cancel request to the end of the stream
  grpc::Status status;
};

CancelOutcome CancelAfter(Daemon& d, const std::string& probe, const char* spec,
                          std::chrono::milliseconds when) {
  auto stub = d.Stub();
  std::mutex mutex;
  std::string job_id;
  Clock::time_point started{};
  StreamOutcome stream;
  std::thread bake([&] {
    stream = BakeStream(*stub, MakeRequest(probe, spec), 120s,
                        [&](const v1::BakeEvent& e, grpc::ClientContext&) {
                          std::lock_guard lock(mutex);
                          if (e.has_started() && job_id.empty()) {
                            job_id = e.job_id();
                            started = Clock::now();
                          }
                        });
  });
  const bool ok = WaitFor(
      [&] {
        std::lock_guard lock(mutex);
        return !job_id.empty();
      },
      60s);
  CancelOutcome out;
  if (!ok) {
    bake.join();
    return out;
  }
  std::this_thread::sleep_until(started + when);
  grpc::ClientContext ctx;
  v1::CancelJobRequest request;
  request.set_job_id(job_id);
  v1::CancelJobResponse response;
  const auto t0 = Clock::now();
  EXPECT_TRUE(stub->CancelJob(&ctx, request, &response).ok());
  bake.join();
  out.latency_seconds = Seconds(Clock::now() - t0);
  out.status = stream.status;
  return out;
}

// The cancel latency is a property of the code (a check between bounded chunks of work in every
// long phase), so the bound below is generous, for a loaded machine; the figure is printed.
TEST(Admission, LargestAdmittedJobStopsSoonAfterACancel) {
  TempDir sock, work;
  WriteFile(work / "largest.json", kLargestSpec);
  ASSERT_EQ(ValidateCost(RealProbePath(), work / "largest.json").value("valid", false), true);
  Daemon d({"unix:" + (sock / "d.sock")});
  const std::string probe = ReadFile(RealProbePath());
  ASSERT_TRUE(Upload(*d.Stub(), probe).ok());
  // Into the lat-long resampling, the moment pyramid and the gather dispatches.
  for (const auto when : {300ms, 2500ms, 5000ms, 8000ms}) {
    SCOPED_TRACE(when.count());
    const CancelOutcome c = CancelAfter(d, probe, kLargestSpec, when);
    ASSERT_GE(c.latency_seconds, 0.0);
    std::printf("[ cancel ] %5lld ms after start: stopped %.3f s after the cancel\n",
                static_cast<long long>(when.count()), c.latency_seconds);
    EXPECT_EQ(c.status.error_code(), grpc::StatusCode::CANCELLED) << c.status.error_message();
    EXPECT_LT(c.latency_seconds, 2.5);
  }
  // The mirror level of a 2048 face: its ~300 MB EXR is the longest single encode admitted.
  const char* mirror =
      R"({"input": {"face_size": 2048}, "specular": {"lobe": "ggx", "levels": [{"roughness": 0}]}})";
  const CancelOutcome c = CancelAfter(d, probe, mirror, 6000ms);
  std::printf("[ cancel ] mirror level, 6000 ms after start: stopped %.3f s after the cancel\n",
              c.latency_seconds);
  EXPECT_EQ(c.status.error_code(), grpc::StatusCode::CANCELLED) << c.status.error_message();
  EXPECT_LT(c.latency_seconds, 2.5);
  EXPECT_EQ(d.Stop(), 0);
}

TEST(Admission, ShutdownGraceIsEnforcedOnTheLargestAdmittedJob) {
  TempDir sock;
  Daemon d({"unix:" + (sock / "d.sock")}, {"--shutdown-grace-seconds", "1"});
  auto stub = d.Stub();
  const std::string probe = ReadFile(RealProbePath());
  ASSERT_TRUE(Upload(*stub, probe).ok());
  std::atomic<bool> started{false};
  StreamOutcome stream;
  std::thread bake([&] {
    stream = BakeStream(*stub, MakeRequest(probe, kLargestSpec), 120s,
                        [&](const v1::BakeEvent& e, grpc::ClientContext&) {
                          if (e.has_started()) started = true;
                        });
  });
  ASSERT_TRUE(WaitFor([&] { return started.load(); }, 60s));
  std::this_thread::sleep_for(2s);
  const auto t0 = Clock::now();
  d.process().Signal(SIGTERM);
  const auto code = d.process().Wait(30s);
  const double exit_seconds = Seconds(Clock::now() - t0);
  bake.join();
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << d.Log();
  std::printf("[ shutdown ] grace 1 s: exited %.3f s after SIGTERM\n", exit_seconds);
  EXPECT_LT(exit_seconds, 1.0 + 2.5);
  EXPECT_EQ(stream.status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << stream.status.error_message();
}

}  // namespace
}  // namespace probebake::it
