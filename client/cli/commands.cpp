#include "cli/commands.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "cli/blobs.h"
#include "cli/connection.h"
#include "cli/events.h"
#include "cli/failure.h"
#include "contract/exit_codes.h"
#include "contract/face_files.h"
#include "contract/output_folder.h"
#include "contract/presets.h"
#include "contract/spec_json.h"
#include "probebake/v1/service.grpc.pb.h"

#ifndef PROBEBAKE_VERSION
#define PROBEBAKE_VERSION "0.0.0"
#endif

namespace probebake::cli {

namespace fs = std::filesystem;

namespace {

// A gRPC failure thrown out of a callback.
class StatusError : public std::runtime_error {
 public:
  explicit StatusError(grpc::Status status)
      : std::runtime_error(status.error_message()), status_(std::move(status)) {}
  const grpc::Status& status() const { return status_; }

 private:
  grpc::Status status_;
};


int Report(const grpc::Status& status) {
  return ReportFailure(contract::ExitCodeForStatus(status.error_code()),
                       contract::StatusCodeName(status.error_code()), status.error_message());
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The JSON spec with protobuf's JSON mapping (contract/spec_json.h); semantic checks are the
// server's (or validate's).
grpc::Status ParseSpec(const std::string& path, v1::BakeSpec* spec) {
  try {
    *spec = contract::ParseSpecJson(ReadText(path));
  } catch (const std::runtime_error& e) {  // IoError, contract::BadInputError
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, path + ": " + e.what());
  }
  return grpc::Status::OK;
}

// A file name from the server that is safe to create inside the output folder.
bool SafeOutputName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos && name.front() != '.';
}

// What writing a job's outputs came to: the exit code, and for a failed download its status (a
// download from a daemon that went away is retried like the bake).
struct WriteResult {
  int exit_code = contract::kExitOk;
  grpc::Status status;       // the download's (or the outputs list's) failure, if that was it
  bool from_download = false;  // `status` is a GetBlob's: the daemon may have gone away
  std::string io_error;      // a local I/O failure's message
};

// Downloads every output of `done` into `out`, published atomically. Reports nothing.
WriteResult WriteOutputs(v1::ProbeBake::Stub& stub, const v1::Done& done, const std::string& out) {
  WriteResult w;
  bool has_manifest = false;
  for (const v1::OutputFile& f : done.outputs()) {
    if (!SafeOutputName(f.path())) {
      w.status = grpc::Status(grpc::StatusCode::INTERNAL,
                              "the server named an output \"" + f.path() + "\"; refusing it");
      w.exit_code = contract::ExitCodeForStatus(w.status.error_code());
      return w;
    }
    has_manifest = has_manifest || f.path() == "manifest.json";
  }
  if (!has_manifest) {
    w.status = grpc::Status(grpc::StatusCode::INTERNAL, "the server's outputs have no manifest.json");
    w.exit_code = contract::ExitCodeForStatus(w.status.error_code());
    return w;
  }
  try {
    contract::PublishOutputFolder(out, [&](const std::string& tmp) {
      for (const v1::OutputFile& f : done.outputs()) {
        const grpc::Status s = DownloadBlob(stub, f.digest(), tmp + "/" + f.path());
        if (!s.ok()) throw StatusError(s);
      }
    });
  } catch (const StatusError& e) {
    w.status = e.status();
    w.from_download = true;
    w.exit_code = contract::ExitCodeForStatus(w.status.error_code());
  } catch (const contract::OutputFolderError& e) {
    w.io_error = e.what();
    w.exit_code = contract::kExitIo;
  } catch (const IoError& e) {
    w.io_error = e.what();
    w.exit_code = contract::kExitIo;
  }
  return w;
}

int ReportWrite(const WriteResult& w) {
  if (!w.io_error.empty()) {
    return ReportFailure(contract::kExitIo, "io", w.io_error);
  }
  if (!w.status.ok()) return Report(w.status);
  return w.exit_code;
}

std::optional<std::chrono::system_clock::time_point> Deadline(double seconds) {
  if (seconds <= 0) return std::nullopt;
  return std::chrono::system_clock::now() +
         std::chrono::duration_cast<std::chrono::system_clock::duration>(
             std::chrono::duration<double>(seconds));
}

// Streams WatchJob after `r.last_seq` and merges what it delivers into `r`.
void Watch(v1::ProbeBake::Stub& stub, StreamResult& r, EventPrinter& printer,
           std::optional<std::chrono::system_clock::time_point> deadline,
           InterruptWatcher& interrupt) {
  grpc::ClientContext context;
  AddSessionMetadata(context);
  if (deadline) context.set_deadline(*deadline);
  interrupt.Arm([&context] { context.TryCancel(); });
  v1::WatchJobRequest request;
  request.set_job_id(r.job_id);
  request.set_after_seq(r.last_seq);
  auto reader = stub.WatchJob(&context, request);
  StreamResult w = ReadEvents(*reader, printer);
  interrupt.Disarm();
  r.attachment = AttachmentOf(context);
  r.status = w.status;
  if (w.last_seq > 0) r.last_seq = w.last_seq;
  if (w.done) r.done = w.done;
  if (w.failed) r.failed = w.failed;
}

// After a lost stream (UNAVAILABLE without a last event), re-attaches a few times.
void ReattachIfLost(v1::ProbeBake::Stub& stub, StreamResult& r, EventPrinter& printer,
                    std::optional<std::chrono::system_clock::time_point> deadline,
                    InterruptWatcher& interrupt) {
  for (int attempt = 0; attempt < 5; ++attempt) {
    if (interrupt.interrupted() || r.done || r.failed || r.job_id.empty() ||
        r.status.error_code() != grpc::StatusCode::UNAVAILABLE) {
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500 * (attempt + 1)));
    Watch(stub, r, printer, deadline, interrupt);
  }
}

int CancelAfterInterrupt(v1::ProbeBake::Stub& stub, const StreamResult& r) {
  if (!r.job_id.empty() && !r.done && !r.failed) {
    grpc::ClientContext context;
    AddSessionMetadata(context);
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    v1::CancelJobRequest request;
    request.set_job_id(r.job_id);
    request.set_attachment(r.attachment);
    v1::CancelJobResponse response;
    const grpc::Status s = stub.CancelJob(&context, request, &response);
    if (!s.ok()) {
      std::fprintf(stderr, "probebake: interrupted; %s could not be cancelled: %s\n",
                   r.job_id.c_str(), s.error_message().c_str());
    } else if (response.detached()) {
      std::fprintf(stderr,
                   "probebake: interrupted; detached from %s, which goes on for the %u other "
                   "caller(s) waiting for it\n",
                   r.job_id.c_str(), response.other_callers());
    } else {
      std::fprintf(stderr, "probebake: interrupted; %s cancelled\n", r.job_id.c_str());
    }
  } else {
    std::fprintf(stderr, "probebake: interrupted\n");
  }
  RecordFailure(contract::kExitCancelled, "CANCELLED", "interrupted");
  return contract::kExitCancelled;
}

// The manifest's warnings (outputs whose measured error is over their bound), on stderr.
void PrintManifestWarnings(const std::string& manifest_json) {
  const nlohmann::json m = nlohmann::json::parse(manifest_json, nullptr, false);
  if (!m.is_object() || !m.contains("warnings") || !m["warnings"].is_array()) return;
  for (const nlohmann::json& w : m["warnings"]) {
    if (!w.is_string()) continue;
    std::fprintf(stderr, "probebake: warning: %s\n", w.get<std::string>().c_str());
  }
}

// A failure, reported on stderr.
BakeOutcome Failed(const grpc::Status& s) {
  BakeOutcome outcome;
  outcome.code_name = std::string(contract::StatusCodeName(s.error_code()));
  outcome.message = s.error_message();
  outcome.exit_code = Report(s);
  return outcome;
}

// The end of every bake and fetch: the outputs of a finished stream downloaded into `out` and the
// manifest's warnings printed, or the failure reported.
BakeOutcome Finish(v1::ProbeBake::Stub& stub, const StreamResult& r, const std::string& out,
                   const WriteResult* written = nullptr) {
  if (r.done && r.status.ok()) {
    BakeOutcome outcome;
    outcome.key = r.done->key();
    outcome.cache_hit = r.done->cache_hit();
    const WriteResult w = written ? *written : WriteOutputs(stub, *r.done, out);
    outcome.exit_code = ReportWrite(w);
    if (outcome.exit_code == contract::kExitOk) {
      PrintManifestWarnings(r.done->manifest_json());
    } else {
      outcome.code_name = "io";
      outcome.message = out + ": the outputs could not be written";
    }
    return outcome;
  }
  if (r.failed) {
    return Failed(grpc::Status(static_cast<grpc::StatusCode>(r.failed->code()), r.failed->message()));
  }
  if (r.status.ok()) {
    return Failed(grpc::Status(grpc::StatusCode::INTERNAL, "the stream ended without a result"));
  }
  return Failed(r.status);
}

// Why a bake attempt is worth running again, if it is: the daemon it reached went away or did
// not keep the job (killed, draining, restarting). The bake is idempotent by its key, so it runs
// again in a new session, which a balancer most likely sends to another daemon.
struct Retry {
  std::string reason;
  // The daemon refused or handed back the job before baking it (draining): nothing was lost, and
  // the next session may reach the same draining daemon again, so these have a budget of their own.
  bool refused = false;
};

// A status without a Done or Failed event is a lost stream (after ReattachIfLost): UNAVAILABLE,
// a stream reset by a proxy (UNKNOWN, INTERNAL), a call the server cancelled as it stopped
// (CANCELLED; an interrupt of the user's never gets here), or NOT_FOUND from a re-attach that
// reached another daemon.
std::optional<Retry> RetryReason(const StreamResult& r, const WriteResult* written) {
  const auto describe = [](const grpc::Status& s) {
    return std::string(contract::StatusCodeName(s.error_code())) + ": " + s.error_message();
  };
  if (written) {
    // A download cut off by a daemon that died or stopped: a proxy's reset (INTERNAL, UNKNOWN),
    // the server's cancel as it stopped (CANCELLED), or the blob gone with it (NOT_FOUND).
    const grpc::StatusCode c = written->status.error_code();
    if (written->from_download &&
        (c == grpc::StatusCode::UNAVAILABLE || c == grpc::StatusCode::NOT_FOUND ||
         c == grpc::StatusCode::INTERNAL || c == grpc::StatusCode::UNKNOWN ||
         c == grpc::StatusCode::CANCELLED))
      return Retry{"the outputs could not be fetched (" + describe(written->status) + ")"};
    return std::nullopt;
  }
  if (r.failed) {
    if (r.failed->code() != static_cast<int>(grpc::StatusCode::UNAVAILABLE)) return std::nullopt;
    // A running job cancelled by its daemon's shutdown lost its work (engine error "cancelled");
    // a queued one handed back had not started.
    const bool started = !r.failed->engine_error().empty();
    return Retry{(started ? "the server stopped the job (UNAVAILABLE: "
                          : "the server handed the job back (UNAVAILABLE: ") +
                     r.failed->message() + ")",
                 !started};
  }
  if (r.done || r.status.ok()) return std::nullopt;
  switch (r.status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
      if (r.job_id.empty())
        return Retry{"the server did not take the job (" + describe(r.status) + ")", true};
      [[fallthrough]];
    case grpc::StatusCode::UNKNOWN:
    case grpc::StatusCode::INTERNAL:
    case grpc::StatusCode::CANCELLED:  // by the server as it stopped (the user's is handled before)
      return Retry{"the connection to the server was lost (" + describe(r.status) + ")"};
    case grpc::StatusCode::NOT_FOUND:
      if (!r.job_id.empty())
        return Retry{"the job was lost with its server (" + describe(r.status) + ")"};
      return std::nullopt;
    default:
      return std::nullopt;
  }
}

// How many times a bake is asked again when daemons refuse it before baking (Retry::refused).
constexpr int kRefusedAttempts = 10;

}  // namespace

int RunBake(const CommonOptions& common, const BakeOptions& options, InterruptWatcher& interrupt) {
  v1::BakeSpec spec;
  if (!options.spec.empty()) {
    if (grpc::Status s = ParseSpec(options.spec, &spec); !s.ok()) return Report(s);
  } else {
    try {
      spec =
          contract::PresetSpec(options.preset.empty() ? contract::kDefaultPreset : options.preset);
    } catch (const contract::BadInputError& e) {
      return Report(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, e.what()));
    }
  }
  const BakeOutcome outcome = BakeWithSpec(common, options, spec, interrupt);
  if (outcome.exit_code == contract::kExitOk && !common.json) {
    std::printf("%s/manifest.json\n", fs::absolute(options.out).lexically_normal().string().c_str());
  }
  return outcome.exit_code;
}

BakeOutcome BakeWithSpec(const CommonOptions& common, const BakeOptions& options,
                         const v1::BakeSpec& spec, InterruptWatcher& interrupt) {
  BakeOutcome outcome;

  v1::BakeRequest request;
  *request.mutable_spec() = spec;
  request.set_skip_cache(options.no_cache);
  std::vector<LocalBlob> blobs;
  try {
    contract::CheckOutputFolder(options.out);
  } catch (const contract::OutputFolderError& e) {
    outcome.code_name = "io";
    outcome.message = e.what();
    outcome.exit_code = ReportFailure(contract::kExitIo, "io", e.what());
    return outcome;
  }
  // A probe that is missing, unreadable or an incomplete folder of faces is bad input.
  try {
    for (const std::string& f : contract::ProbeFiles(options.probe)) blobs.push_back(ReadLocalBlob(f));
  } catch (const std::runtime_error& e) {
    return Failed(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, e.what()));
  }
  if (blobs.size() == 1) {
    *request.mutable_probe() = blobs[0].digest;
  } else {
    for (const LocalBlob& b : blobs) *request.add_faces() = b.digest;
  }
  request.set_probe_name(fs::path(options.probe).filename().string().substr(0, 256));
  std::vector<const LocalBlob*> pointers;
  for (const LocalBlob& b : blobs) pointers.push_back(&b);
  std::shared_ptr<grpc::Channel> channel;
  try {
    channel = Connect(ResolveServer(common.server, common.credentials), !common.quiet && !common.json);
  } catch (const ConnectError& e) {
    return Failed(grpc::Status(ConnectErrorCode(e), e.what()));
  }
  auto stub = v1::ProbeBake::NewStub(channel);
  EventPrinter printer(EventPrinter::ChooseMode(common.json, common.quiet));
  const auto deadline = Deadline(options.timeout_seconds);
  const int attempts = 1 + std::max(0, options.retries);
  // The session's seed: what the bake is (not the probe's name), so the same bake reaches the same
  // daemon behind a balancer; the attempt's number is added to it.
  std::string content;
  {
    v1::BakeRequest keyed = request;
    keyed.clear_probe_name();
    google::protobuf::io::StringOutputStream stream(&content);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    keyed.SerializeToCodedStream(&coded);
  }
  int attempt = 1;  // counts the attempts that lost work
  for (int refusals = 0;;) {
    BakeSession session(content + "#" + std::to_string(attempt + refusals - 1));
    StreamResult r;
    std::optional<Retry> retry;
    for (int upload = 0; upload < 2; ++upload) {
      // Upload what the server lacks; a blob evicted between upload and Bake is sent again once.
      if (grpc::Status s = UploadMissing(*stub, pointers, nullptr); !s.ok()) {
        r.status = s;
        break;
      }
      grpc::ClientContext context;
      AddSessionMetadata(context);
      if (deadline) context.set_deadline(*deadline);
      interrupt.Arm([&context] { context.TryCancel(); });
      auto reader = stub->Bake(&context, request);
      r = ReadEvents(*reader, printer);
      interrupt.Disarm();
      r.attachment = AttachmentOf(context);
      if (!(r.status.error_code() == grpc::StatusCode::FAILED_PRECONDITION && r.job_id.empty()))
        break;
    }
    ReattachIfLost(*stub, r, printer, deadline, interrupt);
    if (interrupt.interrupted()) {
      outcome.code_name = "CANCELLED";
      outcome.message = "interrupted";
      outcome.exit_code = CancelAfterInterrupt(*stub, r);
      return outcome;
    }
    std::optional<WriteResult> written;
    if (r.done && r.status.ok()) written = WriteOutputs(*stub, *r.done, options.out);
    retry = RetryReason(r, written ? &*written : nullptr);
    const bool past_deadline = deadline && std::chrono::system_clock::now() >= *deadline;
    const bool budget = retry && (retry->refused ? refusals < kRefusedAttempts && attempts > 1
                                                 : attempt < attempts);
    if (!retry || !budget || past_deadline)
      return Finish(*stub, r, options.out, written ? &*written : nullptr);
    printer.Close();
    if (retry->refused) {
      ++refusals;
      std::fprintf(stderr, "probebake: %s; asking again\n", retry->reason.c_str());
    } else {
      ++attempt;
      std::fprintf(stderr, "probebake: %s; baking again (attempt %d of %d)\n",
                   retry->reason.c_str(), attempt, attempts);
    }
    const auto resume = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(std::min(1000, 100 * (refusals + attempt)));
    while (std::chrono::steady_clock::now() < resume && !interrupt.interrupted())
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (interrupt.interrupted()) {
      std::fprintf(stderr, "probebake: interrupted\n");
      RecordFailure(contract::kExitCancelled, "CANCELLED", "interrupted");
      outcome.code_name = "CANCELLED";
      outcome.message = "interrupted";
      outcome.exit_code = contract::kExitCancelled;
      return outcome;
    }
  }
}

int RunFetch(const CommonOptions& common, const std::string& job_id, const std::string& out,
             InterruptWatcher& interrupt) {
  try {
    contract::CheckOutputFolder(out);
  } catch (const contract::OutputFolderError& e) {
    return ReportFailure(contract::kExitIo, "io", e.what());
  }
  std::shared_ptr<grpc::Channel> channel;
  try {
    channel = Connect(ResolveServer(common.server, common.credentials), false);
  } catch (const ConnectError& e) {
    return Report(grpc::Status(ConnectErrorCode(e), e.what()));
  }
  auto stub = v1::ProbeBake::NewStub(channel);
  EventPrinter printer(EventPrinter::ChooseMode(common.json, common.quiet));
  StreamResult r;
  r.job_id = job_id;
  Watch(*stub, r, printer, std::nullopt, interrupt);
  ReattachIfLost(*stub, r, printer, std::nullopt, interrupt);
  if (interrupt.interrupted()) {
    std::fprintf(stderr, "probebake: interrupted (the job keeps running)\n");
    RecordFailure(contract::kExitCancelled, "CANCELLED", "interrupted (the job keeps running)");
    return contract::kExitCancelled;
  }
  const BakeOutcome outcome = Finish(*stub, r, out);
  if (outcome.exit_code == contract::kExitOk && !common.json) {
    std::printf("%s/manifest.json\n", fs::absolute(out).lexically_normal().string().c_str());
  }
  return outcome.exit_code;
}

namespace {

template <typename Call>
int Unary(const CommonOptions& common, Call&& call) {
  std::shared_ptr<grpc::Channel> channel;
  try {
    channel = Connect(ResolveServer(common.server, common.credentials), false);
  } catch (const ConnectError& e) {
    return Report(grpc::Status(ConnectErrorCode(e), e.what()));
  }
  auto stub = v1::ProbeBake::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  return call(*stub, context);
}

void PrintJob(const v1::JobStatus& s) {
  static const char* kStates[] = {"unspecified", "queued", "running", "succeeded", "failed"};
  const int state = s.state() >= 0 && s.state() <= 4 ? s.state() : 0;
  std::printf("%s %s", s.job_id().c_str(), kStates[state]);
  const v1::BakeEvent& e = s.last_event();
  if (e.has_queued()) std::printf(" (position %u)", e.queued().position());
  if (e.has_progress()) {
    std::printf(" (stage %u/%u %s, %.0f%%)", e.progress().stage_index(), e.progress().stage_count(),
                e.progress().stage().c_str(), 100 * e.progress().fraction());
  }
  if (e.has_failed())
    std::printf(" [%s] %s", e.failed().code_name().c_str(), e.failed().message().c_str());
  if (e.has_done())
    std::printf(" (%d files, key %s)", e.done().outputs_size(), e.done().key().c_str());
  std::printf("\n");
}

}  // namespace

int RunStatus(const CommonOptions& common, const std::string& job_id) {
  return Unary(common, [&](v1::ProbeBake::Stub& stub, grpc::ClientContext& context) {
    if (job_id.empty()) {
      v1::ServerInfoResponse info;
      if (grpc::Status s = stub.ServerInfo(&context, v1::ServerInfoRequest(), &info); !s.ok())
        return Report(s);
      if (common.json) {
        std::printf("%s\n", ToJsonLine(info).c_str());
      } else {
        std::printf("%s: %u running, %u queued, %s\n", info.version().c_str(), info.running_jobs(),
                    info.queued_jobs(), info.accepting_jobs() ? "accepting jobs" : "shutting down");
      }
      return static_cast<int>(contract::kExitOk);
    }
    v1::GetJobRequest request;
    request.set_job_id(job_id);
    v1::JobStatus status;
    if (grpc::Status s = stub.GetJob(&context, request, &status); !s.ok()) return Report(s);
    if (common.json) {
      std::printf("%s\n", ToJsonLine(status).c_str());
    } else {
      PrintJob(status);
    }
    return static_cast<int>(contract::kExitOk);
  });
}

int RunCancel(const CommonOptions& common, const std::string& job_id) {
  return Unary(common, [&](v1::ProbeBake::Stub& stub, grpc::ClientContext& context) {
    v1::CancelJobRequest request;
    request.set_job_id(job_id);
    v1::CancelJobResponse response;
    if (grpc::Status s = stub.CancelJob(&context, request, &response); !s.ok()) return Report(s);
    if (common.json) {
      std::printf("%s\n", ToJsonLine(response).c_str());
    } else {
      if (response.detached()) {
        std::printf("%s not cancelled: %u caller(s) still wait for it\n", job_id.c_str(),
                    response.other_callers());
      } else {
        std::printf("%s %s\n", job_id.c_str(),
                    response.state() == v1::JOB_STATE_RUNNING     ? "stopping at its next dispatch"
                    : response.state() == v1::JOB_STATE_SUCCEEDED ? "had already succeeded"
                                                                  : "cancelled");
      }
    }
    return static_cast<int>(contract::kExitOk);
  });
}

int RunPresets(const std::string& name) {
  if (!name.empty()) {
    const contract::PresetText* p = contract::FindPreset(name);
    if (!p) return ReportFailure(contract::kExitUsage, "usage", "unknown preset " + name);
    std::fwrite(p->json.data(), 1, p->json.size(), stdout);
    return contract::kExitOk;
  }
  for (const contract::Preset& p : contract::Presets()) {
    std::printf("%-10.*s %.*s%s\n", static_cast<int>(p.name.size()), p.name.data(),
                static_cast<int>(p.description.size()), p.description.data(),
                p.name == contract::kDefaultPreset ? " (without --spec or --preset)" : "");
  }
  return contract::kExitOk;
}

std::string VersionText(const CommonOptions& common) {
  std::string text = std::string("probebake ") + PROBEBAKE_VERSION + " (protocol " +
                     v1::ProbeBake::service_full_name() + ")\n";
  try {
    // Ask, never start a daemon nor make its folder.
    ServerTarget target = ResolveServer(common.server, common.credentials, false);
    target.local = false;
    const std::string address = target.address;
    auto stub = v1::ProbeBake::NewStub(Connect(target, false));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    v1::ServerInfoResponse info;
    const grpc::Status s = stub->ServerInfo(&context, v1::ServerInfoRequest(), &info);
    if (!s.ok()) return text + "server " + address + ": " + s.error_message();
    text += "server " + address + ": probebaked " + info.version() + "\n";
    text += "  engine         " + info.engine_version() + "\n";
    text += "  kernel digest  " + info.kernel_digest() + "\n";
    text += "  device         " + info.device();
  } catch (const AuthError& e) {
    text += std::string("server: answered and refused the credentials (") + e.what() + ")";
  } catch (const ConnectError& e) {
    text += std::string("server: none answered (") + e.what() + ")";
  }
  return text;
}

int RunInfo(const CommonOptions& common) {
  return Unary(common, [&](v1::ProbeBake::Stub& stub, grpc::ClientContext& context) {
    v1::ServerInfoResponse info;
    if (grpc::Status s = stub.ServerInfo(&context, v1::ServerInfoRequest(), &info); !s.ok())
      return Report(s);
    if (common.json) {
      std::printf("%s\n", ToJsonLine(info).c_str());
      return static_cast<int>(contract::kExitOk);
    }
    std::string profiles;
    for (const std::string& p : info.profiles()) profiles += (profiles.empty() ? "" : ", ") + p;
    const v1::Limits& l = info.limits();
    std::printf(
        "version         %s\nengine          %s\nkernel digest   %s\ndevice          %s\n"
        "driver          %s\nprofiles        %s\nbakes           %u at a time, %u more may queue\n"
        "max blob        %lld bytes (chunks of %lld)\nmax probe       %lld pixels\n"
        "now             %u running, %u queued, %s\n",
        info.version().c_str(), info.engine_version().c_str(), info.kernel_digest().c_str(),
        info.device().c_str(), info.driver().empty() ? "-" : info.driver().c_str(),
        profiles.c_str(), l.max_concurrent_bakes(), l.max_queued_jobs(),
        static_cast<long long>(l.max_blob_bytes()), static_cast<long long>(l.max_chunk_bytes()),
        static_cast<long long>(l.max_pixels()), info.running_jobs(), info.queued_jobs(),
        info.accepting_jobs() ? "accepting jobs" : "shutting down");
    return static_cast<int>(contract::kExitOk);
  });
}

}  // namespace probebake::cli
