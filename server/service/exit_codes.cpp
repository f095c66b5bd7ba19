#include "service/exit_codes.h"

namespace probebake::service {

ExitCode ExitCodeFor(engine::ErrorCode code) {
  using engine::ErrorCode;
  switch (code) {
    case ErrorCode::kInvalidSpec:
    case ErrorCode::kUnsupportedFormat:
    case ErrorCode::kMalformedInput:
    case ErrorCode::kBadTexels:
    case ErrorCode::kUnreadableInput: return kExitBadInput;
    case ErrorCode::kLimitExceeded:
    case ErrorCode::kStorageFull: return kExitExhausted;
    case ErrorCode::kIo: return kExitIo;
    case ErrorCode::kCancelled:
    case ErrorCode::kDeadlineExceeded: return kExitCancelled;
    case ErrorCode::kDevice:
    case ErrorCode::kInternal: return kExitInternal;
  }
  return kExitInternal;
}

}  // namespace probebake::service
