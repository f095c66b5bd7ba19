#include "cache/redis_client.h"

#include <hiredis/hiredis.h>
#include <sys/time.h>

#include <charconv>
#include <memory>

#include "engine/base/errors.h"

namespace probebake::cache {

RedisAddress RedisAddress::Parse(const std::string& text) {
  RedisAddress a;
  if (text.rfind("unix:", 0) == 0) {
    a.unix_path = text.substr(5);
    if (a.unix_path.empty()) {
      throw engine::EngineError(engine::ErrorCode::kInvalidSpec,
                                "redis: \"" + text + "\" names no socket path");
    }
    return a;
  }
  const std::size_t colon = text.rfind(':');
  int port = 0;
  const char* end = text.data() + text.size();
  if (colon == std::string::npos || colon == 0 ||
      std::from_chars(text.data() + colon + 1, end, port).ptr != end || port <= 0 || port > 65535) {
    throw engine::EngineError(engine::ErrorCode::kInvalidSpec,
                              "redis: \"" + text + "\" is not unix:PATH or HOST:PORT");
  }
  a.host = text.substr(0, colon);
  a.port = port;
  return a;
}

std::string RedisAddress::ToString() const {
  return unix_path.empty() ? host + ":" + std::to_string(port) : "unix:" + unix_path;
}

namespace {

timeval ToTimeval(std::chrono::milliseconds t) {
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(t.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((t.count() % 1000) * 1000);
  return tv;
}

RedisReply Convert(const redisReply* r) {
  RedisReply out;
  switch (r->type) {
    case REDIS_REPLY_STRING:
      out.type = RedisReply::Type::kString;
      out.str.assign(r->str, r->len);
      break;
    case REDIS_REPLY_STATUS:
    case REDIS_REPLY_ERROR:
      out.type = RedisReply::Type::kStatus;
      out.str.assign(r->str, r->len);
      break;
    case REDIS_REPLY_INTEGER:
      out.type = RedisReply::Type::kInteger;
      out.integer = r->integer;
      break;
    case REDIS_REPLY_ARRAY:
      out.type = RedisReply::Type::kArray;
      for (std::size_t i = 0; i < r->elements; ++i) out.elements.push_back(Convert(r->element[i]));
      break;
    default:
      break;
  }
  return out;
}

struct ReplyDeleter {
  void operator()(void* r) const { freeReplyObject(r); }
};

}  // namespace

RedisConnection::~RedisConnection() { Close(); }

void RedisConnection::Close() {
  if (ctx_ != nullptr) redisFree(ctx_);
  ctx_ = nullptr;
}

void RedisConnection::Fail(const std::string& what) {
  std::string message = "redis " + address_ + ": " + what;
  if (ctx_ != nullptr && ctx_->err != 0) message += ": " + std::string(ctx_->errstr);
  Close();
  throw RedisError(message);
}

void RedisConnection::Connect(const RedisAddress& address, std::chrono::milliseconds timeout) {
  Close();
  address_ = address.ToString();
  const timeval tv = ToTimeval(timeout);
  ctx_ = address.unix_path.empty() ? redisConnectWithTimeout(address.host.c_str(), address.port, tv)
                                   : redisConnectUnixWithTimeout(address.unix_path.c_str(), tv);
  if (ctx_ == nullptr) throw RedisError("redis " + address_ + ": cannot allocate a connection");
  if (ctx_->err != 0) Fail("cannot connect");
  if (redisSetTimeout(ctx_, tv) != REDIS_OK) Fail("cannot set the command timeout");
}

RedisReply RedisConnection::Command(const std::vector<std::string_view>& args) {
  std::vector<std::vector<std::string_view>> one{args};
  return std::move(Pipeline(one).front());
}

std::vector<RedisReply> RedisConnection::Pipeline(
    const std::vector<std::vector<std::string_view>>& commands) {
  if (ctx_ == nullptr) throw RedisError("redis " + address_ + ": not connected");
  for (const auto& args : commands) {
    std::vector<const char*> argv;
    std::vector<std::size_t> lens;
    for (std::string_view a : args) {
      argv.push_back(a.data());
      lens.push_back(a.size());
    }
    if (redisAppendCommandArgv(ctx_, static_cast<int>(argv.size()), argv.data(), lens.data()) !=
        REDIS_OK) {
      Fail("cannot queue a command");
    }
  }
  std::vector<RedisReply> replies;
  std::string error;
  for (std::size_t i = 0; i < commands.size(); ++i) {
    void* raw = nullptr;
    if (redisGetReply(ctx_, &raw) != REDIS_OK || raw == nullptr) Fail("no reply");
    std::unique_ptr<void, ReplyDeleter> holder(raw);
    const auto* r = static_cast<const redisReply*>(raw);
    if (r->type == REDIS_REPLY_ERROR && error.empty()) {
      error = std::string(commands[i].front()) + ": " + std::string(r->str, r->len);
    }
    replies.push_back(Convert(r));
  }
  if (!error.empty()) throw RedisError("redis " + address_ + ": " + error);
  return replies;
}

}  // namespace probebake::cache
