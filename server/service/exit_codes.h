// The exit code of each engine failure kind: the commands' side of the exit-code table both
// command lines share (contract/exit_codes.h).
#pragma once

#include "contract/exit_codes.h"
#include "engine/base/errors.h"

namespace probebake::service {

using contract::ExitCode;
using contract::kExitBadInput;
using contract::kExitCancelled;
using contract::kExitExhausted;
using contract::kExitInternal;
using contract::kExitIo;
using contract::kExitOk;
using contract::kExitPartialBatch;
using contract::kExitUnavailable;
using contract::kExitUsage;

ExitCode ExitCodeFor(engine::ErrorCode code);

}  // namespace probebake::service
