#include "service/status.h"

namespace probebake::service {

grpc::StatusCode StatusCodeFor(engine::ErrorCode code) {
  using engine::ErrorCode;
  switch (code) {
    case ErrorCode::kInvalidSpec:
    case ErrorCode::kUnsupportedFormat:
    case ErrorCode::kMalformedInput:
    case ErrorCode::kBadTexels:
    case ErrorCode::kUnreadableInput:
      return grpc::StatusCode::INVALID_ARGUMENT;
    case ErrorCode::kLimitExceeded:
    case ErrorCode::kStorageFull:
      return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case ErrorCode::kCancelled:
      return grpc::StatusCode::CANCELLED;
    case ErrorCode::kDeadlineExceeded:
      return grpc::StatusCode::DEADLINE_EXCEEDED;
    case ErrorCode::kIo:
    case ErrorCode::kDevice:
    case ErrorCode::kInternal:
      return grpc::StatusCode::INTERNAL;
  }
  return grpc::StatusCode::INTERNAL;
}

grpc::Status ToGrpcStatus(const engine::EngineError& error) {
  return grpc::Status(StatusCodeFor(error.code()), error.what());
}

}  // namespace probebake::service
