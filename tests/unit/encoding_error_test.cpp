// The encoding-error figure every container reports (engine/containers/encoding_error.h), checked
// on values small enough to compute by hand.
#include "engine/containers/encoding_error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace probebake::engine {
namespace {

TEST(EncodingError, RelativeRmsAndMaximaOfHandComputedTexels) {
  // Two texels: r = (3, 4, 0) (|r| = 5) decoded (3, 4, 1); r = (0, 0, 1) decoded exactly.
  const std::vector<float> ref = {3, 4, 0, 0, 0, 1};
  const std::vector<float> dec = {3, 4, 1, 0, 0, 1};
  const EncodingError e = MeasureEncodingError(ref, dec, {});
  EXPECT_DOUBLE_EQ(e.rel_rms, std::sqrt(1.0 / 26.0));
  EXPECT_DOUBLE_EQ(e.max_rel, 1.0 / 5.0);
  EXPECT_DOUBLE_EQ(e.max_abs, 1.0);
  EXPECT_EQ(e.texels, 2);
  // Weights 1 and 3 weigh the second texel's energy (no error) three times.
  const std::vector<double> w = {1, 3};
  EXPECT_DOUBLE_EQ(MeasureEncodingError(ref, dec, w).rel_rms, std::sqrt(1.0 / 28.0));
}

TEST(EncodingError, TexelsBelowTheFloorDoNotSetTheRelativeMaximum) {
  // The dark texel's error is 100 % of itself but it is 1e-6 of the bright one.
  const std::vector<float> ref = {1e6f, 0, 0, 1, 0, 0};
  const std::vector<float> dec = {1e6f, 0, 0, 2, 0, 0};
  const EncodingError e = MeasureEncodingError(ref, dec, {});
  EXPECT_EQ(e.max_rel, 0.0);
  EXPECT_DOUBLE_EQ(e.max_abs, 1.0);
}

TEST(EncodingError, ACubeIsWeightedBySolidAngle) {
  // An error only in a corner texel of a 2x2 face weighs its solid angle (pi/6 per texel at size 2:
  // all four texels of a face are congruent), so a 1 % error on one of 24 equal texels is 1%/sqrt(24).
  CubeMap ref(2), dec(2);
  for (float& v : ref.texels) v = 1;
  dec = ref;
  dec.Texel(kPosZ, 0, 0)[1] = 1.01f;
  const EncodingError e = MeasureCubeEncodingError(ref, dec);
  EXPECT_NEAR(e.rel_rms, 0.01 / std::sqrt(72.0), 1e-8);
  EXPECT_NEAR(e.max_rel, 0.01 / std::sqrt(3.0), 1e-7);
  EncodingErrorSum sum;
  sum.AddCube(ref, dec);
  sum.AddCube(ref, ref);
  EXPECT_NEAR(sum.Result().rel_rms, 0.01 / std::sqrt(144.0), 1e-8);
  EXPECT_EQ(sum.Result().texels, 48);
}

TEST(EncodingError, ZeroReferenceIsExactOnlyWhenDecodedIsZero) {
  const std::vector<float> zero = {0, 0, 0};
  const std::vector<float> one = {0, 1, 0};
  EXPECT_EQ(MeasureEncodingError(zero, zero, {}).rel_rms, 0.0);
  EXPECT_TRUE(std::isinf(MeasureEncodingError(zero, one, {}).rel_rms));
  EXPECT_GT(EncodingErrorJson(MeasureEncodingError(zero, one, {}))["rel_rms"].get<double>(), 1e300);
}

}  // namespace
}  // namespace probebake::engine
