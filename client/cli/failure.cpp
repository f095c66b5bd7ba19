#include "cli/failure.h"

#include <cstdio>
#include <mutex>

#include "contract/exit_codes.h"

namespace probebake::cli {

namespace {

// Batch workers report from several threads.
std::mutex mutex;

std::optional<Failure>& Last() {
  static std::optional<Failure> last;
  return last;
}

}  // namespace

void RecordFailure(int exit_code, std::string_view status, const std::string& message) {
  std::lock_guard lock(mutex);
  Last() = Failure{exit_code, std::string(status), message};
}

int ReportFailure(int exit_code, std::string_view status, const std::string& message) {
  std::fprintf(stderr, "probebake: error [%.*s]: %s\n", static_cast<int>(status.size()),
               status.data(), message.c_str());
  RecordFailure(exit_code, status, message);
  return exit_code;
}

const std::optional<Failure>& LastFailure() { return Last(); }

std::string ExitEventLine(int exit_code) {
  std::lock_guard lock(mutex);
  if (Last() && Last()->exit_code == exit_code)
    return contract::ExitEventLine(exit_code, Last()->status, Last()->message);
  return contract::ExitEventLine(exit_code, "", "");
}

}  // namespace probebake::cli
