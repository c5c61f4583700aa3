// The distributed-strength kinetics (src/pbm/kinetics.h, docs/science.md §3.1) as a specification:
// the gamma quadrature's moments, first order at cv = 0, the top size's disappearance as the
// mixture of exponentials the sub-classes make, mass conservation, and the O(n) Newton solve
// against the Jacobian it inverts.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <stdexcept>

#include "src/common/input_error.h"
#include "src/pbm/case_file.h"
#include "src/pbm/kinetics.h"
#include "src/pbm/solver.h"
#include "tests/pbm/test_support.h"

namespace millpbm {
namespace {

std::vector<double> minutes_to_s(std::initializer_list<double> minutes) {
  std::vector<double> out;
  for (double t : minutes) out.push_back(60.0 * t);
  return out;
}

SolverOptions tight() {
  SolverOptions o;
  o.relative_tolerance = 1e-11;
  o.absolute_tolerance = 1e-15;
  return o;
}

TEST(StrengthDistribution, GammaQuadratureHasUnitMeanAndTheGammasMomentsUpToTheNinth) {
  for (double cv : {0.05, 0.3, 0.5, 1.0, 2.0}) {
    const StrengthDistribution d = gamma_strength_distribution(cv);
    ASSERT_EQ(d.node.size(), kStrengthNodes);
    // E[s^r] of Gamma(α, 1/α): Π_{q<r} (α + q)/α; five Gauss nodes are exact for r <= 9. The
    // tolerance is roundoff in the eigenvalues, relative to the moment (which grows like cv^(2r)).
    const double alpha = 1.0 / (cv * cv);
    double exact = 1.0;
    for (int r = 0; r <= 9; ++r) {
      double moment = 0.0;
      for (std::size_t m = 0; m < d.node.size(); ++m) moment += d.weight[m] * std::pow(d.node[m], r);
      EXPECT_NEAR(moment / exact, 1.0, 1e-10) << "cv " << cv << " moment " << r;
      exact *= (alpha + r) / alpha;
    }
    for (std::size_t m = 1; m < d.node.size(); ++m) EXPECT_LT(d.node[m - 1], d.node[m]);
    for (double w : d.weight) EXPECT_GT(w, 0.0);
  }
}

// ∂s_m/∂cv and ∂w_m/∂cv (eigenpair perturbation) against differences of the rule itself (no
// integrator): Richardson-extrapolated central differences, h = 1e-3 cv, truncation ~(h/cv)⁴ = 1e-12;
// rounding ~1e-13 (the eigenvectors of a Jacobi matrix with entries ~1/cv²) over h, 1e-7 at cv = 1e-3.
TEST(StrengthDistribution, GammaQuadratureDerivativesInCvAgreeWithDifferences) {
  for (double cv : {1e-3, 0.05, 0.3, 0.6, 1.0, 2.0}) {
    const StrengthDistribution d = gamma_strength_distribution(cv);
    const double h = 1e-3 * cv;
    auto central = [cv](double step, std::size_t m, bool weight) {
      const StrengthDistribution p = gamma_strength_distribution(cv + step), q = gamma_strength_distribution(cv - step);
      return weight ? (p.weight[m] - q.weight[m]) / (2.0 * step) : (p.node[m] - q.node[m]) / (2.0 * step);
    };
    auto richardson = [&](std::size_t m, bool weight) {
      return (4.0 * central(h / 2.0, m, weight) - central(h, m, weight)) / 3.0;
    };
    ASSERT_EQ(d.node_derivative.size(), kStrengthNodes);
    ASSERT_EQ(d.weight_derivative.size(), kStrengthNodes);
    double sum = 0.0, mean = 0.0;
    for (std::size_t m = 0; m < kStrengthNodes; ++m) {
      const double ds = richardson(m, false), dw = richardson(m, true);
      EXPECT_NEAR(d.node_derivative[m], ds, 1e-7 * (std::abs(ds) + 1.0)) << "cv " << cv << " node " << m;
      EXPECT_NEAR(d.weight_derivative[m], dw, 1e-7 * (std::abs(dw) + 1.0)) << "cv " << cv << " weight " << m;
      sum += d.weight_derivative[m];
      mean += d.weight_derivative[m] * d.node[m] + d.weight[m] * d.node_derivative[m];
    }
    EXPECT_NEAR(sum, 0.0, 1e-12) << "cv " << cv;   // Σ w_m = 1 for every cv
    EXPECT_NEAR(mean, 0.0, 1e-8) << "cv " << cv;   // Σ w_m s_m = 1 for every cv
  }
  // Below 1e-8 the nodes are 1 and the derivatives 0 (every class mass depends on cv through cv²).
  const StrengthDistribution d = gamma_strength_distribution(0.0);
  for (std::size_t m = 0; m < kStrengthNodes; ++m) {
    EXPECT_EQ(d.node_derivative[m], 0.0);
    EXPECT_EQ(d.weight_derivative[m], 0.0);
  }
}

TEST(StrengthDistribution, CvZeroIsOneStrengthAndNegativeCvIsRefused) {
  const StrengthDistribution d = gamma_strength_distribution(0.0);
  for (double s : d.node) EXPECT_EQ(s, 1.0);
  EXPECT_DOUBLE_EQ(std::accumulate(d.weight.begin(), d.weight.end(), 0.0), 1.0);
  EXPECT_THROW(gamma_strength_distribution(-0.1), std::invalid_argument);
  EXPECT_THROW(gamma_strength_distribution(NAN), std::invalid_argument);
}

TEST(DistributedStrength, CvZeroReproducesFirstOrder) {
  const auto first = test::austin_model(20, 2.0);
  const auto split = test::austin_model(20, 2.0, make_distributed_strength_kinetics(0.0));
  EXPECT_EQ(split->state_size(), 20 * kStrengthNodes);
  const auto times = minutes_to_s({0.0, 1.0, 4.0, 15.0});
  const Trajectory a = make_cvode_solver()->solve(*first, test::coarse_feed(20), times, tight());
  const Trajectory b = make_cvode_solver()->solve(*split, test::coarse_feed(20), times, tight());
  for (std::size_t t = 0; t < times.size(); ++t)
    for (std::size_t i = 0; i < 20; ++i) EXPECT_NEAR(b.mass_fraction[t][i], a.mass_fraction[t][i], 1e-9);
}

TEST(DistributedStrength, TopSizeDisappearsAsTheMixtureOfExponentialsAndSlowerThanFirstOrder) {
  const double cv = 0.5;
  const auto model = test::austin_model(20, 2.0, make_distributed_strength_kinetics(cv));
  const StrengthDistribution& d = *model->kinetics().strength;
  std::vector<double> k(20);
  model->selection().rates_per_s(0.0, k);
  const auto times = minutes_to_s({0.0, 0.5, 1.0, 2.0, 4.0, 8.0});
  const std::vector<double> feed = test::coarse_feed(20);
  const Trajectory traj = make_cvode_solver()->solve(*model, feed, times, tight());
  for (std::size_t t = 1; t < times.size(); ++t) {
    // Class 1 receives nothing: m_1(t)/m_1(0) = Σ_m w_m exp(−s_m k_1 t), exactly, to the integrator.
    double mixture = 0.0;
    for (std::size_t m = 0; m < d.node.size(); ++m) mixture += d.weight[m] * std::exp(-d.node[m] * k[0] * times[t]);
    const double ratio = traj.mass_fraction[t][0] / feed[0];
    EXPECT_NEAR(ratio / mixture, 1.0, 1e-8) << "t = " << times[t];
    // Slower than first order (Jensen: the mean of exp(−s kt) exceeds exp(−kt)), and close to the
    // gamma's (1 + cv² kt)^(−1/cv²) while kt <= 2 (the five-node rule's error there is < 3e-5).
    EXPECT_GT(ratio, std::exp(-k[0] * times[t]));
    const double kt = k[0] * times[t];
    if (kt <= 2.0) {
      EXPECT_NEAR(ratio / std::pow(1.0 + cv * cv * kt, -1.0 / (cv * cv)), 1.0, 1e-4) << "kt " << kt;
    }
    EXPECT_NEAR(std::accumulate(traj.mass_fraction[t].begin(), traj.mass_fraction[t].end(), 0.0), 1.0, 1e-10);
  }
}

// (I − γJ) y = c solved in O(n) must satisfy it: checked with J y from jacobian_times, for a
// structured (Austin) and a tabulated B.
TEST(DistributedStrength, NewtonSolveInvertsTheJacobianForStructuredAndTabulatedB) {
  const auto structured = test::austin_model(12, 2.0, make_distributed_strength_kinetics(0.8));
  SizeGrid grid = SizeGrid::per_octave(4e-3, 2.0, 12);
  std::vector<std::vector<double>> b(12, std::vector<double>(12, 0.0));
  for (std::size_t j = 0; j + 1 < 12; ++j)
    for (std::size_t i = j + 1; i < 12; ++i) b[i][j] = structured->breakage().b(i, j);
  auto selection =
      std::shared_ptr<const SelectionFunction>(make_austin_selection(grid, {0.8 / 60.0, 1.2, 2.5e-3, 3.0}));
  const auto tabulated = std::make_shared<BatchGrindingModel>(grid, selection, BreakageDistribution::tabulated(grid, b),
                                                              make_distributed_strength_kinetics(0.8));
  for (const auto& model : {structured, tabulated}) {
    ModelEvaluator ev(*model);
    const std::size_t n = model->state_size();
    std::vector<double> c(n), y(n), jy(n);
    for (std::size_t i = 0; i < n; ++i) c[i] = 0.01 * static_cast<double>(i % 7 + 1);
    const double gamma = 30.0;  // seconds: a long step, so that the coupling matters
    ev.solve_newton(0.0, gamma, c, c, y);
    ev.jacobian_times(0.0, c, y, jy);
    for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(y[i] - gamma * jy[i], c[i], 1e-13) << "entry " << i;
  }
}

TEST(DistributedStrength, ReidAndKluRefuseIt) {
  const auto model = test::austin_model(10, 2.0, make_distributed_strength_kinetics(0.5));
  const auto times = minutes_to_s({0.0, 1.0});
  EXPECT_THROW(make_reid_solver()->solve(*model, test::coarse_feed(10), times, {}), std::invalid_argument);
  SolverOptions klu;
  klu.linear_solver = LinearSolver::kKlu;
  EXPECT_THROW(make_cvode_solver()->solve(*model, test::coarse_feed(10), times, klu), std::invalid_argument);
}

const std::string kCase = R"([grid]
top_um = 4000
ratio = 1.4142135623730951
classes = 8
[selection]
model = "power-law"
a_per_min = 0.8
alpha = 1.2
[breakage]
model = "vogel"
q = 1.5
[feed]
mass_fraction = [1.0]
[output]
times_min = [0.0, 1.0]
)";

TEST(DistributedStrength, CaseFileReadsCvAndParamsCsvSwitchesTheKineticsToIt) {
  const GrindingCase c = parse_case(kCase + "[kinetics]\nmodel = \"distributed-strength\"\ncv = 0.4\n", "case.toml");
  EXPECT_EQ(c.kinetics_model, "distributed-strength");
  ASSERT_TRUE(c.model->kinetics().distributed_strength());
  EXPECT_EQ(c.model->kinetics().strength->cv, 0.4);
  EXPECT_EQ(c.model->state_size(), 8 * kStrengthNodes);
  // A fit's params.csv with the flag row replaces a cushioning case's kinetics, c and reference_um.
  CaseReadOptions o;
  o.parameter_overrides = {{"kinetics_distributed_strength", 1.0}, {"kinetics_cv", 0.3}};
  o.overrides_source = "fit/params.csv";
  const GrindingCase k =
      parse_case(kCase + "[kinetics]\nmodel = \"cushioning\"\nc = 1.0\nreference_um = 500\n", "case.toml", o);
  ASSERT_TRUE(k.model->kinetics().distributed_strength());
  EXPECT_FALSE(k.model->kinetics().has_factor());
  EXPECT_EQ(k.model->kinetics().strength->cv, 0.3);
  try {
    parse_case(kCase + "[kinetics]\nmodel = \"distributed-strength\"\ncv = -0.5\n", "case.toml");
    FAIL() << "a negative cv was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace millpbm
