// Orientation presets of the cube containers (docs/orientation.md): the file's cube is the
// canonical cube of CONVENTIONS.md read through a signed permutation of directions, so that the
// engine the preset names, sampling the file with its own lookup rule in its own world frame,
// fetches the radiance our frame has in the same direction. Every preset and mirror is a signed
// permutation of the axes, which maps texel centres onto texel centres: the transform moves
// texels, it never resamples.
#pragma once

#include <array>
#include <glm/vec3.hpp>

#include "engine/cubemap/cubemap.h"
#include "engine/job/outputs_job.h"

namespace probebake::engine {

// d -> (sign[0] d[axis[0]], sign[1] d[axis[1]], sign[2] d[axis[2]]).
struct SignedPermutation {
  std::array<int, 3> axis{0, 1, 2};
  std::array<int, 3> sign{1, 1, 1};

  glm::dvec3 operator()(const glm::dvec3& d) const {
    return {sign[0] * d[axis[0]], sign[1] * d[axis[1]], sign[2] * d[axis[2]]};
  }
  bool IsIdentity() const {
    return axis == std::array<int, 3>{0, 1, 2} && sign == std::array<int, 3>{1, 1, 1};
  }
};

// The map from a direction of the written file (in the face convention of CONVENTIONS.md) to
// the direction of our frame whose radiance that texel holds: the preset applied after the
// mirror, T(g) = P(M(g)).
SignedPermutation FileToCanonical(Orientation preset, MirrorAxis mirror);

// out(f, i, j) = cube at T(direction of (f, i, j)): the cube as the file holds it.
CubeMap OrientCube(const CubeMap& cube, const SignedPermutation& t);

// The manifest's description of a preset: its world frame, lookup rule and the map T.
const char* OrientationDescription(Orientation preset);

}  // namespace probebake::engine
