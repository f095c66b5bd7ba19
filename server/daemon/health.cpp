#include "daemon/health.h"

#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "contract/user_paths.h"
#include "daemon/serve_config.h"
#include "health.grpc.pb.h"
#include "service/exit_codes.h"

extern char** environ;

namespace probebake::daemon {

namespace {

struct HealthOptions {
  std::string server;
  std::string service;
  std::string config;
  double timeout_seconds = 5;
};

// The address a client reaches the daemon of `config` at: its first listen address, with a
// wildcard host replaced by loopback.
std::string AddressOf(const ServeConfig& config) {
  if (config.listen.empty()) return "unix:" + contract::LocalSocketPath();
  std::string a = config.listen.front();
  for (const char* wildcard : {"0.0.0.0:", "[::]:"}) {
    if (a.rfind(wildcard, 0) == 0) a = "127.0.0.1:" + a.substr(std::string(wildcard).size());
  }
  return a;
}

int Check(const HealthOptions& o) {
  std::string address = o.server;
  if (address.empty()) {
    ServeConfig config;
    try {
      if (!o.config.empty()) ApplyConfigFile(o.config, config);
      ApplyConfigEnvironment(config, environ);
    } catch (const ConfigError& e) {
      std::fprintf(stderr, "probebaked health: %s\n", e.what());
      return service::kExitUsage;
    }
    address = AddressOf(config);
  }
  if (!address.empty() && address.front() == '/') address = "unix:" + address;
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::duration_cast<std::chrono::system_clock::duration>(
                           std::chrono::duration<double>(o.timeout_seconds)));
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(o.service);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = stub->Check(&context, request, &response);
  if (!status.ok()) {
    std::fprintf(stderr, "probebaked health: %s: %s\n", address.c_str(),
                 status.error_message().c_str());
    return service::kExitUnavailable;
  }
  const std::string name = grpc::health::v1::HealthCheckResponse::ServingStatus_Name(
      response.status());
  std::printf("%s\n", name.c_str());
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING
             ? service::kExitOk
             : service::kExitUnavailable;
}

}  // namespace

commands::Subcommand AddHealthCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "health", "Ask a daemon's grpc.health.v1 service; exit 0 when SERVING, 4 otherwise");
  auto o = std::make_shared<HealthOptions>();
  cmd->add_option("--server", o->server,
                  "HOST:PORT or unix:PATH (default: the first listen address of the config)");
  cmd->add_option("--config", o->config, "The daemon's JSON config file (for its address)");
  cmd->add_option("--service", o->service,
                  "Service to ask about (default \"\": the whole server; or probebake.v1.ProbeBake)");
  cmd->add_option("--timeout-seconds", o->timeout_seconds, "Longest wait for the answer")
      ->check(CLI::Range(0.01, 3600.0));
  return {cmd, [o] { return Check(*o); }};
}

}  // namespace probebake::daemon
