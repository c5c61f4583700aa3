#include "src/common/parameter_spec.h"

#include <cmath>

namespace millpbm {

ParameterSpec declare_parameter(std::string name, std::string case_key, std::string unit, double to_si,
                                ParameterDomain domain, double case_default, double start, double lower, double upper,
                                bool log_scale, std::string meaning) {
  ParameterSpec s;
  s.name = std::move(name);
  s.case_key = std::move(case_key);
  s.unit = std::move(unit);
  s.to_si = to_si;
  s.domain = domain;
  s.case_default = case_default;
  s.start = start;
  s.lower = lower;
  s.upper = upper;
  s.log_scale = log_scale;
  s.meaning = std::move(meaning);
  return s;
}

double read_parameter(TableReader& table, const ParameterSpec& spec) {
  if (!table.has(spec.case_key) && !std::isnan(spec.case_default)) return spec.case_default;
  switch (spec.domain) {
    case ParameterDomain::kPositive:
      return table.positive(spec.case_key);
    case ParameterDomain::kNonNegative:
      return table.non_negative(spec.case_key);
    case ParameterDomain::kAny:
      break;
  }
  return table.number(spec.case_key);
}

}  // namespace millpbm
