// probebake: the thin client of probebaked (README, "probebake"). Subcommands bake, status,
// cancel, fetch, info, validate, plan, presets; exit codes in contract/exit_codes.h.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstring>

#include "cli/batch.h"
#include "cli/commands.h"
#include "cli/failure.h"
#include "cli/interrupt.h"
#include "cli/preview.h"
#include "contract/command_docs.h"
#include "contract/exit_codes.h"
#include "contract/presets.h"

#ifndef PROBEBAKE_VERSION
#define PROBEBAKE_VERSION "0.0.0"
#endif

namespace {

// The whole run of a command line; main() adds the --json exit event.
int Run(int argc, char** argv, probebake::cli::InterruptWatcher& interrupt, bool& json_mode);

}  // namespace

int main(int argc, char** argv) {
  // First, before gRPC starts threads: SIGINT / SIGTERM go to the watcher thread only.
  probebake::cli::InterruptWatcher interrupt;
  // A command line that does not parse cannot say whether it asked for --json: the word decides.
  bool json = false;
  for (int i = 1; i < argc; ++i) json = json || std::strcmp(argv[i], "--json") == 0;
  const int rc = Run(argc, argv, interrupt, json);
  if (json && rc != probebake::contract::kExitOk) {
    std::printf("%s\n", probebake::cli::ExitEventLine(rc).c_str());
    std::fflush(stdout);
  }
  return rc;
}

namespace {

int Run(int argc, char** argv, probebake::cli::InterruptWatcher& interrupt, bool& json_mode) {
  using namespace probebake::cli;
  using probebake::cli::ReportFailure;

  CLI::App app{
      "bake image-based lighting through probebaked.\n"
      "Server: --server ADDR, else $PROBEBAKE_SERVER, else a per-user local daemon (started if\n"
      "needed).",
      "probebake"};
  app.footer(probebake::contract::ExitCodeHelp());
  app.require_subcommand(1);

  CommonOptions common;
  app.set_version_flag(
      "--version", [&common] { return VersionText(common); },
      "This program's version and protocol, and the version, engine, kernel "
      "digest and device of the server if one answers (none is started)");
  const auto add_common = [&common](CLI::App* cmd, bool json = true) {
    cmd->add_option("--server", common.server, "HOST:PORT or unix:PATH of probebaked");
    cmd->add_option("--token", common.credentials.token,
                    "Bearer token for the server (default $PROBEBAKE_TOKEN, the client config)");
    cmd->add_option("--ca", common.credentials.ca_file,
                    "CA bundle (PEM) to verify the server with: use TLS ($PROBEBAKE_CA)");
    cmd->add_option("--cert", common.credentials.cert_file,
                    "Client certificate (PEM) for mutual TLS ($PROBEBAKE_CERT)");
    cmd->add_option("--key", common.credentials.key_file,
                    "Key (PEM) of --cert ($PROBEBAKE_KEY)");
    cmd->add_flag("--tls", common.credentials.tls, "Use TLS with the system's CA roots");
    if (json) cmd->add_flag("--json", common.json, "JSON lines on stdout");
  };

  BakeOptions bake;
  CLI::App* bake_cmd = app.add_subcommand("bake", "Bake a probe through the server");
  // PROBE and --spec are required unless --batch names them (checked after parsing).
  bake_cmd->add_option("probe", bake.probe, "Probe file (EXR/HDR), or a folder of six faces");
  bake_cmd->add_option("--spec", bake.spec,
                       "Job spec (JSON); without --spec or --preset the \"default\" preset");
  std::vector<std::string> preset_names;
  for (const auto& p : probebake::contract::Presets()) preset_names.emplace_back(p.name);
  bake_cmd->add_option("--preset", bake.preset, "A built-in spec (probebake presets lists them)")
      ->check(CLI::IsMember(preset_names));
  std::string batch_file;  // cli/batch.h
  bake_cmd->add_option("--batch", batch_file,
                       "Batch file (JSON): one spec, many probes; DIR/<name>/ and DIR/batch.json");
  bake_cmd->add_option("--out", bake.out, "Output folder (written atomically)")->required();
  bake_cmd->add_option("--timeout", bake.timeout_seconds,
                       "Deadline of the job in seconds (0 = none)");
  bake_cmd->add_flag("--quiet", common.quiet, "No progress on stderr");
  bake_cmd->add_flag("--no-cache", bake.no_cache,
                     "Bake even if the server has the result cached, and do not cache it");
  bake_cmd->add_option("--retries", bake.retries,
                       "Bake again this many times when the server goes away or hands the job "
                       "back (each retry is one line on stderr)")
      ->check(CLI::Range(0, 10));
  int batch_jobs = 1;
  bake_cmd->add_option("--jobs", batch_jobs,
                       "With --batch: probes baked at a time (behind a balancer, over its daemons)")
      ->check(CLI::Range(1, 64));
  add_common(bake_cmd);

  BakeOptions preview;  // cli/preview.h
  CLI::App* preview_cmd = app.add_subcommand(
      "preview", "Bake with preview renders: baked vs brute-force spheres and the error");
  preview_cmd->add_option("probe", preview.probe, "Probe file (EXR/HDR), or a folder of six faces")
      ->required();
  preview_cmd->add_option("--spec", preview.spec,
                          "Job spec (JSON); \"preview\": {} is added if absent (default: "
                          "docs/runtime.md's preview spec)");
  preview_cmd->add_option("--out", preview.out, "Output folder (written atomically)")->required();
  preview_cmd->add_option("--timeout", preview.timeout_seconds, "Seconds before the job is cancelled");
  preview_cmd->add_flag("--quiet", common.quiet, "No progress on stderr");
  add_common(preview_cmd);

  std::string job_id;
  CLI::App* status_cmd = app.add_subcommand("status", "A job's state, or the server's load");
  status_cmd->add_option("job", job_id, "Job id (job-...)");
  add_common(status_cmd);

  CLI::App* cancel_cmd = app.add_subcommand("cancel", "Cancel a job");
  cancel_cmd->add_option("job", job_id, "Job id (job-...)")->required();
  add_common(cancel_cmd);

  std::string fetch_out;
  CLI::App* fetch_cmd = app.add_subcommand("fetch", "Wait for a job and write its outputs");
  fetch_cmd->add_option("job", job_id, "Job id (job-...)")->required();
  fetch_cmd->add_option("--out", fetch_out, "Output folder (written atomically)")->required();
  fetch_cmd->add_flag("--quiet", common.quiet, "No progress on stderr");
  add_common(fetch_cmd);

  CLI::App* info_cmd =
      app.add_subcommand("info", "Server version, digests, device, limits, profiles");
  add_common(info_cmd);

  std::string validate_probe, validate_spec;
  CLI::App* validate_cmd =
      app.add_subcommand("validate", "Check a spec (and a probe) locally, without baking");
  validate_cmd->add_option("probe", validate_probe, "Probe file or folder of six faces (optional)");
  validate_cmd->add_option("--spec", validate_spec, "Job spec (JSON)")->required();
  validate_cmd->add_flag("--json", common.json, "A JSON report on stdout");

  std::string plan_spec, plan_probe;
  CLI::App* plan_cmd =
      app.add_subcommand("plan", "What a scene spec would bake (levels, sizes, bytes, time)");
  plan_cmd->add_option("spec", plan_spec, "Job spec with a scene section (JSON)")->required();
  plan_cmd->add_option("--probe", plan_probe, "Probe file or folder (for its face size)");
  plan_cmd->add_flag("--json", common.json, "The plan as JSON on stdout");

  std::string preset_name;
  CLI::App* presets_cmd = app.add_subcommand(
      "presets", "List the built-in specs for --preset, or print one (JSON, to edit as a --spec)");
  presets_cmd->add_option("name", preset_name, "A preset to print")
      ->check(CLI::IsMember(preset_names));

  const probebake::contract::DocCommands docs(app, PROBEBAKE_VERSION);

  const auto usage = [](const std::string& message) {
    return ReportFailure(probebake::contract::kExitUsage, "usage", message);
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    if (rc == 0) return 0;
    RecordFailure(probebake::contract::kExitUsage, "usage", e.what());
    return probebake::contract::kExitUsage;
  }
  json_mode = common.json;
  try {
    if (docs.Run()) return probebake::contract::kExitOk;
    if (*presets_cmd) return RunPresets(preset_name);
    if (*bake_cmd && !batch_file.empty()) {
      if (!bake.probe.empty() || !bake.spec.empty() || !bake.preset.empty()) {
        return usage(
            "bake: --batch names the probes and the spec; give neither PROBE "
            "nor --spec nor --preset with it");
      }
      return RunBatch(common, batch_file, bake, batch_jobs, interrupt);
    }
    if (*bake_cmd && batch_jobs != 1)
      return usage("bake: --jobs is for --batch (one probe bakes as one job)");
    if (*bake_cmd && bake.probe.empty()) return usage("bake: PROBE is required (or --batch)");
    if (*bake_cmd && !bake.spec.empty() && !bake.preset.empty()) {
      return usage(
          "bake: give --spec or --preset, not both (probebake presets NAME "
          "prints a preset to edit into a spec)");
    }
    if (*plan_cmd) return RunPlan(common, plan_spec, plan_probe);
    if (*bake_cmd) return RunBake(common, bake, interrupt);
    if (*preview_cmd) return RunPreview(common, preview, interrupt);
    if (*status_cmd) return RunStatus(common, job_id);
    if (*cancel_cmd) return RunCancel(common, job_id);
    if (*fetch_cmd) return RunFetch(common, job_id, fetch_out, interrupt);
    if (*info_cmd) return RunInfo(common);
    if (*validate_cmd) return RunValidate(common, validate_probe, validate_spec);
  } catch (const std::exception& e) {
    return ReportFailure(probebake::contract::kExitInternal, "INTERNAL",
                         std::string("internal error: ") + e.what());
  }
  return probebake::contract::kExitUsage;
}

}  // namespace
