#include "cli/blobs.h"

#include <cstdio>
#include <fstream>
#include <iterator>

#include "contract/output_folder.h"
#include "contract/protocol.h"
#include "contract/sha256.h"
#include "cli/connection.h"

namespace probebake::cli {

LocalBlob ReadLocalBlob(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open");
  LocalBlob blob;
  blob.path = path;
  blob.bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(path + ": cannot read");
  blob.digest.set_hash(contract::Sha256Hex(blob.bytes));
  blob.digest.set_size_bytes(static_cast<std::int64_t>(blob.bytes.size()));
  return blob;
}

grpc::Status UploadBlob(v1::ProbeBake::Stub& stub, const LocalBlob& blob) {
  grpc::ClientContext context;
  AddSessionMetadata(context);
  v1::UploadBlobResponse response;
  auto writer = stub.UploadBlob(&context, &response);
  std::size_t offset = 0;
  do {
    v1::UploadBlobRequest chunk;
    if (offset == 0) *chunk.mutable_digest() = blob.digest;
    const std::size_t n = std::min(contract::kChunkBytes, blob.bytes.size() - offset);
    chunk.set_offset(static_cast<std::int64_t>(offset));
    chunk.set_data(blob.bytes.data() + offset, n);
    offset += n;
    // A failed write means the server finished early (already present, or an error): Finish tells.
    if (!writer->Write(chunk)) break;
  } while (offset < blob.bytes.size());
  writer->WritesDone();
  return writer->Finish();
}

grpc::Status UploadMissing(v1::ProbeBake::Stub& stub, const std::vector<const LocalBlob*>& blobs,
                           std::int64_t* uploaded_bytes) {
  if (uploaded_bytes) *uploaded_bytes = 0;
  v1::FindMissingBlobsRequest request;
  for (const LocalBlob* b : blobs) *request.add_digests() = b->digest;
  v1::FindMissingBlobsResponse response;
  grpc::ClientContext context;
  AddSessionMetadata(context);
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  if (grpc::Status s = stub.FindMissingBlobs(&context, request, &response); !s.ok()) return s;
  for (const v1::Digest& missing : response.missing_digests()) {
    for (const LocalBlob* b : blobs) {
      if (b->digest.hash() != missing.hash() || b->digest.size_bytes() != missing.size_bytes())
        continue;
      if (grpc::Status s = UploadBlob(stub, *b); !s.ok()) return s;
      if (uploaded_bytes) *uploaded_bytes += b->digest.size_bytes();
      break;
    }
  }
  return grpc::Status::OK;
}

grpc::Status DownloadBlob(v1::ProbeBake::Stub& stub, const v1::Digest& digest,
                          const std::string& path) {
  grpc::ClientContext context;
  AddSessionMetadata(context);
  v1::GetBlobRequest request;
  *request.mutable_digest() = digest;
  auto reader = stub.GetBlob(&context, request);
  std::FILE* out = std::fopen(path.c_str(), "wb");
  if (!out) {
    context.TryCancel();
    reader->Finish();
    throw IoError(path + ": cannot create");
  }
  contract::Sha256 hash;
  std::int64_t received = 0;
  v1::BlobChunk chunk;
  grpc::Status problem = grpc::Status::OK;
  bool write_failed = false;
  while (reader->Read(&chunk)) {
    if (chunk.offset() != received ||
        received + static_cast<std::int64_t>(chunk.data().size()) > digest.size_bytes()) {
      problem =
          grpc::Status(grpc::StatusCode::DATA_LOSS, path + ": the server sent a chunk at offset " +
                                                        std::to_string(chunk.offset()) +
                                                        ", expected " + std::to_string(received));
      context.TryCancel();
      break;
    }
    hash.Update(chunk.data());
    if (std::fwrite(chunk.data().data(), 1, chunk.data().size(), out) != chunk.data().size()) {
      write_failed = true;
      context.TryCancel();
      break;
    }
    received += static_cast<std::int64_t>(chunk.data().size());
  }
  const grpc::Status status = reader->Finish();
  const bool closed = std::fclose(out) == 0;
  if (write_failed || !closed) {
    std::remove(path.c_str());
    throw IoError(path + ": write failed");
  }
  if (!problem.ok()) {
    std::remove(path.c_str());
    return problem;
  }
  if (!status.ok()) {
    std::remove(path.c_str());
    return status;
  }
  if (received != digest.size_bytes() || hash.FinishHex() != digest.hash()) {
    std::remove(path.c_str());
    return grpc::Status(grpc::StatusCode::DATA_LOSS,
                        path + ": the bytes received do not match sha256:" + digest.hash() + "/" +
                            std::to_string(digest.size_bytes()));
  }
  return grpc::Status::OK;
}

}  // namespace probebake::cli
