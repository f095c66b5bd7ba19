// The deterministic results the crash-test writer stores (tools/cache_writer.cpp) and the test
// checks (cache_crash_test.cpp).
#pragma once

#include <cstdint>
#include <string>

#include "engine/base/digest.h"

namespace probebake::it {

// Result i's key: SHA-256 of "crash-writer/<i>".
inline std::string WriterKey(long i) {
  return engine::Sha256Hex("crash-writer/" + std::to_string(i));
}

inline std::string OutputName(long i, int j) {
  return "r" + std::to_string(i) + "_" + std::to_string(j);
}

// 1 KiB to ~96 KiB of pseudo-random bytes (a 64-bit LCG seeded by i and j): big enough that a
// kill often lands inside a write.
inline std::string ExpectedBytes(long i, int j) {
  std::uint64_t s = 0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(i * 3 + j + 1);
  const std::size_t n = 1024 + static_cast<std::size_t>((s >> 40) % (95 * 1024));
  std::string out(n, '\0');
  for (char& c : out) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    c = static_cast<char>(s >> 56);
  }
  return out;
}

}  // namespace probebake::it
