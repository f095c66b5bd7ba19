// Showing a job's events: one JSON object per line on stdout (--json: protobuf's JSON mapping of
// BakeEvent with the proto field names), a progress bar on a terminal, or a line per stage.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "probebake/v1/service.grpc.pb.h"

namespace probebake::cli {

class EventPrinter {
 public:
  enum class Mode { kJson, kBar, kLines, kQuiet };
  explicit EventPrinter(Mode mode) : mode_(mode) {}
  // kJson if `json`, else kBar when stderr is a terminal, else kLines (kQuiet if `quiet`).
  static Mode ChooseMode(bool json, bool quiet);

  void Print(const v1::BakeEvent& event);
  // Ends the progress bar's line.
  void Close();

 private:
  Mode mode_;
  bool bar_open_ = false;
  int last_stage_ = -1;
  // When the first progress event arrived and how far the job was then (the ETA's rate is
  // measured from there).
  std::optional<std::chrono::steady_clock::time_point> progress_start_;
  double start_total_ = 0.0;
};

// The bar's estimate of the time left, "ETA 1m05s": the job went from `start_total` to `total`
// (fractions of the whole job) in `elapsed_seconds`, and the rest is assumed to go at that rate.
// "" while that says little: under kEtaMinSeconds elapsed or kEtaMinFraction of the job done in
// them, or nothing left.
inline constexpr double kEtaMinSeconds = 2.0;
inline constexpr double kEtaMinFraction = 0.05;
std::string EtaText(double elapsed_seconds, double start_total, double total);

// A message as one line of JSON (proto field names, default values printed).
std::string ToJsonLine(const google::protobuf::Message& message);

// What a Bake or WatchJob stream delivered.
struct StreamResult {
  grpc::Status status;
  std::string job_id;
  std::uint32_t last_seq = 0;
  std::optional<v1::Done> done;
  std::optional<v1::Failed> failed;
  std::uint64_t attachment = 0;  // the stream's attachment id (CancelJobRequest.attachment)
};

// The attachment id of a stream whose first message has arrived (0 if the server sent none).
std::uint64_t AttachmentOf(const grpc::ClientContext& context);

// Reads the stream to its end, printing each event.
StreamResult ReadEvents(grpc::ClientReaderInterface<v1::BakeEvent>& reader, EventPrinter& printer);

}  // namespace probebake::cli
