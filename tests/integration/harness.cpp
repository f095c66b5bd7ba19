#include "harness.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <google/protobuf/util/json_util.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "engine/base/digest.h"
#include "engine/image/image.h"

namespace probebake::it {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

TempDir::TempDir() {
  std::string templ = "/tmp/pbit-XXXXXX";
  if (!::mkdtemp(templ.data())) throw std::runtime_error("mkdtemp failed");
  path_ = templ;
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

Process::Process(const std::vector<std::string>& argv, const EnvChanges& env,
                 std::string stdout_path, std::string stderr_path)
    : stdout_path_(std::move(stdout_path)), stderr_path_(std::move(stderr_path)) {
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    for (const auto& [name, value] : env) {
      if (value) {
        ::setenv(name.c_str(), value->c_str(), 1);
      } else {
        ::unsetenv(name.c_str());
      }
    }
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(stdout_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(stderr_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    for (int fd = 3; fd < 1024; ++fd) ::close(fd);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
}

Process::~Process() {
  if (!exit_code_) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
}

void Process::Signal(int sig) {
  if (!exit_code_) ::kill(pid_, sig);
}

std::optional<int> Process::Wait(std::chrono::milliseconds timeout) {
  if (exit_code_) return exit_code_;
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int status = 0;
    struct rusage usage {};
    const pid_t r = ::wait4(pid_, &status, WNOHANG, &usage);
    if (r == pid_) {
      max_rss_bytes_ = static_cast<std::int64_t>(usage.ru_maxrss) * 1024;
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return exit_code_;
    }
    if (std::chrono::steady_clock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(10ms);
  }
}

std::string Process::Stdout() const { return ReadFile(stdout_path_); }
std::string Process::Stderr() const { return ReadFile(stderr_path_); }

ProcessResult RunProcess(const std::vector<std::string>& argv, const EnvChanges& env,
                         std::chrono::seconds timeout) {
  TempDir io;
  Process p(argv, env, io / "out", io / "err");
  ProcessResult r;
  const auto code = p.Wait(timeout);
  r.exit_code = code ? *code : -1;
  r.max_rss_bytes = p.max_rss_bytes();
  r.out = p.Stdout();
  r.err = p.Stderr();
  return r;
}

Daemon::Daemon(const std::vector<std::string>& listen, const std::vector<std::string>& flags) {
  std::vector<std::string> argv = {PROBEBAKED_BIN, "serve", "--ready-file", dir_ / "ready.json"};
  for (const std::string& a : listen) {
    argv.push_back("--listen");
    argv.push_back(a);
  }
  argv.insert(argv.end(), flags.begin(), flags.end());
  process_ =
      std::make_unique<Process>(argv, EnvChanges{}, dir_ / "daemon.out", dir_ / "daemon.log");
  const bool ready = WaitFor(
      [&] { return fs::exists(dir_ / "ready.json") || process_->Wait(0ms).has_value(); }, 20s);
  if (!ready || !fs::exists(dir_ / "ready.json")) {
    throw std::runtime_error("probebaked did not start: " + process_->Stderr());
  }
  const auto j = nlohmann::json::parse(ReadFile(dir_ / "ready.json"));
  addresses_ = j.at("listen").get<std::vector<std::string>>();
  metrics_port_ = j.at("metrics_port").get<int>();
}

Daemon::~Daemon() {
  if (!process_->Wait(0ms)) {
    process_->Signal(SIGTERM);
    if (!process_->Wait(30s)) process_->Signal(SIGKILL);
  }
}

std::shared_ptr<grpc::Channel> Daemon::Channel(std::size_t i) const {
  return grpc::CreateChannel(addresses_.at(i), grpc::InsecureChannelCredentials());
}

std::unique_ptr<v1::ProbeBake::Stub> Daemon::Stub(std::size_t i) const {
  return v1::ProbeBake::NewStub(Channel(i));
}

int Daemon::Stop(std::chrono::seconds timeout) {
  process_->Signal(SIGTERM);
  const auto code = process_->Wait(timeout);
  return code ? *code : -1;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

std::string Sha256Hex(const std::string& bytes) { return engine::Sha256Hex(bytes); }

v1::Digest DigestOf(const std::string& bytes) {
  v1::Digest d;
  d.set_hash(Sha256Hex(bytes));
  d.set_size_bytes(static_cast<std::int64_t>(bytes.size()));
  return d;
}

void WriteLatLongProbe(const std::string& path, int width, int height) {
  std::vector<float> rgb(static_cast<std::size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double v = (y + 0.5) / height;  // 0 at the top (+Y)
      float* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
      const bool ground = v > 0.5;
      p[0] = static_cast<float>(ground ? 0.3 : 0.4 + 0.6 * v);
      p[1] = static_cast<float>(ground ? 0.25 : 0.5 + 0.4 * v);
      p[2] = static_cast<float>(ground ? 0.2 : 1.0);
      const double dx = x - 0.3 * width, dy = y - 0.25 * height;
      if (dx * dx + dy * dy < 4.0) p[0] = p[1] = p[2] = 500.0f;
    }
  }
  engine::WriteExr(path, width, height, rgb, engine::PixelType::kFloat);
}

void WriteNoiseProbe(const std::string& path, int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> rgb(static_cast<std::size_t>(width) * height * 3);
  for (float& v : rgb) v = u(rng);
  engine::WriteExr(path, width, height, rgb, engine::PixelType::kFloat);
}

grpc::Status Upload(v1::ProbeBake::Stub& stub, const std::string& bytes, std::size_t chunk,
                    const std::function<void(v1::UploadBlobRequest&)>& corrupt,
                    v1::UploadBlobResponse* response) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 60s);
  v1::UploadBlobResponse local;
  auto writer = stub.UploadBlob(&context, response ? response : &local);
  std::size_t offset = 0;
  do {
    v1::UploadBlobRequest r;
    if (offset == 0) *r.mutable_digest() = DigestOf(bytes);
    const std::size_t n = std::min(chunk, bytes.size() - offset);
    r.set_offset(static_cast<std::int64_t>(offset));
    r.set_data(bytes.data() + offset, n);
    offset += n;
    if (corrupt) corrupt(r);
    if (!writer->Write(r)) break;
  } while (offset < bytes.size());
  writer->WritesDone();
  return writer->Finish();
}

bool IsMissing(v1::ProbeBake::Stub& stub, const v1::Digest& digest) {
  grpc::ClientContext context;
  v1::FindMissingBlobsRequest request;
  *request.add_digests() = digest;
  v1::FindMissingBlobsResponse response;
  const grpc::Status s = stub.FindMissingBlobs(&context, request, &response);
  if (!s.ok()) throw std::runtime_error("FindMissingBlobs: " + s.error_message());
  return response.missing_digests_size() == 1;
}

grpc::Status Download(v1::ProbeBake::Stub& stub, const v1::Digest& digest, std::string* bytes) {
  grpc::ClientContext context;
  v1::GetBlobRequest request;
  *request.mutable_digest() = digest;
  auto reader = stub.GetBlob(&context, request);
  bytes->clear();
  v1::BlobChunk chunk;
  while (reader->Read(&chunk)) {
    if (chunk.offset() != static_cast<std::int64_t>(bytes->size())) {
      return grpc::Status(grpc::StatusCode::DATA_LOSS, "chunk out of order");
    }
    if (chunk.data().size() > (1u << 20))
      return grpc::Status(grpc::StatusCode::DATA_LOSS, "chunk over 1 MiB");
    *bytes += chunk.data();
  }
  return reader->Finish();
}

namespace {
StreamOutcome ReadAll(
    grpc::ClientReader<v1::BakeEvent>& reader, grpc::ClientContext& context,
    const std::function<void(const v1::BakeEvent&, grpc::ClientContext&)>& on_event) {
  StreamOutcome out;
  v1::BakeEvent e;
  while (reader.Read(&e)) {
    out.job_id = e.job_id();
    out.events.push_back(e);
    if (on_event) on_event(e, context);
  }
  out.status = reader.Finish();
  return out;
}
}  // namespace

StreamOutcome BakeStream(
    v1::ProbeBake::Stub& stub, const v1::BakeRequest& request,
    std::optional<std::chrono::milliseconds> deadline,
    const std::function<void(const v1::BakeEvent&, grpc::ClientContext&)>& on_event) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       deadline.value_or(std::chrono::milliseconds(100000)));
  auto reader = stub.Bake(&context, request);
  return ReadAll(*reader, context, on_event);
}

StreamOutcome WatchStream(v1::ProbeBake::Stub& stub, const std::string& job_id,
                          std::uint32_t after_seq) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 100s);
  v1::WatchJobRequest request;
  request.set_job_id(job_id);
  request.set_after_seq(after_seq);
  auto reader = stub.WatchJob(&context, request);
  return ReadAll(*reader, context, nullptr);
}

v1::BakeRequest MakeRequest(const std::string& probe_bytes, const std::string& spec_json) {
  v1::BakeRequest r;
  *r.mutable_probe() = DigestOf(probe_bytes);
  google::protobuf::util::JsonParseOptions options;
  const auto s = google::protobuf::util::JsonStringToMessage(spec_json, r.mutable_spec(), options);
  if (!s.ok()) throw std::runtime_error("bad test spec: " + std::string(s.message()));
  r.set_probe_name("test-probe.exr");
  return r;
}

std::string HttpGet(int port, const std::string& path) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    throw std::runtime_error("cannot connect to the metrics port");
  }
  const std::string request = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
  (void)!::write(fd, request.data(), request.size());
  std::string response;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    response.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  const auto body = response.find("\r\n\r\n");
  return body == std::string::npos ? response : response.substr(body + 4);
}

bool WaitFor(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

std::vector<std::string> ListDir(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<nlohmann::json> JsonLines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line.front() == '{') out.push_back(nlohmann::json::parse(line));
  return out;
}

}  // namespace probebake::it
