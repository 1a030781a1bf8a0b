// `thixodem bench dem [--threads N] [--pin-threads M] [--balance measured|cost] [--steps S] [--json]
//                    [--scene settle|rotor] [--bonded ...]`
//
// The DEM throughput benchmark (never a ctest test): the standard scene of
// shared/notes/bench-scene.md exactly as bench/support/standard_scene.hpp builds it (5903 spheres,
// radii 1.5-3.0 mm, seed 20240611, 50 mm beaker, k_n 1200 N/m, k_s 200 N/m, friction 0.2,
// C_n 0.28, dt 1e-4 s, skin 1 mm; the rotor variant adds a 10 mm closed cylinder at 10 rpm).
// Only the stepping loop is timed (packing and World::initialize are reported apart). Prints
// particle-steps/s; --json prints ONE object (keys in docs/DEM_IO.md, stable).
//
// --write-lammps-data FILE writes the initial packing as a LAMMPS/LIGGGHTS data file
// (atom_style sphere: id type diameter density x y z, SI) and exits: bench/peers/run_peers.sh
// starts every code from this same packing.
//
// --bonded: settle --settle-steps steps unbonded, bond every touching pair
// (bench::bond_all_touching_pairs, Table 4 series-1 rest stiffness k_n 1000, k_s 400 N/m, l 0.5,
// unbreakable so that the bond count stays fixed while timed), stiffen them to --bond-k-n,
// --bond-k-s if asked (e.g. 4966/1705 N/m, the end of Eqs 16-17), then time --steps steps. The
// bonds raise the critical step's frequency: Δt stays the scene's 1e-4 s while that is at most
// half the bonded critical step, else it is lowered to half of it (dt_s, dt_crit_s in the JSON
// are the stepping values, with the bonds). The bonds are evaluated inside the contact pass
// (docs/BONDS_CLUMPS.md §7.12).
//
// Timing: wall_s / particle_steps_per_s (wall clock of the stepping loop) and cpu_s /
// particle_steps_per_cpu_s (process CPU time of the loop, less sensitive to other processes on
// a shared machine), phase_*_s (World::phase_times over the loop).
#include <CLI/CLI.hpp>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "app/commands.hpp"
#include "app/thread_options.hpp"
#include "bench/support/bonding.hpp"
#include "bench/support/standard_scene.hpp"
#include "dem/thread_affinity.hpp"
#include "dem/world.hpp"
#include "io/atomic_file.hpp"
#include "io/input_error.hpp"
#include "thixodem_version.hpp"
#include "dem/bond_network.hpp"

namespace thixodem::app {
namespace {
namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

struct BenchArgs {
  int threads = 1;
  long long steps = 20000;
  bool json = false;
  std::string scene = "settle";
  std::string lammps_data;
  bool bonded = false;
  long long settle_steps = 5000;
  double bond_k_n = 1000.0;  // N/m
  double bond_k_s = 400.0;   // N/m
  std::string pin_threads = "auto";
  std::string balance = "cost";
  double rolling_friction = 0.0;  // μ_r of every contact (dem/contact_law_rolling.hpp)
};

double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

long peak_rss_kb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;  // kilobytes on Linux
}

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

std::string lammps_data_text(const bench::StandardScene& s) {
  const auto packed = dem::random_loose_packing(bench::standard_packing(s));
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line,
                "LAMMPS data file: thixodem standard DEM scene (seed %llu, %zu spheres, SI units)\n\n",
                static_cast<unsigned long long>(s.seed), packed.size());
  out += line;
  std::snprintf(line, sizeof line, "%zu atoms\n1 atom types\n\n", packed.size());
  out += line;
  const double R = s.beaker_radius_m + 0.005;  // box a little wider than the beaker
  std::snprintf(line, sizeof line, "%.6f %.6f xlo xhi\n%.6f %.6f ylo yhi\n%.6f %.6f zlo zhi\n\n", -R,
                R, -R, R, -0.005, s.beaker_height_m + 0.010);
  out += line;
  out += "Atoms # sphere\n\n";
  for (std::size_t k = 0; k < packed.size(); ++k) {
    const auto& q = packed[k];
    std::snprintf(line, sizeof line, "%zu 1 %.17g %.17g %.17g %.17g %.17g\n", k + 1, 2.0 * q.radius,
                  s.density_kg_m3, q.x.x(), q.x.y(), q.x.z());
    out += line;
  }
  return out;
}

int run_bench(const BenchArgs& a) {
  bench::StandardScene s;
  s.rotor = a.scene == "rotor";
  s.contact.rolling_friction = a.rolling_friction;
  if (!a.lammps_data.empty()) {
    io::write_text_atomically(a.lammps_data, lammps_data_text(s));
    if (!a.json) std::printf("wrote %s (%zu spheres)\n", a.lammps_data.c_str(), s.particles);
    return 0;
  }
  const auto t_setup = clock_type::now();
  dem::WorldConfig config = bench::standard_config(s, a.threads);
  config.balance = dem::parse_range_balance(a.balance);
  dem::World w(config, s.contact, s.contact);
  bench::populate_standard_world(w, s);
  const double inf = std::numeric_limits<double>::infinity();
  std::unique_ptr<dem::BondNetwork> net;
  if (a.bonded) {
    net = std::make_unique<dem::BondNetwork>(dem::BondLaw{1000.0, 400.0, inf, inf, 0.5});
    w.set_bonded_law(net.get());
  }
  w.initialize();  // resolves --threads 0 to the OpenMP default
  const dem::PinningReport pinning =
      dem::pin_openmp_threads(w.threads(), dem::parse_thread_pinning(a.pin_threads));
  const double setup_s = seconds_since(t_setup);
  std::size_t bonds = 0;
  double settle_s = 0.0, bond_dt_ratio = 0.0;
  const double dt_scene_s = w.dt_s();
  if (a.bonded) {
    const auto t0 = clock_type::now();
    w.advance(static_cast<std::uint64_t>(a.settle_steps));
    settle_s = seconds_since(t0);
    // create_bonds and set_bond_stiffness re-check Δt (World::recheck_time_step): a Δt above
    // the bonded critical step would be refused, so lower it first where the target needs it
    bonds = bench::bond_all_touching_pairs(w, *net);
    const double crit = net->critical_time_step_with(w, a.bond_k_n, a.bond_k_s);
    if (w.dt_s() > 0.5 * crit) w.set_time_step(0.5 * crit);
    if (a.bond_k_n != net->law().k_n || a.bond_k_s != net->law().k_s)
      net->set_bond_stiffness(w, a.bond_k_n, a.bond_k_s);
    bond_dt_ratio = net->time_step_ratio(w);
  }
  const dem::PhaseTimes phases0 = w.phase_times();
  const double cpu0 = process_cpu_s();
  const auto steps = static_cast<std::uint64_t>(a.steps);
  const std::uint64_t start = w.step_count();
  // rotor torque at t = 1 s (the peers' figure) and its mean over 0.95..1.05 s: reading it
  // between steps costs nothing measurable
  const auto step_1s = static_cast<std::uint64_t>(std::llround(1.0 / s.dt_s));
  const std::optional<std::size_t> rotor = w.find_wall_set("rotor");
  double torque_1s = std::numeric_limits<double>::quiet_NaN(), torque_sum = 0.0;
  std::uint64_t torque_n = 0;
  const auto t0 = clock_type::now();
  if (rotor) {
    for (std::uint64_t k = 0; k < steps; ++k) {
      w.step();
      const std::uint64_t n = w.step_count();
      const double tz = w.wall_state(*rotor).torque.z();
      if (n == step_1s) torque_1s = tz;
      if (n + step_1s / 20 >= step_1s && n <= step_1s + step_1s / 20) {
        torque_sum += tz;
        ++torque_n;
      }
    }
  } else {
    w.advance(steps);
  }
  const double wall_s = seconds_since(t0);
  const double cpu_s = process_cpu_s() - cpu0;
  const dem::PhaseTimes& phases = w.phase_times();
  const auto n = static_cast<double>(w.particles().size());
  const double pps = n * static_cast<double>(w.step_count() - start) / wall_s;
  const double pps_cpu = n * static_cast<double>(w.step_count() - start) / cpu_s;
  double z_top = -std::numeric_limits<double>::infinity();
  for (const auto& x : w.particles().x) z_top = std::max(z_top, x.z());
  const dem::ContactStats st = w.contact_stats();
  const dem::EnergyReport e = w.energies();

  if (a.json) {
    nlohmann::json j;
    j["particles"] = w.particles().size();
    j["steps"] = steps;
    j["threads"] = w.threads();
    j["rolling_friction"] = a.rolling_friction;
    j["threads_pinned"] = pinning.pinned;
    j["pinning"] = pinning.detail;
    j["balance"] = a.balance;
    j["range_shares"] = w.range_shares();
    j["rebalances"] = w.rebalance_count();
    j["wall_s"] = wall_s;
    j["particle_steps_per_s"] = pps;
    j["cpu_s"] = cpu_s;
    j["particle_steps_per_cpu_s"] = pps_cpu;
    j["phase_integrate_s"] = phases.integrate_s - phases0.integrate_s;
    j["phase_neighbor_s"] = phases.neighbor_s - phases0.neighbor_s;
    j["phase_contact_s"] = phases.contact_s - phases0.contact_s;
    j["phase_extensions_s"] = phases.extensions_s - phases0.extensions_s;
    j["phase_other_s"] = phases.other_s() - phases0.other_s();
    j["peak_rss_kb"] = peak_rss_kb();
    j["top_z_mm"] = z_top * 1e3;
    j["rebuilds"] = w.rebuild_count();
    j["reorders"] = w.reorder_count();
    j["scene"] = a.scene;
    j["bonded"] = a.bonded;
    j["t_end_s"] = w.time_s();
    j["dt_s"] = w.dt_s();
    j["dt_crit_s"] = w.time_step().dt_crit_s;
    j["dt_ratio"] = w.time_step().ratio;
    j["setup_s"] = setup_s;
    j["contacts_particle_particle"] = st.particle_particle;
    j["contacts_particle_wall"] = st.particle_wall;
    j["max_overlap_ratio"] = st.max_overlap_ratio;
    j["E_kinetic_J"] = e.kinetic_translational + e.kinetic_rotational;
    if (rotor) {
      j["rotor_torque_z_Nm"] = w.wall_state(*rotor).torque.z();
      if (torque_n > 0) {
        j["rotor_torque_z_at_1s_Nm"] = torque_1s;
        j["rotor_torque_z_mean_0.95_1.05s_Nm"] = torque_sum / static_cast<double>(torque_n);
      }
    }
    if (a.bonded) {
      j["settle_steps"] = a.settle_steps;
      j["settle_s"] = settle_s;
      j["bonds"] = bonds;
      j["bond_dt_ratio"] = bond_dt_ratio;
      j["bond_k_n_N_per_m"] = net->law().k_n;
      j["bond_k_s_N_per_m"] = net->law().k_s;
      j["dt_scene_s"] = dt_scene_s;
    }
#ifdef THIXODEM_MARCH_NATIVE
    j["build_cpu"] = "native";
#else
    j["build_cpu"] = "generic x86-64";
#endif
    j["version"] = thixodem::version;
    j["git_hash"] = thixodem::git_hash;
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("DEM benchmark, scene %s%s: %zu particles, %d threads, dt = %g s (dt/dt_crit = %.3g)\n",
              a.scene.c_str(), a.bonded ? " (bonded)" : "", w.particles().size(), w.threads(),
              w.dt_s(), w.time_step().ratio);
  std::printf("%s\n", pinning.detail.c_str());
  if (w.threads() > 1) {
    std::printf("thread balance %s: %llu rebalances, shares", a.balance.c_str(),
                static_cast<unsigned long long>(w.rebalance_count()));
    for (const double share : w.range_shares()) std::printf(" %.3f", share);
    std::printf("\n");
  }
  if (a.bonded)
    std::printf("settled %lld steps in %.2f s, then bonded %zu touching pairs (k_n %g, k_s %g N/m; "
                "dt %g s, dt_crit with bonds %g s, ratio %.3g)\n",
                a.settle_steps, settle_s, bonds, net->law().k_n, net->law().k_s, w.dt_s(),
                w.time_step().dt_crit_s, bond_dt_ratio);
  std::printf("set-up (packing + initialize) %.2f s; stepping loop: %llu steps in %.3f s\n", setup_s,
              static_cast<unsigned long long>(steps), wall_s);
  std::printf("particle-steps/s: %.4g (per CPU second of the process: %.4g)\n", pps, pps_cpu);
  std::printf("phases (wall s): integrate %.3f, neighbour lists %.3f, contacts %.3f, extensions %.3f, other %.3f\n",
              phases.integrate_s - phases0.integrate_s, phases.neighbor_s - phases0.neighbor_s,
              phases.contact_s - phases0.contact_s, phases.extensions_s - phases0.extensions_s,
              phases.other_s() - phases0.other_s());
  std::printf("peak RSS %ld kB; %llu list rebuilds, %llu reorders; top particle centre z = %.2f mm\n",
              peak_rss_kb(), static_cast<unsigned long long>(w.rebuild_count()),
              static_cast<unsigned long long>(w.reorder_count()), z_top * 1e3);
  std::printf("contacts: %llu particle-particle, %llu particle-wall; max overlap %.3g of the radius\n",
              static_cast<unsigned long long>(st.particle_particle),
              static_cast<unsigned long long>(st.particle_wall), st.max_overlap_ratio);
  if (rotor && torque_n > 0)
    std::printf("rotor torque about z at t = 1 s: %.3g N m (mean over 0.95-1.05 s %.3g N m)\n",
                torque_1s, torque_sum / static_cast<double>(torque_n));
  return 0;
}

}  // namespace

void add_bench_dem_command(CLI::App& bench, int& exit_code) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = bench.add_subcommand(
      "dem", "DEM throughput on the standard scene (5903 spheres settling in a 50 mm beaker, "
             "dt 1e-4 s): particle-steps/s of the stepping loop");
  cmd->add_option("--threads", args->threads, "OpenMP threads (default 1; 0 = all cores)")
      ->check(CLI::Range(0, 64));
  add_pin_threads_option(*cmd, args->pin_threads);
  add_balance_option(*cmd, args->balance, "default cost");
  cmd->add_option("--steps", args->steps, "time steps to time (default 20000 = 2 s of settling)")
      ->check(CLI::Range(1LL, 100000000LL));
  cmd->add_flag("--json", args->json,
                "print one JSON object: particles, steps, threads, wall_s, particle_steps_per_s, "
                "peak_rss_kb, top_z_mm, rebuilds, ...");
  cmd->add_option("--scene", args->scene,
                  "settle (default) or rotor (adds a 10 mm closed cylinder turning at 10 rpm)")
      ->check(CLI::IsMember({"settle", "rotor"}));
  cmd->add_option("--write-lammps-data", args->lammps_data,
                  "write the initial packing as a LAMMPS/LIGGGHTS data file (atom_style sphere, "
                  "SI: m, kg/m3) to this path and exit (bench/peers/run_peers.sh)");
  cmd->add_flag("--bonded", args->bonded,
                "settle --settle-steps steps, bond every touching pair (Table 4 series-1 bond "
                "stiffness, unbreakable), then time --steps steps");
  cmd->add_option("--settle-steps", args->settle_steps,
                  "with --bonded: unbonded settling steps before bonding (default 5000 = 0.5 s)")
      ->check(CLI::Range(0LL, 100000000LL));
  cmd->add_option("--bond-k-n", args->bond_k_n,
                  "with --bonded: bond normal stiffness k_n in N/m (default 1000, Table 4 series 1 "
                  "at rest; 4966 = end of Eqs 16-17); dt is lowered to half the bonded critical "
                  "step if needed")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--bond-k-s", args->bond_k_s,
                  "with --bonded: bond shear stiffness k_s in N/m (default 400; 1705 = end of Eqs 16-17)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rolling-friction", args->rolling_friction,
                  "rolling resistance mu_r of every contact (default 0, the paper's contact; "
                  "docs/DEM.md 'Rolling resistance')")
      ->check(CLI::Range(0.0, 1.0));
  cmd->callback([args, &exit_code] { exit_code = run_bench(*args); });
}

}  // namespace thixodem::app
