// `probebaked health`: one grpc.health.v1.Health/Check call, for container health checks and
// scripts. Exit 0 when the service is SERVING, 4 (unavailable) when it is not or cannot be reached.
#pragma once

#include "commands/subcommand.h"

namespace probebake::daemon {

// Adds `health` to `app`. Without --server the address is the first of the daemon's own `listen`
// (read from --config FILE and the PROBEBAKED_ environment like `serve`), with a wildcard host
// asked on loopback; without any, the per-user socket.
commands::Subcommand AddHealthCommand(CLI::App& app);

}  // namespace probebake::daemon
