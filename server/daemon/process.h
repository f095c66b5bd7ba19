// Process-level pieces of `probebaked serve`: the per-user socket path, the lock that keeps two
// daemons off one socket, the ready file, and waiting for SIGTERM / SIGINT.
#pragma once

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>

namespace probebake::daemon {

// An exclusive flock on PATH.lock, held for the life of the object.
class SocketLock {
 public:
  // Throws std::runtime_error if another process holds the lock.
  explicit SocketLock(const std::string& socket_path);
  ~SocketLock();
  SocketLock(const SocketLock&) = delete;
  SocketLock& operator=(const SocketLock&) = delete;

 private:
  int fd_ = -1;
};

// Writes `json` to `path` atomically (temporary file + rename). Throws std::runtime_error.
void WriteJsonFileAtomic(const std::string& path, const nlohmann::json& json);

// Blocks SIGTERM, SIGINT (and SIGPIPE) in the calling thread and every thread it creates later;
// call first thing in main, before any thread exists.
void BlockShutdownSignals();
// Waits up to `timeout` for SIGTERM or SIGINT; returns the signal number, or 0 on timeout.
int WaitForShutdownSignal(std::chrono::milliseconds timeout);

}  // namespace probebake::daemon
