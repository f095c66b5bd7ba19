// The subcommands of `probebake`. Each returns the process exit code (cli/exit_codes.h); messages
// go to stderr, results to stdout.
#pragma once

#include <string>

#include "cli/interrupt.h"

namespace probebake::cli {

struct CommonOptions {
  std::string server;  // --server; "" = $PROBEBAKE_SERVER, then the local daemon
  bool json = false;   // JSON lines on stdout
  bool quiet = false;  // no progress
};

struct BakeOptions {
  std::string probe;
  std::string spec;
  std::string out;
  double timeout_seconds = 0;  // 0 = no deadline
};

int RunBake(const CommonOptions& common, const BakeOptions& options, InterruptWatcher& interrupt);
// Re-attaches to a job, waits for it to end and writes its outputs to `out`.
int RunFetch(const CommonOptions& common, const std::string& job_id, const std::string& out,
             InterruptWatcher& interrupt);
int RunStatus(const CommonOptions& common, const std::string& job_id);
int RunCancel(const CommonOptions& common, const std::string& job_id);
int RunInfo(const CommonOptions& common);
// Checks a spec (and a probe, if given) locally with the validator the server uses.
int RunValidate(const CommonOptions& common, const std::string& probe, const std::string& spec);

}  // namespace probebake::cli
