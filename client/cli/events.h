// Showing a job's events: one JSON object per line on stdout (--json: protobuf's JSON mapping of
// BakeEvent with the proto field names), a progress bar on a terminal, or a line per stage.
#pragma once

#include <grpcpp/grpcpp.h>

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
};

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
