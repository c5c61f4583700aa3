// DIR/report.html of a study: one self-contained page (inline SVG, no scripts, no external files)
// with k_i against size per variant, each variant's impact-energy spectra, the shares above the
// threshold, the no-threshold error (k without / k with the threshold, both energy measures), the
// drum power and specific energy, the energy-specific rate k^E, and with [evolution] k_i(t) and the
// PSD per step.
#pragma once

#include <string>

#include "app/study/study_file.h"
#include "app/study/study_runner.h"

namespace millpbm::study {

std::string study_report_html(const StudyDefinition& study, const StudySummary& summary);

}  // namespace millpbm::study
