// The documented exit codes of `probebake` (README, "Exit codes"): the same table as probebaked's
// (server/service/exit_codes.h, checked equal by tests/integration), reached from gRPC statuses.
#pragma once

#include <grpcpp/support/status.h>

namespace probebake::cli {

enum ExitCode : int {
  kExitOk = 0,
  kExitInternal = 1,  // a bug, or the server failed (INTERNAL, UNKNOWN, ...)
  kExitUsage = 2,     // the command line itself is wrong
  kExitBadInput =
      3,  // the spec or the probe is invalid (INVALID_ARGUMENT, FAILED_PRECONDITION, NOT_FOUND)
  kExitUnavailable = 4,  // no server could be reached, or it is shutting down (UNAVAILABLE)
  kExitCancelled = 5,    // cancelled or past its deadline (CANCELLED, DEADLINE_EXCEEDED)
  kExitExhausted = 6,    // over a limit, or the server's queue is full (RESOURCE_EXHAUSTED)
  kExitIo = 7,           // the outputs could not be written here
};

inline ExitCode ExitCodeForStatus(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return kExitOk;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::NOT_FOUND:
    case grpc::StatusCode::OUT_OF_RANGE:
      return kExitBadInput;
    case grpc::StatusCode::UNAVAILABLE:
      return kExitUnavailable;
    case grpc::StatusCode::CANCELLED:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return kExitCancelled;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return kExitExhausted;
    default:
      return kExitInternal;
  }
}

}  // namespace probebake::cli
