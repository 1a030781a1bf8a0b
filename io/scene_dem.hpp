#pragma once
// The DEM scene format (TOML; docs/DEM_IO.md): what `thixodem dem SCENE.toml` reads and turns
// into a dem::World. Units are in the key names (r_min_mm, density_kg_per_m3, k_n_N_per_m, dt_s,
// rpm, ...); the reader converts to the engine's SI units (mm → m, rpm → rad/s).
//
//   top level        name, dt_s | (automatic: dt_safety × critical), steps | duration_s,
//                    snapshot_interval_s, timeseries_interval_s, threads,
//                    thread_balance = "cost" (default) | "measured", seed,
//                    (see also [output] checkpoint_interval_s)
//                    gravity_m_per_s2, skin_mm, overlap_tolerance, reorder_interval_steps,
//                    domain_min_mm / domain_max_mm
//   [output]         checkpoint_interval_s (simulated time between checkpoints, s)
//   [particles]      a seeded random loose packing (dem/packing.hpp) in a region:
//                    region = "annulus" | "cylinder" | "box", count, r_min_mm, r_max_mm,
//                    density_kg_per_m3, ...
//   [[sphere]]       explicit spheres (x_mm, r_mm, density_kg_per_m3, v_m_per_s, omega_rad_per_s)
//   [contact.particle], [contact.wall]
//                    k_n_N_per_m, k_s_N_per_m, C_n, C_s (fractions of critical damping), friction
//   [[walls]]        kind = "plane" | "cylinder" | "cone" | "rotor", each with its geometry,
//                    an optional motion (rpm or speed_schedule; velocity_mm_per_s or, for a cone,
//                    lift_speed_mm_per_s) and an optional [walls.contact] override.
//
// Every problem is an io::InputError naming the file, the line, the key and what was expected:
// values out of range and unknown keys when reading (TableReader); and, when the world is built,
// the engine's dem::SetupError (initial overlaps, particles outside their walls, a dt above the
// critical one, a packing that does not fit) mapped back to the key or entry that caused it
// (build_dem_world). The command line maps InputError to exit status 2.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dem/contact_params.hpp"
#include "dem/errors.hpp"
#include "dem/packing.hpp"
#include "dem/walls.hpp"
#include "dem/world.hpp"
#include "io/input_error.hpp"

namespace thixodem::io {

class TomlDocument;

// An explicit sphere ([[sphere]] entry), SI.
struct DemSceneSphere {
  dem::Vec3 x = dem::Vec3::Zero();
  double radius = 0.0;
  double density = 0.0;
  dem::Vec3 v = dem::Vec3::Zero();
  dem::Vec3 omega = dem::Vec3::Zero();
  long line = 0;  // of its [[sphere]] header
};

// Where things are in the file, so that an engine error can name the key that caused it.
struct DemSceneLocation {
  std::string key;  // "dt_s", "particles", "walls[2]"
  long line = 0;
};

struct DemScene {
  std::string source_name;  // as messages name the file
  std::string text;         // the full scene text (stored as a provenance attribute)
  std::string name;         // `name` key (default: the file stem)

  dem::WorldConfig config;  // gravity, dt, skin, tolerance, threads (scene value)
  dem::ContactParams particle_contact;
  dem::ContactParams wall_contact;

  std::optional<dem::PackingSpec> packing;  // [particles]
  double packing_density = 0.0;             // kg/m³
  dem::Vec3 packing_velocity = dem::Vec3::Zero();
  std::vector<DemSceneSphere> spheres;      // [[sphere]], after the packed ones (ids follow)
  std::vector<dem::WallSet> walls;          // [[walls]], in file order

  // Run length: exactly one of them (steps_for() turns a duration into steps once dt is known).
  std::optional<std::uint64_t> steps;
  std::optional<double> duration_s;
  std::optional<double> snapshot_interval_s;    // default: 10 snapshots over the run
  std::optional<double> timeseries_interval_s;  // default: snapshot interval / 10
  std::optional<double> checkpoint_interval_s;  // [output]; default: run / 20 (every 5 %)

  // locations for error mapping
  DemSceneLocation dt_loc{"dt_s", 1};
  DemSceneLocation particles_loc{"particles", 1};
  DemSceneLocation contact_particle_loc{"contact.particle", 1};
  DemSceneLocation contact_wall_loc{"contact.wall", 1};
  std::vector<DemSceneLocation> wall_locs;  // one per wall set
};

// Reads and checks a scene file (syntax, types, ranges, unknown keys). Throws InputError.
DemScene read_dem_scene(const std::filesystem::path& path);
DemScene read_dem_scene(const TomlDocument& document);
// Convenience for tests: a scene from text, named `source_name` in messages.
DemScene parse_dem_scene(const std::string& text, const std::string& source_name);

// Packs the [particles] region, adds the spheres and the walls to `world` (not initialised).
// A packing that cannot be placed → InputError at [particles].
void populate_dem_world(dem::World& world, const DemScene& scene);

// A world built from the scene and initialised (validation, Δt choice, lists). `threads`
// overrides the scene's `threads` when given. Every dem::SetupError is rethrown as InputError
// at the key or entry that caused it (see setup_error_to_input_error).
std::unique_ptr<dem::World> build_dem_world(const DemScene& scene,
                                            std::optional<int> threads = std::nullopt);

// The InputError for an engine SetupError raised while building `scene`'s world: the message
// of the engine, placed at the scene entry it names (a particle id → its [[sphere]] entry or
// [particles]; a wall name → its [[walls]] entry; the time step → dt_s; ...).
InputError setup_error_to_input_error(const DemScene& scene, const dem::SetupError& e);

// The numerical domain of a DEM run (docs/DEM_IO.md, "Numerical domain"): what the scene's keys
// may ask for once the time step is known. Outside it: InputError at the key, with the limit.
namespace dem_domain {
inline constexpr double max_particles = 2e6;       // [particles] count (about 1 kB each in memory)
inline constexpr double max_rotor_elements = 4096; // a rotor's facets
inline constexpr double max_steps = 1e12;          // steps of a run (as --steps)
inline constexpr double max_snapshots = 1e5;       // snapshots of a run
inline constexpr double max_timeseries_rows = 1e7; // rows of the time series (held in memory: ~8 B per column)
inline constexpr double max_checkpoints = 1e5;     // periodic checkpoints of a run
// A particle moves at most its radius and turns at most one radian per time step at the start:
// beyond, contacts are stepped over and the energies overflow (a sphere at 1e300 rad/s).
inline constexpr double max_step_travel_radii = 1.0;
inline constexpr double max_step_turn_rad = 1.0;
}  // namespace dem_domain

// Checks the scene's run against dem_domain for the world's time step (called by build_dem_world
// for the scene's own steps and initial speeds): InputError at duration_s / steps, [[sphere]] v /
// omega, [particles] velocity.
void check_dem_run_domain(const DemScene& scene, const dem::World& world);
// The output side for a run of `steps` steps at dt (the command line may change the steps):
// snapshots, time-series rows and checkpoints within dem_domain. InputError at the interval key.
void check_dem_output_domain(const DemScene& scene, double dt_s, std::uint64_t steps,
                             std::uint64_t checkpoint_every);

// Steps of the run for the time step dt (duration_s rounded to the nearest step, at least 1;
// check_dem_run_domain keeps it at most dem_domain::max_steps).
std::uint64_t steps_for(const DemScene& scene, double dt_s);
// Steps between snapshots / time-series rows for the time step dt (at least 1).
std::uint64_t snapshot_every_steps(const DemScene& scene, double dt_s);
std::uint64_t timeseries_every_steps(const DemScene& scene, double dt_s);
// Steps between checkpoints (io/dem_checkpoint.hpp) for the time step dt: `interval_s` (the
// command line's) when given, else the scene's [output] checkpoint_interval_s, else every 5 % of
// the scene's run (at least 1). An interval of 0 gives 0: no periodic checkpoint (only the last).
std::uint64_t checkpoint_every_steps(const DemScene& scene, double dt_s,
                                     std::optional<double> interval_s = std::nullopt);

}  // namespace thixodem::io
