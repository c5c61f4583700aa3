// `millpbm study ... --scheduler slurm` (issue 21): the variants that need a run are submitted as ONE
// Slurm job array, one task per variant (the array index is the variant's number k), each task
// running exactly the commands of the variant's VariantRun (variant_run.h: millpbm dem, millpbm
// rates, the done stamp). The runner then waits, printing "k of n done, m running, p pending" as
// it changes, and hands the finished folders to the study's collector.
//
// Files under DIR (all kept; the variant folders stay the study's resumable state):
//   DIR/study.sbatch                   the script of the last submission (readable; `sbatch
//                                      DIR/study.sbatch` resubmits it, `--array=K,...` others)
//   DIR/.millpbm-slurm.jobs            "<array job id> <k,k,...>" per submission whose tasks may
//                                      still be queued
//   DIR/variant_<k>/slurm-<job>_<k>.log the task's stdout and stderr
//   DIR/variant_<k>/.millpbm-slurm.status  written by the task: "running <job>_<k> <host>", "done
//                                      <job>_<k>", or three lines "failed <code>", the step, the log
// Where a task is: its done stamp (done), its status file (failed), else `squeue -r -j JOB`
// (pending, running); a task gone from the queue with neither stamp nor failure ended without
// finishing (scancel, time limit, node failure) and counts as failed. No sacct: it needs
// slurmdbd, which a cluster may not run (docs/cluster.md).
//
// Resume: a rerun submits only the variants that are neither done nor still queued by an earlier
// submission (pending or running tasks are waited for, not resubmitted). SIGINT or SIGTERM while
// waiting runs `scancel` on the arrays waited for and exits with 128 + the signal; DIR stays
// resumable (a cancelled task's DEM keeps its checkpoint, and a rerun continues from it).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "app/study/variant_run.h"

namespace millpbm::study {

struct SlurmOptions {
  std::string partition;                 // --partition; empty: the cluster's default
  std::string time;                      // --time per task; empty: the partition's default
  int max_parallel = 0;                  // the array's %N; 0: no limit
  std::vector<std::string> sbatch_args;  // more #SBATCH lines, each as given ("--mem=4G")
  bool wait = true;                      // false: --no-wait, return after submission
  double poll_s = 10.0;                  // seconds between squeue calls while waiting
  int ntasks = 1;                        // Slurm tasks per array task (LIGGGHTS ranks)
  int cpus_per_task = 1;                 // the mills' run.threads
  std::string study_name = "study";      // the job's name: millpbm-<name>
};

// What a wait ended with.
struct SlurmOutcome {
  std::string job_id;                 // the array submitted by this call; empty when none
  bool waited = false;                // false with --no-wait
  std::vector<std::string> failures;  // one line per failed variant, naming its log
  bool all_refused_input = false;     // every failure was an exit code 2 (input refused)
};

// The job script for `variants` (all of the study's, so that a hand-made --array can name any),
// with `#SBATCH --array` listing `array` (variant numbers).
std::string sbatch_script(const std::vector<VariantRun>& variants, const std::vector<int>& array,
                          const std::filesystem::path& out, const SlurmOptions& options, const std::string& source);

// "1-3,5,7-8" (+ "%N" with max_parallel).
std::string array_spec(const std::vector<int>& indices, int max_parallel);

// Submits the variants of `variants` whose `done` is false and that no earlier submission still
// has in the queue, then (unless options.wait is false) waits for all of them. `say` prints.
SlurmOutcome run_on_slurm(const std::vector<VariantRun>& variants, const std::vector<bool>& done,
                          const std::filesystem::path& out, const SlurmOptions& options, const std::string& source,
                          const std::function<void(const std::string&)>& say);

// For --collect: where a variant that is not done stands ("pending in job 12", "running in job 12 on
// node1", "failed: millpbm dem exited with code 2; log ...", "not run yet ...").
std::string slurm_variant_state(const std::filesystem::path& out, const VariantRun& variant);

}  // namespace millpbm::study
