#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/cubemap.h"

namespace probebake::engine {
namespace {

TEST(CubeMap, SolidAnglesSumToFourPi) {
  for (int size : {1, 2, 3, 8, 64}) {
    double sum = 0;
    for (double w : FaceSolidAngles(size)) sum += w;
    EXPECT_NEAR(6 * sum, 4 * std::numbers::pi, 1e-12) << "size " << size;
  }
}

}  // namespace
}  // namespace probebake::engine
