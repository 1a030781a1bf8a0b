#include "driver/coupled_sample.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "coupling/dem_targets.hpp"
#include "coupling/topology_planner.hpp"

namespace thixodem::driver {
namespace {

struct Totals {
  std::size_t count = 0;
  double mass = 0.0;
  dem::Vec3 momentum = dem::Vec3::Zero();
  double momentum_scale = 0.0;  // Σ m|v|: the size rounding is measured against
};

Totals totals(const dem::World& w) {
  const auto& p = w.particles();
  Totals t;
  t.count = p.size();
  for (std::size_t i = 0; i < p.size(); ++i) {
    t.mass += p.mass[i];
    t.momentum += p.mass[i] * p.v[i];
    t.momentum_scale += p.mass[i] * p.v[i].norm();
  }
  return t;
}

std::vector<dem::Vec3> momenta_by_id(const dem::World& w) {
  const auto& p = w.particles();
  std::vector<dem::Vec3> m(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) m[p.id[i]] = p.mass[i] * p.v[i];
  return m;
}

}  // namespace

CoupledSample::CoupledSample(dem::World& world, dem::BondNetwork& bonds, dem::ClumpSystem& clumps,
                             const kinetics::KineticParameters& params,
                             const CoupledSampleOptions& options,
                             const kinetics::PopulationState& start)
    : world_(world), bonds_(bonds), clumps_(clumps), params_(params), options_(options),
      integrator_(kinetics::derive_rates(params), options.ode) {
  state_.population = start;
  const auto& p = world_.particles();
  const std::size_t n = p.size();
  radius_.resize(n);
  mass_.resize(n);
  x_begin_.resize(n);
  x_end_.resize(n);
  local_shear_.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    radius_[p.id[i]] = p.radius[i];
    mass_[p.id[i]] = p.mass[i];
  }
}

void CoupledSample::begin_macro_step() {
  const auto& p = world_.particles();
  for (std::size_t i = 0; i < p.size(); ++i) x_begin_[p.id[i]] = p.x[i];
  t_dem_begin_ = world_.time_s();
}

void CoupledSample::step_dem(std::uint64_t steps) {
  if (stepper_)
    stepper_(steps);
  else
    world_.advance(steps);
}

void CoupledSample::restore(const CoupledSampleState& s, const std::vector<double>& local_shear_by_id) {
  if (local_shear_by_id.size() != local_shear_.size())
    throw std::invalid_argument("CoupledSample::restore: " + std::to_string(local_shear_by_id.size()) +
                                " local shear rates for " + std::to_string(local_shear_.size()) + " particles");
  state_ = s;
  local_shear_ = local_shear_by_id;
}

void CoupledSample::kinetics_advance(double physical_s, double shear_rate_per_s, MacroRecord& r) {
  if (physical_s > 0.0) {
    const kinetics::PopulationStep s =
        integrator_.advance(state_.population, physical_s, shear_rate_per_s);
    state_.population = s.state;
    r.kinetics_negative_clamps = s.stats.negative_clamps;
  }
  r.physical_s = physical_s;
  r.shear_rate_kinetics_per_s = physical_s > 0.0 ? shear_rate_per_s : 0.0;
}

MacroRecord CoupledSample::end_macro_step(double physical_s, double rate_scale) {
  if (!(rate_scale > 0.0) || !std::isfinite(rate_scale))
    throw std::invalid_argument("CoupledSample::end_macro_step: the rate scale must be finite and > 0");
  MacroRecord r;
  const auto& p = world_.particles();
  for (std::size_t i = 0; i < p.size(); ++i) x_end_[p.id[i]] = p.x[i];
  r.dem_window_s = world_.time_s() - t_dem_begin_;
  if (r.dem_window_s > 0.0) {
    const coupling::StrainRateField f = coupling::strain_rate_from_displacements(
        x_begin_, x_end_, radius_, mass_, r.dem_window_s, options_.strain);
    r.shear_rate_dem_per_s = rate_scale * f.mean_per_s;
    r.shear_rate_p90_per_s = rate_scale * f.p90_per_s;
    r.strain_not_fitted = f.not_fitted;
    for (std::size_t k = 0; k < f.shear_rate_per_s.size(); ++k)
      local_shear_[k] = std::isfinite(f.shear_rate_per_s[k]) ? rate_scale * f.shear_rate_per_s[k] : 0.0;
  }
  kinetics_advance(physical_s, options_.fixed_shear_rate_per_s.value_or(r.shear_rate_dem_per_s), r);
  apply_topology(r);
  return r;
}

MacroRecord CoupledSample::rest(double physical_s) {
  MacroRecord r;
  std::fill(local_shear_.begin(), local_shear_.end(), 0.0);
  kinetics_advance(physical_s, 0.0, r);
  apply_topology(r);
  return r;
}

MacroRecord CoupledSample::advance_kinetics(double physical_s, double shear_rate_per_s) {
  MacroRecord r;
  r.shear_rate_dem_per_s = shear_rate_per_s;
  kinetics_advance(physical_s, options_.fixed_shear_rate_per_s.value_or(shear_rate_per_s), r);
  apply_topology(r);
  return r;
}

MacroRecord CoupledSample::reclassify_now() {
  MacroRecord r;
  apply_topology(r);
  return r;
}

void CoupledSample::apply_topology(MacroRecord& r) {
  const auto& p = world_.particles();
  const std::size_t n = p.size();
  // bonds the DEM broke by stress since the last reclassification (counted once: the plan
  // starts from the classes they left)
  {
    const dem::StressBreaks b = bonds_.take_stress_breaks();
    r.bonds_broken_by_stress = b.bonds;
    r.dispersed_by_stress = b.dispersed_ids.size();
  }

  // the view: particles by persistent id, touching and bonded pairs
  coupling::TopologyView view;
  view.id.resize(n);
  view.clump.resize(n);
  view.local_shear = local_shear_;
  for (std::size_t i = 0; i < n; ++i) {
    view.id[p.id[i]] = p.id[i];
    view.clump[p.id[i]] = p.clump[i];
  }
  // the listed pairs that hold a bond, or whose surfaces are within the bonding gap
  const dem::PairList& l = world_.pair_list();
  const double f = options_.bond_gap_factor;
  for (std::size_t i = 0; i + 1 < l.offset.size(); ++i)
    for (std::uint32_t e = l.offset[i]; e < l.offset[i + 1]; ++e) {
      if (l.state[e] == dem::PairState::same_clump) continue;
      const std::uint32_t j = l.j[e];
      const double gap = (p.x[j] - p.x[i]).norm() - p.radius[i] - p.radius[j];
      const bool near = gap <= f * std::min(p.radius[i], p.radius[j]);
      const bool bonded = l.state[e] == dem::PairState::bonded;
      if (near || bonded) view.pairs.push_back({p.id[i], p.id[j], bonded, near});
    }
  const coupling::DemTargets targets = coupling::dem_targets(params_, state_.population, n);
  const coupling::TopologyPlan plan =
      coupling::plan_topology(view, targets.counts, options_.seed ^ 0x7468697865ULL);

  const Totals before = totals(world_);
  const std::vector<dem::Vec3> p_before = momenta_by_id(world_);
  if (!plan.delete_bonds.empty()) r.bonds_deleted = bonds_.delete_bonds(world_, plan.delete_bonds).deleted;
  for (const auto& ids : plan.merges) clumps_.merge(world_, ids);
  r.clump_merges = plan.merges.size();
  if (!plan.create_bonds.empty()) {
    const dem::BondCreation made = bonds_.create_bonds(world_, plan.create_bonds);
    r.bonds_made = made.created;
    r.bonds_refused = made.refused.size();
  }
  // Eqs 16–17 on every bond; create_bonds and set_bond_stiffness re-check the time step
  bonds_.set_bond_stiffness(world_, targets.bond.k_nt_N_per_m, targets.bond.k_st_N_per_m);
  const Totals after = totals(world_);
  const double tol = 1e-12 * std::max(before.mass, 1e-300);
  if (after.count != before.count || std::abs(after.mass - before.mass) > tol ||
      (after.momentum - before.momentum).norm() > 1e-9 * before.momentum_scale + 1e-300) {
    const std::vector<dem::Vec3> p_after = momenta_by_id(world_);
    std::size_t worst = 0;
    double worst_change = -1.0;
    for (std::size_t k = 0; k < p_after.size() && k < p_before.size(); ++k)
      if ((p_after[k] - p_before[k]).norm() > worst_change) {
        worst_change = (p_after[k] - p_before[k]).norm();
        worst = k;
      }
    std::ostringstream m;
    m << "reclassification at macro step " << state_.macro_steps << " (t = " << state_.population.t_s
      << " s, DEM step " << world_.step_count() << ") did not conserve the sample: particles "
      << before.count << " -> " << after.count << ", mass " << before.mass << " -> " << after.mass
      << " kg, momentum change " << (after.momentum - before.momentum).norm()
      << " kg m/s; largest change at particle id " << worst << " (" << worst_change << " kg m/s)";
    throw ConservationError(m.str());
  }
  ++state_.macro_steps;

  r.target_clumped = targets.counts.clumped;
  r.target_flocculated = targets.counts.flocculated;
  r.target_dispersed = targets.counts.dispersed;
  r.clumped_excess = plan.clumped_excess;
  r.unmet_flocculated = plan.unmet_flocculated;
  r.k_nt_N_per_m = targets.bond.k_nt_N_per_m;
  r.k_st_N_per_m = targets.bond.k_st_N_per_m;
  fill_counts(r);
}

void CoupledSample::fill_counts(MacroRecord& r) const {
  const auto& p = world_.particles();
  r.t_s = state_.population.t_s;
  r.t_dem_s = world_.time_s();
  r.x_h = state_.population.x_h;
  r.x_d = state_.population.x_d;
  r.x_f = state_.population.x_f;
  r.clumped = r.flocculated = r.dispersed = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    (p.class_id[i] == 2 ? r.clumped : p.class_id[i] == 1 ? r.flocculated : r.dispersed)++;
  r.bonds = bonds_.size();
  r.clumps = clumps_.size();
  r.dt_s = world_.dt_s();
  r.dt_ratio = world_.time_step().ratio;
}

}  // namespace thixodem::driver
