// Who is calling, and what they may see (README, "Authentication and TLS").
//
// Callers on a unix socket are the socket's owner (the socket is created with per-user
// permissions) and see everything. Callers over TCP present a bearer token ("authorization:
// Bearer <token>" metadata) when the daemon has a token file: each line is
//     <client> <token> [admin]
// ('#' starts a comment); a call without a known token is UNAUTHENTICATED. The file is re-read
// when its time or size changes: write a new file and rename it into place, so a half-written
// file is never read. While it cannot be read the last tokens stay (and the log says so). Without a token file,
// a TCP caller is known by its peer address and, like a unix caller, sees everything.
//
// Visibility. A job is visible to the clients that submitted it (identical requests share one
// job: each submitter is one of its owners) and to admin tokens; to any other client it does not
// exist (NOT_FOUND, with the message of an unknown job). A blob is readable by a client that
// uploaded it or owns a job that produced it (BlobGrants), and by admins.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>

namespace probebake::service {

struct Caller {
  std::string client;   // the token's client name, "local" on a unix socket, else the peer host
  bool admin = false;   // sees every job and blob
};

class TokenTable {
 public:
  // An empty path: no tokens (every caller is admitted). Throws std::runtime_error naming the
  // line of a malformed file.
  explicit TokenTable(std::string path);

  bool enabled() const { return !path_.empty(); }
  // Re-reads the file if it changed since it was read (a malformed new file keeps the old table
  // and returns its error). Returns "" on success or nothing to do.
  std::string ReloadIfChanged();
  std::optional<Caller> Find(const std::string& token) const;
  std::size_t size() const;

 private:
  void Load();

  const std::string path_;
  std::filesystem::file_time_type mtime_{};
  std::uintmax_t size_ = 0;
  bool missing_reported_ = false;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, Caller> by_token_;
};

// The caller of `context`, or UNAUTHENTICATED in `status`.
std::optional<Caller> Authenticate(const grpc::CallbackServerContext& context,
                                   const TokenTable& tokens, grpc::Status* status);

// Which clients may read which blobs: the uploads and the outputs of their jobs. Bounded: past
// `max_entries` (client, blob) pairs the oldest are forgotten (a client that lost a grant gets
// NOT_FOUND and bakes again, a cache hit that grants the outputs anew).
class BlobGrants {
 public:
  explicit BlobGrants(std::size_t max_entries = 1 << 20) : max_entries_(max_entries) {}
  void Grant(const std::string& client, const std::string& hash);
  bool Allowed(const Caller& caller, const std::string& hash) const;
  std::size_t size() const;

 private:
  const std::size_t max_entries_;
  mutable std::mutex mutex_;
  std::list<std::pair<std::string, std::string>> order_;  // (client, hash), oldest first
  std::map<std::pair<std::string, std::string>,
           std::list<std::pair<std::string, std::string>>::iterator>
      index_;
};

}  // namespace probebake::service
