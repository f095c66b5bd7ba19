#include "cli/failure.h"

#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>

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
  std::string status(contract::ExitCodeName(exit_code)), message;
  if (Last() && Last()->exit_code == exit_code) {
    status = Last()->status;
    message = Last()->message;
  } else {
    for (const contract::ExitCodeRow& r : contract::ExitCodeTable())
      if (static_cast<int>(r.code) == exit_code) message = std::string(r.meaning);
  }
  const nlohmann::ordered_json e = {{"exit",
                                     {{"code", exit_code},
                                      {"name", std::string(contract::ExitCodeName(exit_code))},
                                      {"status", status},
                                      {"message", message}}}};
  return e.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace probebake::cli
