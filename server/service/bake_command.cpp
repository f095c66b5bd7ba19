#include "service/bake_command.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "engine/bake.h"
#include "engine/errors.h"
#include "engine/executor.h"
#include "engine/output_dir.h"
#include "engine/probe.h"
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

}  // namespace

int RunBakeCommand(const BakeCommandOptions& options) {
  try {
    engine::Job job = ToEngineJob(ParseSpecJson(ReadText(options.spec)));
    engine::Probe probe;
    if (fs::is_directory(options.probe)) {
      if (job.input.layout != engine::Layout::kAuto && job.input.layout != engine::Layout::kFaces) {
        throw EngineError(ErrorCode::kInvalidSpec,
                          "input.layout: " + options.probe + " is a folder, which holds six faces");
      }
      const auto files = FindFaceFiles(options.probe);
      std::array<std::vector<std::byte>, 6> faces;
      for (int f = 0; f < 6; ++f) faces[f] = engine::ReadFileBytes(files[f], options.limits);
      job.input.layout = engine::Layout::kFaces;
      probe = engine::LoadProbeFaces(faces, job.input, options.limits, options.probe);
    } else {
      const auto bytes = engine::ReadFileBytes(options.probe, options.limits);
      probe = engine::LoadProbe(bytes, job.input, options.limits, options.probe);
    }
    engine::Executor executor(options.threads);
    StderrProgress control(options.quiet);
    engine::EngineContext context{executor, engine::EngineIdentity{}};
    const engine::BakeResult result = engine::Bake(probe, std::move(job), context, control);
    engine::PublishOutputDir(options.out, [&](const std::string& tmp) {
      engine::WriteBakeOutputs(result, tmp);
    });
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
