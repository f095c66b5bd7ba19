// The file(s) of a probe on the command line: one image file, or a folder of six face files named
// px/nx/py/ny/pz/nz, posx/negx/..., or +x/-x/... (any extension, case-insensitive), as
// `probebaked bake` reads them.
#pragma once

#include <string>
#include <vector>

namespace probebake::cli {

// One path for a file, six in face order (+X, -X, +Y, -Y, +Z, -Z) for a folder. Throws IoError
// naming the missing face.
std::vector<std::string> ProbeFiles(const std::string& probe);

}  // namespace probebake::cli
