#include "service/bake_command.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cache/cache_key.h"
#include "cache/device_identity_cache.h"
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

std::array<std::string, 6> FindFaceFiles(const std::string& folder) {
  static const std::array<std::array<const char*, 3>, 6> kNames = {{{"px", "posx", "+x"},
                                                                    {"nx", "negx", "-x"},
                                                                    {"py", "posy", "+y"},
                                                                    {"ny", "negy", "-y"},
                                                                    {"pz", "posz", "+z"},
                                                                    {"nz", "negz", "-z"}}};
  std::array<std::string, 6> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string stem = entry.path().stem().string();
    std::transform(stem.begin(), stem.end(), stem.begin(), ::tolower);
    for (int f = 0; f < 6; ++f)
      for (const char* n : kNames[f])
        if (stem == n) out[f] = entry.path().string();
  }
  if (ec) throw EngineError(ErrorCode::kIo, folder + ": cannot list: " + ec.message());
  for (int f = 0; f < 6; ++f) {
    if (out[f].empty()) {
      throw EngineError(ErrorCode::kIo, folder + ": no face file named " + kNames[f][0] + ".*, " +
                                            kNames[f][1] + ".* or " + kNames[f][2] + ".*");
    }
  }
  return out;
}

namespace {

class StderrProgress final : public engine::JobControl {
 public:
  explicit StderrProgress(bool quiet) : quiet_(quiet) {}
  void Progress(std::string_view name, int stage, int stages, double fraction) override {
    if (quiet_ || fraction != 0.0) return;
    std::fprintf(stderr, "probebaked: stage %d/%d %.*s\n", stage, stages,
                 static_cast<int>(name.size()), name.data());
  }
  void Check() override {}

 private:
  bool quiet_;
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw EngineError(ErrorCode::kIo, path + ": cannot open spec");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out.flush()) throw EngineError(ErrorCode::kIo, path.string() + ": cannot write");
}

}  // namespace

int RunBakeCommand(const BakeCommandOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto ms = [&t0] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  try {
    engine::Job job = ToEngineJob(ParseSpecJson(ReadText(options.spec)));
    // The probe's bytes: one file, or six faces in face order.
    std::vector<std::vector<std::byte>> inputs;
    const bool folder = fs::is_directory(options.probe);
    if (folder) {
      if (job.input.layout != engine::Layout::kAuto && job.input.layout != engine::Layout::kFaces) {
        throw EngineError(ErrorCode::kInvalidSpec,
                          "input.layout: " + options.probe + " is a folder, which holds six faces");
      }
      for (const std::string& f : FindFaceFiles(options.probe))
        inputs.push_back(engine::ReadFileBytes(f, options.limits));
      job.input.layout = engine::Layout::kFaces;
    } else {
      inputs.push_back(engine::ReadFileBytes(options.probe, options.limits));
    }
    std::vector<std::span<const std::byte>> spans(inputs.begin(), inputs.end());
    const std::string cache_dir =
        options.cache_dir.empty() ? cache::DefaultCacheDir() : options.cache_dir;
    std::unique_ptr<cache::ResultCache> results;
    if (!options.no_cache)
      results = std::make_unique<cache::ResultCache>(cache_dir, options.cache_max_bytes);
    // The manifest's warnings (outputs measured over their bound), on stderr.
    const auto print_warnings = [](const nlohmann::json& m) {
      if (!m.is_object() || !m.contains("warnings")) return;
      for (const nlohmann::json& w : m["warnings"]) {
        if (!w.is_string()) continue;
        std::fprintf(stderr, "probebaked: warning: %s\n", w.get<std::string>().c_str());
      }
    };
    // A hit is served from the outputs alone: publish them, print the manifest path.
    const auto serve_hit = [&](const std::string& hit_key,
                               const std::vector<cache::CachedFile>& files) {
      engine::PublishOutputDir(options.out, [&](const std::string& tmp) {
        for (const cache::CachedFile& f : files) WriteBytes(fs::path(tmp) / f.path, *f.bytes);
      });
      for (const cache::CachedFile& f : files) {
        if (f.path != "manifest.json") continue;
        print_warnings(nlohmann::json::parse(*f.bytes, nullptr, false));
      }
      // From reading the spec to the published folder (process start-up not included).
      if (!options.quiet)
        std::fprintf(stderr, "probebaked: cache hit %s (%.1f ms)\n", hit_key.c_str(), ms());
      std::cout << fs::absolute(options.out).lexically_normal().string() << "/manifest.json\n";
      return kExitOk;
    };

    // The device identity (part of the key) as recorded for this environment: a hit then never
    // opens OpenCL (cache/device_identity_cache.h). A miss opens the device below and keys the
    // result with the identity it reports.
    const engine::opencl::RuntimeConfig cl_config = engine::opencl::WithEnvironment(options.opencl);
    std::string fingerprint;
    std::string key;
    if (results && !options.no_opencl && options.device_cache) {
      fingerprint = cache::DeviceFingerprint(cl_config);
      if (const auto identity = cache::RecordedIdentity(cache_dir, fingerprint)) {
        key = cache::ResultKey(job, spans, *identity);
        if (const auto hit = results->Lookup(key)) return serve_hit(key, *hit);
      }
    }

    engine::Executor executor(options.threads);
    StderrProgress control(options.quiet);
    std::unique_ptr<engine::opencl::Runtime> opencl;
    if (!options.no_opencl) {
      try {
        opencl = std::make_unique<engine::opencl::Runtime>(cl_config);
      } catch (const EngineError& e) {
        // A device that was asked for by name must exist; with none asked for, run on the CPU.
        if (!cl_config.platform.empty() || !cl_config.device.empty()) throw;
        std::fprintf(stderr, "probebaked: no OpenCL device, baking with the CPU reference: %s\n",
                     e.what());
      }
    }
    engine::EngineContext context = MakeEngineContext(executor, opencl.get());
    if (opencl && !fingerprint.empty())
      cache::RecordIdentity(cache_dir, fingerprint, context.identity);

    if (results) {
      const std::string live_key = cache::ResultKey(job, spans, context.identity);
      // Looked up above already when the recorded identity gave the same key.
      if (live_key != key) {
        key = live_key;
        if (const auto hit = results->Lookup(key)) return serve_hit(key, *hit);
      }
    }

    engine::Probe probe;
    if (folder) {
      std::array<std::vector<std::byte>, 6> faces;
      for (int f = 0; f < 6; ++f) faces[f] = std::move(inputs[f]);
      probe = engine::LoadProbeFaces(faces, job.input, options.limits, options.probe);
    } else {
      probe = engine::LoadProbe(inputs[0], job.input, options.limits, options.probe);
    }
    const engine::BakeResult result = engine::Bake(probe, std::move(job), context, control);
    std::vector<cache::CachedFile> outputs;
    nlohmann::json manifest;
    engine::PublishOutputDir(options.out, [&](const std::string& tmp) {
      manifest = engine::WriteBakeOutputs(result, tmp);
      if (results) outputs = cache::ReadOutputFolder(tmp);
    });
    print_warnings(manifest);
    if (results) {
      // The cache is an optimisation: a result it cannot take still is a successful bake.
      try {
        if (results->Store(key, outputs) == cache::PutOutcome::kNondeterministic) {
          std::fprintf(stderr,
                       "probebaked: warning: key %s was cached with other output bytes "
                       "(non-deterministic bake); the cached entry is kept\n",
                       key.c_str());
        }
      } catch (const EngineError& e) {
        std::fprintf(stderr, "probebaked: warning: result not cached: %s\n", e.what());
      }
    }
    if (!options.quiet) std::fprintf(stderr, "probebaked: baked in %.1f ms\n", ms());
    std::cout << fs::absolute(options.out).lexically_normal().string() << "/manifest.json\n";
    return kExitOk;
  } catch (const EngineError& e) {
    std::fprintf(stderr, "probebaked: error [%s]: %s\n",
                 std::string(engine::ErrorCodeName(e.code())).c_str(), e.what());
    return ExitCodeFor(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "probebaked: internal error: %s\n", e.what());
    return kExitInternal;
  }
}

}  // namespace probebake::service
