#include "support/cube_images.h"

#include <random>

namespace probebake::testing {

RgbImage StackImage(const indep::Cube& cube) {
  const int s = cube.size;
  RgbImage img{s, 6 * s, std::vector<float>(cube.rgb.size())};
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i)
        for (int c = 0; c < 3; ++c)
          img.Pixel(i, f * s + j)[c] = static_cast<float>(cube.At(f, i, j)[c]);
  return img;
}

indep::Cube CubeFromStack(const RgbImage& stack) {
  const int s = stack.width;
  indep::Cube cube(s);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i)
        for (int c = 0; c < 3; ++c) cube.At(f, i, j)[c] = stack.Pixel(i, f * s + j)[c];
  return cube;
}

indep::Cube RoundToFloat(const indep::Cube& cube) {
  indep::Cube out = cube;
  for (double& v : out.rgb) v = static_cast<float>(v);
  return out;
}

std::vector<double> Flat(const indep::Cube& cube) { return cube.rgb; }

indep::Cube SyntheticCube(int size, std::uint32_t seed, double hot, int hot_face, int hot_i,
                          int hot_j) {
  std::mt19937 rng(seed);
  indep::Cube cube(size);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i) {
        const indep::Vec3 d = indep::TexelDirection(f, i, j, size);
        const double smooth[3] = {2.0 + 0.6 * d.x + 0.3 * d.y - 0.5 * d.z + 0.4 * d.x * d.y,
                                  1.5 - 0.4 * d.x + 0.5 * d.y + 0.2 * d.z * d.z,
                                  1.0 + 0.3 * d.x - 0.2 * d.y + 0.6 * d.z - 0.1 * d.x * d.z};
        for (int c = 0; c < 3; ++c) {
          const double noise = 0.5 + static_cast<double>(rng()) / 4294967296.0;
          cube.At(f, i, j)[c] = smooth[c] * noise;
        }
      }
  for (int c = 0; c < 3; ++c) cube.At(hot_face, hot_i, hot_j)[c] = hot * (1.0 + 0.25 * c);
  return RoundToFloat(cube);
}

}  // namespace probebake::testing
