#include "commands/command_line.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands/bake_command.h"
#include "commands/batch_command.h"
#include "commands/cache_command.h"
#include "commands/plan_command.h"
#include "commands/preview_command.h"
#include "commands/validate_command.h"
#include "contract/presets.h"
#include "engine/base/errors.h"
#include "service/exit_codes.h"

namespace probebake::commands {

namespace {

// The input and cost limits of every command that admits a bake (`bake`, `preview`, `validate`).
void AddLimitFlags(CLI::App* cmd, engine::LoadLimits& limits, engine::CostLimits& cost) {
  cmd->add_option("--max-file-bytes", limits.max_file_bytes, "Largest probe file");
  cmd->add_option("--max-pixels", limits.max_pixels, "Largest probe in pixels");
  cmd->add_option("--max-job-bytes", cost.max_job_bytes,
                  "Largest estimated peak memory of the job in bytes (0 = no limit)");
  cmd->add_option("--max-job-work-seconds", cost.max_job_work_seconds,
                  "Largest estimated work of the job, in seconds of the reference machine "
                  "(0 = no limit)");
}

// The options of an in-process bake, shared by `bake` and `preview`.
void AddBakeOptions(CLI::App* cmd, BakeCommandOptions& o) {
  cmd->add_option("--out", o.out, "Output folder")->required();
  cmd->add_option("--threads", o.threads, "Worker threads (0 = all cores)");
  AddLimitFlags(cmd, o.limits, o.cost_limits);
  cmd->add_flag("--quiet", o.quiet, "No progress on stderr");
  cmd->add_option("--cl-platform", o.opencl.platform, "OpenCL platform (name part or index)");
  cmd->add_option("--cl-device", o.opencl.device, "OpenCL device (name part or index)");
  cmd->add_option("--cl-cache-dir", o.opencl.cache_dir, "PoCL kernel cache directory");
  cmd->add_flag("--no-opencl", o.no_opencl, "CPU reference only");
  cmd->add_option("--cache", o.cache_dir,
                  "Local result cache folder (default $XDG_CACHE_HOME/probebake, else "
                  "~/.cache/probebake)");
  cmd->add_option("--cache-max-bytes", o.cache_max_bytes, "Byte cap of the local cache");
  cmd->add_flag("--no-cache", o.no_cache, "Neither read nor write the result cache");
  cmd->add_flag("--no-device-cache{false}", o.device_cache,
                "Open the OpenCL device before the cache lookup instead of using the device "
                "identity recorded in the cache folder");
}

}  // namespace

Subcommand AddBakeCommand(CLI::App& app) {
  auto options = std::make_shared<BakeCommandOptions>();
  auto batch = std::make_shared<BatchCommandOptions>();
  BakeCommandOptions& o = *options;
  BatchCommandOptions& b = *batch;
  CLI::App* cmd = app.add_subcommand("bake", "Bake one probe in-process (no network)");
  // PROBE and --spec are required unless --batch names them all (checked after parsing).
  cmd->add_option("probe", o.probe, "Probe file (EXR/HDR), or a folder of six faces");
  cmd->add_option("--spec", o.spec,
                  "Job spec (JSON); without --spec or --preset the \"default\" preset");
  auto preset = std::make_shared<std::string>();
  std::vector<std::string> preset_names;
  for (const contract::Preset& p : contract::Presets()) preset_names.emplace_back(p.name);
  cmd->add_option("--preset", *preset,
                  "A built-in spec: " + contract::PresetNames() + " (probebake presets)")
      ->check(CLI::IsMember(preset_names));
  cmd->add_option("--batch", b.batch, "Batch file (JSON): one spec, many probes");
  cmd->add_flag("--json", b.json, "With --batch: JSON-lines events on stdout");
  AddBakeOptions(cmd, o);
  return {cmd, [options, batch, preset] {
            if (!batch->batch.empty()) {
              if (!options->probe.empty() || !options->spec.empty() || !preset->empty()) {
                std::fprintf(stderr,
                             "probebaked bake: --batch names the probes and the spec; give "
                             "neither PROBE nor --spec nor --preset with it\n");
                return int{service::kExitUsage};
              }
              batch->bake = *options;
              return RunBatchCommand(*batch);
            }
            if (options->probe.empty()) {
              std::fprintf(stderr, "probebaked bake: PROBE is required (or --batch)\n");
              return int{service::kExitUsage};
            }
            if (!options->spec.empty() && !preset->empty()) {
              std::fprintf(stderr, "probebaked bake: give --spec or --preset, not both\n");
              return int{service::kExitUsage};
            }
            if (!options->spec.empty()) return RunBakeCommand(*options);
            // A preset (or the default one) is a spec like a file's (its name in errors).
            v1::BakeSpec spec;
            try {
              spec = contract::PresetSpec(preset->empty() ? contract::kDefaultPreset : *preset);
            } catch (const contract::BadInputError& e) {
              std::fprintf(stderr, "probebaked: error [INVALID_ARGUMENT]: %s\n", e.what());
              return int{service::kExitBadInput};
            }
            return RunBakeCommand(*options, &spec);
          }};
}

Subcommand AddPreviewCommand(CLI::App& app) {
  auto options = std::make_shared<BakeCommandOptions>();
  BakeCommandOptions& o = *options;
  CLI::App* cmd = app.add_subcommand(
      "preview", "Bake with preview renders: baked vs brute-force spheres and the error");
  cmd->add_option("probe", o.probe, "Probe file (EXR/HDR), or a folder of six faces")->required();
  cmd->add_option("--spec", o.spec,
                  "Job spec (JSON); \"preview\": {} is added if absent. Default: the "
                  "preview spec of docs/runtime.md");
  AddBakeOptions(cmd, o);
  return {cmd, [options] { return RunPreviewCommand(*options); }};
}

Subcommand AddCacheCommand(CLI::App& app) {
  auto options = std::make_shared<CacheCommandOptions>();
  CacheCommandOptions& o = *options;
  CLI::App* cmd = app.add_subcommand(
      "cache", "The local result cache: stats, ls, verify (re-hash everything), gc");
  cmd->add_option("action", o.action, "stats, ls, verify or gc")
      ->required()
      ->check(CLI::IsMember({"stats", "ls", "verify", "gc"}));
  cmd->add_option("--cache", o.cache_dir,
                  "Cache folder (default $XDG_CACHE_HOME/probebake, else ~/.cache/probebake)");
  cmd->add_flag("--json", o.json, "JSON output");
  cmd->add_option("--max-bytes", o.max_bytes, "gc: evict down to this many bytes");
  return {cmd, [options] { return RunCacheCommand(*options); }};
}

Subcommand AddValidateCommand(CLI::App& app) {
  auto options = std::make_shared<ValidateCommandOptions>();
  ValidateCommandOptions& o = *options;
  CLI::App* cmd =
      app.add_subcommand("validate", "Check a spec, and a probe against it, without baking");
  cmd->add_option("probe", o.probe, "Probe file or folder of six faces (optional)");
  cmd->add_option("--spec", o.spec, "Job spec (JSON)")->required();
  cmd->add_flag("--json", o.json, "A JSON report on stdout");
  AddLimitFlags(cmd, o.limits, o.cost_limits);
  cmd->add_flag("--no-opencl", o.no_opencl, "Estimate the cost of a bake without OpenCL");
  return {cmd, [options] { return RunValidateCommand(*options); }};
}

Subcommand AddPlanCommand(CLI::App& app) {
  auto options = std::make_shared<PlanCommandOptions>();
  PlanCommandOptions& o = *options;
  CLI::App* cmd =
      app.add_subcommand("plan", "What a scene spec would bake (levels, sizes, bytes, time)");
  cmd->add_option("spec", o.spec, "Job spec with a scene section (JSON)")->required();
  cmd->add_option("--probe", o.probe, "Probe file or folder (for its face size)");
  cmd->add_flag("--json", o.json, "The plan as JSON on stdout");
  cmd->add_flag("--no-opencl", o.no_opencl, "Estimate times for the CPU reference");
  return {cmd, [options] { return RunPlanCommand(*options); }};
}

}  // namespace probebake::commands
