#include "src/pbm/psd_output.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "src/common/csv_number.h"
#include "src/common/hdf5_file.h"
#include "src/common/input_error.h"
#include "src/pbm/size_statistics.h"

namespace millpbm {

void write_prediction(const std::filesystem::path& out_dir, const GrindingCase& grinding_case, const Trajectory& trajectory,
                      const SolverOptions& options, const std::string& params_file, const std::string& params_sha256) {
  const SizeGrid& grid = grinding_case.model->grid();
  const std::size_t n = grid.size();

  // Lab units (docs/science.md, "Units in files"): minutes and µm, each number the shortest text that
  // the case reader's conversion turns back into the same double (src/common/csv_number.h).
  auto write_csv = [&](const std::string& name, const SizeGrid& g, const std::vector<std::vector<double>>& mass) {
    {
      const std::filesystem::path path = out_dir / name;
      std::FILE* f = std::fopen(path.c_str(), "wb");
      if (!f) throw InputError(out_dir.string() + ": cannot write into the output folder");
      fmt::print(f, "time_min,class,upper_um,lower_um,mass_fraction\n");
      // Each edge's text once: every time repeats them, and class i's lower edge is class i + 1's
      // upper (src/common/size_grid.h), the pan's lower edge 0.
      std::vector<std::string> edge_um(g.size() + 1);
      for (std::size_t i = 0; i < g.size(); ++i) edge_um[i] = csv_number_um(g.upper_m(i));
      edge_um[g.size()] = csv_number_um(g.lower_m(g.size() - 1));
      fmt::memory_buffer row;
      for (std::size_t t = 0; t < trajectory.times_s.size(); ++t) {
        const std::string time_min = csv_number_min(trajectory.times_s[t]);
        for (std::size_t i = 0; i < g.size(); ++i) {
          row.clear();
          fmt::format_to(std::back_inserter(row), "{},{},{},{},{}\n", time_min, i + 1, edge_um[i], edge_um[i + 1],
                         csv_number(mass[t][i]));
          std::fwrite(row.data(), 1, row.size(), f);
        }
      }
      if (std::fclose(f) != 0) throw InputError(out_dir.string() + "/" + name + ": write failed (disk full?)");
    }
  };
  try {
    write_csv("psd.csv", grid, trajectory.mass_fraction);
    {
      // x10, x50, x80 per output time on the model grid (src/pbm/size_statistics.h).
      std::vector<double> upper(n);
      for (std::size_t i = 0; i < n; ++i) upper[i] = grid.upper_m(i);
      const std::filesystem::path path = out_dir / "psd_stats.csv";
      std::FILE* f = std::fopen(path.c_str(), "wb");
      if (!f) throw InputError(out_dir.string() + ": cannot write into the output folder");
      fmt::print(f, "time_min,x10_um,x50_um,x80_um\n");
      for (std::size_t t = 0; t < trajectory.times_s.size(); ++t) {
        fmt::print(f, "{}", csv_number_min(trajectory.times_s[t]));
        for (double p : kCharacteristicPassing) {
          const double x = size_at_passing_m(upper, trajectory.mass_fraction[t], p);
          fmt::print(f, ",{}", csv_number_um(x));
        }
        fmt::print(f, "\n");
      }
      if (std::fclose(f) != 0) throw InputError(path.string() + ": write failed (disk full?)");
    }
    if (grinding_case.sieve_grid) {
      std::vector<std::vector<double>> sieve_mass;
      for (const auto& m : trajectory.mass_fraction) sieve_mass.push_back(grid.aggregate(m, *grinding_case.sieve_grid));
      write_csv("psd_sieve.csv", *grinding_case.sieve_grid, sieve_mass);
    }

    {
      Hdf5File h5(out_dir / "psd.h5");
      h5.attribute("/", "format", "millpbm prediction 1");
      h5.attribute("/", "case_file", grinding_case.source.string());
      // The case actually run: with --params, the file's text with the replaced values (issue 19).
      h5.attribute("/", "case_text", grinding_case.effective_text.empty() ? grinding_case.source_text
                                                                          : grinding_case.effective_text);
      if (!params_file.empty()) {
        h5.attribute("/", "case_text_as_written", grinding_case.source_text);
        h5.attribute("/", "params_file", params_file);
        h5.attribute("/", "params_file_sha256", params_sha256);
        std::vector<std::string> replaced;
        for (const ParameterReplacement& r : grinding_case.replaced)
          replaced.push_back(r.case_key + ": " + (std::isnan(r.old_value) ? std::string("-") : csv_number(r.old_value)) +
                             " -> " + csv_number(r.new_value));
        if (!replaced.empty()) h5.write_strings("/parameters_replaced", replaced);
      }
      h5.create_group("/grid");
      std::vector<double> upper(n), lower(n), rep(n);
      for (std::size_t i = 0; i < n; ++i) {
        upper[i] = grid.upper_m(i);
        lower[i] = grid.lower_m(i);
        rep[i] = grid.representative_m(i);
      }
      h5.write("/grid/upper_m", upper, "m");
      h5.write("/grid/lower_m", lower, "m");
      h5.write("/grid/representative_m", rep, "m");
      h5.write("/times_s", trajectory.times_s, "s");
      std::vector<double> flat;
      flat.reserve(trajectory.times_s.size() * n);
      for (const auto& row : trajectory.mass_fraction) flat.insert(flat.end(), row.begin(), row.end());
      h5.write("/mass_fraction", flat, "1", trajectory.times_s.size(), n);
      std::vector<double> k(n);
      grinding_case.model->selection().rates_per_s(0.0, k);
      h5.write("/rate_per_s", k, "1/s");
      h5.create_group("/parameters");
      h5.attribute("/parameters", "selection_model", grinding_case.selection_model);
      h5.attribute("/parameters", "breakage_model", grinding_case.breakage_model);
      h5.attribute("/parameters", "kinetics_model", grinding_case.kinetics_model);
      for (const auto& [name, value, unit] : grinding_case.parameters) h5.attribute("/parameters", name, value);
      h5.create_group("/solver");
      const SolverStats& s = trajectory.stats;
      h5.attribute("/solver", "name", s.solver);
      h5.attribute("/solver", "method", s.method);
      h5.attribute("/solver", "relative_tolerance", options.relative_tolerance);
      h5.attribute("/solver", "absolute_tolerance", options.absolute_tolerance);
      h5.attribute("/solver", "steps", static_cast<double>(s.steps));
      h5.attribute("/solver", "rhs_evaluations", static_cast<double>(s.rhs_evaluations));
      h5.attribute("/solver", "solve_seconds", s.solve_seconds);
    }
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const InputError*>(&e)) throw;
    throw InputError(out_dir.string() + ": " + e.what());
  }
}

}  // namespace millpbm
