// The files of a probe named on a command line, on both ends: one image file, or a folder of six
// face files named px/nx/py/ny/pz/nz, posx/negx/... or +x/-x/... (any extension,
// case-insensitive).
#pragma once

#include <string>
#include <vector>

#include "contract/errors.h"

namespace probebake::contract {

// One path for a file, six in face order (+X, -X, +Y, -Y, +Z, -Z) for a folder. Throws
// BadInputError naming the missing face.
std::vector<std::string> ProbeFiles(const std::string& probe);

}  // namespace probebake::contract
