#include "service/metrics.h"

#include <string>

namespace probebake::service {

namespace {

// Bake stages run from about a millisecond (an SH projection of a small probe) to minutes (a
// reference GGX filter of a large face): roughly a factor 2.5 per bucket over that span.
const prometheus::Histogram::BucketBoundaries& StageBuckets() {
  static const prometheus::Histogram::BucketBoundaries kBuckets = {
      0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5,
      1,     2.5,    5,     10,   25,    50,   100, 250,  500};
  return kBuckets;
}

}  // namespace

ServiceMetrics::ServiceMetrics(std::shared_ptr<prometheus::Registry> registry)
    : registry_(std::move(registry)),
      jobs_(prometheus::BuildCounter()
                .Name("probebake_jobs_total")
                .Help("Bake jobs by outcome")
                .Register(*registry_)),
      stages_(prometheus::BuildHistogram()
                  .Name("probebake_stage_duration_seconds")
                  .Help("Duration of bake stages")
                  .Register(*registry_)),
      queue_depth_(prometheus::BuildGauge()
                       .Name("probebake_queue_depth")
                       .Help("Jobs waiting in the queue")
                       .Register(*registry_)
                       .Add({})),
      running_(prometheus::BuildGauge()
                   .Name("probebake_jobs_running")
                   .Help("Jobs baking")
                   .Register(*registry_)
                   .Add({})),
      received_(prometheus::BuildCounter()
                    .Name("probebake_received_bytes_total")
                    .Help("Blob bytes received by UploadBlob")
                    .Register(*registry_)
                    .Add({})),
      sent_(prometheus::BuildCounter()
                .Name("probebake_sent_bytes_total")
                .Help("Blob bytes sent by GetBlob")
                .Register(*registry_)
                .Add({})),
      attached_(prometheus::BuildCounter()
                    .Name("probebake_jobs_attached_total")
                    .Help("Bake requests attached to an identical queued or running job")
                    .Register(*registry_)
                    .Add({})),
      baked_(prometheus::BuildCounter()
                 .Name("probebake_bakes_total")
                 .Help("Jobs whose result this daemon baked (not served from a cache)")
                 .Register(*registry_)
                 .Add({})) {
  for (const char* outcome :
       {"ok", "invalid_argument", "failed_precondition", "resource_exhausted", "cancelled",
        "deadline_exceeded", "unavailable", "internal", "rejected"}) {
    jobs_.Add({{"outcome", outcome}});
  }
}

void ServiceMetrics::JobFinished(std::string_view outcome) {
  jobs_.Add({{"outcome", std::string(outcome)}}).Increment();
}

void ServiceMetrics::StageDuration(std::string_view stage, double seconds) {
  stages_.Add({{"stage", std::string(stage)}}, StageBuckets()).Observe(seconds);
}

void ServiceMetrics::SetQueueDepth(std::size_t n) { queue_depth_.Set(static_cast<double>(n)); }
void ServiceMetrics::SetRunning(std::size_t n) { running_.Set(static_cast<double>(n)); }
void ServiceMetrics::BytesReceived(std::int64_t n) { received_.Increment(static_cast<double>(n)); }
void ServiceMetrics::BytesSent(std::int64_t n) { sent_.Increment(static_cast<double>(n)); }
void ServiceMetrics::JobAttached() { attached_.Increment(); }
void ServiceMetrics::Baked() { baked_.Increment(); }

std::vector<prometheus::MetricFamily> CacheMetrics::Collect() const {
  const auto family = [](const char* name, const char* help, std::uint64_t value) {
    prometheus::MetricFamily f;
    f.name = name;
    f.help = help;
    f.type = prometheus::MetricType::Counter;
    prometheus::ClientMetric m;
    m.counter.value = static_cast<double>(value);
    f.metric.push_back(m);
    return f;
  };
  return {
      family("probebake_cache_hits_total", "Bakes served from the result cache",
             counters_.hits.load()),
      family("probebake_cache_misses_total", "Result cache lookups without a usable result",
             counters_.misses.load()),
      family("probebake_cache_evictions_total", "Blobs evicted under the cache's byte cap",
             counters_.evictions.load()),
      family("probebake_cache_corrupt_total", "Cache entries that failed verification",
             counters_.corrupt.load()),
      family("probebake_cache_nondeterministic_total",
             "Second bakes of a cached key that gave other output bytes",
             counters_.nondeterministic.load()),
      family("probebake_cache_store_errors_total", "Results that could not be cached",
             counters_.store_errors.load()),
      family("probebake_cache_shared_errors_total", "Shared cache tier failures",
             counters_.shared_errors.load()),
      family("probebake_cache_shared_hits_total", "Results served from the shared cache tier",
             counters_.shared_hits.load()),
      family("probebake_cache_shared_stored_total", "Results written to the shared cache tier",
             counters_.shared_stored.load()),
      family("probebake_cache_shared_dropped_total",
             "Results not written to the shared tier (queue full or tier unavailable)",
             counters_.shared_dropped.load()),
      family("probebake_cache_shared_skipped_total",
             "Results kept local because a blob exceeds the shared tier's size limit",
             counters_.shared_skipped.load()),
      family("probebake_cache_flight_leases_total",
             "Bakes run under a shared-tier lease (single flight across daemons)",
             counters_.flight_leases.load()),
      family("probebake_cache_flight_waits_total",
             "Bakes that waited for another daemon's lease on the same key",
             counters_.flight_waits.load()),
  };
}

}  // namespace probebake::service
