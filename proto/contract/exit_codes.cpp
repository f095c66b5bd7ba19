#include "contract/exit_codes.h"

#include <nlohmann/json.hpp>
#include <string>

namespace probebake::contract {

namespace {

constexpr ExitCodeRow kTable[] = {
    {kExitOk, "ok", "every requested output was written", "OK"},
    {kExitInternal, "internal", "internal error (a bug, or the OpenCL device or the server failed)",
     "INTERNAL, UNKNOWN, DATA_LOSS and every status not listed below"},
    {kExitUsage, "usage", "the command line itself is wrong", ""},
    {kExitBadInput, "bad_input",
     "the spec or the probe is invalid or cannot be read (the message names the field or file: "
     "a missing probe, an incomplete folder of faces), or an unknown job",
     "INVALID_ARGUMENT, FAILED_PRECONDITION, NOT_FOUND, OUT_OF_RANGE"},
    {kExitUnavailable, "unavailable", "no server could be reached, or it is shutting down (retry)",
     "UNAVAILABLE"},
    {kExitCancelled, "cancelled", "cancelled, interrupted, or past its deadline",
     "CANCELLED, DEADLINE_EXCEEDED"},
    {kExitExhausted, "exhausted",
     "over a configured limit, or the server's queue is full (retry later)", "RESOURCE_EXHAUSTED"},
    {kExitIo, "io", "the outputs could not be written", ""},
    {kExitPartialBatch, "partial_batch",
     "a batch (bake --batch) in which some probes failed and some succeeded", ""},
    {kExitUnauthenticated, "unauthenticated",
     "the server refused the credentials (no token, an unknown token, no client certificate)",
     "UNAUTHENTICATED, PERMISSION_DENIED"},
};

}  // namespace

std::span<const ExitCodeRow> ExitCodeTable() { return kTable; }

std::string_view ExitCodeName(int code) {
  for (const ExitCodeRow& r : kTable)
    if (static_cast<int>(r.code) == code) return r.name;
  return "internal";
}

std::string ExitCodeHelp() {
  std::string s = "Exit codes:\n";
  for (const ExitCodeRow& r : kTable)
    s += "  " + std::to_string(static_cast<int>(r.code)) + "  " + std::string(r.meaning) + "\n";
  return s;
}

std::string_view StatusCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    default:
      return "UNKNOWN";
  }
}

std::string ExitEventLine(int exit_code, std::string_view status, std::string_view message) {
  std::string text(message);
  if (text.empty()) {
    for (const ExitCodeRow& r : ExitCodeTable())
      if (static_cast<int>(r.code) == exit_code) text = std::string(r.meaning);
  }
  const std::string name(ExitCodeName(exit_code));
  const nlohmann::ordered_json e = {{"exit",
                                     {{"code", exit_code},
                                      {"name", name},
                                      {"status", status.empty() ? name : std::string(status)},
                                      {"message", text}}}};
  return e.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace probebake::contract
