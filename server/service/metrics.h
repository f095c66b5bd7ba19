// The daemon's Prometheus metrics (served by prometheus-cpp's Exposer on the metrics port):
//   probebake_jobs_total{outcome}             jobs by outcome: ok, invalid_argument,
//   failed_precondition,
//                                             resource_exhausted, cancelled, deadline_exceeded,
//                                             unavailable, internal, rejected (queue full /
//                                             shutting down)
//   probebake_stage_duration_seconds{stage}   histogram of bake stage durations (load, prepare,
//                                             irradiance, sh, specular, store,
//                                             cache_hit: a job answered from the result cache)
//   probebake_queue_depth                     jobs waiting now
//   probebake_jobs_running                    jobs baking now
//   probebake_received_bytes_total            blob bytes received by UploadBlob
//   probebake_sent_bytes_total                blob bytes sent by GetBlob
//   probebake_jobs_attached_total             Bake requests served by an identical job already
//                                             queued or running (single flight)
//   probebake_bakes_total                     jobs whose result this daemon baked (no cache hit)
// and, with an on-disk cache (CacheMetrics, read from cache::CacheCounters at each scrape):
//   probebake_cache_hits_total                bakes served from the result cache
//   probebake_cache_misses_total              lookups without a usable result
//   probebake_cache_evictions_total           blobs evicted under the byte cap
//   probebake_cache_corrupt_total             entries that failed verification (deleted)
//   probebake_cache_nondeterministic_total    second bakes of a key with other output bytes
//   probebake_cache_store_errors_total        results that could not be stored
//   probebake_cache_shared_errors_total       shared-tier failures
//   probebake_cache_shared_hits_total         results served from the shared tier (Redis)
//   probebake_cache_shared_stored_total       results written to the shared tier
//   probebake_cache_flight_leases_total       bakes run under a shared-tier lease
//   probebake_cache_flight_waits_total        bakes that waited for another daemon's lease
//   probebake_cache_shared_dropped_total      results not written (queue full / tier off)
//   probebake_cache_shared_skipped_total      results kept local (a blob over redis_max_blob_bytes)
#pragma once

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include "cache/cache_counters.h"

#include <cstdint>
#include <memory>
#include <string_view>

namespace probebake::service {

// The result cache's counters as Prometheus counters, read at each scrape.
class CacheMetrics final : public prometheus::Collectable {
 public:
  // `counters` must outlive the collector's registration.
  explicit CacheMetrics(const cache::CacheCounters& counters) : counters_(counters) {}
  std::vector<prometheus::MetricFamily> Collect() const override;

 private:
  const cache::CacheCounters& counters_;
};

class ServiceMetrics {
 public:
  explicit ServiceMetrics(std::shared_ptr<prometheus::Registry> registry);

  const std::shared_ptr<prometheus::Registry>& registry() const { return registry_; }

  void JobFinished(std::string_view outcome);
  void StageDuration(std::string_view stage, double seconds);
  void SetQueueDepth(std::size_t n);
  void SetRunning(std::size_t n);
  void BytesReceived(std::int64_t n);
  void BytesSent(std::int64_t n);
  // A Bake request attached to an identical queued or running job (single flight).
  void JobAttached();
  // A job whose result was baked here (not served from a cache).
  void Baked();

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>& jobs_;
  prometheus::Family<prometheus::Histogram>& stages_;
  prometheus::Gauge& queue_depth_;
  prometheus::Gauge& running_;
  prometheus::Counter& received_;
  prometheus::Counter& sent_;
  prometheus::Counter& attached_;
  prometheus::Counter& baked_;
};

}  // namespace probebake::service
