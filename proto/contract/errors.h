// What the contract's functions throw, each kind with its exit code on both ends (exit_codes.h).
#pragma once

#include <stdexcept>

namespace probebake::contract {

// A spec, batch file or probe path that is invalid or cannot be read: kExitBadInput. The message
// names the field or the file.
class BadInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An output folder the local file system refuses: kExitIo.
class OutputFolderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The per-user socket folder is missing, not ours or open to others.
class LocalSocketError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace probebake::contract
