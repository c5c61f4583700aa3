// Student's t quantiles (estimation/student_t.h) as a specification, against statistics tables
// (the values to 12 digits from the closed-form CDF of integer ν, Abramowitz & Stegun 26.7.3–4,
// evaluated independently; they agree with printed tables to the tables' digits).
#include "estimation/student_t.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace millpbm::estimation {
namespace {

// The bisection stops at 1e-13 relative and the incomplete beta is good to ~1e-14, so 1e-9
// absolute on values of order 1–10 leaves room.
TEST(StudentT, TwoSidedNinetyFivePercentPointsMatchTheTables) {
  // 1 degree of freedom is the Cauchy distribution: tan(0.475 π) exactly.
  EXPECT_NEAR(student_t_quantile(0.975, 1.0), std::tan(0.475 * std::numbers::pi), 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 2.0), 4.302652729749, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 5.0), 2.570581835636, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 10.0), 2.228138851986, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 30.0), 2.042272456301, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 100.0), 1.983971518524, 1e-9);
}

TEST(StudentT, OtherProbabilitiesMatchTheTables) {
  EXPECT_NEAR(student_t_quantile(0.95, 1.0), 6.313751514675, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.95, 10.0), 1.812461122811, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.995, 20.0), 2.845339709786, 1e-9);
  // 2 degrees of freedom has a closed form: t = (2p − 1) sqrt(2 / (1 − (2p − 1)²)).
  const double u = 2 * 0.9 - 1;
  EXPECT_NEAR(student_t_quantile(0.9, 2.0), u * std::sqrt(2.0 / (1.0 - u * u)), 1e-10);
}

TEST(StudentT, ManyDegreesOfFreedomApproachTheNormalQuantile) {
  // t_ν → z with an O(1/ν) gap: at ν = 1e7 it is ~1e-7.
  EXPECT_NEAR(student_t_quantile(0.975, 1e7), 1.959963984540, 1e-6);
  EXPECT_GT(student_t_quantile(0.975, 1e3), 1.959963984540);
}

TEST(StudentT, ProbabilitiesOutsideTheUpperHalfAreRefused) {
  EXPECT_THROW(student_t_quantile(0.5, 10.0), std::invalid_argument);
  EXPECT_THROW(student_t_quantile(1.0, 10.0), std::invalid_argument);
  EXPECT_THROW(student_t_quantile(0.975, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace millpbm::estimation
