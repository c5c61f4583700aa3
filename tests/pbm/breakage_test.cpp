#include "src/pbm/breakage_function.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

using millpbm::AustinBreakageParams;
using millpbm::BreakageDistribution;
using millpbm::SizeGrid;

namespace {

std::vector<std::vector<double>> dense(const BreakageDistribution& b) {
  const std::size_t n = b.size();
  std::vector<std::vector<double>> out(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < i; ++j) out[i][j] = b.b(i, j);
  return out;
}

std::vector<double> random_vector(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> v(n);
  for (double& x : v) x = u(gen);
  return v;
}

}  // namespace

TEST(AustinBreakage, CumulativeFollowsScienceConventionReferencedToLowerEdgeOfParent) {
  const SizeGrid g = SizeGrid::geometric(4e-3, std::sqrt(2.0), 12);
  const AustinBreakageParams p{0.4, 0.85, 4.5, 0.1};
  const auto b = BreakageDistribution::austin(g, p);
  for (std::size_t j = 0; j + 1 < g.size(); ++j) {
    EXPECT_NEAR(b.cumulative(j + 1, j), 1.0, 1e-14) << "B_{j+1,j} = 1: everything broken leaves class j";
    const double phi_j = p.phi * std::pow(g.representative_m(j) / 1e-3, -p.delta);
    for (std::size_t i = j + 1; i < g.size(); ++i) {
      const double z = g.upper_m(i) / g.lower_m(j);
      EXPECT_NEAR(b.cumulative(i, j), phi_j * std::pow(z, p.gamma) + (1 - phi_j) * std::pow(z, p.beta), 1e-13);
    }
  }
}

TEST(AustinBreakage, EveryBreakingColumnSumsToOneAndEntriesAreNonNegative) {
  const SizeGrid g = SizeGrid::per_octave(4e-3, 8.0, 120);
  const auto b = BreakageDistribution::austin(g, {0.55, 0.85, 4.5, 0.0});
  for (std::size_t j = 0; j + 1 < g.size(); ++j) {
    double sum = 0.0;
    for (std::size_t i = j + 1; i < g.size(); ++i) {
      EXPECT_GE(b.b(i, j), 0.0);
      sum += b.b(i, j);
    }
    EXPECT_NEAR(sum, 1.0, 1e-13);
  }
}

TEST(AustinBreakage, NormalisableFormDependsOnlyOnIMinusJOnGeometricGrid) {
  const SizeGrid g = SizeGrid::geometric(4e-3, std::sqrt(2.0), 15);
  const auto b = BreakageDistribution::austin(g, {0.55, 0.85, 4.5, 0.0});
  for (std::size_t j = 1; j + 4 < g.size(); ++j) EXPECT_NEAR(b.b(j + 3, j), b.b(3, 0), 1e-14);
}

TEST(AustinBreakage, PhiOutsideUnitIntervalIsRefusedWhereItMakesSomeBNegativeNotClipped) {
  const SizeGrid g = SizeGrid::geometric(4e-3, std::sqrt(2.0), 20);
  // Φ = 1.2 keeps every b_ij >= 0 on this grid (negative from Φ ≈ 1.48): accepted, with a warning.
  EXPECT_EQ(BreakageDistribution::austin(g, {1.2, 0.85, 4.5, 0.0}).warnings().size(), 1u);
  EXPECT_THROW(BreakageDistribution::austin(g, {1.6, 0.85, 4.5, 0.0}), std::invalid_argument);
  EXPECT_THROW(BreakageDistribution::austin(g, {-0.1, 0.85, 4.5, 0.0}), std::invalid_argument);
  // δ > 0 makes Φ_j grow for fine parents until b_{j+1,j} < 0
  EXPECT_THROW(BreakageDistribution::austin(g, {0.9, 0.85, 4.5, 0.5}), std::invalid_argument);
  EXPECT_THROW(BreakageDistribution::austin(g, {0.5, -1.0, 4.5, 0.0}), std::invalid_argument);
}

TEST(BreakageOperator, StructuredBirthEqualsDenseMatrixProduct) {
  const SizeGrid g = SizeGrid::per_octave(4e-3, 3.0, 40);
  const auto b = BreakageDistribution::austin(g, {0.4, 0.9, 3.5, 0.1});
  const auto d = dense(b);
  const auto v = random_vector(g.size(), 1);
  std::vector<double> r(g.size());
  b.birth(v, r);
  for (std::size_t i = 0; i < g.size(); ++i) {
    double expected = 0.0;
    for (std::size_t j = 0; j < i; ++j) expected += d[i][j] * v[j];
    EXPECT_NEAR(r[i], expected, 1e-14);
  }
}

TEST(BreakageOperator, ForwardSubstitutionSolvesImplicitStepExactly) {
  const SizeGrid g = SizeGrid::per_octave(4e-3, 3.0, 40);
  for (const auto& b : {BreakageDistribution::austin(g, {0.4, 0.9, 3.5, 0.1}), BreakageDistribution::vogel(g, 1.3)}) {
    const auto d = dense(b);
    const std::size_t n = g.size();
    auto s = random_vector(n, 2);
    s[n - 1] = 0.0;
    const auto c = random_vector(n, 3);
    Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n, n);
    for (std::size_t i = 0; i < n; ++i) {
      M(i, i) += s[i];
      for (std::size_t j = 0; j < i; ++j) M(i, j) = -d[i][j] * s[j];
    }
    const Eigen::VectorXd expected = M.partialPivLu().solve(Eigen::Map<const Eigen::VectorXd>(c.data(), n));
    std::vector<double> y(n);
    b.solve_lower(s, c, y);
    for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(y[i], expected[i], 1e-12);
  }
}

TEST(BreakageOperator, InterleavedBirthAndSolveEqualOneVectorAtATime) {
  // Widths 1..19 (register groups full and partly used, and above 16 lanes the row-by-row path),
  // in place (out = v, y = c) as the sensitivity solve uses it, for every form of b. Same
  // recurrences, so equal to rounding.
  const SizeGrid g = SizeGrid::per_octave(4e-3, 3.0, 31);
  const std::size_t n = g.size();
  auto s = random_vector(n, 4);
  s[n - 1] = 0.0;
  const auto austin = BreakageDistribution::austin(g, {0.4, 0.9, 3.5, 0.1});
  for (const auto& b : {austin, BreakageDistribution::vogel(g, 1.3), BreakageDistribution::tabulated(g, dense(austin))}) {
    for (std::size_t width = 1; width <= 19; ++width) {
      const auto v = random_vector(width * n, static_cast<unsigned>(10 + width));
      std::vector<double> birth(width * n), in_place = v, solved = v, scratch(2 * width), column(n), one(n);
      b.birth_interleaved(width, v.data(), birth.data(), scratch);
      b.birth_interleaved(width, in_place.data(), in_place.data(), scratch);
      b.solve_lower_interleaved(s, width, solved.data(), solved.data(), scratch);
      for (std::size_t q = 0; q < width; ++q) {
        for (std::size_t i = 0; i < n; ++i) column[i] = v[i * width + q];
        b.birth(column, one);
        for (std::size_t i = 0; i < n; ++i) {
          EXPECT_NEAR(birth[i * width + q], one[i], 1e-15) << width << " " << q;
          EXPECT_EQ(in_place[i * width + q], birth[i * width + q]) << width << " " << q;
        }
        b.solve_lower(s, column, one);
        for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(solved[i * width + q], one[i], 1e-15) << width << " " << q;
      }
    }
  }
}

TEST(TabulatedBreakage, AgreesWithStructuredFormItWasTabulatedFrom) {
  const SizeGrid g = SizeGrid::per_octave(4e-3, 2.0, 25);
  const auto austin = BreakageDistribution::austin(g, {0.55, 0.85, 4.5, 0.0});
  auto d = dense(austin);
  // The tabulated check wants columns exact to 1e-12: renormalise away the last roundoff.
  for (std::size_t j = 0; j + 1 < g.size(); ++j) {
    double s = 0.0;
    for (std::size_t i = j + 1; i < g.size(); ++i) s += d[i][j];
    for (std::size_t i = j + 1; i < g.size(); ++i) d[i][j] /= s;
  }
  const auto table = BreakageDistribution::tabulated(g, d);
  EXPECT_FALSE(table.structured());
  const auto v = random_vector(g.size(), 4);
  std::vector<double> r1(g.size()), r2(g.size()), y1(g.size()), y2(g.size());
  austin.birth(v, r1);
  table.birth(v, r2);
  austin.solve_lower(v, v, y1);
  table.solve_lower(v, v, y2);
  for (std::size_t i = 0; i < g.size(); ++i) {
    EXPECT_NEAR(r1[i], r2[i], 1e-13);
    EXPECT_NEAR(y1[i], y2[i], 1e-13);
  }
}

TEST(TabulatedBreakage, RefusesColumnsNotSummingToOneNegativeEntriesAndUpperTriangle) {
  const SizeGrid g = SizeGrid::from_upper_edges({4e-3, 2e-3, 1e-3});
  EXPECT_NO_THROW(BreakageDistribution::tabulated(g, {{0, 0, 0}, {0.6, 0, 0}, {0.4, 1, 0}}));
  EXPECT_THROW(BreakageDistribution::tabulated(g, {{0, 0, 0}, {0.6, 0, 0}, {0.3, 1, 0}}), std::invalid_argument);
  EXPECT_THROW(BreakageDistribution::tabulated(g, {{0, 0, 0}, {1.2, 0, 0}, {-0.2, 1, 0}}), std::invalid_argument);
  EXPECT_THROW(BreakageDistribution::tabulated(g, {{0, 0.1, 0}, {0.6, 0, 0}, {0.4, 1, 0}}), std::invalid_argument);
  EXPECT_THROW(BreakageDistribution::tabulated(g, {{0, 0, 0}, {0.6, 0, 0}, {NAN, 1, 0}}), std::invalid_argument);
  EXPECT_THROW(BreakageDistribution::tabulated(g, {{0, 0, 0}, {0.6, 0, 0}}), std::invalid_argument);
}

// Issue 11, item 5: Φ_j = Φ (x̄_j/1 mm)^−δ above 1 in the fine classes (δ > 0) is not by itself a
// non-monotone B; only a negative b_ij is. On a √2 grid with γ = 0.85, β = 4.5 the first b_{j+1,j}
// turns negative at Φ_j ≈ 1.48.
TEST(AustinBreakage, PhiJAboveOneIsAcceptedWithAWarningWhileEveryBIsNonNegative) {
  const SizeGrid g = SizeGrid::geometric(4e-3, std::sqrt(2.0), 20);
  const AustinBreakageParams p{0.9, 0.85, 4.5, 0.05};
  ASSERT_GT(p.phi * std::pow(g.representative_m(g.size() - 2) / 1e-3, -p.delta), 1.0) << "the case must have Phi_j > 1";
  const auto b = BreakageDistribution::austin(g, p);
  for (std::size_t j = 0; j + 1 < g.size(); ++j) {
    double sum = 0.0;
    for (std::size_t i = j + 1; i < g.size(); ++i) {
      EXPECT_GE(b.b(i, j), 0.0) << i << "," << j;
      sum += b.b(i, j);
      // Monotone: B_ij does not increase towards finer i.
      if (i + 1 < g.size()) {
        EXPECT_GE(b.cumulative(i, j), b.cumulative(i + 1, j));
      }
    }
    EXPECT_NEAR(sum, 1.0, 1e-13);
  }
  ASSERT_EQ(b.warnings().size(), 1u);
  EXPECT_NE(b.warnings()[0].find("outside [0, 1]"), std::string::npos) << b.warnings()[0];
  EXPECT_TRUE(BreakageDistribution::austin(g, {0.55, 0.85, 4.5, 0.0}).warnings().empty());
}

TEST(AustinBreakage, ANegativeBIsRefusedNamingTheClasses) {
  const SizeGrid g = SizeGrid::geometric(4e-3, std::sqrt(2.0), 20);
  try {
    (void)BreakageDistribution::austin(g, {0.9, 0.85, 4.5, 0.3});
    FAIL() << "Phi_j up to 4 gives negative b_ij";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(" < 0: B would not be monotone"), std::string::npos) << m;
    EXPECT_NE(m.find("for class "), std::string::npos) << m;
    EXPECT_NE(m.find("gives b_"), std::string::npos) << m;
  }
}
