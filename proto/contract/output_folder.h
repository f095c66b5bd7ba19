// Publishing an output folder atomically (`probebake bake`, `probebaked bake` and `--batch`):
// files are written into a fresh temporary folder beside the target, flushed, and renamed into
// place, so a failed or interrupted bake never leaves a half-written folder, and an existing folder
// is replaced whole or not at all (only if it is empty or holds a manifest.json).
#pragma once

#include <functional>
#include <string>

#include "contract/errors.h"

namespace probebake::contract {

// Checks that `dir` could be published to (before any work is done). Throws OutputFolderError.
void CheckOutputFolder(const std::string& dir);

// Calls write(tmp_dir), then moves tmp_dir to `dir`. On any exception the temporary folder is
// removed, `dir` is untouched, and the exception propagates.
void PublishOutputFolder(const std::string& dir,
                         const std::function<void(const std::string&)>& write);

}  // namespace probebake::contract
