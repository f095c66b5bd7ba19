#include "redis_harness.h"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace probebake::it {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string FindRedisServer() {
  std::string dirs = std::getenv("PATH") ? std::getenv("PATH") : "";
  dirs += ":/usr/bin:/usr/sbin";
  std::stringstream in(dirs);
  std::string d;
  while (std::getline(in, d, ':')) {
    if (d.empty()) continue;
    const std::string p = d + "/redis-server";
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return "";
}

RedisServer::RedisServer(const std::string& dir, std::string socket_perm)
    : dir_(dir), socket_(dir + "/redis.sock"), socket_perm_(std::move(socket_perm)) {}

RedisServer::~RedisServer() { Kill(); }

std::string RedisServer::Start() {
  const std::string bin = FindRedisServer();
  if (bin.empty()) {
    return "redis-server not found on PATH: the shared cache tier's tests need the Debian package "
           "redis-server (scripts/install-deps.sh installs it)";
  }
  Kill();
  std::error_code ec;
  fs::remove(socket_, ec);
  const std::string n = std::to_string(++starts_);
  process_ = std::make_unique<Process>(
      std::vector<std::string>{bin, "--port", "0", "--unixsocket", socket_, "--unixsocketperm",
                               socket_perm_, "--save", "", "--appendonly", "no", "--daemonize", "no",
                               "--dir", dir_, "--loglevel", "warning"},
      EnvChanges{}, dir_ + "/redis-" + n + ".out", dir_ + "/redis-" + n + ".err");
  std::string last_error;
  const bool up = WaitFor(
      [&] {
        if (process_->Wait(0ms).has_value()) return true;
        try {
          const auto c = Connect();
          return c->Command({"PING"}).str == "PONG";
        } catch (const cache::RedisError& e) {
          last_error = e.what();
          return false;
        }
      },
      10s);
  if (process_->Wait(0ms).has_value()) {
    return "redis-server exited at start: " + process_->Stdout() + process_->Stderr();
  }
  if (!up) return "redis-server does not answer on " + socket_ + ": " + last_error;
  return "";
}

void RedisServer::Kill() {
  if (!process_) return;
  if (!process_->Wait(0ms)) {
    process_->Signal(SIGCONT);
    process_->Signal(SIGKILL);
    process_->Wait(10s);
  }
  process_.reset();
}

void RedisServer::Stop(int sig) {
  if (process_) process_->Signal(sig);
}

std::unique_ptr<cache::RedisConnection> RedisServer::Connect() const {
  auto c = std::make_unique<cache::RedisConnection>();
  c->Connect(cache::RedisAddress::Parse(address()), 1000ms);
  return c;
}

}  // namespace probebake::it
