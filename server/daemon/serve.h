// `probebaked serve`: the daemon's lifecycle. It opens the stores (memory, or the disk cache with
// its optional Redis tier), the OpenCL device (every kernel built before the first job), the bake
// slots, the scheduler and the gRPC service; serves until SIGTERM / SIGINT or until idle; then
// shuts down gracefully: NOT_SERVING, no new jobs, running jobs finish within the grace period or
// are cancelled, the streams deliver their last events, the sockets and the ready file go.
#pragma once

#include <string>

#include "commands/subcommand.h"
#include "daemon/serve_config.h"

namespace probebake::daemon {

// Runs the daemon; returns the process exit code (0 after a clean stop).
int Serve(ServeConfig config, const std::string& version);

// Adds `serve` to `app`: --config FILE and a flag per config key (serve_config.h); run() blocks the
// shutdown signals before any thread exists, reads the config and serves.
commands::Subcommand AddServeCommand(CLI::App& app, const std::string& version);

}  // namespace probebake::daemon
