#include "dem/contact_ledger.h"

#include <cmath>

namespace millpbm::dem {

std::int32_t ContactLedger::new_event() {
  if (free_event_ >= 0) {
    const std::int32_t e = free_event_;
    free_event_ = events_[e].next_free;
    events_[e] = ContactEvent{};
    return e;
  }
  events_.push_back(ContactEvent{});
  return static_cast<std::int32_t>(events_.size() - 1);
}

void ContactLedger::finish(std::int32_t e, bool complete, std::uint64_t step, double dt_s,
                           const double* inv_mass_per_kg) {
  ContactEvent& ev = events_[e];
  const double duration = static_cast<double>(step - ev.start_step) * dt_s;
  for (std::int32_t rec : {ev.record_i, ev.record_j}) {
    if (rec < 0) continue;
    Impact& im = impacts_[rec];
    im.contact_work_J_per_kg = ev.work_J * inv_mass_per_kg[im.particle];
    im.dissipated_J = ev.dissipated_J;
    im.duration_s = duration;
    im.peak_normal_force_N = ev.peak_N;
    im.complete = complete ? 1 : 0;
  }
  ev.next_free = free_event_;
  free_event_ = e;
}

void ContactLedger::clear() {
  decisions_.clear();
  impacts_.clear();
  events_.clear();
  free_event_ = -1;
}

void ContactLedger::process(std::vector<PendingContact>& pending, std::uint64_t step, double dt_s,
                            const LedgerParticles& p, ContactHistory& pairs, ContactHistory& walls) {
  const double time_s = static_cast<double>(step) * dt_s;
  // The contact work of an event is final once its loading ends (or the contact ends while still
  // loading, e.g. after a single step); the records then wait for the breakage decision.
  auto work_known = [&](std::int32_t e) {
    ContactEvent& ev = events_[e];
    for (std::int32_t rec : {ev.record_i, ev.record_j})
      if (rec >= 0) {
        impacts_[rec].contact_work_J_per_kg = ev.work_J * p.inv_mass_per_kg[impacts_[rec].particle];
        decisions_.push_back(rec);
      }
  };
  for (const PendingContact& pd : pending) {
    if (pd.is_end == 2) {
      if (decision_ == BreakageDecision::kAtLoadingEnd) work_known(pd.event);
      continue;
    }
    if (pd.is_end) {
      if (decision_ == BreakageDecision::kAtLoadingEnd && events_[pd.event].loading) work_known(pd.event);
      finish(pd.event, true, step, dt_s, p.inv_mass_per_kg);
      continue;
    }
    const std::int32_t e = new_event();
    ContactEvent& ev = events_[e];
    ev.start_step = step;
    ev.delta_prev_m = pd.delta;
    ev.fn_prev_N = pd.fn;
    ev.work_J = 0.5 * pd.fn * pd.delta;  // trapezoid from zero overlap, zero force
    ev.peak_N = pd.fn;
    const bool wall = pd.partner < 0;
    const double approach = std::max(0.0, -pd.vn);
    auto make_record = [&](std::int32_t a, std::int32_t b) {
      Impact im;
      im.time_s = time_s;
      im.particle = a;
      im.partner = b;
      im.partner_type =
          static_cast<std::int8_t>(wall ? PartnerType::kWall : (p.feed[b] ? PartnerType::kFeed : PartnerType::kBall));
      im.size_class = p.size_class[a];
      im.diameter_m = 2.0 * p.radius_m[a];
      im.normal_speed_m_per_s = approach;
      im.tangential_speed_m_per_s = pd.vt;
      const double ma = p.mass_kg[a];
      const double mb = wall ? INFINITY : p.mass_kg[b];
      // A wall is infinitely heavy: m* = m_p.
      const double mstar = wall ? ma : ma * mb / (ma + mb);
      im.reduced_mass_kg = mstar;
      im.onset_J_per_kg = 0.5 * mstar * approach * approach / ma;
      im.onset_pfm_J_per_kg = wall ? im.onset_J_per_kg : 0.5 * mstar * approach * approach / (ma + mb);
      im.onset_musen_J_per_kg = mstar * pd.vrel2 / ma;
      p.accumulated_energy_J_per_kg[a] += im.onset_J_per_kg;
      impacts_.push_back(im);
      const auto rec = static_cast<std::int32_t>(impacts_.size() - 1);
      if (decision_ == BreakageDecision::kAtOnset) decisions_.push_back(rec);
      return rec;
    };
    if (p.feed[pd.i]) ev.record_i = make_record(pd.i, pd.partner);
    if (!wall && p.feed[pd.partner]) ev.record_j = make_record(pd.partner, pd.i);
    (wall ? walls : pairs).event[static_cast<std::size_t>(pd.slot)] = e;
  }
  pending.clear();
}

}  // namespace millpbm::dem
