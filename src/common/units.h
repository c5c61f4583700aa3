// Unit conversions at the file boundary. Inside the code every quantity is SI (m, kg, s, J);
// files and reports show µm, mm, minutes and hours with the unit in the key or column name.
#pragma once

namespace millpbm::units {

inline constexpr double kSecondsPerMinute = 60.0;
inline constexpr double kSecondsPerHour = 3600.0;
inline constexpr double kMetresPerMicrometre = 1e-6;
inline constexpr double kMetresPerMillimetre = 1e-3;

// Rates: a value per minute in a file is value / 60 per second inside.
inline constexpr double per_minute_to_per_s(double v) { return v / kSecondsPerMinute; }
inline constexpr double per_s_to_per_minute(double v) { return v * kSecondsPerMinute; }
inline constexpr double minutes_to_s(double v) { return v * kSecondsPerMinute; }
inline constexpr double s_to_minutes(double v) { return v / kSecondsPerMinute; }
inline constexpr double um_to_m(double v) { return v * kMetresPerMicrometre; }
inline constexpr double m_to_um(double v) { return v / kMetresPerMicrometre; }

}  // namespace millpbm::units
