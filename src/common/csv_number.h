// Numbers in the CSV files a person reads (docs/science.md, "Units in files"): the shortest text
// that reads back exactly (std::to_chars), so that two commands writing the same double write the
// same characters, and a value the user typed in a file unit comes back as typed.
#pragma once

#include <string>

namespace millpbm {

// The shortest decimal text that std::strtod reads back as `v` ("2000", "0.1", "1e-07"); "nan",
// "inf" and "-inf" for the non-finite.
std::string csv_number(double v);

// `si` shown in a file unit: the shortest decimal d such that the file reader's conversion gives
// back `si` exactly (d * si_per_unit when `multiply`, d / unit_per_si otherwise, as
// src/common/units.h converts). So a 2000 µm edge, read as 2000 * 1e-6 m, prints as "2000", not as
// the shortest text of 0.002 / 1e-6 (which may be 1999.9999999999998).
std::string csv_number_um(double metres);            // µm; the reader multiplies by 1e-6
std::string csv_number_min(double seconds);          // minutes; the reader multiplies by 60
std::string csv_number_per_min(double per_second);   // 1/min; the reader divides by 60

}  // namespace millpbm
