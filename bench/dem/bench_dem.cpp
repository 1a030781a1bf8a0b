// bench_dem: the engine side of the standard benchmark scene (shared/notes/bench-scene.md,
// bench/support/standard_scene.hpp), standalone (no CLI11, no io): used by bench/peers/run_peers.sh so
// that the peer comparison does not depend on the rest of the application.
//
//   bench_dem [--threads N] [--steps S] [--rotor] [--json]
//   bench_dem --write-lammps-data FILE     the initial packing for LAMMPS/LIGGGHTS, then exit
//   bench_dem --write-rotor-stl FILE       the rotor as an STL mesh (LIGGGHTS), then exit
//
// Only the stepping loop is timed. --json prints one object: particles, steps, threads, wall_s,
// particle_steps_per_s, peak_rss_kb, top_z_mm, mean_z_mm, contacts_pp, contacts_pw,
// max_overlap_ratio, rebuilds, dt_s, dt_crit_s (+ rotor_torque_Nm with --rotor).
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>

#include "bench/support/standard_scene.hpp"

using namespace thixodem::dem;
using namespace thixodem::bench;

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: bench_dem [--threads N] [--steps S] [--rotor] [--json]\n"
               "       bench_dem --write-lammps-data FILE | --write-rotor-stl FILE\n");
  return 2;
}

bool write_lammps_data(const StandardScene& s, const char* path) {
  FILE* f = std::fopen(path, "w");
  if (!f) return false;
  const auto spheres = random_loose_packing(standard_packing(s));
  const double R = s.beaker_radius_m + 0.01;
  std::fprintf(f, "thixodem standard settle scene (bench/support/standard_scene.hpp), SI units\n\n");
  std::fprintf(f, "%zu atoms\n1 atom types\n\n", spheres.size());
  std::fprintf(f, "%.6f %.6f xlo xhi\n%.6f %.6f ylo yhi\n%.6f %.6f zlo zhi\n\n", -R, R, -R, R, -0.01,
               s.beaker_height_m + 0.01);
  std::fprintf(f, "Atoms # sphere\n\n");
  for (std::size_t k = 0; k < spheres.size(); ++k)  // id type diameter density x y z
    std::fprintf(f, "%zu 1 %.17g %.17g %.17g %.17g %.17g\n", k + 1, 2.0 * spheres[k].radius,
                 s.density_kg_m3, spheres[k].x.x(), spheres[k].x.y(), spheres[k].x.z());
  return std::fclose(f) == 0;
}

// Closed cylinder r = rotor_radius, z = rotor_z_min..rotor_z_max, 64 sides, outward normals.
bool write_rotor_stl(const StandardScene& s, const char* path) {
  FILE* f = std::fopen(path, "w");
  if (!f) return false;
  const int n = 64;
  const double R = s.rotor_radius_m, z0 = s.rotor_z_min_m, z1 = s.rotor_z_max_m;
  auto tri = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 nn = (b - a).cross(c - a).normalized();
    std::fprintf(f, " facet normal %g %g %g\n  outer loop\n", nn.x(), nn.y(), nn.z());
    for (const Vec3* v : {&a, &b, &c}) std::fprintf(f, "   vertex %.9g %.9g %.9g\n", v->x(), v->y(), v->z());
    std::fprintf(f, "  endloop\n endfacet\n");
  };
  std::fprintf(f, "solid rotor\n");
  for (int k = 0; k < n; ++k) {
    const double a0 = 2.0 * std::numbers::pi * k / n, a1 = 2.0 * std::numbers::pi * (k + 1) / n;
    const Vec3 p0(R * std::cos(a0), R * std::sin(a0), 0.0), p1(R * std::cos(a1), R * std::sin(a1), 0.0);
    const Vec3 b0 = p0 + Vec3(0, 0, z0), b1 = p1 + Vec3(0, 0, z0), t0 = p0 + Vec3(0, 0, z1), t1 = p1 + Vec3(0, 0, z1);
    tri(b0, b1, t1);
    tri(b0, t1, t0);
    tri(Vec3(0, 0, z1), t0, t1);
    tri(Vec3(0, 0, z0), b1, b0);
  }
  std::fprintf(f, "endsolid rotor\n");
  return std::fclose(f) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 1;
  long long steps = -1;
  bool json = false;
  StandardScene s;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto next = [&]() -> const char* { return a + 1 < argc ? argv[++a] : nullptr; };
    if (arg == "--threads") {
      const char* v = next();
      if (!v) return usage();
      threads = std::atoi(v);
    } else if (arg == "--steps") {
      const char* v = next();
      if (!v) return usage();
      steps = std::atoll(v);
    } else if (arg == "--rotor") {
      s.rotor = true;
    } else if (arg == "--json") {
      json = true;
    } else if (arg == "--write-lammps-data") {
      const char* v = next();
      if (!v) return usage();
      return write_lammps_data(s, v) ? 0 : 1;
    } else if (arg == "--write-rotor-stl") {
      const char* v = next();
      if (!v) return usage();
      return write_rotor_stl(s, v) ? 0 : 1;
    } else {
      return usage();
    }
  }
  if (steps < 0) steps = static_cast<long long>(s.steps);
  World w(standard_config(s, threads), s.contact, s.contact);
  populate_standard_world(w, s);
  w.initialize();
  const auto t0 = std::chrono::steady_clock::now();
  double torque_at_1s = std::nan("");
  if (s.rotor && steps >= 10000) {  // the peers' cross-check: the rotor torque at t = 1 s
    w.advance(10000);
    torque_at_1s = w.wall_state(2).torque.z();
    w.advance(static_cast<std::uint64_t>(steps - 10000));
  } else {
    w.advance(static_cast<std::uint64_t>(steps));
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  double top = 0.0, mz = 0.0, mass = 0.0;
  const Particles& P = w.particles();
  for (std::size_t i = 0; i < P.size(); ++i) {
    top = std::max(top, P.x[i].z());
    mz += P.mass[i] * P.x[i].z();
    mass += P.mass[i];
  }
  const ContactStats cs = w.contact_stats();
  const double pps = static_cast<double>(P.size()) * static_cast<double>(steps) / wall_s;
  if (json) {
    std::printf("{\"particles\": %zu, \"steps\": %lld, \"threads\": %d, \"wall_s\": %.6f, "
                "\"particle_steps_per_s\": %.6g, \"peak_rss_kb\": %ld, \"top_z_mm\": %.4f, "
                "\"mean_z_mm\": %.4f, \"contacts_pp\": %llu, \"contacts_pw\": %llu, "
                "\"max_overlap_ratio\": %.5f, \"rebuilds\": %llu, \"dt_s\": %g, \"dt_crit_s\": %.6g",
                P.size(), steps, w.threads(), wall_s, pps, ru.ru_maxrss, 1e3 * top, 1e3 * mz / mass,
                static_cast<unsigned long long>(cs.particle_particle),
                static_cast<unsigned long long>(cs.particle_wall), cs.max_overlap_ratio,
                static_cast<unsigned long long>(w.rebuild_count()), w.dt_s(), w.time_step().dt_crit_s);
    if (s.rotor) std::printf(", \"rotor_torque_Nm\": %.6g, \"rotor_torque_at_1s_Nm\": %.6g",
                             w.wall_state(2).torque.z(), torque_at_1s);
    std::printf("}\n");
  } else {
    std::printf("%zu particles, %lld steps, %d threads: %.3f s, %.3e particle-steps/s, peak RSS %ld kB\n",
                P.size(), steps, w.threads(), wall_s, pps, ru.ru_maxrss);
    std::printf("top particle centre z = %.3f mm, centre of mass z = %.3f mm, %llu + %llu contacts, "
                "max overlap %.4f r, %llu list builds\n",
                1e3 * top, 1e3 * mz / mass, static_cast<unsigned long long>(cs.particle_particle),
                static_cast<unsigned long long>(cs.particle_wall), cs.max_overlap_ratio,
                static_cast<unsigned long long>(w.rebuild_count()));
    if (s.rotor) std::printf("rotor torque T_z = %.4e N m (at t = 1 s: %.4e N m)\n", w.wall_state(2).torque.z(), torque_at_1s);
  }
  return 0;
}
