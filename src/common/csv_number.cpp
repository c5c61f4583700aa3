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

double read_back(const std::string& s) {
  double v = 0.0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

// The number of significant digits of a shortest round-trip text ("1.25e-07" → 3).
int significant_digits(const std::string& s) {
  int digits = 0, leading = 1;
  for (char c : s) {
    if (c == 'e' || c == 'E') break;
    if (c < '0' || c > '9') continue;
    if (leading && c == '0') continue;
    leading = 0;
    ++digits;
  }
  return digits;
}

// The shortest text d with to_si(d) == si; the shortest text of the shown value when none gives
// that back. The values that map to `si` lie within about one ulp of `shown` (1e-16 relative), so
// no decimal of fewer than 15 significant digits other than `shown`'s own rounding can: if the
// shortest text of `shown` has at most 15 digits it is the answer, else shown rounded to 15, 16 and
// 17 digits are the only candidates (a typed 2000 µm edge read as 1999.9999999999998 comes back
// as "2000" from the 15-digit rounding). At most four conversions a number, not seventeen: psd.csv
// of 100 000 classes writes as fast as before the rule.
template <class ToSi>
std::string in_unit(double si, double shown, ToSi to_si) {
  if (!std::isfinite(si) || !std::isfinite(shown)) return non_finite(shown);
  std::string shortest = chars(shown, 0);
  if (significant_digits(shortest) <= 15 && to_si(read_back(shortest)) == si) return shortest;
  for (int p = 15; p <= 17; ++p) {
    const double v = read_back(chars(shown, p));
    if (to_si(v) == si) return chars(v, 0);
  }
  return shortest;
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
