// Non-first-order kinetics (src/pbm/kinetics.h) as a specification: the two factors' values and
// limits, their derivatives by F and by c, and which classes make up F.
#include "src/pbm/kinetics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "src/pbm/parameters.h"

namespace millpbm {
namespace {

TEST(Kinetics, CushioningIsOneOverOnePlusCF) {
  const auto k = make_cushioning_factor(2.0);
  EXPECT_EQ(k->name(), "cushioning");
  EXPECT_EQ(k->value(0.0), 1.0);  // no fines, no cushioning
  EXPECT_DOUBLE_EQ(k->value(0.25), 1.0 / 1.5);
  EXPECT_DOUBLE_EQ(k->value(1.0), 1.0 / 3.0);  // all fines: the strongest damping, 1/(1 + c)
}

TEST(Kinetics, PowerIsOneMinusFToTheC) {
  const auto k = make_power_factor(1.5);
  EXPECT_EQ(k->name(), "power");
  EXPECT_EQ(k->value(0.0), 1.0);
  EXPECT_DOUBLE_EQ(k->value(0.75), std::pow(0.25, 1.5));
  EXPECT_EQ(k->value(1.0), 0.0);  // all fines: nothing left to break
  // A trial iterate may overshoot F by roundoff; the factor stays defined (clamped to [0, 1]).
  EXPECT_EQ(k->value(1.0 + 1e-15), 0.0);
  EXPECT_EQ(k->value(-1e-15), 1.0);
}

TEST(Kinetics, CZeroIsFirstOrderForBothForms) {
  for (const char* model : {"cushioning", "power"}) {
    const auto k = make_effectiveness_factor(model, 0.0);
    for (double f : {0.0, 0.3, 0.999}) {
      EXPECT_EQ(k->value(f), 1.0) << model;
      EXPECT_EQ(k->derivative(f), 0.0) << model;
    }
  }
}

TEST(Kinetics, NegativeOrNonFiniteCIsRefused) {
  EXPECT_THROW(make_cushioning_factor(-0.1), std::invalid_argument);
  EXPECT_THROW(make_power_factor(std::nan("")), std::invalid_argument);
  EXPECT_THROW(make_effectiveness_factor("linear", 1.0), std::invalid_argument);
}

// h = 1e-6 on O(1) functions: truncation ~1e-12, rounding ~1e-10, so 1e-8 holds with room.
TEST(Kinetics, DerivativesByFAndByCAreThoseOfTheValue) {
  for (const char* model : {"cushioning", "power"})
    for (double c : {0.5, 1.5, 4.0})
      for (double f : {0.05, 0.4, 0.8}) {
        const double h = 1e-6;
        const auto k = make_effectiveness_factor(model, c);
        EXPECT_NEAR(k->derivative(f), (k->value(f + h) - k->value(f - h)) / (2 * h), 1e-8) << model << " c " << c;
        const auto up = make_effectiveness_factor(model, c + h), down = make_effectiveness_factor(model, c - h);
        EXPECT_NEAR(k->derivative_c(f), (up->value(f) - down->value(f)) / (2 * h), 1e-8) << model << " c " << c;
      }
}

TEST(Kinetics, DerivativeByCVanishesWithoutFines) {
  // κ(0) = 1 for every c: c cannot be seen before fines are made (the fit's sensitivities start at 0).
  for (const char* model : {"cushioning", "power"})
    EXPECT_EQ(make_effectiveness_factor(model, 2.0)->derivative_c(0.0), 0.0);
  // The power form at F = 1 is 0 for every c > 0, so ∂κ/∂c is 0 there too (not ln 0 · 0).
  EXPECT_EQ(make_power_factor(2.0)->derivative_c(1.0), 0.0);
}

TEST(PopulationKinetics, FCountsTheClassesAtOrBelowTheReferenceSize) {
  const SizeGrid grid = SizeGrid::geometric(4e-3, 2.0, 6);  // upper edges 4, 2, 1, 0.5, 0.25, 0.125 mm
  const PopulationKinetics k = make_population_kinetics(grid, make_cushioning_factor(1.0), 0.5e-3);
  EXPECT_EQ(k.first_fine_class, 3u);
  EXPECT_FALSE(k.first_order());
  const std::vector<double> m{0.1, 0.2, 0.3, 0.15, 0.15, 0.1};
  EXPECT_DOUBLE_EQ(k.finer_fraction(m), 0.4);
  // A reference size off the grid by rounding (1e-9 relative) still means that edge.
  EXPECT_EQ(make_population_kinetics(grid, nullptr, 0.5e-3 * (1 - 1e-12)).first_fine_class, 3u);
  EXPECT_TRUE(PopulationKinetics{}.first_order());
}

TEST(PopulationKinetics, AReferenceBelowEveryClassOrNotPositiveIsRefused) {
  const SizeGrid grid = SizeGrid::geometric(4e-3, 2.0, 6);
  EXPECT_THROW(make_population_kinetics(grid, nullptr, 1e-6), std::invalid_argument);
  EXPECT_THROW(make_population_kinetics(grid, nullptr, 0.0), std::invalid_argument);
  EXPECT_THROW(make_population_kinetics(grid, nullptr, INFINITY), std::invalid_argument);
}

}  // namespace
}  // namespace millpbm
