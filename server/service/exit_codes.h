// The documented exit codes of both command lines (README, "Exit codes").
#pragma once

#include "engine/errors.h"

namespace probebake::service {

enum ExitCode : int {
  kExitOk = 0,
  kExitInternal = 1,       // a bug or a device failure on our side
  kExitUsage = 2,          // the command line itself is wrong
  kExitBadInput = 3,       // the spec or the probe is invalid (INVALID_ARGUMENT, FAILED_PRECONDITION)
  kExitUnavailable = 4,    // no server could be reached (UNAVAILABLE)
  kExitCancelled = 5,      // cancelled or past its deadline (CANCELLED, DEADLINE_EXCEEDED)
  kExitExhausted = 6,      // over a limit, or the server's queue is full (RESOURCE_EXHAUSTED)
  kExitIo = 7,             // the outputs could not be written
};

ExitCode ExitCodeFor(engine::ErrorCode code);

}  // namespace probebake::service
