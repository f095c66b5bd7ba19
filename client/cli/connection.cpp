#include "cli/connection.h"

#include <fcntl.h>
#include <grpcpp/support/client_interceptor.h>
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
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "cli/failure.h"
#include "contract/exit_codes.h"
#include "contract/protocol.h"
#include "contract/sha256.h"
#include "contract/user_paths.h"
#include "probebake/v1/service.grpc.pb.h"

namespace probebake::cli {

namespace fs = std::filesystem;

namespace {

// The client config file's keys, or an empty object when there is no file.
nlohmann::json ClientConfig() {
  std::string path;
  if (const char* env = std::getenv("PROBEBAKE_CONFIG"); env && *env) {
    path = env;
  } else if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg) {
    path = std::string(xdg) + "/probebake/client.json";
  } else if (const char* home = std::getenv("HOME"); home && *home) {
    path = std::string(home) + "/.config/probebake/client.json";
  }
  if (path.empty() || !fs::exists(path)) {
    if (std::getenv("PROBEBAKE_CONFIG") && !path.empty())
      throw ConnectError(path + ": the client config file ($PROBEBAKE_CONFIG) does not exist");
    return nlohmann::json::object();
  }
  std::ifstream in(path);
  nlohmann::json json = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!json.is_object()) throw ConnectError(path + ": the client config is not a JSON object");
  for (const auto& [key, value] : json.items()) {
    if (key != "server" && key != "token" && key != "ca" && key != "cert" && key != "key")
      throw ConnectError(path + ": " + key + ": unknown key (server, token, ca, cert, key)");
    if (!value.is_string()) throw ConnectError(path + ": " + key + ": expected a string");
  }
  return json;
}

// `value` if set, else $env, else the config's `key`.
void Fill(std::string& value, const char* env, const nlohmann::json& config, const char* key) {
  if (!value.empty()) return;
  if (const char* e = std::getenv(env); e && *e) {
    value = e;
  } else if (config.contains(key)) {
    value = config[key].get<std::string>();
  }
}

}  // namespace

ServerTarget ResolveServer(const std::string& flag, ClientCredentials flags,
                           bool create_local_folder) {
  const nlohmann::json config = ClientConfig();
  ClientCredentials credentials = std::move(flags);
  Fill(credentials.token, "PROBEBAKE_TOKEN", config, "token");
  Fill(credentials.ca_file, "PROBEBAKE_CA", config, "ca");
  Fill(credentials.cert_file, "PROBEBAKE_CERT", config, "cert");
  Fill(credentials.key_file, "PROBEBAKE_KEY", config, "key");
  credentials.tls = credentials.tls || !credentials.ca_file.empty();
  std::string address = flag;
  Fill(address, "PROBEBAKE_SERVER", config, "server");
  if (address.empty()) {
    try {
      return {"unix:" + contract::LocalSocketPath(create_local_folder), true, credentials};
    } catch (const contract::LocalSocketError& e) {
      throw ConnectError(e.what());
    }
  }
  if (address.front() == '/') address = "unix:" + address;
  return {address, false, credentials};
}

namespace {

// Adds "authorization: Bearer <token>" to every call (on plaintext channels too, where gRPC's
// call credentials are not sent: a unix socket or a loopback daemon).
class TokenInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit TokenInterceptor(const std::string& token) : value_("Bearer " + token) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->insert({"authorization", value_});
    }
    methods->Proceed();
  }

 private:
  const std::string value_;
};

class TokenInterceptorFactory final
    : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit TokenInterceptorFactory(std::string token) : token_(std::move(token)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new TokenInterceptor(token_);
  }

 private:
  const std::string token_;
};

std::string ReadPem(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw ConnectError(path + ": cannot read the " + std::string(what));
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::shared_ptr<grpc::Channel> MakeChannel(const ServerTarget& target) {
  grpc::ChannelArguments args;
  // Reconnect quickly: the server is local or on the build farm's network. Not
  // GRPC_ARG_MIN_RECONNECT_BACKOFF_MS: gRPC also takes it as the shortest time a connection
  // attempt may take, and a loaded server's handshake can take longer than a short one.
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  const ClientCredentials& c = target.credentials;
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (c.tls && target.address.rfind("unix:", 0) != 0) {
    grpc::SslCredentialsOptions ssl;
    if (!c.ca_file.empty()) ssl.pem_root_certs = ReadPem(c.ca_file, "CA file (--ca)");
    if (!c.cert_file.empty()) ssl.pem_cert_chain = ReadPem(c.cert_file, "certificate (--cert)");
    if (!c.key_file.empty()) ssl.pem_private_key = ReadPem(c.key_file, "key (--key)");
    credentials = grpc::SslCredentials(ssl);
  }
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> interceptors;
  if (!c.token.empty()) interceptors.push_back(std::make_unique<TokenInterceptorFactory>(c.token));
  return grpc::experimental::CreateCustomChannelWithInterceptors(target.address, credentials, args,
                                                                 std::move(interceptors));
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

namespace {

thread_local std::string current_session;

}  // namespace

BakeSession::BakeSession(const std::string& seed)
    : id_(contract::Sha256Hex(seed).substr(0, 32)), previous_(current_session) {
  current_session = id_;
}

BakeSession::~BakeSession() { current_session = previous_; }

void AddSessionMetadata(grpc::ClientContext& context) {
  if (!current_session.empty())
    context.AddMetadata(std::string(contract::kSessionMetadata), current_session);
}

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
    return ReportFailure(contract::kExitInternal, "INTERNAL", e.what());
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
  return ReportFailure(contract::kExitInternal, "INTERNAL",
                       "cannot run " + binary + ": " + std::strerror(errno));
}

std::shared_ptr<grpc::Channel> Connect(const ServerTarget& target, bool verbose) {
  auto channel = MakeChannel(target);
  const grpc::Status first = Ping(channel, std::chrono::milliseconds(target.local ? 2000 : 10000));
  if (first.ok()) return channel;
  if (first.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
      first.error_code() == grpc::StatusCode::PERMISSION_DENIED) {
    throw AuthError("the server at " + target.address + " refused the call: " +
                    first.error_message());
  }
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
    channel = MakeChannel(target);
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
