// Little-endian byte buffers for the binary container writers (KTX2, DDS): every multi-byte
// field of both formats is little-endian, whatever the host.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "engine/base/errors.h"

namespace probebake::engine::containers_internal {

class ByteWriter {
 public:
  void U8(std::uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void U16(std::uint16_t v) {
    for (int i = 0; i < 2; ++i) U8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void U32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) U8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void U64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) U8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void F32(float v) {
    std::uint32_t u;
    std::memcpy(&u, &v, 4);
    U32(u);
  }
  void Bytes(const void* p, std::size_t n) { bytes_.append(static_cast<const char*>(p), n); }
  void PadTo(std::size_t alignment) {
    while (bytes_.size() % alignment != 0) U8(0);
  }
  // Overwrites a field written earlier (offsets known only later).
  void PatchU32(std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes_[at + i] = static_cast<char>(v >> (8 * i));
  }
  void PatchU64(std::size_t at, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) bytes_[at + i] = static_cast<char>(v >> (8 * i));
  }
  std::size_t size() const { return bytes_.size(); }

  // The bytes written, moved out (the writer is empty afterwards).
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

}  // namespace probebake::engine::containers_internal
