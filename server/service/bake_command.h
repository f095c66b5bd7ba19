// `probebaked bake PROBE --spec SPEC.json --out DIR`: one bake in-process, no network.
#pragma once

#include <string>

#include "engine/image.h"

namespace probebake::service {

struct BakeCommandOptions {
  std::string probe;   // a file, or a folder of six face files for layout "faces"
  std::string spec;    // path of the JSON spec
  std::string out;     // output folder (published atomically)
  unsigned threads = 0;
  engine::LoadLimits limits;
  bool quiet = false;
};

// Returns the process exit code; messages go to stderr, the output folder to stdout.
int RunBakeCommand(const BakeCommandOptions& options);

// The six face files of a folder, in face order: px/nx/py/ny/pz/nz, posx/negx/..., or +x/-x/...
// (any extension, case-insensitive). Throws EngineError(kIo) naming the missing face.
std::array<std::string, 6> FindFaceFiles(const std::string& folder);

}  // namespace probebake::service
