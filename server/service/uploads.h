// The daemon's bounds on unfinished uploads (README, "Limits"): the bytes every unfinished
// UploadBlob stream holds together (each stream grows its buffer only with bytes it has received,
// and only within the daemon-wide budget), how many streams one client may have open, and how long
// a stream may go without a chunk before it is ended. A stream refused or ended for any of these
// stores nothing; the client retries the upload.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>

namespace probebake::service {

struct UploadLimitOptions {
  std::int64_t max_buffer_bytes = std::int64_t{1} << 30;  // all unfinished uploads together
  std::uint32_t max_per_client = 8;                       // open UploadBlob streams per client
  double idle_seconds = 30;                               // longest wait for the next chunk
};

class UploadLimits {
 public:
  using Clock = std::chrono::steady_clock;
  explicit UploadLimits(UploadLimitOptions options) : options_(options) {}

  const UploadLimitOptions& options() const { return options_; }

  // A stream of `client` opens; false (and nothing counted) when the client has max_per_client
  // open already. `expire` is called (under the registry's lock, so the stream is alive) when the
  // stream has been idle for longer than idle_seconds; it must only ask the stream to end.
  bool Open(std::uint64_t id, const std::string& client, std::function<void()> expire);
  // The stream ended: its bytes are released.
  void Close(std::uint64_t id);
  // The stream received a chunk (resets its idle time).
  void Touch(std::uint64_t id);
  // Grows the bytes held by the stream by `bytes`; false (nothing counted) when that would take
  // the daemon over max_buffer_bytes.
  bool Reserve(std::uint64_t id, std::int64_t bytes);

  // Ends (through their `expire`) the streams idle since before now - idle_seconds; returns how
  // many. Called periodically.
  int ExpireIdle(Clock::time_point now = Clock::now());

  std::int64_t held_bytes() const;
  std::size_t open_streams() const;

 private:
  struct Stream {
    std::string client;
    std::int64_t bytes = 0;
    Clock::time_point last;
    std::function<void()> expire;
    bool expired = false;
  };
  const UploadLimitOptions options_;
  mutable std::mutex mutex_;
  std::map<std::uint64_t, Stream> streams_;
  std::map<std::string, std::uint32_t> per_client_;
  std::int64_t held_ = 0;
};

}  // namespace probebake::service
