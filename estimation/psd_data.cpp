#include "estimation/psd_data.h"

#include <fmt/format.h>
#include <hdf5.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include "src/common/input_error.h"
#include "src/common/units.h"

namespace millpbm::estimation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Sums of fractions may be off by rounding and by what sticks to the sieves; 2 % is the tolerance
// the issue sets before a distribution must be rescaled explicitly (--normalize).
constexpr double kSumTolerance = 0.02;
// Class edges written with a few digits must still meet: relative tolerance for "same edge".
constexpr double kEdgeTolerance = 1e-6;

std::string trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return std::string(s.substr(b, e - b));
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(
        trim(std::string_view(line).substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::optional<double> parse_number(const std::string& s) {
  double v = 0.0;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

bool is_missing(const std::string& s) { return s.empty() || s == "nan" || s == "NaN" || s == "NA"; }

struct Location {
  std::string file;
  std::string at(std::size_t line) const { return fmt::format("{}:{}", file, line); }
  std::string at(std::size_t line, std::size_t column, const std::string& name) const {
    return fmt::format("{}:{}:{} (column {})", file, line, column, name);
  }
};

// A column name t_<x>_min (or sd_t_<x>_min) gives x in minutes.
std::optional<double> time_of_column(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() + 4 || name.compare(0, prefix.size(), prefix) != 0 ||
      name.compare(name.size() - 4, 4, "_min") != 0)
    return std::nullopt;
  return parse_number(name.substr(prefix.size(), name.size() - prefix.size() - 4));
}

}  // namespace

std::vector<std::string> psd_quantities() {
  return {"retained_fraction", "retained_percent", "retained_g", "passing_fraction", "passing_percent"};
}

MeasuredPsd parse_psd_text(const std::string& text, const std::filesystem::path& path, const PsdReadOptions& options) {
  const Location loc{path.string()};
  MeasuredPsd out;
  out.source = path;
  std::optional<double> top_size_um;
  std::size_t quantity_line = 0;

  std::vector<std::string> header;
  std::size_t header_line = 0;
  struct Row {
    std::size_t line;
    std::vector<std::string> fields;
  };
  std::vector<Row> rows;

  std::istringstream in(text);
  std::string raw;
  std::size_t line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = trim(raw);
    if (line.empty()) continue;
    if (line[0] == '#') {
      const std::string body = trim(std::string_view(line).substr(1));
      if (!body.empty()) out.comments.push_back(body);
      const std::size_t colon = body.find(':');
      if (colon == std::string::npos) continue;
      const std::string key = trim(std::string_view(body).substr(0, colon));
      std::string value = trim(std::string_view(body).substr(colon + 1));
      // A comment after the value ("retained_fraction   (or ...)") is not part of it.
      if (const std::size_t space = value.find_first_of(" \t"); space != std::string::npos)
        value = value.substr(0, space);
      if (key == "quantity") {
        const auto q = psd_quantities();
        if (std::find(q.begin(), q.end(), value) == q.end())
          throw InputError(
              fmt::format("{}: unknown quantity '{}'; expected one of {}", loc.at(line_no), value, fmt::join(q, ", ")));
        out.quantity = value;
        quantity_line = line_no;
      } else if (key == "top_size_um") {
        top_size_um = parse_number(value);
        if (!top_size_um || *top_size_um <= 0.0)
          throw InputError(fmt::format("{}: top_size_um must be a positive number, got '{}'", loc.at(line_no), value));
      }
      continue;
    }
    if (header.empty()) {
      header = split_fields(line);
      header_line = line_no;
    } else {
      rows.push_back({line_no, split_fields(line)});
    }
  }
  if (out.quantity.empty())
    throw InputError(fmt::format("{}: no '# quantity: ...' header line; expected one of {}", loc.file,
                                 fmt::join(psd_quantities(), ", ")));
  if (header.empty()) throw InputError(fmt::format("{}: no column header line", loc.file));
  (void)quantity_line;

  // Column layout.
  const bool sieve_table = header[0] == "aperture_um";
  const std::size_t first_value_column = sieve_table ? 1 : 2;
  if (!sieve_table && (header[0] != "upper_um" || header.size() < 2 || header[1] != "lower_um"))
    throw InputError(
        fmt::format("{}: the first columns must be 'upper_um,lower_um' (class table) or 'aperture_um' "
                    "(sieve table), got '{}'",
                    loc.at(header_line, 1, header[0]), header[0]));
  if (sieve_table && !top_size_um)
    throw InputError(fmt::format("{}: a sieve table needs a '# top_size_um: ...' header line", loc.file));
  std::vector<std::size_t> value_columns;  // file column of each time
  std::vector<std::optional<std::size_t>> sd_columns;
  std::vector<double> times_min;
  for (std::size_t c = first_value_column; c < header.size(); ++c) {
    if (auto t = time_of_column(header[c], "t_")) {
      if (t && *t < 0.0) throw InputError(fmt::format("{}: negative time", loc.at(header_line, c + 1, header[c])));
      if (!times_min.empty() && *t <= times_min.back())
        throw InputError(fmt::format("{}: times must increase from column to column ({} min after {} min)",
                                     loc.at(header_line, c + 1, header[c]), *t, times_min.back()));
      times_min.push_back(*t);
      value_columns.push_back(c);
      sd_columns.emplace_back();
    }
  }
  for (std::size_t c = first_value_column; c < header.size(); ++c) {
    if (time_of_column(header[c], "t_")) continue;
    const auto t = time_of_column(header[c], "sd_t_");
    if (!t)
      throw InputError(fmt::format("{}: unknown column; expected t_<minutes>_min or sd_t_<minutes>_min",
                                   loc.at(header_line, c + 1, header[c])));
    const auto it = std::find(times_min.begin(), times_min.end(), *t);
    if (it == times_min.end())
      throw InputError(fmt::format("{}: standard deviation for a time with no t_{}_min column",
                                   loc.at(header_line, c + 1, header[c]), header[c].substr(5, header[c].size() - 9)));
    sd_columns[static_cast<std::size_t>(it - times_min.begin())] = c;
  }
  if (times_min.empty()) throw InputError(fmt::format("{}: no t_<minutes>_min columns", loc.at(header_line)));
  if (times_min.front() != 0.0)
    throw InputError(fmt::format("{}: no feed: the first time column must be t_0_min (the PSD at t = 0)",
                                 loc.at(header_line, value_columns.front() + 1, header[value_columns.front()])));
  if (rows.size() < 2) throw InputError(fmt::format("{}: at least two size classes are needed", loc.file));
  const bool any_sd = std::any_of(sd_columns.begin(), sd_columns.end(), [](const auto& c) { return c.has_value(); });

  // Values, edges and their checks.
  const std::size_t n = rows.size(), nt = times_min.size();
  std::vector<std::vector<double>> value(nt, std::vector<double>(n, kNaN));
  std::vector<std::vector<double>> sd(nt, std::vector<double>(n, kNaN));
  std::vector<double> upper_um(n), lower_um(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Row& row = rows[i];
    if (row.fields.size() != header.size())
      throw InputError(
          fmt::format("{}: {} fields, the header has {}", loc.at(row.line), row.fields.size(), header.size()));
    auto number = [&](std::size_t c) {
      const auto v = parse_number(row.fields[c]);
      if (!v)
        throw InputError(fmt::format("{}: not a number: '{}'", loc.at(row.line, c + 1, header[c]), row.fields[c]));
      return *v;
    };
    if (sieve_table) {
      lower_um[i] = number(0);
      upper_um[i] = i == 0 ? *top_size_um : lower_um[i - 1];
      if (lower_um[i] < 0.0) throw InputError(fmt::format("{}: negative aperture", loc.at(row.line, 1, header[0])));
      if (lower_um[i] >= upper_um[i])
        throw InputError(
            fmt::format("{}: apertures must decrease down the table (coarsest first) and stay below the "
                        "top size; {} um follows {} um",
                        loc.at(row.line, 1, header[0]), lower_um[i], upper_um[i]));
    } else {
      upper_um[i] = number(0);
      lower_um[i] = number(1);
      if (lower_um[i] < 0.0) throw InputError(fmt::format("{}: negative size", loc.at(row.line, 2, header[1])));
      if (upper_um[i] <= lower_um[i])
        throw InputError(fmt::format("{}: upper edge {} um is not above the lower edge {} um",
                                     loc.at(row.line, 1, header[0]), upper_um[i], lower_um[i]));
      if (i > 0) {
        const double previous_lower = lower_um[i - 1];
        if (upper_um[i] >= upper_um[i - 1])
          throw InputError(fmt::format("{}: classes are not sorted coarsest first ({} um after {} um)",
                                       loc.at(row.line, 1, header[0]), upper_um[i], upper_um[i - 1]));
        const double tol = kEdgeTolerance * upper_um[i - 1];
        if (upper_um[i] > previous_lower + tol)
          throw InputError(
              fmt::format("{}: class overlaps the one above it (upper edge {} um > lower edge {} um there)",
                          loc.at(row.line, 1, header[0]), upper_um[i], previous_lower));
        if (upper_um[i] < previous_lower - tol)
          throw InputError(
              fmt::format("{}: gap between this class and the one above it ({} um to {} um is not covered)",
                          loc.at(row.line, 1, header[0]), upper_um[i], previous_lower));
        upper_um[i] = previous_lower;
      }
    }
    for (std::size_t t = 0; t < nt; ++t) {
      const std::size_t c = value_columns[t];
      if (is_missing(row.fields[c])) continue;
      const double v = number(c);
      if (v < 0.0) throw InputError(fmt::format("{}: negative amount {}", loc.at(row.line, c + 1, header[c]), v));
      value[t][i] = v;
      if (sd_columns[t]) {
        const std::size_t sc = *sd_columns[t];
        const double s = number(sc);
        if (s <= 0.0)
          throw InputError(fmt::format("{}: a standard deviation must be positive, got {}",
                                       loc.at(row.line, sc + 1, header[sc]), s));
        sd[t][i] = s;
      } else if (any_sd) {
        throw InputError(fmt::format("{}: standard deviations are given for some times but not for t_{}_min",
                                     loc.at(header_line), times_min[t]));
      }
    }
  }
  if (lower_um.back() != 0.0)
    throw InputError(fmt::format("{}: the finest class must be the pan ({} 0), got {} um",
                                 loc.at(rows.back().line, sieve_table ? 1 : 2, header[sieve_table ? 0 : 1]),
                                 sieve_table ? "aperture" : "lower edge", lower_um.back()));

  // No data for a class or a time.
  for (std::size_t i = 0; i < n; ++i) {
    bool any = false;
    for (std::size_t t = 0; t < nt; ++t) any = any || !std::isnan(value[t][i]);
    if (!any)
      throw InputError(fmt::format("{}: class {} ({} to {} um) has no data at any time", loc.at(rows[i].line), i + 1,
                                   lower_um[i], upper_um[i]));
  }
  const bool retained = out.quantity.rfind("retained", 0) == 0;
  const bool fraction_like = out.quantity != "retained_g";
  const double scale = out.quantity.find("percent") != std::string::npos ? 0.01 : 1.0;
  if (!retained && any_sd)
    throw InputError(
        fmt::format("{}: standard deviations are supported for retained quantities only (a cumulative "
                    "passing value's error is not one class's error)",
                    loc.at(header_line)));
  out.mass_fraction.assign(nt, std::vector<double>(n, kNaN));
  if (any_sd) out.std_dev.assign(nt, std::vector<double>(n, kNaN));
  for (std::size_t t = 0; t < nt; ++t) {
    const std::size_t c = value_columns[t];
    std::size_t missing = 0;
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isnan(value[t][i])) {
        ++missing;
      } else {
        sum += value[t][i];
      }
    }
    out.raw_sums.push_back(sum);
    if (missing == n)
      throw InputError(fmt::format("{}: time {} min has no data", loc.at(header_line, c + 1, header[c]), times_min[t]));
    if (missing > 0 && (t == 0 || !retained || !fraction_like))
      throw InputError(fmt::format(
          "{}: {} of {} values missing; only measured times of a retained_fraction or "
          "retained_percent table may leave values empty{}",
          loc.at(header_line, c + 1, header[c]), missing, n, t == 0 ? " (the feed at t = 0 must be complete)" : ""));
    std::vector<double> m(n), s(n, kNaN);
    if (retained) {
      double factor = scale;
      if (!fraction_like) {
        if (sum <= 0.0) throw InputError(fmt::format("{}: no mass retained", loc.at(header_line, c + 1, header[c])));
        factor = 1.0 / sum;
      } else if (missing == 0 && std::abs(sum * scale - 1.0) > kSumTolerance) {
        if (!options.normalize)
          throw InputError(
              fmt::format("{}: values sum to {:.4g} {}, off by more than 2 %; check the data or pass "
                          "--normalize to rescale",
                          loc.at(header_line, c + 1, header[c]), sum, scale == 1.0 ? "" : "%"));
        factor = 1.0 / sum;
      } else if (options.normalize && missing == 0) {
        factor = 1.0 / sum;
      }
      for (std::size_t i = 0; i < n; ++i) {
        m[i] = value[t][i] * factor;
        s[i] = sd[t][i] * factor;
      }
    } else {
      // Cumulative passing is given at each row's lower edge (the aperture of the sieve that retains
      // the class): the pan's row is 0, and the class above the top sieve holds 1 − P_1.
      std::vector<double> passing(n);
      for (std::size_t i = 0; i < n; ++i) passing[i] = value[t][i] * scale;
      if (passing.back() != 0.0)
        throw InputError(fmt::format("{}: the pan's cumulative passing must be 0, got {}",
                                     loc.at(rows.back().line, c + 1, header[c]), value[t].back()));
      if (passing[0] > 1.0 + kSumTolerance && !options.normalize)
        throw InputError(fmt::format("{}: cumulative passing {} exceeds 100 % by more than 2 %",
                                     loc.at(rows[0].line, c + 1, header[c]), value[t][0]));
      const double top = options.normalize || passing[0] > 1.0 ? std::max(passing[0], 1.0) : 1.0;
      for (std::size_t i = 0; i < n; ++i) {
        const double above = i == 0 ? top : passing[i - 1];
        m[i] = (above - passing[i]) / top;
        if (m[i] < 0.0)
          throw InputError(
              fmt::format("{}: cumulative passing rises from {} to {} towards finer sizes (a negative amount)",
                          loc.at(rows[i].line, c + 1, header[c]), value[t][i - 1], value[t][i]));
      }
    }
    out.mass_fraction[t] = m;
    if (any_sd) out.std_dev[t] = s;
  }
  out.upper_edges_m.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.upper_edges_m[i] = units::um_to_m(upper_um[i]);
  for (double t : times_min) out.times_s.push_back(units::minutes_to_s(t));
  return out;
}

namespace {

// Reads a 1-D or 2-D double dataset; empty optional if absent.
std::optional<std::vector<double>> read_dataset(hid_t file, const std::string& name, std::vector<hsize_t>& dims) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) return std::nullopt;
  const hid_t set = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (set < 0) return std::nullopt;
  const hid_t space = H5Dget_space(set);
  const int rank = H5Sget_simple_extent_ndims(space);
  dims.assign(static_cast<std::size_t>(std::max(rank, 0)), 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  std::vector<double> v(count);
  const herr_t status = count > 0 ? H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) : 0;
  H5Sclose(space);
  H5Dclose(set);
  if (status < 0) return std::nullopt;
  return v;
}

// The HDF5 layout is turned into the class-table text with every digit kept, so that it passes the
// same checks; messages then name the dataset and the index instead of a line.
MeasuredPsd read_psd_hdf5(const std::filesystem::path& path, const PsdReadOptions& options) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become InputErrors below, not HDF5 noise
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw InputError(path.string() + ": cannot open the HDF5 file");
  std::vector<hsize_t> dt, de, dm, ds;
  auto times = read_dataset(file, "times_s", dt);
  double time_scale = units::s_to_minutes(1.0);
  if (!times) {
    times = read_dataset(file, "times_min", dt);
    time_scale = 1.0;
  }
  auto edges = read_dataset(file, "upper_edges_m", de);
  if (!edges) edges = read_dataset(file, "grid/upper_m", de);
  const auto mass = read_dataset(file, "mass_fraction", dm);
  const auto sd = read_dataset(file, "std_dev", ds);
  H5Fclose(file);
  const std::string f = path.string();
  if (!times) throw InputError(f + ": no dataset times_s (or times_min)");
  if (!edges) throw InputError(f + ": no dataset upper_edges_m (or grid/upper_m)");
  if (!mass) throw InputError(f + ": no dataset mass_fraction");
  const std::size_t nt = times->size(), n = edges->size();
  if (dm.size() != 2 || dm[0] != nt || dm[1] != n)
    throw InputError(fmt::format("{}: dataset mass_fraction must be {} times x {} classes", f, nt, n));
  if (sd && (ds.size() != 2 || ds[0] != nt || ds[1] != n))
    throw InputError(fmt::format("{}: dataset std_dev must have the shape of mass_fraction ({} x {})", f, nt, n));
  std::string text = "# quantity: retained_fraction\nupper_um,lower_um";
  for (std::size_t t = 0; t < nt; ++t) text += fmt::format(",t_{}_min", (*times)[t] * time_scale);
  if (sd)
    for (std::size_t t = 0; t < nt; ++t) text += fmt::format(",sd_t_{}_min", (*times)[t] * time_scale);
  text += "\n";
  for (std::size_t i = 0; i < n; ++i) {
    text += fmt::format("{},{}", units::m_to_um((*edges)[i]), i + 1 < n ? units::m_to_um((*edges)[i + 1]) : 0.0);
    for (std::size_t t = 0; t < nt; ++t) {
      const double v = (*mass)[t * n + i];
      text += std::isnan(v) ? std::string(",") : fmt::format(",{}", v);
    }
    if (sd)
      for (std::size_t t = 0; t < nt; ++t) text += fmt::format(",{}", (*sd)[t * n + i]);
    text += "\n";
  }
  try {
    MeasuredPsd out = parse_psd_text(text, path, options);
    out.quantity = "mass_fraction (HDF5)";
    return out;
  } catch (const InputError& e) {
    // "file:LINE:COL (column t_X_min)": line L is class L−2, the column names the time.
    std::string msg = e.what();
    const std::string prefix = f + ":";
    if (msg.rfind(prefix, 0) == 0) {
      std::size_t pos = prefix.size(), end = pos;
      while (end < msg.size() && std::isdigit(static_cast<unsigned char>(msg[end]))) ++end;
      if (end > pos) {
        const long line = std::stol(msg.substr(pos, end - pos));
        std::string rest = msg.substr(end);
        if (!rest.empty() && rest[0] == ':') {
          std::size_t colon = rest.find(' ');
          rest = colon == std::string::npos ? rest : rest.substr(colon);
        }
        msg = line >= 3 ? fmt::format("{}: dataset mass_fraction, class {}{}", f, line - 2, rest)
                        : fmt::format("{}: datasets times/upper edges{}", f, rest);
      }
    }
    throw InputError(msg);
  }
}

}  // namespace

MeasuredPsd read_psd_file(const std::filesystem::path& path, const PsdReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open the file");
  char signature[8] = {};
  in.read(signature, 8);
  if (in.gcount() == 8 && std::string(signature, 8) == std::string("\x89HDF\r\n\x1a\n", 8))
    return read_psd_hdf5(path, options);
  in.clear();
  in.seekg(0);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return parse_psd_text(buffer.str(), path, options);
}

}  // namespace millpbm::estimation
