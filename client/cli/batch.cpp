// `probebake bake --batch`: the batch file (proto BatchSpec, batch.proto) read with protobuf's JSON
// mapping; the spec's own checks are the server's (a bad spec fails every probe with its reason).
#include "cli/batch.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "cli/failure.h"
#include "contract/batch_file.h"
#include "contract/exit_codes.h"
#include "probebake/v1/batch.pb.h"

namespace probebake::cli {

namespace fs = std::filesystem;

namespace {

int Usage(const std::string& what) {
  return ReportFailure(contract::kExitBadInput, "INVALID_ARGUMENT", what);
}

void Emit(bool json, const nlohmann::json& e) {
  if (!json) return;
  std::printf("%s\n", e.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

int RunBatch(const CommonOptions& common, const std::string& batch_path, const BakeOptions& each,
             int jobs, InterruptWatcher& interrupt) {
  const std::string& out = each.out;
  contract::LoadedBatch batch;
  try {
    batch = contract::LoadBatchFile(batch_path);
  } catch (const contract::BadInputError& e) {
    return Usage(batch_path + ": " + e.what());
  }
  const v1::BakeSpec& spec = batch.spec;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    return ReportFailure(contract::kExitIo, "io", out + ": cannot create: " + ec.message());
  }

  // Probes bake `jobs` at a time, each on its own channel and session (behind a balancer, on
  // whichever daemon its session reaches); the report keeps the batch file's order. With more
  // than one at a time, each bake's own events are not shown (only the probe_* events).
  const std::size_t count = batch.probes.size();
  std::vector<BakeOutcome> outcomes(count);
  std::vector<bool> ran(count, false);
  CommonOptions one = common;
  if (jobs > 1) {
    one.json = false;
    one.quiet = true;
  }
  std::mutex mutex;  // guards next, outcomes, ran and the emitted lines
  std::size_t next = 0;
  const auto worker = [&] {
    for (;;) {
      std::size_t i = 0;
      {
        std::lock_guard lock(mutex);
        if (next >= count || interrupt.interrupted()) return;
        i = next++;
        const contract::BatchProbeEntry& p = batch.probes[i];
        Emit(common.json, {{"event", "probe_started"}, {"probe", p.name}});
        if (!common.json && !common.quiet) std::fprintf(stderr, "probebake: [%s]\n", p.name.c_str());
      }
      const contract::BatchProbeEntry& p = batch.probes[i];
      BakeOptions bake = each;
      bake.probe = p.file;
      bake.out = (fs::path(out) / p.name).string();
      BakeOutcome o;
      try {
        o = BakeWithSpec(one, bake, spec, interrupt);
      } catch (const std::exception& e) {  // never out of a worker thread
        o.exit_code = contract::kExitInternal;
        o.code_name = "INTERNAL";
        o.message = e.what();
      }
      std::lock_guard lock(mutex);
      outcomes[i] = o;
      ran[i] = true;
      if (o.exit_code == contract::kExitOk) {
        Emit(common.json,
             {{"event", "probe_done"}, {"probe", p.name}, {"key", o.key}, {"cache_hit", o.cache_hit}});
      } else {
        Emit(common.json, {{"event", "probe_failed"},
                           {"probe", p.name},
                           {"code", o.code_name},
                           {"message", o.message}});
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < jobs && static_cast<std::size_t>(t) < count; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();

  nlohmann::json probes = nlohmann::json::array();
  int ok = 0, failed = 0, first_failure = contract::kExitOk;
  std::string first_status;
  for (std::size_t i = 0; i < count; ++i) {
    const contract::BatchProbeEntry& p = batch.probes[i];
    nlohmann::json r = {{"name", p.name}, {"file", p.file}};
    r.update(p.placement);
    const BakeOutcome& o = outcomes[i];
    if (!ran[i]) {
      r["status"] = "skipped";
    } else if (o.exit_code == contract::kExitOk) {
      ++ok;
      r["status"] = "ok";
      r["key"] = o.key;
      r["cache_hit"] = o.cache_hit;
      r["manifest"] = p.name + "/manifest.json";
    } else {
      ++failed;
      if (first_failure == contract::kExitOk) {
        first_failure = o.exit_code;
        first_status = o.code_name;
      }
      r["status"] = "failed";
      r["error"] = {{"code", o.code_name}, {"message", o.message}, {"exit_code", o.exit_code}};
    }
    probes.push_back(r);
  }
  const int skipped = static_cast<int>(probes.size()) - ok - failed;
  nlohmann::json report = {{"schema", "probebake.batch/1"},
                           {"batch", fs::absolute(batch_path).lexically_normal().string()},
                           {"spec", nlohmann::json::parse(batch.spec_json)},
                           {"probes", probes},
                           {"succeeded", ok},
                           {"failed", failed},
                           {"skipped", skipped}};
  const fs::path final_path = fs::path(out) / "batch.json";
  const fs::path tmp_path = fs::path(out) / ".batch.json.tmp";
  {
    std::ofstream f(tmp_path);
    f << report.dump(2) << "\n";
    if (!f.flush()) {
      return ReportFailure(contract::kExitIo, "io", tmp_path.string() + ": cannot write");
    }
  }
  fs::rename(tmp_path, final_path, ec);
  if (ec) {
    return ReportFailure(contract::kExitIo, "io", final_path.string() + ": " + ec.message());
  }
  int rc = failed == 0 ? contract::kExitOk : ok == 0 ? first_failure : contract::kExitPartialBatch;
  if (interrupt.interrupted()) rc = contract::kExitCancelled;
  if (rc != contract::kExitOk && !interrupt.interrupted()) {
    RecordFailure(rc, rc == contract::kExitPartialBatch ? "partial_batch" : first_status,
                  std::to_string(failed) + " of " + std::to_string(count) +
                      " probes failed (report: " + final_path.string() + ")");
  }
  Emit(common.json, {{"event", "batch_done"},
                     {"succeeded", ok},
                     {"failed", failed},
                     {"skipped", skipped},
                     {"report", fs::absolute(final_path).lexically_normal().string()},
                     {"exit_code", rc}});
  if (!common.json)
    std::printf("%s\n", fs::absolute(final_path).lexically_normal().string().c_str());
  return rc;
}

}  // namespace probebake::cli
