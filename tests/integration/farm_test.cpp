// A farm on one machine: three `probebaked serve` on 127.0.0.1 (port 0, then the same port again
// after a restart) sharing one real redis-server on a unix socket, behind Debian's nginx rendered
// from deploy/nginx/probebake.conf.in (listening on a unix socket), driven by the real probebake
// CLI through the balancer. The nodes are processes, or with PROBEBAKE_FARM_IMAGE set containers
// of that image (`docker run --network host`, tests/docker/farm.sh), in the same topology.
//
// What is checked is what a farm must do: bakes spread over the nodes; the same bake reaches the
// same node (its local tier), and on another node it is a shared-tier hit with the same bytes; a
// node killed mid-bake costs the client one retry line and no failure; a drained node (SIGTERM)
// reports NOT_SERVING and no client call fails; identical bakes on several nodes at once bake once
// (single flight through a Redis lease that expires, so a dead holder blocks nobody); a batch
// spreads over the nodes. The figures
// (cross-node hit, retry after a kill, the drain) are printed, never asserted: timings belong in
// benchmarks (Farm.DISABLED_BatchThroughputByNodeCount prints the batch throughput per node count).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <thread>

#include "harness.h"
#include "health.grpc.pb.h"
#include "redis_harness.h"

namespace probebake::it {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::string SourceDir() { return fs::path(PROBEBAKE_TEST_DATA).parent_path().parent_path(); }

std::string FindNginx() {
  for (const char* p : {"/usr/sbin/nginx", "/usr/bin/nginx"})
    if (::access(p, X_OK) == 0) return p;
  return "";
}

// The image the nodes run from, or "" for processes.
std::string FarmImage() {
  const char* image = std::getenv("PROBEBAKE_FARM_IMAGE");
  return image ? image : "";
}

// The docker client: $DOCKER, else Debian's.
std::string Docker() {
  const char* docker = std::getenv("DOCKER");
  return docker && *docker ? docker : "/usr/bin/docker";
}

// One daemon of the farm: `probebaked serve` on 127.0.0.1 with its own cache folder, the shared
// Redis and a metrics port, as a process or as a container of the farm image.
class Node {
 public:
  Node(std::string name, std::string dir, std::string redis)
      : name_(std::move(name)), dir_(std::move(dir)), redis_(std::move(redis)) {
    fs::create_directories(dir_);
    if (!FarmImage().empty()) {
      // The container writes the cache and the ready file into the bind-mounted folder as its
      // own non-root user.
      fs::permissions(dir_, fs::perms::all);
    }
  }
  ~Node() {
    if (Running()) Signal(SIGKILL);
    if (process_) process_->Wait(30s);
  }

  // Starts on `listen` ("127.0.0.1:0" first, then the port it had); waits for its ready file.
  void Start(const std::string& listen = "127.0.0.1:0") {
    const std::string ready = dir_ + "/ready.json";
    fs::remove(ready);
    std::vector<std::string> serve = {
        "serve",         "--listen",       listen,
        "--cache-dir",   dir_ + "/cache",  "--redis",
        redis_,          "--metrics-listen", "127.0.0.1:0",
        "--ready-file",  ready,            "--max-concurrent-bakes",
        "1",             "--threads-per-bake", "1",
        // Short enough for the tests to see a dead holder's lease expire.
        "--redis-lease-seconds", "3", "--shutdown-grace-seconds", "60"};
    std::vector<std::string> argv;
    if (core_ >= 0) argv = {"/usr/bin/taskset", "-c", std::to_string(core_)};
    if (FarmImage().empty()) {
      argv.push_back(PROBEBAKED_BIN);
    } else {
      container_ = "probebake-farm-" + std::to_string(::getpid()) + "-" + name_;
      // The farm's folder (this node's, and Redis's socket) at the same path inside.
      const std::string farm = fs::path(redis_.substr(5)).parent_path().string();
      argv.insert(argv.end(), {Docker(), "run", "--rm", "--name", container_, "--network", "host",
                               "-v", farm + ":" + farm, FarmImage()});
    }
    argv.insert(argv.end(), serve.begin(), serve.end());
    process_ = std::make_unique<Process>(argv, EnvChanges{}, dir_ + "/out.log",
                                         dir_ + "/daemon.log");
    const bool up = WaitFor([&] { return fs::exists(ready) || process_->Wait(0ms).has_value(); },
                            FarmImage().empty() ? 30s : 90s);
    if (!up || !fs::exists(ready))
      throw std::runtime_error(name_ + " did not start: " + process_->Stderr());
    const auto j = nlohmann::json::parse(ReadFile(ready));
    address_ = j.at("listen").at(0).get<std::string>();
    metrics_port_ = j.at("metrics_port").get<int>();
  }

  // Runs the daemon (its bake threads and PoCL's) on one CPU only; -1 = any.
  void PinTo(int core) { core_ = core; }
  bool Running() { return process_ && !process_->Wait(0ms).has_value(); }
  void Signal(int sig) {
    if (container_.empty()) {
      process_->Signal(sig);
    } else {
      RunProcess({Docker(), "kill", "--signal", std::to_string(sig), container_}, {}, 30s);
    }
  }
  std::optional<int> Wait(std::chrono::milliseconds timeout) { return process_->Wait(timeout); }

  // A counter or gauge of the node's /metrics (0 if absent).
  double Metric(const std::string& name) const {
    const std::string text = HttpGet(metrics_port_, "/metrics");
    const std::regex line("(^|\n)" + name + "(\\{\\})? ([0-9.e+-]+)");
    std::smatch m;
    return std::regex_search(text, m, line) ? std::stod(m[3]) : 0;
  }

  // grpc.health.v1 on the node's own address, bypassing the balancer.
  std::string Health() const {
    auto stub = grpc::health::v1::Health::NewStub(
        grpc::CreateChannel(address_, grpc::InsecureChannelCredentials()));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 2s);
    grpc::health::v1::HealthCheckRequest request;
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status s = stub->Check(&context, request, &response);
    if (!s.ok()) return "unreachable";
    return grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status());
  }

  const std::string& name() const { return name_; }
  const std::string& address() const { return address_; }
  std::string Log() const { return process_ ? process_->Stderr() : ""; }

 private:
  std::string name_, dir_, redis_, address_, container_;
  int metrics_port_ = 0;
  int core_ = -1;
  std::unique_ptr<Process> process_;
};

// Redis, `count` nodes and nginx in front of them.
class Farm {
 public:
  // Containers run as the image's own user: they need to reach the farm's folder and Redis.
  // `pin`: node i runs on CPU i mod the machine's CPUs (a node a core, where there are enough).
  explicit Farm(int count, bool pin = false)
      : redis_(dir_.path(), FarmImage().empty() ? "700" : "777") {
    if (!FarmImage().empty()) fs::permissions(dir_.path(), fs::perms::all);
    if (FindNginx().empty())
      throw std::runtime_error("nginx is not installed (Debian package nginx-light, "
                               "scripts/packages.txt)");
    if (std::string e = redis_.Start(); !e.empty()) throw std::runtime_error(e);
    for (int i = 1; i <= count; ++i) {
      nodes_.push_back(std::make_unique<Node>("n" + std::to_string(i),
                                              dir_ / ("n" + std::to_string(i)), redis_.address()));
      if (pin)
        nodes_.back()->PinTo(static_cast<int>((i - 1) % std::max(1u, std::thread::hardware_concurrency())));
      nodes_.back()->Start();
    }
    StartNginx();
  }
  ~Farm() {
    if (nginx_) {
      nginx_->Signal(SIGQUIT);
      if (!nginx_->Wait(10s)) nginx_->Signal(SIGKILL);
    }
  }

  std::string balancer() const { return "unix:" + dir_ / "lb.sock"; }
  Node& node(std::size_t i) { return *nodes_.at(i); }
  std::size_t size() const { return nodes_.size(); }
  const TempDir& dir() const { return dir_; }
  std::string NginxLog() const { return ReadFile(dir_ / "nginx/error.log"); }

  // The sum over the nodes of a metric, and each node's value.
  std::vector<double> PerNode(const std::string& metric) {
    std::vector<double> v;
    for (auto& n : nodes_) v.push_back(n->Running() ? n->Metric(metric) : 0);
    return v;
  }

  // The node running a job, once one does (nullopt after `timeout`).
  std::optional<std::size_t> WaitForRunningNode(std::chrono::seconds timeout) {
    std::optional<std::size_t> found;
    WaitFor(
        [&] {
          const std::vector<double> running = PerNode("probebake_jobs_running");
          for (std::size_t i = 0; i < running.size() && !found; ++i)
            if (running[i] >= 1) found = i;
          return found.has_value();
        },
        timeout);
    return found;
  }

  // Restarts node `i` on the port it had, after it stopped.
  void Restart(std::size_t i) {
    Node& n = node(i);
    n.Wait(60s);
    n.Start(n.address());
  }

 private:
  void StartNginx() {
    std::vector<std::string> render = {"/bin/sh", SourceDir() + "/deploy/nginx/render.sh", "--listen",
                                       balancer(), "--prefix", dir_ / "nginx"};
    // A master started as root hands the workers to `nobody` otherwise.
    if (::geteuid() == 0) render.insert(render.end(), {"--user", "root"});
    for (auto& n : nodes_) render.push_back(n->address());
    const ProcessResult conf = RunProcess(render, {}, 30s);
    if (conf.exit_code != 0) throw std::runtime_error("render.sh failed: " + conf.err);
    WriteFile(dir_ / "nginx.conf", conf.out);
    // -g "daemon off;": nginx stays the child the test stops.
    nginx_ = std::make_unique<Process>(
        std::vector<std::string>{FindNginx(), "-p", dir_ / "nginx", "-e", dir_ / "nginx/error.log",
                                 "-c", dir_ / "nginx.conf", "-g", "daemon off;"},
        EnvChanges{}, dir_ / "nginx.out", dir_ / "nginx.err");
    if (!WaitFor([&] { return fs::exists(dir_ / "lb.sock") || nginx_->Wait(0ms).has_value(); },
                 10s) ||
        !fs::exists(dir_ / "lb.sock")) {
      throw std::runtime_error("nginx did not start: " + nginx_->Stderr() +
                               ReadFile(dir_ / "nginx/error.log"));
    }
  }

  TempDir dir_;
  RedisServer redis_;
  std::vector<std::unique_ptr<Node>> nodes_;
  std::unique_ptr<Process> nginx_;
};

double Sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

std::vector<double> Minus(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  return d;
}

std::string Show(const std::vector<double>& v) {
  std::string s;
  for (double x : v) s += (s.empty() ? "" : " ") + std::to_string(static_cast<long long>(x));
  return s;
}

// A spec of `base` with irradiance.size = `size`: distinct sizes are distinct keys.
std::string SpecWithIrradiance(const char* base, int size) {
  nlohmann::json j = nlohmann::json::parse(base);
  j["irradiance"] = {{"size", size}};
  return j.dump();
}

// Every file of a folder, name -> bytes.
std::map<std::string, std::string> Folder(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const std::string& name : ListDir(dir)) files[name] = ReadFile(dir + "/" + name);
  return files;
}

// The outputs of a folder with the manifest's measured timings left out (they differ between two
// bakes of one key; everything else, every image byte and every digest, does not).
std::map<std::string, std::string> Baked(const std::string& dir) {
  std::map<std::string, std::string> files = Folder(dir);
  if (files.contains("manifest.json")) {
    nlohmann::json m = nlohmann::json::parse(files["manifest.json"]);
    m.erase("timings_ms");
    files["manifest.json"] = m.dump();
  }
  return files;
}

class FarmTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { farm_ = new Farm(3); }
  static void TearDownTestSuite() {
    delete farm_;
    farm_ = nullptr;
  }
  void TearDown() override {
    if (HasFailure()) {
      for (std::size_t i = 0; i < farm_->size(); ++i)
        std::fprintf(stderr, "--- %s log:\n%s\n", farm_->node(i).name().c_str(),
                     farm_->node(i).Log().c_str());
      std::fprintf(stderr, "--- nginx error log:\n%s\n", farm_->NginxLog().c_str());
    }
  }

  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = farm_->dir() / name;
    WriteFile(path, text);
    return path;
  }

  // `probebake bake` through the balancer.
  ProcessResult Bake(const std::string& probe, const std::string& spec_path, const std::string& out,
                     std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {PROBEBAKE_BIN, "bake",   probe,     "--spec", spec_path,
                                     "--out",       out,      "--server", farm_->balancer(),
                                     "--quiet"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return RunProcess(argv, {}, 300s);
  }

  static Farm* farm_;
};

Farm* FarmTest::farm_ = nullptr;

std::string Probe() { return std::string(PROBEBAKE_TEST_DATA) + "/sunset.exr"; }

int RetryLines(const std::string& err) {
  int n = 0;
  for (std::size_t p = err.find("baking again"); p != std::string::npos;
       p = err.find("baking again", p + 1))
    ++n;
  return n;
}

TEST_F(FarmTest, BakesThroughTheBalancerSpreadOverTheNodes) {
  // A bake's session is a digest of what it bakes, and the nodes' ports are picked anew each run,
  // so which node a bake reaches is as good as random: bake distinct keys until every node has
  // baked one. Each reaches a given node with probability about 1/3, so 60 bakes leave a node
  // without work with probability 3 (2/3)^60 < 1e-10.
  const std::vector<double> before = farm_->PerNode("probebake_bakes_total");
  int bakes = 0;
  std::vector<double> done;
  for (int size = 4; size < 64; ++size) {
    const std::string spec = Write("spread" + std::to_string(size) + ".json",
                                   SpecWithIrradiance(kSmallSpec, size));
    const ProcessResult r = Bake(Probe(), spec, farm_->dir() / ("spread" + std::to_string(size)));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ++bakes;
    done = Minus(farm_->PerNode("probebake_bakes_total"), before);
    if (std::all_of(done.begin(), done.end(), [](double d) { return d >= 1; })) break;
  }
  std::printf("bakes per node after %d bakes through nginx: %s\n", bakes, Show(done).c_str());
  EXPECT_EQ(Sum(done), bakes) << "every bake ran on exactly one node";
  for (double d : done) EXPECT_GE(d, 1) << Show(done);
}

TEST_F(FarmTest, TheSameBakeReachesTheSameNodeAndAnotherNodeHitsTheSharedTier) {
  const std::string spec = Write("shared.json", SpecWithIrradiance(kSmallSpec, 70));
  const std::vector<double> baked_before = farm_->PerNode("probebake_bakes_total");
  ASSERT_EQ(Bake(Probe(), spec, farm_->dir() / "shared0").exit_code, 0);
  const std::vector<double> baked = Minus(farm_->PerNode("probebake_bakes_total"), baked_before);
  ASSERT_EQ(Sum(baked), 1);
  const std::size_t baker = std::max_element(baked.begin(), baked.end()) - baked.begin();

  // Through the balancer again: the session is the bake's, so the same node answers from its
  // local tier (no shared-tier hit anywhere).
  const std::vector<double> hits_before = farm_->PerNode("probebake_cache_hits_total");
  const std::vector<double> shared_before = farm_->PerNode("probebake_cache_shared_hits_total");
  auto t0 = Clock::now();
  ASSERT_EQ(Bake(Probe(), spec, farm_->dir() / "shared1").exit_code, 0);
  const double local_seconds = Seconds(Clock::now() - t0);
  const std::vector<double> hits = Minus(farm_->PerNode("probebake_cache_hits_total"), hits_before);
  EXPECT_EQ(hits[baker], 1) << Show(hits);
  EXPECT_EQ(Sum(Minus(farm_->PerNode("probebake_cache_shared_hits_total"), shared_before)), 0);
  EXPECT_EQ(Folder(farm_->dir() / "shared1"), Folder(farm_->dir() / "shared0"));

  // The same bake on each other node (as after a scale-up or a node's restart moved its sessions):
  // a shared-tier hit with the same bytes, nothing baked.
  for (std::size_t i = 0; i < farm_->size(); ++i) {
    if (i == baker) continue;
    const std::string out = farm_->dir() / ("shared-on-" + farm_->node(i).name());
    const double before = farm_->node(i).Metric("probebake_cache_shared_hits_total");
    t0 = Clock::now();
    const ProcessResult r =
        RunProcess({PROBEBAKE_BIN, "bake", Probe(), "--spec", spec, "--out", out, "--server",
                    farm_->node(i).address(), "--quiet"},
                   {}, 120s);
    const double seconds = Seconds(Clock::now() - t0);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(farm_->node(i).Metric("probebake_cache_shared_hits_total") - before, 1);
    EXPECT_EQ(Folder(out), Folder(farm_->dir() / "shared0"));
    std::printf("%s baked; the rebake through nginx was a local hit on it in %.3f s; on %s it was "
                "a shared-tier hit in %.3f s (CLI call)\n",
                farm_->node(baker).name().c_str(), local_seconds, farm_->node(i).name().c_str(),
                seconds);
  }
  EXPECT_EQ(Sum(Minus(farm_->PerNode("probebake_bakes_total"), baked_before)), 1);
}

TEST_F(FarmTest, IdenticalBakesOnSeveralNodesAtOnceBakeOnce) {
  // Two clients per node at once, each on the node's own address: every node is asked for the
  // key; one holds its lease and bakes, the others wait for its result. Then three more through
  // the balancer, at once: the bake's session sends them to one node, which joins them into one
  // job (a hit by then).
  const std::string spec = Write("flight.json", SpecWithIrradiance(kSlowSpec, 12));
  const std::vector<double> before = farm_->PerNode("probebake_bakes_total");
  const std::vector<double> waits_before = farm_->PerNode("probebake_cache_flight_waits_total");
  std::vector<std::thread> clients;
  std::vector<ProcessResult> results(6);
  for (int i = 0; i < 6; ++i) {
    clients.emplace_back([&, i] {
      results[i] = RunProcess({PROBEBAKE_BIN, "bake", Probe(), "--spec", spec, "--out",
                               farm_->dir() / ("flight" + std::to_string(i)), "--server",
                               farm_->node(i % farm_->size()).address(), "--quiet"},
                              {}, 300s);
    });
  }
  for (std::thread& t : clients) t.join();
  for (const ProcessResult& r : results) ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<double> baked = Minus(farm_->PerNode("probebake_bakes_total"), before);
  const std::vector<double> waits =
      Minus(farm_->PerNode("probebake_cache_flight_waits_total"), waits_before);
  std::printf("6 identical bakes at once, 2 per node: bakes per node %s, lease waits per node %s\n",
              Show(baked).c_str(), Show(waits).c_str());
  EXPECT_EQ(Sum(baked), 1);
  EXPECT_GE(Sum(waits), 1) << "a node without the lease waited for it";
  for (int i = 1; i < 6; ++i)
    EXPECT_EQ(Folder(farm_->dir() / ("flight" + std::to_string(i))),
              Folder(farm_->dir() / "flight0"));

  clients.clear();
  const std::vector<double> hits_before = farm_->PerNode("probebake_cache_hits_total");
  const std::vector<double> attached_before = farm_->PerNode("probebake_jobs_attached_total");
  for (int i = 0; i < 3; ++i) {
    clients.emplace_back([&, i] {
      results[i] = Bake(Probe(), spec, farm_->dir() / ("flight-lb" + std::to_string(i)));
    });
  }
  for (std::thread& t : clients) t.join();
  // One node took all three (a hit each, or a hit joined by the others).
  const std::vector<double> served =
      Minus(farm_->PerNode("probebake_cache_hits_total"), hits_before);
  const std::vector<double> attached =
      Minus(farm_->PerNode("probebake_jobs_attached_total"), attached_before);
  std::size_t nodes_used = 0;
  for (std::size_t i = 0; i < served.size(); ++i) nodes_used += served[i] + attached[i] > 0;
  EXPECT_EQ(nodes_used, 1u) << "hits " << Show(served) << ", attached " << Show(attached);
  EXPECT_EQ(Sum(served) + Sum(attached), 3);
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(results[i].exit_code, 0) << results[i].err;
    EXPECT_EQ(Folder(farm_->dir() / ("flight-lb" + std::to_string(i))),
              Folder(farm_->dir() / "flight0"));
  }
  EXPECT_EQ(Sum(Minus(farm_->PerNode("probebake_bakes_total"), before)), 1);
}

TEST_F(FarmTest, AKilledNodeCostsOneRetryAndTheSameBytes) {
  const std::string spec = Write("kill.json", SpecWithIrradiance(kSlowSpec, 13));
  // The bytes the bake must give: the same spec baked by a daemon of its own, outside the farm.
  const std::string reference = farm_->dir() / "kill-reference";
  {
    Daemon alone({"127.0.0.1:0"});
    const ProcessResult r =
        RunProcess({PROBEBAKE_BIN, "bake", Probe(), "--spec", spec, "--out", reference, "--server",
                    alone.addresses()[0], "--quiet"},
                   {}, 300s);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const std::vector<double> waits_before = farm_->PerNode("probebake_cache_flight_waits_total");
  ProcessResult result;
  std::thread client([&] { result = Bake(Probe(), spec, farm_->dir() / "kill-out"); });
  const std::optional<std::size_t> victim = farm_->WaitForRunningNode(60s);
  if (!victim) {
    client.join();
    FAIL() << "no node ran the job: " << result.err;
  }
  std::this_thread::sleep_for(300ms);  // well into the bake
  farm_->node(*victim).Signal(SIGKILL);
  const auto killed = Clock::now();
  client.join();
  const double retry_seconds = Seconds(Clock::now() - killed);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(RetryLines(result.err), 1) << result.err;
  EXPECT_EQ(Baked(farm_->dir() / "kill-out"), Baked(reference));
  const std::vector<double> waits =
      Minus(farm_->PerNode("probebake_cache_flight_waits_total"), waits_before);
  std::printf("SIGKILL of %s mid-bake: the CLI finished %.2f s later after one retry (\"%s\"); "
              "lease waits on the other nodes: %s (the dead holder's lease expires in 3 s)\n",
              farm_->node(*victim).name().c_str(), retry_seconds,
              result.err.substr(0, result.err.find('\n')).c_str(), Show(waits).c_str());
  farm_->Restart(*victim);
}

TEST_F(FarmTest, ADrainingNodeFinishesItsJobsAndNoClientFails) {
  // Slow bakes of distinct keys from several clients at once; a node running one gets SIGTERM.
  constexpr int kClients = 6;
  std::vector<std::thread> clients;
  std::vector<ProcessResult> results(kClients);
  for (int i = 0; i < kClients; ++i) {
    const std::string spec =
        Write("drain" + std::to_string(i) + ".json", SpecWithIrradiance(kSlowSpec, 20 + i));
    clients.emplace_back([&, i, spec] {
      results[i] = Bake(Probe(), spec, farm_->dir() / ("drain-out" + std::to_string(i)));
    });
  }
  const std::optional<std::size_t> drained = farm_->WaitForRunningNode(60s);
  if (!drained) {
    for (std::thread& t : clients) t.join();
    FAIL() << "no node ran a job";
  }
  Node& node = farm_->node(*drained);
  node.Signal(SIGTERM);
  const auto t0 = Clock::now();
  std::string health;
  // The node says NOT_SERVING while it drains (health on its own address).
  EXPECT_TRUE(WaitFor([&] { return (health = node.Health()) == "NOT_SERVING"; }, 10s)) << health;
  for (std::thread& t : clients) t.join();
  const std::optional<int> code = node.Wait(120s);
  const double drain_seconds = Seconds(Clock::now() - t0);
  int failed = 0, retries = 0, asked_again = 0;
  for (const ProcessResult& r : results) {
    failed += r.exit_code != 0;
    retries += RetryLines(r.err);
    for (std::size_t p = r.err.find("asking again"); p != std::string::npos;
         p = r.err.find("asking again", p + 1))
      ++asked_again;
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << node.Log();
  EXPECT_NE(node.Log().find("stopped reason=SIGTERM"), std::string::npos) << node.Log();
  std::printf("SIGTERM of %s with %d clients baking: it drained and stopped in %.2f s; failed "
              "clients %d, bakes run again %d, refusals asked again elsewhere %d\n",
              node.name().c_str(), kClients, drain_seconds, failed, retries, asked_again);
  farm_->Restart(*drained);
}

TEST_F(FarmTest, ABatchSpreadsOverTheNodes) {
  // 30 distinct probes, 3 at a time: each reaches a given node with p ~ 1/3, so a node is left
  // without work with probability 3 (2/3)^30 < 2e-5.
  nlohmann::json batch = {{"spec", nlohmann::json::parse(kSmallSpec)}, {"probes", nlohmann::json::array()}};
  for (int i = 0; i < 30; ++i) {
    const std::string probe = farm_->dir() / ("batch" + std::to_string(i) + ".exr");
    WriteNoiseProbe(probe, 64, 32, 1000 + i);
    batch["probes"].push_back({{"name", "p" + std::to_string(i)}, {"file", probe}});
  }
  const std::string batch_file = Write("batch.json", batch.dump());
  const std::vector<double> before = farm_->PerNode("probebake_bakes_total");
  const ProcessResult r =
      RunProcess({PROBEBAKE_BIN, "bake", "--batch", batch_file, "--out", farm_->dir() / "batch-out",
                  "--server", farm_->balancer(), "--jobs", "3", "--quiet"},
                 {}, 600s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<double> baked = Minus(farm_->PerNode("probebake_bakes_total"), before);
  std::printf("batch of 30 probes, --jobs 3: bakes per node %s\n", Show(baked).c_str());
  EXPECT_EQ(Sum(baked), 30);
  for (double b : baked) EXPECT_GE(b, 1) << Show(baked);
  const auto report = nlohmann::json::parse(ReadFile(farm_->dir() / "batch-out/batch.json"));
  EXPECT_EQ(report["succeeded"], 30);
}

// Throughput of one batch through the balancer with 1, 2 and 3 nodes (a figure, not a check), with
// the nodes free to use every core and then each pinned to one core (PoCL's device threads use
// every core a process may run on, so on a machine of few cores only the pinned run shows what a
// node adds):
//   probebake_integration_tests --gtest_also_run_disabled_tests
//     --gtest_filter='Farm.DISABLED_BatchThroughputByNodeCount'
TEST(Farm, DISABLED_BatchThroughputByNodeCount) {
  // The bundled default chain (GGX 128 with four levels, irradiance, SH) on 512x256 probes.
  const int probes = 16;
  for (int run = 0; run < 6; ++run) {
    const int nodes = run % 3 + 1;
    const bool pinned = run >= 3;
    Farm farm(nodes, pinned);
    nlohmann::json batch = {
        {"spec", nlohmann::json::parse(ReadFile(SourceDir() + "/examples/default.json"))},
        {"probes", nlohmann::json::array()}};
    for (int i = 0; i < probes; ++i) {
      const std::string probe = farm.dir() / ("t" + std::to_string(i) + ".exr");
      WriteNoiseProbe(probe, 512, 256, 2000 + i);
      batch["probes"].push_back({{"name", "t" + std::to_string(i)}, {"file", probe}});
    }
    WriteFile(farm.dir() / "batch.json", batch.dump());
    const auto t0 = Clock::now();
    const ProcessResult r = RunProcess(
        {PROBEBAKE_BIN, "bake", "--batch", farm.dir() / "batch.json", "--out",
         farm.dir() / "out", "--server", farm.balancer(), "--jobs", std::to_string(nodes * 2),
         "--quiet"},
        {}, 1200s);
    const double seconds = Seconds(Clock::now() - t0);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::printf("%d node(s)%s, %d probes, --jobs %d: %.2f s, %.3f probes/s, bakes per node %s\n",
                nodes, pinned ? " a core each" : " on every core", probes, nodes * 2, seconds,
                probes / seconds, Show(farm.PerNode("probebake_bakes_total")).c_str());
  }
}

}  // namespace
}  // namespace probebake::it
