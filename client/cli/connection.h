// Which server the CLI talks to, and the channel to it: --server, then $PROBEBAKE_SERVER, then the
// per-user unix socket, where `probebaked serve` is started if nothing answers (it exits again
// after $PROBEBAKE_IDLE_EXIT_SECONDS, default 300, without work).
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace probebake::cli {

// The byte cap of the result cache of the daemon `probebake` starts itself (README, "Cache").
inline constexpr std::int64_t kLocalCacheMaxBytes = std::int64_t{4} << 30;

// No server could be reached (exit code contract::kExitUnavailable).
class ConnectError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// How the CLI proves who it is to a server (README, "Authentication and TLS"). Each field comes
// from its flag (--token, --ca, --cert, --key, --tls), else the environment ($PROBEBAKE_TOKEN,
// $PROBEBAKE_CA, $PROBEBAKE_CERT, $PROBEBAKE_KEY), else the client config file ($PROBEBAKE_CONFIG,
// else $XDG_CONFIG_HOME/probebake/client.json, else ~/.config/probebake/client.json: a JSON
// object with "server", "token", "ca", "cert", "key"). TLS is used with a CA file (or --tls: the
// system's roots); cert and key are the client certificate of mutual TLS. The token goes with
// every call as "authorization: Bearer <token>".
struct ClientCredentials {
  std::string token;
  std::string ca_file;
  std::string cert_file;
  std::string key_file;
  bool tls = false;
};

// The server refused the caller's credentials (exit code contract::kExitUnauthenticated).
class AuthError : public ConnectError {
 public:
  using ConnectError::ConnectError;
};

// The status a connection failure stands for: UNAUTHENTICATED for an AuthError, else UNAVAILABLE.
inline grpc::StatusCode ConnectErrorCode(const ConnectError& e) {
  return dynamic_cast<const AuthError*>(&e) ? grpc::StatusCode::UNAUTHENTICATED
                                            : grpc::StatusCode::UNAVAILABLE;
}

struct ServerTarget {
  std::string address;  // a gRPC target: "host:port" or "unix:/path"
  bool local = false;   // the per-user socket: auto-start allowed
  ClientCredentials credentials;
};

// `flag` is the --server value ("" if not given). A path starting with '/' means a unix socket.
// `flags`: what the command line gave; the rest is filled from the environment and the config
// file. Throws ConnectError for an unreadable config file. `create_local_folder` false: the
// per-user socket's folder is not created when missing (contract::LocalSocketPath).
ServerTarget ResolveServer(const std::string& flag, ClientCredentials flags = {},
                           bool create_local_folder = true);

// The probebaked binary: $PROBEBAKED, else next to this program, else on PATH. Throws ConnectError.
std::string FindDaemonBinary();

// Runs `probebaked ARGS...` (FindDaemonBinary) in place of this process, with the signals the
// interrupt watcher blocks unblocked again so Ctrl-C reaches it. Returns only when that fails,
// with the exit code for it (the error printed).
int ExecDaemon(const std::vector<std::string>& args);

// The session of one bake attempt (contract/protocol.h, kSessionMetadata): while it lives, every
// call this thread tags with AddSessionMetadata carries its id, so a balancer keeps the attempt on
// one daemon. The id is a digest of `seed`: the bake's content (its probe digests and spec) and
// the attempt's number, so the same bake reaches the same daemon (its local cache, and identical
// concurrent requests joined in its scheduler) while a retried attempt, and any other bake, is
// hashed afresh. Per thread: the concurrent bakes of a batch each have their own.
class BakeSession {
 public:
  explicit BakeSession(const std::string& seed);
  ~BakeSession();
  BakeSession(const BakeSession&) = delete;
  BakeSession& operator=(const BakeSession&) = delete;
  const std::string& id() const { return id_; }

 private:
  std::string id_;
  std::string previous_;
};
// Adds the current thread's session id to `context` (nothing outside a BakeSession).
void AddSessionMetadata(grpc::ClientContext& context);

// A channel on which the server answered ServerInfo. For a local target, starts the daemon if
// needed and waits up to 30 s for it. `verbose` prints what is done on stderr. Throws ConnectError.
std::shared_ptr<grpc::Channel> Connect(const ServerTarget& target, bool verbose);

}  // namespace probebake::cli
