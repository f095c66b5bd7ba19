// A probe in: decoded image(s) -> sanitised -> layout detected -> cube map at the bake's face size.
// Lat-long input is resampled by supersampled, solid-angle-weighted area integration (never one
// tap per texel, which aliases suns); cube input is used as it is.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/image/image.h"
#include "engine/job/job.h"

namespace probebake::engine {

// Per-kind counts of sanitised pixels: a pixel is counted once per kind it has in any channel.
struct SanitizeStats {
  std::int64_t nan = 0;
  std::int64_t inf = 0;
  std::int64_t negative = 0;  // finite negative values, and -Inf
  std::int64_t clamped = 0;   // finite values above the ceiling
};

// Cleans an image in place under `policy`: clamp (NaN, negative, -Inf -> 0; +Inf and values above
// max_value -> max_value) or strict (throws EngineError(kBadTexels) naming the first bad pixel).
SanitizeStats Sanitize(Image& image, SanitizePolicy policy, double max_value,
                       const std::string& name);

// The layout `auto` picks from the aspect ratio: 2:1 latlong, 1:6 cube_stack, 4:3 cross_h,
// 3:4 cross_v; anything else is refused (kUnsupportedFormat).
Layout DetectLayout(int width, int height, const std::string& name);

// The default cube face size for a lat-long image: the power of two nearest to width / 4.
int DefaultLatLongFaceSize(int width);

struct Probe {
  CubeMap cube;
  Layout layout = Layout::kAuto;  // as detected or given
  int width = 0;                  // of the (first) input image
  int height = 0;
  SanitizeStats sanitized;
  std::string digest;  // "sha256:<hex>" of the input bytes (six files: of their digests in order)
};

// One image file (latlong, cube_stack, cross_h, cross_v).
Probe LoadProbe(std::span<const std::byte> bytes, const InputOptions& options,
                const LoadLimits& limits, const std::string& name);

// Six face files in face order +X, -X, +Y, -Y, +Z, -Z, each a square face in canonical orientation.
Probe LoadProbeFaces(const std::array<std::vector<std::byte>, 6>& faces,
                     const InputOptions& options, const LoadLimits& limits,
                     const std::string& name);

// One input file of a probe and its hex SHA-256, computed once where the bytes arrive (read from
// disk, or uploaded and verified against the digest the client declared).
struct ProbeFile {
  std::shared_ptr<const std::string> bytes;
  std::string sha256;
};

// "sha256:<hex>" of a probe's input: one file's own digest, or for six face files the SHA-256 of
// their hex digests in face order (what Probe::digest and the cache key hold).
std::string ProbeDigest(std::span<const ProbeFile> files);

// The layout check of a probe of `file_count` files, one image or six faces: six files need
// layout "auto" or "faces" (it is set to "faces"); one file may not be "faces"; any other count is
// refused. Throws EngineError(kInvalidSpec) naming the field and `name`.
void ResolveProbeLayout(InputOptions& options, std::size_t file_count, const std::string& name);

// The probe of one image file or six face files in face order, as every bake loads it; the
// digest is ProbeDigest(files), nothing is hashed again. The layout is checked and resolved by
// ResolveProbeLayout. Throws EngineError naming the field or file.
// `executor` (may be null) runs the lat-long resampling.
Probe LoadProbeFiles(std::span<const ProbeFile> files, InputOptions& options,
                     const LoadLimits& limits, const std::string& name,
                     Executor* executor = nullptr);

// What a probe's headers say about the bake before any pixel is decoded: the first file's size
// and channels, the layout (`auto` detected), the face size the input arrives at (`native_face`,
// the lat-long's default) and the face size it is baked at (`input.face_size`, else native).
// Admission estimates a job's cost from it (engine/pipeline/cost.h). Throws EngineError as
// LoadProbeFiles would for a refused layout, format or size.
struct ProbeShape {
  int width = 0;
  int height = 0;
  int channels = 0;
  int files = 1;
  Layout layout = Layout::kAuto;
  int native_face = 0;
  int face_size = 0;
};
ProbeShape ReadProbeShape(std::span<const ProbeFile> files, InputOptions options,
                          const LoadLimits& limits, const std::string& name);

// Lat-long image -> cube of face size `size`: each texel is the solid-angle-weighted mean of k x k
// sub-texel samples (k chosen so samples are no further apart than half a source pixel in
// latitude, at least 2), each a bilinear tap of the lat-long image whose longitude footprint is
// widened to the sample's own width where that spans more than a pixel (towards the poles), so
// narrow polar pixels are averaged, not point-sampled. `rotation_deg` rotates the probe about +Y,
// positive turning +Z towards +X: out(d) = in(R(-rotation) d).
// With `executor` the rows are spread over its threads (and its interrupt checked between them).
CubeMap LatLongToCube(const Image& latlong, int size, double rotation_deg = 0.0,
                      Executor* executor = nullptr);

// Cube -> lat-long image (previews, round-trip tests): each pixel averages 2x2 bilinear cube taps.
Image CubeToLatLong(const CubeMap& cube, int width, int height);

// Bilinear lookup of a cube within the face a direction falls on (edges clamped, no seam
// filtering).
std::array<float, 3> SampleCubeBilinear(const CubeMap& cube, const glm::dvec3& d);

// Bilinear lookup of a lat-long image (longitude wraps, latitude clamps).
std::array<float, 3> SampleLatLongBilinear(const Image& img, const glm::dvec3& d);

// Lat-long mapping of CONVENTIONS: pixel centre -> direction, direction -> continuous (u, v) in
// [0,1]^2 (u = 0.5 + phi / 2pi, v = theta / pi).
glm::dvec3 LatLongDirection(double x, double y, int width, int height);
void DirectionToLatLong(const glm::dvec3& d, double* u, double* v);

}  // namespace probebake::engine
