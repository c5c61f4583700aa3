// The two-sided 95 % (or any) quantile of Student's t distribution, for the confidence intervals of
// a fit: small and self-contained, so that estimation/ needs no statistics library.
#pragma once

namespace millpbm::estimation {

// t such that P(T <= t) = probability for T ~ t(degrees_of_freedom), probability in (0.5, 1):
// bisection on the CDF 1 − ½ I_{ν/(ν+t²)}(ν/2, ½), the regularised incomplete beta function by its
// continued fraction (Numerical Recipes §6.4); accurate to ~1e-12 relative.
double student_t_quantile(double probability, double degrees_of_freedom);

}  // namespace millpbm::estimation
