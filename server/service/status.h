// The one mapping from the engine's error table to gRPC status codes (README, "Exit codes" gives
// the CLI's mapping of those codes to exit statuses).
#pragma once

#include <grpcpp/support/status.h>

#include <string_view>

#include "contract/exit_codes.h"
#include "engine/base/errors.h"

namespace probebake::service {

using contract::StatusCodeName;

// kInvalidSpec, kUnsupportedFormat, kMalformedInput, kBadTexels -> INVALID_ARGUMENT;
// kLimitExceeded -> RESOURCE_EXHAUSTED; kCancelled -> CANCELLED; kDeadlineExceeded ->
// DEADLINE_EXCEEDED; kIo (the server could not write its own files), kDevice, kInternal ->
// INTERNAL.
grpc::StatusCode StatusCodeFor(engine::ErrorCode code);

// The status for an engine error, its message unchanged.
grpc::Status ToGrpcStatus(const engine::EngineError& error);

}  // namespace probebake::service
