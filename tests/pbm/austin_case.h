// The README's Austin case as text, for the tests that read, edit or run case files (no
// dependencies, so the CLI tests and the fuzz targets can include it too).
#pragma once

namespace millpbm::test {

// The README's Austin case (datasets/cases/austin_20.toml, shorter): 20 classes from 4 mm on the
// √2 series, the feed in classes 1 and 2, output at 0, 0.5, 2 and 10 min. Tests edit it by
// replacing one line, so keep each key on its own line.
inline constexpr const char* kAustinCaseToml = R"([grid]
top_um = 4000                  # upper edge of class 1
ratio = 1.4142135623730951     # x_i / x_{i+1}
classes = 20                   # including the pan
[selection]
model = "austin"
a_per_min = 0.8
alpha = 1.2
mu_um = 2500
lambda = 3.0
[breakage]
model = "austin"
phi = 0.55
gamma = 0.85
beta = 4.5
delta = 0.0
[feed]
mass_fraction = [0.7, 0.3]     # classes 1 and 2; the rest are 0
[output]
times_min = [0.0, 0.5, 2.0, 10.0]
)";

}  // namespace millpbm::test
