#include "driver/settle.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace thixodem::driver {

double settle_energy_scale(const dem::World& world) {
  const auto& p = world.particles();
  const double g = world.config().gravity.norm();
  double m = 0.0, r = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    m += p.mass[i];
    r += p.radius[i];
  }
  const double r_mean = p.size() > 0 ? r / static_cast<double>(p.size()) : 0.0;
  return m * g * r_mean;
}

SettleResult settle(dem::World& world, const io::SettleSpec& spec, double check_interval_s,
                    const std::function<void(double, double, double)>& progress) {
  const auto wall0 = std::chrono::steady_clock::now();
  SettleResult r;
  r.threshold_J = spec.kinetic_energy_ratio * settle_energy_scale(world);
  const double t0 = world.time_s();
  const std::uint64_t step0 = world.step_count();
  const double dt = world.dt_s();
  const auto chunk = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(check_interval_s / dt)));
  while (true) {
    world.advance(chunk);
    const double t = world.time_s() - t0;
    const dem::EnergyReport e = world.energies();
    r.kinetic_energy_J = e.kinetic_translational + e.kinetic_rotational;
    if (progress) progress(t, r.kinetic_energy_J, r.threshold_J);
    if (t >= spec.min_s && r.kinetic_energy_J < r.threshold_J) {
      r.converged = true;
      break;
    }
    if (t >= spec.max_s) break;
  }
  r.t_s = world.time_s() - t0;
  r.steps = world.step_count() - step0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

}  // namespace thixodem::driver
