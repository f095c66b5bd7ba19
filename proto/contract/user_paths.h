// The per-user places both ends agree on: the local daemon's socket and the user's cache folder.
#pragma once

#include <string>

#include "contract/errors.h"

namespace probebake::contract {

// The per-user unix socket of the local daemon: $XDG_RUNTIME_DIR/probebake/probebaked.sock, else
// /tmp/probebake-<uid>/probebaked.sock. `probebake` connects there (and starts `probebaked serve`
// on it when nothing answers); `probebaked serve` listens there when given no address.
// Creates the socket's folder (mode 0700) if needed (not when `create_folder` is false: then a
// missing folder is left missing, and nothing listens at the path returned) and returns the
// socket's path. Throws LocalSocketError when the folder cannot be made, is not a folder, belongs
// to another user or is open to others.
std::string LocalSocketPath(bool create_folder = true);

// The user's result cache folder: $XDG_CACHE_HOME/probebake, else $HOME/.cache/probebake (else
// /tmp/probebake-cache). `probebaked bake` and the daemon `probebake` starts use it by default.
std::string DefaultCacheDir();

}  // namespace probebake::contract
