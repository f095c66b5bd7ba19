// Fuzz target: the upload stream's message handling (service/upload_assembler.h), driven by a
// sequence of operations decoded from the input, each one byte and its operands:
//   0  a message with a digest: 1 byte picks the hash (0: the digest of every chunk the input
//      sends, hash and size, so complete uploads are reached; else a fixed or an invalid hash),
//      4 bytes its size
//   1  a message with a chunk: 2 bytes of length, then that many bytes; offset as expected
//   2  the same with an offset of its own (4 bytes)
//   3  a message with another digest and a chunk
//   4  the end of the stream (Finish)
// The invariants: a committed blob's bytes hash to its digest and have its size; the bytes the
// budget granted are never more than the budget.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "contract/sha256.h"
#include "service/upload_assembler.h"

using namespace probebake;

namespace {

struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  bool Byte(std::uint8_t* v) {
    if (n < 1) return false;
    *v = *p++;
    --n;
    return true;
  }
  std::uint32_t Uint(int bytes) {
    std::uint32_t v = 0;
    for (int i = 0; i < bytes && n > 0; ++i, --n) v = (v << 8) | *p++;
    return v;
  }
  std::string Take(std::size_t k) {
    k = std::min(k, n);
    std::string s(reinterpret_cast<const char*>(p), k);
    p += k;
    n -= k;
    return s;
  }
};

// Decodes the operations; `assembler` null: only gathers the chunks' bytes.
void Run(const std::uint8_t* data, std::size_t size, service::UploadAssembler* assembler,
         const cache::BlobDigest& sent, std::string* gathered, std::int64_t budget) {
  Reader in{data, size};
  std::int64_t offset = 0;
  std::uint8_t op = 0;
  while (in.Byte(&op)) {
    v1::UploadBlobRequest r;
    switch (op % 5) {
      case 0:
      case 3: {
        std::uint8_t pick = 0;
        in.Byte(&pick);
        const std::string hash = pick == 0   ? sent.hash
                                 : pick == 1 ? std::string(64, 'f')
                                 : pick == 2 ? std::string(64, 'A')
                                             : std::string(pick % 70, 'a');
        r.mutable_digest()->set_hash(hash);
        const std::int32_t declared = static_cast<std::int32_t>(in.Uint(4));
        r.mutable_digest()->set_size_bytes(pick == 0 ? sent.size_bytes : declared);
        if (op % 5 == 3) r.set_data(in.Take(in.Uint(2)));
        r.set_offset(offset);
        break;
      }
      case 1:
      case 2:
        r.set_data(in.Take(in.Uint(2)));
        r.set_offset(op % 5 == 2 ? static_cast<std::int32_t>(in.Uint(4)) : offset);
        break;
      case 4: {
        if (!assembler) return;
        cache::BlobDigest digest;
        std::string bytes;
        if (assembler->Finish(&digest, &bytes).ok()) {
          if (static_cast<std::int64_t>(bytes.size()) != digest.size_bytes ||
              contract::Sha256Hex(bytes) != digest.hash) {
            __builtin_trap();
          }
        }
        return;
      }
    }
    if (!assembler) {
      *gathered += r.data();
      continue;
    }
    if (!assembler->Accept(r).ok() || assembler->already_present()) return;
    offset += static_cast<std::int64_t>(r.data().size());
    if (assembler->reserved() > budget) __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  constexpr std::int64_t kMaxBlob = 1 << 20;
  constexpr std::int64_t kBudget = 256 << 10;
  std::string gathered;
  Run(data, size, nullptr, {}, &gathered, kBudget);
  const cache::BlobDigest sent{contract::Sha256Hex(gathered),
                               static_cast<std::int64_t>(gathered.size())};
  std::int64_t granted = 0;
  service::UploadAssembler assembler(
      kMaxBlob,
      [&](std::int64_t bytes) {
        if (bytes < 0) __builtin_trap();
        if (granted + bytes > kBudget) return false;
        granted += bytes;
        return true;
      },
      [](const cache::BlobDigest& d) { return !d.hash.empty() && d.hash[0] == 'f'; });
  Run(data, size, &assembler, sent, nullptr, kBudget);
  return 0;
}
