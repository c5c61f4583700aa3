#include "src/common/csv_number.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <system_error>

#include "src/common/units.h"

namespace millpbm {
namespace {

std::string chars(double v, int precision) {
  char buffer[64];
  const auto r = precision > 0 ? std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::general, precision)
                               : std::to_chars(buffer, buffer + sizeof buffer, v);
  return r.ec == std::errc() ? std::string(buffer, r.ptr) : std::string("nan");
}

std::string non_finite(double v) { return std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf"; }

// The shortest text d, at 1 to 17 significant digits, with to_si(strtod(d)) == si; the shortest
// text of the shown value when no precision gives that back.
template <class ToSi>
std::string in_unit(double si, double shown, ToSi to_si) {
  if (!std::isfinite(si) || !std::isfinite(shown)) return non_finite(shown);
  for (int p = 1; p <= 17; ++p) {
    std::string s = chars(shown, p);
    if (to_si(std::strtod(s.c_str(), nullptr)) == si) return chars(std::strtod(s.c_str(), nullptr), 0);
  }
  return chars(shown, 0);
}

}  // namespace

std::string csv_number(double v) { return std::isfinite(v) ? chars(v, 0) : non_finite(v); }

std::string csv_number_um(double metres) {
  return in_unit(metres, units::m_to_um(metres), [](double um) { return units::um_to_m(um); });
}

std::string csv_number_min(double seconds) {
  return in_unit(seconds, units::s_to_minutes(seconds), [](double min) { return units::minutes_to_s(min); });
}

std::string csv_number_per_min(double per_second) {
  return in_unit(per_second, units::per_s_to_per_minute(per_second),
                 [](double per_min) { return units::per_minute_to_per_s(per_min); });
}

}  // namespace millpbm
