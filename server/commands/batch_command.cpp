#include "commands/batch_command.h"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>

#include "cache/cached_bake.h"
#include "commands/probe_files.h"
#include "contract/batch_file.h"
#include "engine/base/errors.h"
#include "service/exit_codes.h"
#include "service/spec_convert.h"

namespace probebake::commands {

using service::ExitCodeFor;
using service::kExitIo;
using service::kExitOk;

namespace fs = std::filesystem;
using engine::EngineError;
using engine::ErrorCode;

namespace {

class BatchProgress final : public engine::JobControl {
 public:
  BatchProgress(std::string name, bool json, bool quiet)
      : name_(std::move(name)), json_(json), quiet_(quiet) {}
  void Progress(std::string_view stage_name, int stage, int stages, double fraction) override {
    if (fraction != 0.0) return;
    if (json_) {
      const nlohmann::json e = {{"event", "progress"},
                                {"probe", name_},
                                {"stage", stage},
                                {"stages", stages},
                                {"name", std::string(stage_name)}};
      std::printf("%s\n", e.dump().c_str());
      std::fflush(stdout);
    } else if (!quiet_) {
      std::fprintf(stderr, "probebaked: [%s] stage %d/%d %.*s\n", name_.c_str(), stage, stages,
                   static_cast<int>(stage_name.size()), stage_name.data());
    }
  }
  void Check() override {}

 private:
  std::string name_;
  bool json_;
  bool quiet_;
};

void Emit(bool json, const nlohmann::json& e) {
  if (!json) return;
  std::printf("%s\n", e.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

int RunBatchCommand(const BatchCommandOptions& options) {
  const BakeCommandOptions& o = options.bake;
  contract::LoadedBatch batch;
  engine::Job spec_job;
  try {
    batch = contract::LoadBatchFile(options.batch);
    spec_job = service::ToEngineJob(batch.spec);
  } catch (const contract::BadInputError& e) {
    std::fprintf(stderr, "probebaked: error [invalid_spec]: %s: %s\n", options.batch.c_str(),
                 e.what());
    return service::kExitBadInput;
  } catch (const EngineError& e) {
    std::fprintf(stderr, "probebaked: error [%s]: %s: %s\n",
                 std::string(engine::ErrorCodeName(e.code())).c_str(), options.batch.c_str(),
                 e.what());
    return ExitCodeFor(e.code());
  }
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) {
    std::fprintf(stderr, "probebaked: error: %s: cannot create: %s\n", o.out.c_str(),
                 ec.message().c_str());
    return kExitIo;
  }

  const std::unique_ptr<cache::ResultCache> results = OpenResultCache(o);
  LocalEngine engine(EngineOptionsOf(o));
  cache::CachedBake bake(results.get(), nullptr);

  nlohmann::json report = {{"schema", "probebake.batch/1"},
                           {"batch", fs::absolute(options.batch).lexically_normal().string()},
                           {"spec", nlohmann::json::parse(batch.spec_json)}};
  nlohmann::json probes = nlohmann::json::array();
  int ok = 0, failed = 0, first_failure = kExitOk;
  for (const contract::BatchProbeEntry& p : batch.probes) {
    const auto t0 = std::chrono::steady_clock::now();
    nlohmann::json r = {{"name", p.name}, {"file", p.file}};
    r.update(p.placement);
    Emit(options.json, {{"event", "probe_started"}, {"probe", p.name}});
    try {
      cache::CachedBakeRequest request;
      request.job = spec_job;
      request.probe = ReadProbeFiles(p.file, request.job.input, o.limits);
      request.probe_name = p.file;
      request.limits = o.limits;
      request.cost_limits = o.cost_limits;
      BatchProgress control(p.name, options.json, o.quiet);
      const cache::CachedBakeResult result = bake.Run(std::move(request), engine, control);
      const fs::path dir = fs::path(o.out) / p.name;
      PublishOutputs(dir.string(), result.outputs);
      for (const std::string& w : result.warnings)
        std::fprintf(stderr, "probebaked: [%s] warning: %s\n", p.name.c_str(), w.c_str());
      const std::string& key = result.key;
      const bool hit = result.cache_hit;
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      r["status"] = "ok";
      r["key"] = key;
      r["cache_hit"] = hit;
      r["manifest"] = p.name + "/manifest.json";
      r["ms"] = ms;
      ++ok;
      Emit(options.json, {{"event", "probe_done"},
                          {"probe", p.name},
                          {"key", key},
                          {"cache_hit", hit},
                          {"manifest", (dir / "manifest.json").string()}});
      if (!o.quiet && !options.json) {
        std::fprintf(stderr, "probebaked: [%s] %s %s (%.1f ms)\n", p.name.c_str(),
                     hit ? "cache hit" : "baked", key.c_str(), ms);
      }
    } catch (const std::exception& e) {
      const EngineError* engine_error = dynamic_cast<const EngineError*>(&e);
      const ErrorCode kind = engine_error ? engine_error->code() : ErrorCode::kInternal;
      const int code = ExitCodeFor(kind);
      r["status"] = "failed";
      r["error"] = {{"code", std::string(engine::ErrorCodeName(kind))},
                    {"message", e.what()},
                    {"exit_code", code}};
      ++failed;
      if (first_failure == kExitOk) first_failure = code;
      Emit(options.json, {{"event", "probe_failed"},
                          {"probe", p.name},
                          {"code", std::string(engine::ErrorCodeName(kind))},
                          {"message", e.what()}});
      std::fprintf(stderr, "probebaked: [%s] error [%s]: %s\n", p.name.c_str(),
                   std::string(engine::ErrorCodeName(kind)).c_str(), e.what());
    }
    probes.push_back(r);
  }
  report["probes"] = probes;
  report["succeeded"] = ok;
  report["failed"] = failed;
  const fs::path final_path = fs::path(o.out) / "batch.json";
  const fs::path tmp_path = fs::path(o.out) / ".batch.json.tmp";
  {
    std::ofstream out(tmp_path);
    out << report.dump(2) << "\n";
    if (!out.flush()) {
      std::fprintf(stderr, "probebaked: error: %s: cannot write\n", tmp_path.string().c_str());
      return kExitIo;
    }
  }
  fs::rename(tmp_path, final_path, ec);
  if (ec) {
    std::fprintf(stderr, "probebaked: error: %s: %s\n", final_path.string().c_str(),
                 ec.message().c_str());
    return kExitIo;
  }
  const int rc = failed == 0 ? kExitOk : ok == 0 ? first_failure : service::kExitPartialBatch;
  Emit(options.json, {{"event", "batch_done"},
                      {"succeeded", ok},
                      {"failed", failed},
                      {"report", fs::absolute(final_path).lexically_normal().string()},
                      {"exit_code", rc}});
  if (!options.json) std::cout << fs::absolute(final_path).lexically_normal().string() << "\n";
  return rc;
}

}  // namespace probebake::commands
