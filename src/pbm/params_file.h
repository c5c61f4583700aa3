// params.csv of `millpbm fit` read back as parameter values for a case (`millpbm predict
// --params`): the header name,value,std_error,ci95_low,ci95_high,unit, one parameter a row.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace millpbm {

// The header of params.csv, exactly (users' scripts read it). One row a parameter of the model,
// named and in the unit src/pbm/parameters.h declares.
inline constexpr std::string_view kParamsCsvHeader = "name,value,std_error,ci95_low,ci95_high,unit";

// The (name, value) pairs of a params.csv; the other columns are not used. Throws InputError
// naming the file and the line.
std::vector<std::pair<std::string, double>> read_params_csv(const std::string& path);
// The same from text in memory; `path` is used in messages only.
std::vector<std::pair<std::string, double>> parse_params_csv(const std::string& text, const std::string& path);

}  // namespace millpbm
