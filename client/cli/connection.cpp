#include "cli/connection.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>
#include <vector>

#include "contract/exit_codes.h"
#include "contract/user_paths.h"
#include "probebake/v1/service.grpc.pb.h"

namespace probebake::cli {

namespace fs = std::filesystem;

ServerTarget ResolveServer(const std::string& flag) {
  std::string address = flag;
  if (address.empty()) {
    if (const char* env = std::getenv("PROBEBAKE_SERVER"); env && *env) address = env;
  }
  if (address.empty()) {
    try {
      return {"unix:" + contract::LocalSocketPath(), true};
    } catch (const contract::LocalSocketError& e) {
      throw ConnectError(e.what());
    }
  }
  if (address.front() == '/') address = "unix:" + address;
  return {address, false};
}

namespace {

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address) {
  grpc::ChannelArguments args;
  // Reconnect quickly: the server is local or on the build farm's network.
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

// One ServerInfo call that fails fast if nothing listens.
grpc::Status Ping(const std::shared_ptr<grpc::Channel>& channel,
                  std::chrono::milliseconds timeout) {
  auto stub = v1::ProbeBake::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + timeout);
  v1::ServerInfoRequest request;
  v1::ServerInfoResponse response;
  return stub->ServerInfo(&context, request, &response);
}

// Starts `probebaked serve` on the socket in its own session, logging to a file beside the socket,
// with the user's result cache (contract::DefaultCacheDir(), capped at kLocalCacheMaxBytes) so a
// rebake that changed nothing is a lookup.
pid_t StartDaemon(const std::string& socket_path, const std::string& log_path) {
  const std::string binary = FindDaemonBinary();
  std::string idle = "300";
  if (const char* env = std::getenv("PROBEBAKE_IDLE_EXIT_SECONDS"); env && *env) idle = env;
  std::vector<std::string> args = {binary,
                                   "serve",
                                   "--listen",
                                   "unix:" + socket_path,
                                   "--idle-exit-seconds",
                                   idle,
                                   "--cache",
                                   contract::DefaultCacheDir(),
                                   "--cache-max-bytes",
                                   std::to_string(kLocalCacheMaxBytes),
                                   "--cache-optional"};
  const pid_t pid = ::fork();
  if (pid < 0)
    throw ConnectError(std::string("cannot start probebaked: fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::setsid();
    // The CLI blocks SIGINT / SIGTERM for its watcher thread; the daemon starts with none blocked.
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    const int null_fd = ::open("/dev/null", O_RDONLY);
    const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
    if (null_fd >= 0) ::dup2(null_fd, 0);
    if (log_fd >= 0) {
      ::dup2(log_fd, 1);
      ::dup2(log_fd, 2);
    }
    for (int fd = 3; fd < 1024; ++fd) ::close(fd);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

}  // namespace

std::string FindDaemonBinary() {
  if (const char* env = std::getenv("PROBEBAKED"); env && *env) return env;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path beside = self.parent_path() / "probebaked";
    if (::access(beside.c_str(), X_OK) == 0) return beside.string();
  }
  if (const char* path = std::getenv("PATH")) {
    std::string p = path;
    std::size_t start = 0;
    while (start <= p.size()) {
      const std::size_t end = std::min(p.find(':', start), p.size());
      const fs::path candidate = fs::path(p.substr(start, end - start)) / "probebaked";
      if (end > start && ::access(candidate.c_str(), X_OK) == 0) return candidate.string();
      start = end + 1;
    }
  }
  throw ConnectError("cannot find probebaked next to " + self.string() +
                     " or on PATH (set PROBEBAKED to its path, or give --server)");
}

int ExecDaemon(const std::vector<std::string>& args) {
  std::string binary;
  try {
    binary = FindDaemonBinary();
  } catch (const ConnectError& e) {
    std::fprintf(stderr, "probebake: error: %s\n", e.what());
    return contract::kExitInternal;
  }
  std::vector<std::string> all = {binary};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  sigset_t none;
  sigemptyset(&none);
  ::pthread_sigmask(SIG_SETMASK, &none, nullptr);
  ::execv(binary.c_str(), argv.data());
  std::fprintf(stderr, "probebake: error: cannot run %s: %s\n", binary.c_str(),
               std::strerror(errno));
  return contract::kExitInternal;
}

std::shared_ptr<grpc::Channel> Connect(const ServerTarget& target, bool verbose) {
  auto channel = MakeChannel(target.address);
  const grpc::Status first = Ping(channel, std::chrono::milliseconds(target.local ? 2000 : 10000));
  if (first.ok()) return channel;
  if (!target.local || first.error_code() != grpc::StatusCode::UNAVAILABLE) {
    throw ConnectError("cannot reach the server at " + target.address + ": " +
                       first.error_message());
  }
  const std::string socket_path = target.address.substr(5);
  const std::string log_path = fs::path(socket_path).parent_path() / "probebaked.log";
  if (verbose)
    std::fprintf(stderr, "probebake: starting probebaked on %s (log: %s)\n", target.address.c_str(),
                 log_path.c_str());
  const pid_t pid = StartDaemon(socket_path, log_path);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  bool exited = false;
  int status = 0;
  while (std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    // A fresh channel each time, so no reconnect backoff delays the first answer.
    channel = MakeChannel(target.address);
    if (Ping(channel, std::chrono::milliseconds(1000)).ok()) return channel;
    // A daemon that lost the race for the socket exits at once; the winner answers soon.
    if (!exited && ::waitpid(pid, &status, WNOHANG) == pid) exited = true;
  }
  throw ConnectError(
      "probebaked did not answer on " + target.address + " within 30 s" +
      (exited ? " (it exited with status " + std::to_string(WEXITSTATUS(status)) + ")" : "") +
      "; see " + log_path);
}

}  // namespace probebake::cli
