// Content-addressed transfers: local files as blobs, uploads of what the server lacks in chunks of
// at most 1 MiB, and verified downloads.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "probebake/v1/service.grpc.pb.h"

namespace probebake::cli {

// A local file the CLI cannot read or write (reading a probe: exit kExitBadInput; writing a
// download: kExitIo).
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LocalBlob {
  std::string path;
  std::string bytes;
  v1::Digest digest;
};

// Reads and hashes a file. Throws IoError.
LocalBlob ReadLocalBlob(const std::string& path);

// Asks which blobs the server lacks and uploads those. `uploaded_bytes` (optional) receives the
// number of bytes sent.
grpc::Status UploadMissing(v1::ProbeBake::Stub& stub, const std::vector<const LocalBlob*>& blobs,
                           std::int64_t* uploaded_bytes);

// Uploads one blob in chunks.
grpc::Status UploadBlob(v1::ProbeBake::Stub& stub, const LocalBlob& blob);

// Downloads a blob into `path`, checking the offsets, the size and the SHA-256 (a mismatch is
// DATA_LOSS and the file is removed). Local write failures throw IoError.
grpc::Status DownloadBlob(v1::ProbeBake::Stub& stub, const v1::Digest& digest,
                          const std::string& path);

}  // namespace probebake::cli
