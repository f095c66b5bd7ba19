#include "commands/validate_command.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cache/cached_bake.h"
#include "commands/plan_command.h"
#include "commands/probe_files.h"
#include "engine/base/errors.h"
#include "engine/pipeline/plan_bake.h"
#include "service/exit_codes.h"
#include "service/spec_convert.h"

namespace probebake::commands {

int RunValidateCommand(const ValidateCommandOptions& options) {
  const std::string& probe = options.probe;
  const std::string& spec = options.spec;
  try {
    engine::Job job = service::ToEngineJob(service::ParseSpecJson(ReadInputText(spec, "the spec")));
    nlohmann::json report = {{"valid", true}, {"spec", spec}};
    std::string stages_at;  // without a probe, the face size a scene's stages were planned at
    if (!probe.empty()) {
      const std::vector<engine::ProbeFile> files = ReadProbeFiles(probe, job.input, options.limits);
      const engine::JobCost cost = cache::AdmitBake(job, files, options.limits,
                                                    options.cost_limits, !options.no_opencl, probe);
      report["cost"] = nlohmann::json::parse(engine::JobCostText(cost));
      const engine::Job requested = job;
      const ValidationSummary s = ValidateJob(std::move(job), files, options.limits, probe);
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
      report["stages"] = engine::BakeStageCount(requested, s.face_size, !options.no_opencl);
    } else if (job.scene) {
      // A scene's plan depends on the face size: the one `plan` assumes without a probe.
      report["stages"] = engine::BakeStageCount(
          job, job.input.face_size.value_or(kPlanAssumedFaceSize), !options.no_opencl);
      stages_at =
          " at face size " + std::to_string(job.input.face_size.value_or(kPlanAssumedFaceSize));
    } else {
      report["stages"] = engine::StageCount(job);
    }
    if (options.json) {
      std::printf("%s\n", report.dump().c_str());
    } else if (probe.empty()) {
      std::printf("%s: valid (%d stages%s; no probe checked)\n", spec.c_str(),
                  report["stages"].get<int>(), stages_at.c_str());
    } else {
      const auto& p = report["probe"];
      std::printf("%s with %s: valid (%s %dx%d, face size %d, %d stages; estimated %.0f MiB, "
                  "%.1f s of work)\n",
                  spec.c_str(), probe.c_str(), p["layout"].get<std::string>().c_str(),
                  p["width"].get<int>(), p["height"].get<int>(), p["face_size"].get<int>(),
                  report["stages"].get<int>(),
                  report["cost"]["peak_bytes"].get<double>() / double(1 << 20),
                  report["cost"]["work_seconds"].get<double>());
    }
    return service::kExitOk;
  } catch (const engine::EngineError& e) {
    if (options.json) {
      const nlohmann::json report = {
          {"valid", false}, {"error", engine::ErrorCodeName(e.code())}, {"message", e.what()}};
      std::printf("%s\n", report.dump().c_str());
    }
    return ReportCommandFailure("validate", options.json, e);
  } catch (const std::exception& e) {
    return ReportCommandFailure("validate", options.json,
                                engine::EngineError(engine::ErrorCode::kInternal, e.what()));
  }
}

}  // namespace probebake::commands
