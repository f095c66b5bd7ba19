#include "engine/base/errors.h"

namespace probebake::engine {

std::string_view ErrorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidSpec:
      return "invalid_spec";
    case ErrorCode::kUnsupportedFormat:
      return "unsupported_format";
    case ErrorCode::kMalformedInput:
      return "malformed_input";
    case ErrorCode::kLimitExceeded:
      return "limit_exceeded";
    case ErrorCode::kBadTexels:
      return "bad_texels";
    case ErrorCode::kIo:
      return "io";
    case ErrorCode::kCancelled:
      return "cancelled";
    case ErrorCode::kDeadlineExceeded:
      return "deadline_exceeded";
    case ErrorCode::kDevice:
      return "device";
    case ErrorCode::kInternal:
      return "internal";
    case ErrorCode::kUnreadableInput:
      return "unreadable_input";
    case ErrorCode::kStorageFull:
      return "storage_full";
  }
  return "unknown";
}

}  // namespace probebake::engine
