// The engine's one numbered error table. The service maps each code to one gRPC status
// (server/service/status.cpp) and the CLI maps statuses to exit codes (README, "Exit codes").
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace probebake::engine {

enum class ErrorCode : int {
  kInvalidSpec = 1,        // a spec field is missing, unknown or out of range
  kUnsupportedFormat = 2,  // not an OpenEXR or Radiance HDR file, or an unsupported layout
  kMalformedInput = 3,     // the file is truncated or corrupt
  kLimitExceeded = 4,      // dimensions, channels or bytes over the configured limits
  kBadTexels = 5,          // NaN / Inf / negative / over-ceiling texels under the strict policy
  kIo = 6,                 // a file could not be read or written
  kCancelled = 7,          // the job was cancelled
  kDeadlineExceeded = 8,   // the job's deadline passed
  kDevice = 9,             // the OpenCL device failed (build, enqueue, out of resources)
  kInternal = 10,          // a broken invariant: a bug
  kUnreadableInput = 11,   // an input file or folder (probe, face, spec, batch) cannot be read
  kStorageFull = 12,       // the cache's file system is full (or over its quota): retryable
};

std::string_view ErrorCodeName(ErrorCode code);

class EngineError : public std::runtime_error {
 public:
  EngineError(ErrorCode code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

}  // namespace probebake::engine
