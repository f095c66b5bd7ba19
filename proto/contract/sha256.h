// SHA-256 (OpenSSL) in lowercase hex: the content digests of probes, outputs and cache keys, on
// both ends of the API.
#pragma once

#include <string>
#include <string_view>

namespace probebake::contract {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(std::string_view bytes);
  std::string FinishHex();

 private:
  void* ctx_;
};

std::string Sha256Hex(std::string_view bytes);

}  // namespace probebake::contract
