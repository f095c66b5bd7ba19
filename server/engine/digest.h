// SHA-256 (OpenSSL) for content addressing.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace probebake::engine {

std::string Sha256Hex(std::span<const std::byte> bytes);
inline std::string Sha256Hex(std::string_view text) {
  return Sha256Hex(std::as_bytes(std::span(text.data(), text.size())));
}

// Incremental hashing of large inputs.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(std::span<const std::byte> bytes);
  void Update(std::string_view text) { Update(std::as_bytes(std::span(text.data(), text.size()))); }
  std::string FinishHex();

 private:
  void* ctx_;
};

}  // namespace probebake::engine
