#include "service/validate_command.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/errors.h"
#include "service/bake_command.h"
#include "service/exit_codes.h"
#include "service/probe_input.h"
#include "service/spec_convert.h"

namespace probebake::service {

int RunValidateCommand(const ValidateCommandOptions& options) {
  const std::string& probe = options.probe;
  const std::string& spec = options.spec;
  try {
    std::ifstream in(spec);
    if (!in)
      throw engine::EngineError(engine::ErrorCode::kInvalidSpec, spec + ": cannot open the spec");
    std::ostringstream text;
    text << in.rdbuf();
    engine::Job job = ToEngineJob(ParseSpecJson(text.str()));
    nlohmann::json report = {{"valid", true}, {"spec", spec}};
    if (!probe.empty()) {
      std::vector<std::string> paths;
      if (std::filesystem::is_directory(probe)) {
        const auto faces = FindFaceFiles(probe);
        paths.assign(faces.begin(), faces.end());
      } else {
        paths.push_back(probe);
      }
      const engine::LoadLimits& limits = options.limits;
      std::vector<std::vector<std::byte>> bytes;
      for (const std::string& p : paths) bytes.push_back(engine::ReadFileBytes(p, limits));
      std::vector<std::span<const std::byte>> spans(bytes.begin(), bytes.end());
      const ValidationSummary s = ValidateJob(std::move(job), spans, limits, probe);
      report["probe"] = {{"path", probe},
                         {"digest", s.probe_digest},
                         {"layout", engine::LayoutName(s.layout)},
                         {"width", s.width},
                         {"height", s.height},
                         {"face_size", s.face_size},
                         {"sanitized",
                          {{"nan", s.sanitized.nan},
                           {"inf", s.sanitized.inf},
                           {"negative", s.sanitized.negative},
                           {"clamped", s.sanitized.clamped}}}};
      report["stages"] = engine::StageCount(s.job);
    } else {
      report["stages"] = engine::StageCount(job);
    }
    if (options.json) {
      std::printf("%s\n", report.dump().c_str());
    } else if (probe.empty()) {
      std::printf("%s: valid (%d stages; no probe checked)\n", spec.c_str(),
                  report["stages"].get<int>());
    } else {
      const auto& p = report["probe"];
      std::printf("%s with %s: valid (%s %dx%d, face size %d, %d stages)\n", spec.c_str(),
                  probe.c_str(), p["layout"].get<std::string>().c_str(), p["width"].get<int>(),
                  p["height"].get<int>(), p["face_size"].get<int>(), report["stages"].get<int>());
    }
    return kExitOk;
  } catch (const engine::EngineError& e) {
    if (options.json) {
      const nlohmann::json report = {
          {"valid", false}, {"error", engine::ErrorCodeName(e.code())}, {"message", e.what()}};
      std::printf("%s\n", report.dump().c_str());
    }
    std::fprintf(stderr, "validate: error [%s]: %s\n",
                 std::string(engine::ErrorCodeName(e.code())).c_str(), e.what());
    // A probe that cannot be read is bad input here (nothing is written).
    return e.code() == engine::ErrorCode::kIo ? kExitBadInput : ExitCodeFor(e.code());
  }
}

}  // namespace probebake::service
