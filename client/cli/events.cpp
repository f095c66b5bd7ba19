#include "cli/events.h"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "contract/protocol.h"

namespace probebake::cli {

EventPrinter::Mode EventPrinter::ChooseMode(bool json, bool quiet) {
  if (json) return Mode::kJson;
  if (quiet) return Mode::kQuiet;
  return ::isatty(2) ? Mode::kBar : Mode::kLines;
}

std::string ToJsonLine(const google::protobuf::Message& message) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

std::string EtaText(double elapsed_seconds, double start_total, double total) {
  const double done = total - start_total;
  if (elapsed_seconds < kEtaMinSeconds || done < kEtaMinFraction || total >= 1.0) return "";
  const long left = std::lround(elapsed_seconds * (1.0 - total) / done);
  char buf[32];
  if (left < 60) {
    std::snprintf(buf, sizeof buf, "ETA %lds", left);
  } else if (left < 3600) {
    std::snprintf(buf, sizeof buf, "ETA %ldm%02lds", left / 60, left % 60);
  } else {
    std::snprintf(buf, sizeof buf, "ETA %ldh%02ldm", left / 3600, (left % 3600) / 60);
  }
  return buf;
}

void EventPrinter::Print(const v1::BakeEvent& e) {
  if (e.has_started()) {
    // A new run of the job (--retries bakes again): its stages and its ETA start over.
    last_stage_ = -1;
    progress_start_.reset();
    start_total_ = 0.0;
  }
  switch (mode_) {
    case Mode::kQuiet:
      return;
    case Mode::kJson: {
      const std::string line = ToJsonLine(e) + "\n";
      std::fwrite(line.data(), 1, line.size(), stdout);
      std::fflush(stdout);
      return;
    }
    case Mode::kLines: {
      if (e.has_queued()) {
        std::fprintf(stderr, "probebake: %s queued at position %u\n", e.job_id().c_str(),
                     e.queued().position());
      } else if (e.has_started()) {
        std::fprintf(stderr, "probebake: %s started (%u stages)\n", e.job_id().c_str(),
                     e.started().stage_count());
      } else if (e.has_progress() && static_cast<int>(e.progress().stage_index()) != last_stage_) {
        last_stage_ = static_cast<int>(e.progress().stage_index());
        std::fprintf(stderr, "probebake: stage %u/%u %s\n", e.progress().stage_index(),
                     e.progress().stage_count(), e.progress().stage().c_str());
      } else if (e.has_done()) {
        std::fprintf(stderr, "probebake: %s done in %.2f s\n", e.job_id().c_str(),
                     e.elapsed_seconds());
      }
      return;
    }
    case Mode::kBar: {
      std::string text;
      if (e.has_queued()) {
        text = "queued, position " + std::to_string(e.queued().position());
      } else if (e.has_started()) {
        text = "started";
      } else if (e.has_progress()) {
        const auto& p = e.progress();
        const double total =
            p.stage_count() > 0
                ? std::clamp(((p.stage_index() - 1) + p.fraction()) / p.stage_count(), 0.0, 1.0)
                : 0.0;
        const auto now = std::chrono::steady_clock::now();
        if (!progress_start_) {
          progress_start_ = now;
          start_total_ = total;
        }
        constexpr int kWidth = 30;
        const int filled = static_cast<int>(total * kWidth + 0.5);
        text = "[" + std::string(filled, '#') + std::string(kWidth - filled, '-') + "] ";
        char pct[16];
        std::snprintf(pct, sizeof pct, "%3d%%", static_cast<int>(total * 100 + 0.5));
        text += pct;
        text += " stage " + std::to_string(p.stage_index()) + "/" +
                std::to_string(p.stage_count()) + " " + p.stage();
        const std::string eta = EtaText(
            std::chrono::duration<double>(now - *progress_start_).count(), start_total_, total);
        if (!eta.empty()) text += " " + eta;
      } else if (e.has_done()) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "done in %.2f s", e.elapsed_seconds());
        text = buf;
      } else if (e.has_failed()) {
        text = "failed";
      }
      std::fprintf(stderr, "\r\033[K%s %s", e.job_id().c_str(), text.c_str());
      std::fflush(stderr);
      bar_open_ = true;
      if (e.has_done() || e.has_failed()) Close();
      return;
    }
  }
}

void EventPrinter::Close() {
  if (bar_open_) std::fputc('\n', stderr);
  bar_open_ = false;
}

std::uint64_t AttachmentOf(const grpc::ClientContext& context) {
  const auto& md = context.GetServerInitialMetadata();
  const auto it = md.find(
      grpc::string_ref(contract::kAttachmentMetadata.data(), contract::kAttachmentMetadata.size()));
  if (it == md.end()) return 0;
  return std::strtoull(std::string(it->second.data(), it->second.size()).c_str(), nullptr, 10);
}

StreamResult ReadEvents(grpc::ClientReaderInterface<v1::BakeEvent>& reader, EventPrinter& printer) {
  StreamResult r;
  v1::BakeEvent event;
  while (reader.Read(&event)) {
    r.job_id = event.job_id();
    r.last_seq = event.seq();
    printer.Print(event);
    if (event.has_done()) r.done = event.done();
    if (event.has_failed()) r.failed = event.failed();
  }
  r.status = reader.Finish();
  printer.Close();
  return r;
}

}  // namespace probebake::cli
