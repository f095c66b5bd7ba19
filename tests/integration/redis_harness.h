// A real redis-server for the shared cache tier's tests: started on a unix socket in a private
// folder, without persistence (--port 0 --save "" --appendonly no), killed and restarted on the
// same socket by the tests. redis-server is a Debian package (scripts/install-deps.sh); a machine
// without it fails these tests with a message saying so, it never skips them.
#pragma once

#include <memory>
#include <string>

#include "cache/redis_client.h"
#include "harness.h"

namespace probebake::it {

// The redis-server on PATH (or /usr/bin, /usr/sbin), or "".
std::string FindRedisServer();

class RedisServer {
 public:
  // Does not start yet; the socket will be <dir>/redis.sock, with permissions `socket_perm`
  // (octal, redis-server's --unixsocketperm: "700" for this user only; containers of another uid
  // need more).
  explicit RedisServer(const std::string& dir, std::string socket_perm = "700");
  ~RedisServer();  // SIGKILL if running

  // Starts redis-server and waits until it answers PING; "" on success, else why not.
  std::string Start();
  // SIGKILL and wait: the Redis is gone at once, with everything it held.
  void Kill();
  void Stop(int sig);  // sends `sig` (SIGSTOP / SIGCONT) without waiting
  // "unix:<dir>/redis.sock", the daemons' --redis.
  std::string address() const { return "unix:" + socket_; }
  // A fresh connection to this Redis (1 s timeout). Throws cache::RedisError.
  std::unique_ptr<cache::RedisConnection> Connect() const;

 private:
  std::string dir_, socket_, socket_perm_;
  std::unique_ptr<Process> process_;
  int starts_ = 0;
};

}  // namespace probebake::it
