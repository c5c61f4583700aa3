// Writes small synthetic spectra.h5 files (dem::write_spectra_h5) into the folder given, as seeds
// for the spectra fuzz target: one with two classes and raw impacts, one with no impacts.
#include <cstdio>
#include <string>

#include "src/spectra/spectra.h"

using millpbm::dem::ClassSpectrum;
using millpbm::dem::kPartnerTypes;
using millpbm::dem::Spectra;

static Spectra make(int classes, int impacts_per_class) {
  Spectra s;
  s.mill_file = "lab_mill.toml";
  s.window_s = 0.5;
  s.dt_s = 1e-5;
  s.steps = 50000;
  s.balls = 4;
  s.bin_edges_J_per_kg = {1e-3, 1e-2, 1e-1, 1.0};
  const std::size_t nb = s.bin_edges_J_per_kg.size() - 1;
  for (int c = 0; c < classes; ++c) {
    ClassSpectrum cs;
    cs.upper_m = 2e-3 / (c + 1);
    cs.lower_m = cs.upper_m / 2;
    cs.representative_m = 0.75 * cs.upper_m;
    cs.particles = 10;
    s.particles += cs.particles;
    s.feed_particles += cs.particles;
    cs.onset_histogram.assign(kPartnerTypes * nb, 0);
    cs.work_histogram.assign(kPartnerTypes * nb, 0);
    for (int k = 0; k < impacts_per_class; ++k) {
      const int t = k % kPartnerTypes;
      cs.impacts[t] += 1;
      cs.onset_J_per_kg.push_back(0.005 * (k + 1));
      cs.contact_work_J_per_kg.push_back(0.004 * (k + 1));
      cs.diameter_m.push_back(cs.representative_m);
      cs.partner_type.push_back(static_cast<std::int8_t>(t));
      cs.complete.push_back(1);
      cs.onset_histogram[t * nb + static_cast<std::size_t>(k) % nb] += 1;
      cs.work_histogram[t * nb + static_cast<std::size_t>(k) % nb] += 1;
    }
    s.classes.push_back(cs);
  }
  s.drum_work_J = 1.0;
  s.dissipated_J = 0.9;
  s.drum_speed_rad_per_s = 8.0;
  return s;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s FOLDER\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  millpbm::dem::write_spectra_h5(make(2, 3), dir + "/two_classes.h5");
  millpbm::dem::write_spectra_h5(make(1, 0), dir + "/no_impacts.h5");
  return 0;
}
