#include "service/batch_command.h"

#include <google/protobuf/util/json_util.h>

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

#include "cache/cache_key.h"
#include "cache/result_cache.h"
#include "engine/bake.h"
#include "engine/errors.h"
#include "engine/executor.h"
#include "engine/output_dir.h"
#include "engine/probe.h"
#include "service/engine_context.h"
#include "service/exit_codes.h"
#include "service/spec_convert.h"

namespace probebake::service {

namespace fs = std::filesystem;
using engine::EngineError;
using engine::ErrorCode;

namespace {

[[noreturn]] void Fail(const std::string& field, const std::string& what) {
  throw EngineError(ErrorCode::kInvalidSpec, field + ": " + what);
}

std::string ReadText(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw EngineError(ErrorCode::kIo, path + ": cannot open " + what);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool ValidName(const std::string& n) {
  if (n.empty() || n.size() > 128 || n[0] == '.') return false;
  for (char c : n) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

nlohmann::json Triple(const std::string& field, const google::protobuf::RepeatedField<double>& v) {
  if (v.size() != 3)
    Fail(field, "give three numbers x, y, z (got " + std::to_string(v.size()) + ")");
  for (double x : v)
    if (!std::isfinite(x)) Fail(field, "every value must be finite");
  return {v[0], v[1], v[2]};
}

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

LoadedBatch LoadBatchFile(const std::string& path) {
  v1::BatchSpec batch;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(ReadText(path, "the batch file"),
                                                                  &batch, options);
  if (!status.ok()) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "batch: " + std::string(status.message().data(), status.message().size()));
  }
  const fs::path base = fs::path(path).parent_path();
  const auto resolve = [&base](const std::string& p) {
    return fs::path(p).is_absolute() || base.empty() ? p : (base / p).string();
  };
  LoadedBatch out;
  if (batch.has_spec() == !batch.spec_file().empty()) {
    Fail("spec", "give exactly one of \"spec\" (inline) and \"spec_file\"");
  }
  if (batch.has_spec()) {
    out.spec = batch.spec();
  } else {
    try {
      out.spec = ParseSpecJson(ReadText(resolve(batch.spec_file()), "the spec"));
    } catch (const EngineError& e) {
      throw EngineError(e.code(), "spec_file: " + batch.spec_file() + ": " + e.what());
    }
  }
  out.spec_json = SpecToJson(out.spec);
  if (batch.probes_size() < 1 || batch.probes_size() > 10000) {
    Fail("probes", std::to_string(batch.probes_size()) + " probes; give 1 to 10000");
  }
  std::set<std::string> names;
  for (int i = 0; i < batch.probes_size(); ++i) {
    const v1::BatchProbe& p = batch.probes(i);
    const std::string f = "probes[" + std::to_string(i) + "]";
    if (!ValidName(p.name())) {
      Fail(f + ".name", "\"" + p.name() +
                            "\" is not 1..128 characters of [A-Za-z0-9._-] not "
                            "starting with '.'");
    }
    if (p.name() == "batch.json") Fail(f + ".name", "\"batch.json\" is the batch report's name");
    if (!names.insert(p.name()).second) Fail(f + ".name", "\"" + p.name() + "\" is used twice");
    if (p.file().empty()) Fail(f + ".file", "missing");
    BatchProbeEntry e;
    e.name = p.name();
    e.file = resolve(p.file());
    e.placement = nlohmann::json::object();
    if (!p.position().empty()) e.placement["position"] = Triple(f + ".position", p.position());
    if (p.has_influence_box()) {
      const nlohmann::json lo = Triple(f + ".influence_box.min", p.influence_box().min());
      const nlohmann::json hi = Triple(f + ".influence_box.max", p.influence_box().max());
      for (int k = 0; k < 3; ++k) {
        if (lo[k].get<double>() > hi[k].get<double>()) {
          Fail(f + ".influence_box", "min is above max on axis " + std::string(1, "xyz"[k]));
        }
      }
      e.placement["influence_box"] = {{"min", lo}, {"max", hi}};
    }
    if (p.has_blend_zone()) {
      if (!std::isfinite(p.blend_zone()) || p.blend_zone() < 0.0) {
        Fail(f + ".blend_zone", "must be a finite distance >= 0");
      }
      e.placement["blend_zone"] = p.blend_zone();
    }
    out.probes.push_back(std::move(e));
  }
  return out;
}

int RunBatchCommand(const BatchCommandOptions& options) {
  const BakeCommandOptions& o = options.bake;
  LoadedBatch batch;
  engine::Job spec_job;
  try {
    batch = LoadBatchFile(options.batch);
    spec_job = ToEngineJob(batch.spec);
  } catch (const EngineError& e) {
    std::fprintf(stderr, "probebaked: error [%s]: %s: %s\n",
                 std::string(engine::ErrorCodeName(e.code())).c_str(), options.batch.c_str(),
                 e.what());
    return e.code() == ErrorCode::kIo ? kExitBadInput : ExitCodeFor(e.code());
  }
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) {
    std::fprintf(stderr, "probebaked: error: %s: cannot create: %s\n", o.out.c_str(),
                 ec.message().c_str());
    return kExitIo;
  }

  engine::Executor executor(o.threads);
  std::unique_ptr<engine::opencl::Runtime> opencl;
  if (!o.no_opencl) {
    const engine::opencl::RuntimeConfig config = engine::opencl::WithEnvironment(o.opencl);
    try {
      opencl = std::make_unique<engine::opencl::Runtime>(config);
    } catch (const EngineError& e) {
      if (!config.platform.empty() || !config.device.empty()) {
        std::fprintf(stderr, "probebaked: error [device]: %s\n", e.what());
        return kExitInternal;
      }
      if (!o.quiet) std::fprintf(stderr, "probebaked: no OpenCL device: %s\n", e.what());
    }
  }
  engine::EngineContext context = MakeEngineContext(executor, opencl.get());
  std::unique_ptr<cache::ResultCache> results;
  if (!o.no_cache) {
    results = std::make_unique<cache::ResultCache>(
        o.cache_dir.empty() ? cache::DefaultCacheDir() : o.cache_dir, o.cache_max_bytes);
  }

  nlohmann::json report = {{"schema", "probebake.batch/1"},
                           {"batch", fs::absolute(options.batch).lexically_normal().string()},
                           {"spec", nlohmann::json::parse(batch.spec_json)}};
  nlohmann::json probes = nlohmann::json::array();
  int ok = 0, failed = 0, first_failure = kExitOk;
  for (const BatchProbeEntry& p : batch.probes) {
    const auto t0 = std::chrono::steady_clock::now();
    nlohmann::json r = {{"name", p.name}, {"file", p.file}};
    r.update(p.placement);
    Emit(options.json, {{"event", "probe_started"}, {"probe", p.name}});
    try {
      engine::Job job = spec_job;
      std::vector<std::vector<std::byte>> inputs;
      const bool folder = fs::is_directory(p.file);
      if (folder) {
        for (const std::string& f : FindFaceFiles(p.file))
          inputs.push_back(engine::ReadFileBytes(f, o.limits));
        job.input.layout = engine::Layout::kFaces;
      } else {
        inputs.push_back(engine::ReadFileBytes(p.file, o.limits));
      }
      std::vector<std::span<const std::byte>> spans(inputs.begin(), inputs.end());
      const std::string key = cache::ResultKey(job, spans, context.identity);
      const fs::path dir = fs::path(o.out) / p.name;
      bool hit = false;
      if (results) {
        if (const auto cached = results->Lookup(key)) {
          engine::PublishOutputDir(dir.string(), [&](const std::string& tmp) {
            for (const cache::CachedFile& f : *cached) {
              std::ofstream out(fs::path(tmp) / f.path, std::ios::binary);
              out.write(f.bytes->data(), static_cast<std::streamsize>(f.bytes->size()));
              if (!out.flush())
                throw EngineError(ErrorCode::kIo, tmp + "/" + f.path + ": cannot write");
            }
          });
          hit = true;
        }
      }
      if (!hit) {
        engine::Probe probe;
        if (folder) {
          std::array<std::vector<std::byte>, 6> faces;
          for (int f = 0; f < 6; ++f) faces[f] = std::move(inputs[f]);
          probe = engine::LoadProbeFaces(faces, job.input, o.limits, p.file);
        } else {
          probe = engine::LoadProbe(inputs[0], job.input, o.limits, p.file);
        }
        BatchProgress control(p.name, options.json, o.quiet);
        const engine::BakeResult result = engine::Bake(probe, std::move(job), context, control);
        std::vector<cache::CachedFile> outputs;
        engine::PublishOutputDir(dir.string(), [&](const std::string& tmp) {
          engine::WriteBakeOutputs(result, tmp);
          if (results) outputs = cache::ReadOutputFolder(tmp);
        });
        if (results) {
          try {
            results->Store(key, outputs);
          } catch (const EngineError& e) {
            std::fprintf(stderr, "probebaked: [%s] warning: result not cached: %s\n",
                         p.name.c_str(), e.what());
          }
        }
      }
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
    } catch (const EngineError& e) {
      // A probe that cannot be read is bad input of this batch entry.
      const int code =
          e.code() == ErrorCode::kIo && !fs::exists(p.file) ? kExitBadInput : ExitCodeFor(e.code());
      r["status"] = "failed";
      r["error"] = {{"code", std::string(engine::ErrorCodeName(e.code()))},
                    {"message", e.what()},
                    {"exit_code", code}};
      ++failed;
      if (first_failure == kExitOk) first_failure = code;
      Emit(options.json, {{"event", "probe_failed"},
                          {"probe", p.name},
                          {"code", std::string(engine::ErrorCodeName(e.code()))},
                          {"message", e.what()}});
      std::fprintf(stderr, "probebaked: [%s] error [%s]: %s\n", p.name.c_str(),
                   std::string(engine::ErrorCodeName(e.code())).c_str(), e.what());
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
  const int rc = failed == 0 ? kExitOk : ok == 0 ? first_failure : kExitPartialBatch;
  Emit(options.json, {{"event", "batch_done"},
                      {"succeeded", ok},
                      {"failed", failed},
                      {"report", fs::absolute(final_path).lexically_normal().string()},
                      {"exit_code", rc}});
  if (!options.json) std::cout << fs::absolute(final_path).lexically_normal().string() << "\n";
  return rc;
}

}  // namespace probebake::service
