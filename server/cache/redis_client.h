// A small synchronous Redis client over Debian's hiredis: one connection, commands as argument
// vectors (binary safe), pipelining, and connect / command timeouts so that a Redis that stops
// answering costs at most the timeout. Not thread-safe: one connection per thread (or a lock).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

struct redisContext;

namespace probebake::cache {

// A Redis address: "unix:/path/to/redis.sock" or "HOST:PORT".
struct RedisAddress {
  std::string unix_path;  // set for "unix:PATH"
  std::string host;
  int port = 0;
  // Throws EngineError(kInvalidSpec) naming `text` when it is neither form.
  static RedisAddress Parse(const std::string& text);
  std::string ToString() const;
};

// One reply: nil, a string (bulk or status), an integer, or an array of replies.
struct RedisReply {
  enum class Type { kNil, kString, kInteger, kArray, kStatus };
  Type type = Type::kNil;
  std::string str;
  std::int64_t integer = 0;
  std::vector<RedisReply> elements;
};

// A failure of the connection or a Redis error reply; the connection is unusable after a
// connection failure (connected() is false) and must be reopened.
class RedisError : public std::exception {
 public:
  explicit RedisError(std::string what) : what_(std::move(what)) {}
  const char* what() const noexcept override { return what_.c_str(); }

 private:
  std::string what_;
};

class RedisConnection {
 public:
  RedisConnection() = default;
  ~RedisConnection();
  RedisConnection(const RedisConnection&) = delete;
  RedisConnection& operator=(const RedisConnection&) = delete;

  // Connects within `timeout`; later commands time out after `timeout` too. Throws RedisError.
  void Connect(const RedisAddress& address, std::chrono::milliseconds timeout);
  void Close();
  bool connected() const { return ctx_ != nullptr; }

  // Runs one command. Throws RedisError (and closes the connection on an I/O error or timeout;
  // an error reply such as WRONGTYPE leaves it open).
  RedisReply Command(const std::vector<std::string_view>& args);
  // Sends every command, then reads every reply, in order (one round trip). An error reply of
  // one command throws after all replies are read.
  std::vector<RedisReply> Pipeline(const std::vector<std::vector<std::string_view>>& commands);

 private:
  [[noreturn]] void Fail(const std::string& what);
  redisContext* ctx_ = nullptr;
  std::string address_;
};

}  // namespace probebake::cache
