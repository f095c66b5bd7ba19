#include "service/plan_command.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/errors.h"
#include "engine/plan.h"
#include "service/bake_command.h"
#include "service/exit_codes.h"
#include "service/probe_input.h"
#include "service/spec_convert.h"

namespace probebake::service {

int RunPlanCommand(const PlanCommandOptions& options) {
  try {
    std::ifstream in(options.spec);
    if (!in) {
      throw engine::EngineError(engine::ErrorCode::kInvalidSpec,
                                options.spec + ": cannot open the spec");
    }
    std::ostringstream text;
    text << in.rdbuf();
    engine::Job job = ToEngineJob(ParseSpecJson(text.str()));
    if (!job.scene) {
      throw engine::EngineError(engine::ErrorCode::kInvalidSpec,
                                "scene: missing (plan works on a spec with a scene section)");
    }
    int face = job.input.face_size.value_or(kPlanAssumedFaceSize);
    std::string face_from = job.input.face_size ? "input.face_size" : "assumed";
    if (!options.probe.empty()) {
      std::vector<std::string> paths;
      if (std::filesystem::is_directory(options.probe)) {
        const auto faces = FindFaceFiles(options.probe);
        paths.assign(faces.begin(), faces.end());
      } else {
        paths.push_back(options.probe);
      }
      std::vector<std::vector<std::byte>> bytes;
      for (const std::string& p : paths) bytes.push_back(engine::ReadFileBytes(p, options.limits));
      std::vector<std::span<const std::byte>> spans(bytes.begin(), bytes.end());
      engine::Job probe_job = job;
      probe_job.scene.reset();  // only the probe's loading is checked here
      probe_job.sh = engine::ShJob{};
      face = ValidateJob(std::move(probe_job), spans, options.limits, options.probe).face_size;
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
    return kExitOk;
  } catch (const engine::EngineError& e) {
    std::fprintf(stderr, "plan: error [%s]: %s\n",
                 std::string(engine::ErrorCodeName(e.code())).c_str(), e.what());
    return e.code() == engine::ErrorCode::kIo ? kExitBadInput : ExitCodeFor(e.code());
  }
}

}  // namespace probebake::service
