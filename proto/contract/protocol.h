// Constants of the gRPC protocol that are not in the messages (service.proto), on both ends.
#pragma once

#include <cstddef>
#include <string_view>

namespace probebake::contract {

// Largest blob chunk either end sends or accepts: 1 MiB (gRPC's default message limit is 4 MiB
// with framing).
inline constexpr std::size_t kChunkBytes = std::size_t{1} << 20;

// Initial metadata of every Bake / WatchJob stream: the stream's attachment id, which the caller
// names in CancelJobRequest.attachment.
inline constexpr std::string_view kAttachmentMetadata = "probebake-attachment";

// Initial metadata of every call of one bake attempt (upload, bake, watch, cancel, download): an id
// the client derives from what it bakes (probe digests, spec) and the attempt's number. A load
// balancer in front of several daemons hashes on it (deploy/nginx/probebake.conf.in: `hash
// $http_probebake_session consistent`), so one attempt's calls reach one daemon, the same bake
// reaches the same daemon again, and other bakes (and retries) spread. Daemons ignore it.
inline constexpr std::string_view kSessionMetadata = "probebake-session";

}  // namespace probebake::contract
