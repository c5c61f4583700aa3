// Throughput of the built-in DEM on the lab mill of docs/lab_mill_reference.md: settle, then
// time steady milling with no output, at the configured thread counts. Prints particle-steps/s
// and the engine's memory per particle, in the form bench/RESULTS.md records.
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "dem/mill_config.h"
#include "dem/simulation.h"
#include "dem/timestep.h"

int main(int argc, char** argv) {
  using namespace millpbm::dem;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s MILL.toml [settle_s] [bench_s] [threads]\n", argv[0]);
    return 2;
  }
  MillConfig cfg = load_mill_config(argv[1]);
  const double settle_s = argc > 2 ? std::atof(argv[2]) : cfg.run.settle_s;
  const double bench_s = argc > 3 ? std::atof(argv[3]) : 0.2;
  if (argc > 4) cfg.run.threads = std::atoi(argv[4]);
  const TimeStepLimit lim = time_step_limit(cfg);
  const double dt = choose_time_step_s(cfg, lim);
  Simulation sim(cfg, dt, insert_charge(cfg));
  const auto settle_steps = static_cast<std::uint64_t>(std::llround(settle_s / dt));
  auto t0 = std::chrono::steady_clock::now();
  sim.run(settle_steps);
  auto t1 = std::chrono::steady_clock::now();
  const auto bench_steps = static_cast<std::uint64_t>(std::llround(bench_s / dt));
  sim.run(bench_steps);
  auto t2 = std::chrono::steady_clock::now();
  const double ts = std::chrono::duration<double>(t1 - t0).count();
  const double tb = std::chrono::duration<double>(t2 - t1).count();
  const double n = static_cast<double>(sim.size());
  fmt::print("millpbm-dem: {} particles, {} threads, dt {:.3g} s\n", sim.size(), cfg.run.threads, dt);
  fmt::print("  settle {} steps {:.2f} s -> {:.3e} particle-steps/s\n", settle_steps, ts,
             n * static_cast<double>(settle_steps) / ts);
  fmt::print("  bench  {} steps {:.2f} s -> {:.3e} particle-steps/s\n", bench_steps, tb,
             n * static_cast<double>(bench_steps) / tb);
  fmt::print("  memory {:.0f} bytes/particle, {} contacts, {} rebuilds, max escape {:.2e} m\n",
             static_cast<double>(sim.memory_bytes()) / n, sim.active_contacts(), sim.neighbour_rebuilds(),
             sim.max_escape_m());
  return 0;
}
