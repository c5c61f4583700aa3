// `millpbm study STUDY.toml --out DIR [--jobs N]`: a thin shell over src/study/study_runner.h.
#include <fmt/format.h>

#include <memory>
#include <string>

#include "src/cli/commands.h"
#include "src/study/study_file.h"
#include "src/study/study_runner.h"

namespace millpbm::cli {
namespace {

struct StudyArguments {
  std::string study_file, out_dir;
  int jobs = 1;
};

void run_study_command(const StudyArguments& a) {
  require_file(a.study_file, "a study TOML");
  // Every variant's mill file is built and validated here, before anything is written.
  const study::StudyDefinition definition = study::read_study_file(a.study_file);
  study::StudyRunOptions options;
  options.out_dir = a.out_dir;
  options.jobs = a.jobs;
  // The variants run as `millpbm dem` in child processes: this very executable, by /proc/self/exe
  // rather than its resolved path, so that a rebuild of millpbm during a long study (which
  // replaces the file) still starts the same program.
  options.executable = "/proc/self/exe";
  (void)study::run_study(definition, options);
}

}  // namespace

void register_study_command(CLI::App& app) {
  auto s = std::make_shared<StudyArguments>();
  CLI::App* cmd = app.add_subcommand(
      "study", "A family of DEM runs of one mill from a study file: study.csv (rates, power), report.html");
  cmd->add_option("study", s->study_file,
                  "Study file (TOML): mill, material, [set], [vary], [evolution] (src/study/README.md)")
      ->required();
  cmd->add_option("--out", s->out_dir,
                  "Output folder: variant_<k>/ (mill.toml and its DEM run), study.csv, report.html; a rerun "
                  "reruns only the variants whose outputs are missing or whose mill.toml changed")
      ->type_name("DIR")
      ->required();
  cmd->add_option("--jobs", s->jobs, "DEM runs at the same time (child processes; default 1)")
      ->check(CLI::Range(1, 1024));
  cmd->callback([s] { run_study_command(*s); });
}

}  // namespace millpbm::cli
