// Engine-side test content and comparisons shared by the filter tests: the bundled probes, the
// corner-sun hard case, fixed texel samples and the relative error against the float64
// reference (engine/filters/reference.h).
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/cubemap/cubemap.h"
#include "engine/image/probe.h"
#include "engine/filters/reference.h"

namespace probebake::test_support {

// The lat-long probes of tests/data, by file name, at face size `face` (a test fails when there
// are none: they are part of the repository).
std::vector<std::pair<std::string, engine::CubeMap>> BundledProbes(int face);

// A 0.5-degree sun of 1e6 centred on the cube corner (1, 1, 1) over a sky of 1, face `n`: the
// corner texels of three faces share it (rasterised with 32 x 32 sub-samples per texel).
engine::CubeMap CornerSun(int n);

// True when every value of `cube` is finite.
bool AllFinite(const engine::CubeMap& cube);

// `cube` as a probe of the cube-stack layout (digest "sha256:test").
engine::Probe ProbeOfCube(engine::CubeMap cube);

// Output texel indices of a cube of face `size`: all of them when there are at most `count`,
// else `count` fixed pseudo-random ones from `seed`.
std::vector<std::size_t> SampleTexels(int size, std::size_t count, unsigned seed);

struct ReferenceError {
  double rel_rms = 0;      // sqrt(sum (out - ref)^2 / sum ref^2) over the texels' RGB
  double worst_texel = 0;  // the same for the worst single texel
};

// `out` against the reference filter of `src` at `texels`, at `directions` (one per texel of
// `out`) or at the texel centres when empty.
ReferenceError CompareToReference(const engine::CubeMap& out, const engine::SourceTexels& src,
                                  const engine::ReferenceLobe& lobe,
                                  const std::vector<std::size_t>& texels,
                                  const std::vector<glm::dvec3>& directions = {});

}  // namespace probebake::test_support
