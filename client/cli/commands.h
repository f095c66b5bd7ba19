// The subcommands of `probebake`. Each returns the process exit code (cli/exit_codes.h); messages
// go to stderr, results to stdout.
#pragma once

#include <string>

#include "cli/connection.h"
#include "cli/interrupt.h"
#include "probebake/v1/spec.pb.h"

namespace probebake::cli {

struct CommonOptions {
  std::string server;  // --server; "" = $PROBEBAKE_SERVER, then the local daemon
  bool json = false;   // JSON lines on stdout
  bool quiet = false;  // no progress
  ClientCredentials credentials;  // --token, --ca, --cert, --key, --tls (cli/connection.h)
};

struct BakeOptions {
  std::string probe;
  std::string spec;    // a spec file, or
  std::string preset;  // a built-in spec (contract/presets.h); neither: the "default" preset
  std::string out;
  double timeout_seconds = 0;  // 0 = no deadline
  bool no_cache = false;       // bake even if cached, store nothing (BakeRequest.skip_cache)
  // Bakes run again when the daemon went away or handed the job back (a lost connection, a
  // killed or draining daemon behind a balancer): at most this many more attempts, each in a new
  // session (cli/connection.h, BakeSession), each announced by one line on stderr.
  int retries = 2;
};

int RunBake(const CommonOptions& common, const BakeOptions& options, InterruptWatcher& interrupt);

// One Bake RPC of `spec` (already parsed) for a batch entry (cli/batch.cpp): what happened, for
// the batch report. `options.spec` is not read. Progress goes to the event printer as for bake.
struct BakeOutcome {
  int exit_code = 0;
  std::string key;
  bool cache_hit = false;
  std::string code_name;  // gRPC status name on failure
  std::string message;    // the failure's message
};
BakeOutcome BakeWithSpec(const CommonOptions& common, const BakeOptions& options,
                         const v1::BakeSpec& spec, InterruptWatcher& interrupt);
// Re-attaches to a job, waits for it to end and writes its outputs to `out`.
int RunFetch(const CommonOptions& common, const std::string& job_id, const std::string& out,
             InterruptWatcher& interrupt);
int RunStatus(const CommonOptions& common, const std::string& job_id);
int RunCancel(const CommonOptions& common, const std::string& job_id);
int RunInfo(const CommonOptions& common);
// `probebake presets`: the presets with what each is for, or (`name` given) that preset's JSON.
int RunPresets(const std::string& name);
// `probebake --version`: this program's version and protocol; the server's version, engine,
// kernel digest and device when one answers at the address a command would use (no daemon is
// started for it), else why not.
std::string VersionText(const CommonOptions& common);
// Checks a spec (and a probe, if given) locally with the validator the server uses.
int RunValidate(const CommonOptions& common, const std::string& probe, const std::string& spec);

}  // namespace probebake::cli
