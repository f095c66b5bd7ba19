// The documented exit codes of both command lines, `probebake` and `probebaked` (README, "Exit
// codes"), the gRPC status each stands for, and the status names both print.
#pragma once

#include <grpcpp/support/status.h>

#include <span>
#include <string>
#include <string_view>

namespace probebake::contract {

enum ExitCode : int {
  kExitOk = 0,
  kExitInternal = 1,  // a bug, or the server failed (INTERNAL, UNKNOWN, ...)
  kExitUsage = 2,     // the command line itself is wrong
  kExitBadInput = 3,  // the spec or the probe is invalid (INVALID_ARGUMENT, FAILED_PRECONDITION,
                      // NOT_FOUND, OUT_OF_RANGE)
  kExitUnavailable = 4,   // no server could be reached, or it is shutting down (UNAVAILABLE)
  kExitCancelled = 5,     // cancelled or past its deadline (CANCELLED, DEADLINE_EXCEEDED)
  kExitExhausted = 6,     // over a limit, or the server's queue is full (RESOURCE_EXHAUSTED)
  kExitIo = 7,            // the outputs could not be written here
  kExitPartialBatch = 8,  // a batch in which some probes failed and some succeeded
  kExitUnauthenticated = 9,  // the server refused the credentials (UNAUTHENTICATED,
                             // PERMISSION_DENIED)
};

// One row of the exit-code table: the code, its name (what `--json` failure events carry,
// client/cli/README.md), what it means and the gRPC statuses it stands for ("" for none).
struct ExitCodeRow {
  ExitCode code;
  std::string_view name;
  std::string_view meaning;
  std::string_view statuses;
};

// Every exit code, in order: the one table the README's, the `--help` texts' and the man pages'
// lists are made from.
std::span<const ExitCodeRow> ExitCodeTable();

// The name of `code` ("bad_input"), "internal" for a code not in the table.
std::string_view ExitCodeName(int code);

// The table as the `--help` epilogue of both command lines prints it: "Exit codes:" and one
// indented line per code.
std::string ExitCodeHelp();

// The exit event that ends the --json output of a command failing with `exit_code` (not 0), in both
// command lines (client/cli/README.md, "--json"): {"exit": {"code", "name", "status", "message"}}
// on one line, without a newline; an empty `status` is the code's name and an empty `message` its
// meaning.
std::string ExitEventLine(int exit_code, std::string_view status, std::string_view message);

// The exit code a failed call with `code` ends a command with.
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
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED:
      return kExitUnauthenticated;
    default:
      return kExitInternal;
  }
}

// "INVALID_ARGUMENT", "UNAVAILABLE", ...: the name of a status code as messages print it.
std::string_view StatusCodeName(grpc::StatusCode code);

}  // namespace probebake::contract
