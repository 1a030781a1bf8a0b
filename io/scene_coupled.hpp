#pragma once
// The scene of a coupled run (`thixodem run SCENE.toml`; format reference docs/COUPLING.md
// "Scene format"): one lab test of the paper on one sample, kinetics and DEM together.
//
//   top level      test = "viscometer" | "flow-table", name, series (1|2|3, Tables 2–4) and/or [mortar],
//                  units = "si" | "paper-table", shear_model = "refloc" | "eq12",
//                  rest_min = [..] (test times after mixing), seed, threads, thread_balance
//   [mortar]       kinetic overrides, the keys of a kinetics scenario's [mortar] (docs/SCENARIO.md)
//   [sample]       particles, r_min_mm, r_max_mm, density_kg_per_m3, fill_solid_fraction
//   [contact.particle], [contact.wall]   k_n_N_per_m, k_s_N_per_m, C_n, C_s, friction
//   [bonds]        sigma_c_Pa, tau_c_Pa, radius_factor (Table 4: σ_c, τ_c, l), strength_scale
//                  (a calibrated factor on both strengths, default 1); the stiffnesses
//                  follow Eqs 16–17 from [mortar]'s k_n0/k_s0/dk_n/dk_s
//   [beaker]       inner_diameter_mm
//   [rotor]        diameter_mm, thickness_mm, elements, immersion_mm (disc mid-plane below the
//                  settled bed's surface)
//   [protocol]     rpm (the up speeds; the down curve mirrors them), level_duration_s (physical
//                  time per level, for the kinetics), dem_min_rpm, [protocol.steady] test
//                  ("drift" | "sem" | "whole"), min_angle_deg, window_angle_deg, batch_angle_deg,
//                  min_batches, rel_tol, max_window_s
//   [coupling]     macro_step_s (DEM time between two kinetics/topology updates),
//                  strain_neighbour_factor
//   [dem]          dt_safety, density_scale (inertia scaling, weights kept), skin_mm
//   [settle]       max_s, min_s, kinetic_energy_ratio, cache ("on" | "off"), cache_dir
//   [output]       snapshot_every_levels, checkpoint_interval_s (wall-clock seconds)
//   flow table (test = "flow-table"; instead of [beaker], [rotor], [protocol]):
//   [cone]         top_diameter_mm, bottom_diameter_mm, height_mm, lift_speed_mm_per_s,
//                  lift_height_mm
//   [table]        diameter_mm (the table's extent: the DEM's grid box)
//   [drops]        count, height_mm, period_s (off by default: the paper mentions none)
//   [spread]       kinetic_energy_ratio, min_s, max_s, stray_gap_factor
//   [output]       snapshot_every_s (DEM seconds), checkpoint_interval_s
//
// Every value has a default that is documented with its source (a table of the paper, or
// "assumed: why") in docs/COUPLING.md; the bundled scenes under scenes/paper/ spell them out.
// Every problem is an io::InputError naming the file, the line, the key and what was expected.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dem/contact_params.hpp"
#include "dem/world.hpp"
#include "kinetics/parameters.hpp"

namespace thixodem::io {

enum class CoupledTest { viscometer, flow_table };
const char* to_string(CoupledTest t);

// Which reading of the shear term the kinetics use (docs/KINETICS.md): the population ODE in
// which shear-dispersed particles re-flocculate (default), or the paper's Eq 12 reading in
// which they stay dispersed while sheared (Eq 14: N_da = N − N_ha − N_fa).
enum class ShearModel { refloc, eq12 };
const char* to_string(ShearModel m);

struct SampleSpec {
  std::size_t particles = 5903;        // §3.3: 5903 discrete particles in the beaker
  double r_min_m = 1.5e-3, r_max_m = 3.0e-3;  // Table 3 (read as radii, audit convention 5)
  double density_kg_per_m3 = 2897.0;   // §3.2, series 1
  double fill_solid_fraction = 0.30;   // loose random fill before settling (assumed)
};

struct BondSpec {
  double sigma_c_Pa = 550.0;   // Table 4
  double tau_c_Pa = 22.0;      // Table 4
  double radius_factor = 0.5;  // Table 4: l
  // A factor on σ_c and τ_c together, so that a calibration moves the bonds' strength while the
  // scene keeps Table 4's values and their ratio visible (docs/CALIBRATION.md §8).
  double strength_scale = 1.0;
};

struct BeakerSpec {
  double inner_diameter_m = 0.085;  // the B-type standard 500 mL beaker (anchors §5.2)
};

struct RotorSpec {
  double diameter_m = 0.0349;   // RV #3 disc (assumed: anchors §5.2)
  double thickness_m = 0.0016;  // (assumed)
  int elements = 32;            // §3.3: the rotor as 32 wall elements
  double immersion_m = 0.025;   // disc mid-plane below the bed surface (assumed)
};

// The flow table (paper §3.1: the cone 40 / 90 mm inner diameter at top / bottom, 75 mm high).
struct ConeSpec {
  double top_diameter_m = 0.040;     // §3.1
  double bottom_diameter_m = 0.090;  // §3.1
  double height_m = 0.075;           // §3.1
  double lift_speed_m_per_s = 0.05;  // assumed: the paper gives none (a lift of 1.5 s)
  double lift_height_m = 0.0;        // 0: the cone and its filling collar clear the deposit
};

struct FlowTableSpec {
  double diameter_m = 0.40;  // assumed: the paper gives none; larger than its 265 mm spread
};

// Table drops (EN 1015-3: 15 drops of 10 mm in about 15 s; ASTM C1437: 25 of 12.7 mm in 15 s).
// The paper mentions none: off by default.
struct DropSpec {
  int count = 0;
  double height_m = 0.010;
  double period_s = 1.0;
};

// When the spread has come to rest and how it is measured (driver/flowtable_analysis.hpp).
struct SpreadSpec {
  double kinetic_energy_ratio = 1e-4;  // at rest: E_kin < ratio × Σ m g r̄ (as the settling)
  double min_s = 0.2;                  // DEM time after the lift (and drops) before the test may end
  double max_s = 4.0;                  // safeguard: DEM time after the lift; then came_to_rest = false
  double stray_gap_factor = 1.0;       // strays: not linked to the deposit by gaps ≤ factor × mean diameter
  // Also at rest when neither diameter has moved by more than steady_mm for steady_s of DEM time
  // (driver/flowtable_analysis.hpp SpreadStillness); steady_s = 0: the energy criterion alone.
  double steady_s = 0.5;
  double steady_mm = 0.5;
};

struct SteadySpec {
  std::string test = "drift";     // "drift" (window halves), "sem" (batch means' standard error),
                                  // "whole" (sem's statistics over the level's whole rotation)
  double min_angle_rad = 0.0;
  double window_angle_rad = 0.0;
  double batch_angle_rad = 0.0;
  int min_batches = 10;
  double rel_tol = 0.05;
  double max_window_s = 0.0;
};

struct ProtocolSpec {
  std::vector<double> up_rpm{0.5, 1.0, 2.5, 5.0, 10.0};  // §3.3
  double level_duration_s = 30.0;  // physical time per level (assumed: the paper records
                                   // "the rotating time when the pointer was stable")
  // The slowest speed the DEM turns the rotor at (0: every level at its own): a slower level is
  // sheared at this speed to the same rotor angle, its strain rates scaled back to the level's
  // speed for the kinetics, which advance by the physical time of that strain (docs/COUPLING.md §4).
  double dem_min_rpm = 0.0;
  SteadySpec steady;
};

struct CouplingSpec {
  double macro_step_s = 0.05;          // DEM time per macro step
  double strain_neighbour_factor = 1.5;
};

struct DemSpec {
  double dt_safety = 0.2;
  double density_scale = 1.0;  // particle density × S, gravity / S: weights kept, inertia × S
  double skin_m = 0.0;
};

struct SettleSpec {
  double min_s = 0.2, max_s = 3.0;     // DEM time of the settling
  double kinetic_energy_ratio = 1e-4;  // settled: E_kin < ratio × Σ m g r_mean
  bool cache = true;
  std::string cache_dir;               // "" = $THIXODEM_CACHE_DIR, $XDG_CACHE_HOME/thixodem, ~/.cache/thixodem
  // The numerical shortcuts of the settling when they differ from the test's ([settle.contact.wall],
  // [settle] dt_safety; unset = the test's own). They let a convergence study change the test's
  // wall stiffness or time step on one settled packing: the cache key holds these, not the test's.
  std::optional<dem::ContactParams> wall_contact;
  std::optional<double> dt_safety;
};

struct CoupledOutputSpec {
  double checkpoint_interval_s = 60.0;  // wall-clock seconds between checkpoints (0: only at stops)
  int snapshot_every_levels = 1;        // a particle snapshot after every this many levels
  double snapshot_every_s = 0.25;       // flow table: a snapshot every this much DEM time
};

struct CoupledScene {
  std::string source_name;  // as messages name the file
  std::string text;         // the full scene text (provenance)
  std::string name;
  CoupledTest test = CoupledTest::viscometer;
  std::optional<int> series;
  kinetics::KineticParameters kinetics;  // units included
  ShearModel shear_model = ShearModel::refloc;
  std::vector<double> rest_min;          // test times after mixing, strictly increasing, ≥ 0
  std::uint64_t seed = 1;
  int threads = 0;
  dem::RangeBalance balance = dem::RangeBalance::cost;

  SampleSpec sample;
  dem::ContactParams particle_contact, wall_contact;
  BondSpec bonds;
  BeakerSpec beaker;        // viscometer
  RotorSpec rotor;
  ProtocolSpec protocol;
  ConeSpec cone;            // flow table
  FlowTableSpec table;
  DropSpec drops;
  SpreadSpec spread;
  CouplingSpec coupling;
  DemSpec dem;
  SettleSpec settle;
  CoupledOutputSpec output;
};

CoupledScene read_coupled_scene(const std::filesystem::path& path);
CoupledScene parse_coupled_scene(const std::string& text, const std::string& source_name);

// Why the test times do not fit the protocol ("" when they do): a viscometer test must end
// before the next one starts (one sample, one history); the flow table fills a fresh cone for
// each test time, so any increasing times fit.
std::string rest_times_problem(const CoupledScene& scene);

// "--rest-min 0,10": strictly increasing times ≥ 0 in minutes; InputError naming the option.
std::vector<double> parse_rest_min_list(const std::string& text);

}  // namespace thixodem::io
