// Publishing a bake's output folder atomically: everything is written into a fresh temporary
// folder beside the target, flushed, and renamed into place, so a failed or interrupted bake never
// leaves a half-written output folder, and an existing folder is replaced whole or not at all.
#pragma once

#include <functional>
#include <string>

namespace probebake::engine {

// Calls write(tmp_dir) and then moves tmp_dir to `dir`. On any exception the temporary folder is
// removed and `dir` is untouched. An existing `dir` is replaced only if it is empty or holds a
// manifest.json (a previous bake); anything else is refused with EngineError(kIo).
void PublishOutputDir(const std::string& dir, const std::function<void(const std::string&)>& write);

}  // namespace probebake::engine
