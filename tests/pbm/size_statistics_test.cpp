// x10, x50, x80 (src/pbm/size_statistics.h): the definition's properties, checked on distributions
// whose answer is known in closed form.
#include "src/pbm/size_statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace millpbm {
namespace {

// Edges 8, 4, 2, 1 mm and the pan below 1 mm.
const std::vector<double> kEdges{8e-3, 4e-3, 2e-3, 1e-3};

TEST(SizeStatistics, AnEdgeIsReturnedWhereThePassingThereIsTheTarget) {
  // Passing at 4 mm = 0.5 (classes 2..4), at 2 mm = 0.3, at 1 mm (pan) = 0.1.
  const std::vector<double> m{0.5, 0.2, 0.2, 0.1};
  EXPECT_NEAR(size_at_passing_m(kEdges, m, 0.5), 4e-3, 1e-15);
  EXPECT_NEAR(size_at_passing_m(kEdges, m, 0.1), 1e-3, 1e-15);
}

TEST(SizeStatistics, BetweenEdgesTheSizeIsLinearInLogSize) {
  const std::vector<double> m{0.5, 0.2, 0.2, 0.1};
  // 0.8 lies halfway between 0.5 (4 mm) and 1 (8 mm) passing: the geometric mean, not 6 mm.
  EXPECT_NEAR(size_at_passing_m(kEdges, m, 0.75), std::sqrt(4e-3 * 8e-3), 1e-15);
  // A quarter of the way from 0.3 (2 mm) to 0.5 (4 mm).
  EXPECT_NEAR(size_at_passing_m(kEdges, m, 0.35), 2e-3 * std::pow(2.0, 0.25), 1e-15);
}

TEST(SizeStatistics, InThePanItIsNaN) {
  const std::vector<double> m{0.5, 0.2, 0.1, 0.2};  // 20 % in the pan: x10 is below 1 mm, unknown
  EXPECT_TRUE(std::isnan(size_at_passing_m(kEdges, m, 0.1)));
  EXPECT_FALSE(std::isnan(size_at_passing_m(kEdges, m, 0.5)));
}

TEST(SizeStatistics, EmptyClassesAndUnnormalisedMassesAreHandled) {
  // Nothing between 2 and 4 mm: x50 is the edge where passing reaches 0.5 from below, and the
  // masses are read relative to their total.
  const std::vector<double> m{10.0, 0.0, 8.0, 2.0};
  EXPECT_NEAR(size_at_passing_m(kEdges, m, 0.5), 2e-3, 1e-15);
  const std::vector<double> missing{0.5, std::nan(""), 0.3, 0.2};  // an incomplete measurement
  EXPECT_TRUE(std::isnan(size_at_passing_m(kEdges, missing, 0.5)));
}

TEST(SizeStatistics, SizesIncreaseWithThePassingFraction) {
  const std::vector<double> m{0.3, 0.3, 0.25, 0.15};
  double previous = 0.0;
  for (double p = 0.2; p <= 1.0; p += 0.05) {
    const double x = size_at_passing_m(kEdges, m, p);
    EXPECT_GE(x, previous) << p;
    previous = x;
  }
}

}  // namespace
}  // namespace millpbm
