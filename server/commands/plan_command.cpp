#include "commands/plan_command.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands/probe_files.h"
#include "engine/base/errors.h"
#include "engine/planner/plan.h"
#include "service/exit_codes.h"
#include "service/spec_convert.h"
#include "service/status.h"

namespace probebake::commands {

int RunPlanCommand(const PlanCommandOptions& options) {
  try {
    engine::Job job =
        service::ToEngineJob(service::ParseSpecJson(ReadInputText(options.spec, "the spec")));
    if (!job.scene) {
      throw engine::EngineError(engine::ErrorCode::kInvalidSpec,
                                "scene: missing (plan works on a spec with a scene section)");
    }
    int face = job.input.face_size.value_or(kPlanAssumedFaceSize);
    std::string face_from = job.input.face_size ? "input.face_size" : "assumed";
    if (!options.probe.empty()) {
      engine::Job probe_job = job;
      probe_job.scene.reset();  // only the probe's loading is checked here
      probe_job.sh = engine::ShJob{};
      const std::vector<engine::ProbeFile> files =
          ReadProbeFiles(options.probe, probe_job.input, options.limits);
      face = ValidateJob(std::move(probe_job), files, options.limits, options.probe).face_size;
      face_from = "probe";
    }
    const engine::ScenePlan plan =
        engine::PlanScene(*job.scene, face, job.pixel, !options.no_opencl);
    if (options.json) {
      nlohmann::json j = engine::PlanJson(plan);
      j["face_size_from"] = face_from;
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::printf("%s", engine::PlanText(plan).c_str());
      if (face_from == "assumed") {
        std::printf(
            "(face size %d assumed: a 1024x512 lat-long probe; give --probe for the real "
            "one)\n",
            face);
      }
    }
    return service::kExitOk;
  } catch (const engine::EngineError& e) {
    return ReportCommandFailure("plan", options.json, e);
  } catch (const std::exception& e) {
    return ReportCommandFailure("plan", options.json,
                                engine::EngineError(engine::ErrorCode::kInternal, e.what()));
  }
}

int ReportCommandFailure(const char* command, bool json, const engine::EngineError& e) {
  std::fprintf(stderr, "%s: error [%s]: %s\n", command,
               std::string(engine::ErrorCodeName(e.code())).c_str(), e.what());
  const int exit_code = service::ExitCodeFor(e.code());
  if (json) {
    std::printf("%s\n",
                contract::ExitEventLine(
                    exit_code, service::StatusCodeName(service::StatusCodeFor(e.code())), e.what())
                    .c_str());
  }
  return exit_code;
}

}  // namespace probebake::commands
