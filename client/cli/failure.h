// How `probebake` reports a failure: one line on stderr ("probebake: error [STATUS]: message"),
// and with --json also one last JSON object on stdout, the exit event (client/cli/README.md,
// "--json"), so that a plugin reads every outcome from stdout alone.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace probebake::cli {

struct Failure {
  int exit_code = 0;
  std::string status;  // gRPC status name ("INVALID_ARGUMENT"), or "io", "usage", ...
  std::string message;
};

// Prints the failure on stderr, remembers it as the command's last one and returns `exit_code`.
int ReportFailure(int exit_code, std::string_view status, const std::string& message);

// Remembers a failure already printed (the interrupt and retry messages print their own lines).
void RecordFailure(int exit_code, std::string_view status, const std::string& message);

// The command's last recorded failure, if any.
const std::optional<Failure>& LastFailure();

// The exit event of a command that ends with `exit_code` (not 0): {"exit": {"code", "name",
// "status", "message"}} on one line; the message and status are the last recorded failure's when
// it has this exit code, else the exit code's meaning (contract/exit_codes.h).
std::string ExitEventLine(int exit_code);

}  // namespace probebake::cli
