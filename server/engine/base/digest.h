// SHA-256 for content addressing: the engine's name for the one implementation both ends of the
// API use (contract/sha256.h, OpenSSL), with byte-span overloads.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "contract/sha256.h"

namespace probebake::engine {

using contract::Sha256;

inline std::string Sha256Hex(std::string_view text) { return contract::Sha256Hex(text); }
inline std::string Sha256Hex(std::span<const std::byte> bytes) {
  return contract::Sha256Hex(
      std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace probebake::engine
