// Publishing an output folder atomically, as `probebaked bake` does (server/engine/output_dir.h):
// files are written into a fresh temporary folder beside the target, flushed, and renamed into
// place, so a failed or interrupted bake never leaves a half-written folder, and an existing folder
// is replaced whole or not at all (only if it is empty or holds a manifest.json).
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

namespace probebake::cli {

// Thrown for anything the local file system refuses (exit code kExitIo).
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Checks that `dir` could be published to (before any work is done). Throws IoError.
void CheckOutputFolder(const std::string& dir);

// Calls write(tmp_dir), then moves tmp_dir to `dir`. On any exception the temporary folder is
// removed, `dir` is untouched, and the exception propagates.
void PublishOutputFolder(const std::string& dir,
                         const std::function<void(const std::string&)>& write);

}  // namespace probebake::cli
