// Conversions between the independent float64 cube (support/independent_reference.h) and images
// in the canonical vertical-stack layout (CONVENTIONS.md: S x 6S, faces top to bottom in face
// order), plus the synthetic test content shared by several tests.
#pragma once

#include <cstdint>

#include "support/independent_reference.h"
#include "support/test_files.h"

namespace probebake::testing {

// Face f, texel (i, j) is pixel (i, f * S + j) of the stack.
RgbImage StackImage(const indep::Cube& cube);
indep::Cube CubeFromStack(const RgbImage& stack);

// Rounds every value to float32, as storing the cube in a float EXR does.
indep::Cube RoundToFloat(const indep::Cube& cube);

// All cube values as one flat vector (texel order of the stack, RGB).
std::vector<double> Flat(const indep::Cube& cube);

// Smooth positive content (a degree-2 polynomial of the direction, different per channel) times
// a random factor in [0.5, 1.5) per value, plus one hot texel of `hot` at (hot_face, hot_i, hot_j).
indep::Cube SyntheticCube(int size, std::uint32_t seed, double hot, int hot_face, int hot_i,
                          int hot_j);

}  // namespace probebake::testing
