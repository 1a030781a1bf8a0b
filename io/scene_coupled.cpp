#include "io/scene_coupled.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "io/contact_ranges.hpp"
#include "io/input_error.hpp"
#include "io/scenario_kinetics.hpp"
#include "io/scene_dem.hpp"
#include "io/toml_reader.hpp"

namespace thixodem::io {
namespace {

constexpr double mm = 1e-3;
constexpr double deg = std::numbers::pi / 180.0;

// Table 3 per series (particle springs, read as N/m), §3.2 densities, Table 2 Δt test times.
struct SeriesDefaults {
  double k_n, k_s, density;
  std::vector<double> rest_min;
};
SeriesDefaults series_defaults(int series) {
  switch (series) {
    case 1: return {1200.0, 200.0, 2897.0, {0.0, 5.0, 10.0}};
    case 2: return {50.0, 20.0, 2628.0, {0.0, 5.0, 10.0}};
    default: return {35.0, 15.0, 2743.0, {0.0, 10.0, 20.0, 30.0}};
  }
}

dem::ContactParams contact_or(TableReader& t, const dem::ContactParams& d) {
  const NumberRange stiff = NumberRange::positive().described_as("a stiffness > 0 (N/m)");
  const NumberRange damping = damping_fraction();
  dem::ContactParams p;
  p.k_n = t.number_or("k_n_N_per_m", d.k_n, stiff);
  p.k_s = t.number_or("k_s_N_per_m", d.k_s, stiff);
  p.C_n = t.number_or("C_n", d.C_n, damping);
  p.C_s = t.number_or("C_s", d.C_s, damping);
  p.friction = t.number_or("friction", d.friction, NumberRange::non_negative());
  p.rolling_friction = t.number_or("rolling_friction", d.rolling_friction, rolling_friction_range());
  p.rolling_damping = t.number_or("rolling_damping", d.rolling_damping, damping);
  t.finish();
  return p;
}

std::vector<double> checked_rest_list(const std::vector<double>& v, const TableReader& root,
                                      std::string_view key) {
  for (std::size_t k = 1; k < v.size(); ++k)
    if (!(v[k] > v[k - 1]))
      root.fail(key, "expected test times that increase strictly (one sample, one history), got " +
                         std::to_string(v[k - 1]) + " then " + std::to_string(v[k]));
  return v;
}

// [cone], [table], [drops], [spread] of a flow-table scene (defaults: io/scene_coupled.hpp,
// docs/COUPLING.md §8).
void read_flow_table(TableReader& root, CoupledScene& s) {
  const auto len = NumberRange::positive().described_as("a length > 0 (mm)");
  if (auto t = root.optional_table("cone")) {
    s.cone.top_diameter_m = mm * t->number_or("top_diameter_mm", s.cone.top_diameter_m / mm, len);
    s.cone.bottom_diameter_m = mm * t->number_or("bottom_diameter_mm", s.cone.bottom_diameter_m / mm, len);
    s.cone.height_m = mm * t->number_or("height_mm", s.cone.height_m / mm, len);
    s.cone.lift_speed_m_per_s = mm * t->number_or(
        "lift_speed_mm_per_s", s.cone.lift_speed_m_per_s / mm,
        NumberRange::positive().described_as("a lifting speed > 0 (mm/s)"));
    s.cone.lift_height_m = mm * t->number_or(
        "lift_height_mm", 0.0,
        NumberRange::non_negative().described_as("a lift >= 0 (mm; 0 = until the cone clears the deposit)"));
    t->finish();
  }
  if (s.cone.bottom_diameter_m < s.cone.top_diameter_m)
    root.fail("cone", "expected a cone wider at the bottom (bottom_diameter_mm >= top_diameter_mm): the "
                      "deposit leaves through its bottom");
  if (s.cone.top_diameter_m < 4.0 * s.sample.r_max_m)
    root.fail("cone", "the cone's top (" + std::to_string(s.cone.top_diameter_m / mm) +
                          " mm) must be at least two particle diameters wide (" +
                          std::to_string(4.0 * s.sample.r_max_m / mm) + " mm)");
  if (auto t = root.optional_table("table")) {
    s.table.diameter_m = mm * t->number_or("diameter_mm", s.table.diameter_m / mm, len);
    t->finish();
  }
  if (s.table.diameter_m < s.cone.bottom_diameter_m + 4.0 * s.sample.r_max_m)
    root.fail("table", "the table (" + std::to_string(s.table.diameter_m / mm) +
                           " mm) must be wider than the cone's bottom (" +
                           std::to_string(s.cone.bottom_diameter_m / mm) + " mm)");
  if (auto t = root.optional_table("drops")) {
    s.drops.count = static_cast<int>(
        t->integer_or("count", 0, NumberRange::closed(0, 100).described_as("a drop count in [0, 100]")));
    s.drops.height_m = mm * t->number_or("height_mm", s.drops.height_m / mm, len);
    s.drops.period_s = t->number_or("period_s", s.drops.period_s,
                                    NumberRange::positive().described_as("a time between drops > 0 (s)"));
    t->finish();
  }
  if (auto t = root.optional_table("spread")) {
    s.spread.kinetic_energy_ratio = t->number_or(
        "kinetic_energy_ratio", s.spread.kinetic_energy_ratio,
        NumberRange{0.0, false, 1.0, false, "a ratio in (0, 1)"});
    const auto time = NumberRange::positive().described_as("a DEM time > 0 (s)");
    s.spread.min_s = t->number_or("min_s", s.spread.min_s, time);
    s.spread.max_s = t->number_or("max_s", s.spread.max_s, time);
    if (s.spread.max_s < s.spread.min_s) t->fail("max_s", "expected max_s >= min_s");
    s.spread.stray_gap_factor = t->number_or(
        "stray_gap_factor", s.spread.stray_gap_factor,
        NumberRange{0.0, false, 10.0, true, "a gap in (0, 10] mean particle diameters"});
    s.spread.steady_s = t->number_or("steady_s", s.spread.steady_s,
                                     NumberRange::non_negative().described_as("a DEM time >= 0 (s; 0: off)"));
    s.spread.steady_mm = t->number_or("steady_mm", s.spread.steady_mm,
                                      NumberRange::positive().described_as("a length > 0 (mm)"));
    t->finish();
  }
}

}  // namespace

const char* to_string(CoupledTest t) {
  switch (t) {
    case CoupledTest::viscometer: return "viscometer";
    case CoupledTest::flow_table: return "flow-table";
  }
  return "?";
}

const char* to_string(ShearModel m) { return m == ShearModel::refloc ? "refloc" : "eq12"; }

CoupledScene parse_coupled_scene(const std::string& text, const std::string& source_name) {
  const TomlDocument doc = TomlDocument::from_string(text, source_name);
  CoupledScene s;
  s.source_name = doc.source_name();
  s.text = doc.text();
  TableReader root = doc.root();
  const std::string test = root.string("test", {"viscometer", "flow-table"});
  s.test = test == "flow-table" ? CoupledTest::flow_table : CoupledTest::viscometer;
  const bool flow = s.test == CoupledTest::flow_table;
  // the other test's tables would silently mean nothing: refused
  for (const char* k : {"beaker", "rotor", "protocol"})
    if (flow && root.contains(k))
      root.fail(k, std::string("[") + k + "] belongs to a viscometer scene; expected no [" + k +
                       "] in a flow-table scene (its tables: [cone], [table], [drops], [spread])");
  for (const char* k : {"cone", "table", "drops", "spread"})
    if (!flow && root.contains(k))
      root.fail(k, std::string("[") + k + "] belongs to a flow-table scene; expected no [" + k +
                       "] in a viscometer scene (or test = \"flow-table\")");
  s.name = root.string_or("name", std::filesystem::path(s.source_name).stem().string());

  // kinetics: series and/or [mortar], units (the reader of kinetics scenarios)
  s.kinetics = read_kinetic_parameters(root, s.series);
  s.shear_model = root.string_or("shear_model", "refloc", {"refloc", "eq12"}) == "refloc"
                      ? ShearModel::refloc
                      : ShearModel::eq12;
  SeriesDefaults d = series_defaults(s.series.value_or(1));
  if (flow) d.rest_min = {0.0, 10.0};  // Table 1: right after mixing and after 10 min rest
  const std::int64_t default_particles = flow ? 4378 : 5903;  // §3.2 : §3.3
  s.sample.particles = static_cast<std::size_t>(default_particles);
  const bool paper = s.series.has_value();
  const auto minutes = NumberRange::non_negative().described_as("a time >= 0 after mixing (min)");
  if (paper)
    s.rest_min = checked_rest_list(root.optional_numbers("rest_min", minutes).value_or(d.rest_min),
                                   root, "rest_min");
  else
    s.rest_min = checked_rest_list(root.numbers("rest_min", minutes), root, "rest_min");
  s.seed = static_cast<std::uint64_t>(root.integer_or("seed", 1, NumberRange::non_negative()));
  s.threads = static_cast<int>(
      root.integer_or("threads", 0, NumberRange::closed(0, 64).described_as("0 (all cores) to 64")));
  s.balance = dem::parse_range_balance(root.string_or("thread_balance", "cost", {"cost", "measured"}));

  // [sample]
  {
    auto t = root.optional_table("sample");
    if (!paper && !t) root.fail("sample", "missing required table [sample] (no series to take it from)");
    s.sample.density_kg_per_m3 = d.density;
    if (t) {
      const auto count = NumberRange::closed(1, 2e6).described_as("a particle count in [1, 2000000]");
      s.sample.particles = static_cast<std::size_t>(t->integer_or("particles", default_particles, count));
      const auto radius = NumberRange::positive().described_as("a radius > 0 (mm)");
      s.sample.r_min_m = mm * t->number_or("r_min_mm", 1.5, radius);
      s.sample.r_max_m = mm * t->number_or("r_max_mm", 3.0, radius);
      if (s.sample.r_max_m < s.sample.r_min_m)
        t->fail("r_max_mm", "expected r_max_mm >= r_min_mm");
      const auto rho = NumberRange::positive().described_as("a density > 0 (kg/m³)");
      s.sample.density_kg_per_m3 =
          paper ? t->number_or("density_kg_per_m3", d.density, rho) : t->number("density_kg_per_m3", rho);
      s.sample.fill_solid_fraction = t->number_or(
          "fill_solid_fraction", 0.30,
          NumberRange{0.0, false, 0.38, true, "a solid fraction in (0, 0.38] (random sequential addition jams near 0.38)"});
      t->finish();
    }
  }

  // [contact.particle], [contact.wall]
  dem::ContactParams pp{d.k_n, d.k_s, 0.3, 0.1, 0.2};       // Tables 3–4
  dem::ContactParams pw{2e6, 2e6, 0.3, 0.1, 0.4};           // Table 3 wall row
  if (auto c = root.optional_table("contact")) {
    if (auto p = c->optional_table("particle")) pp = contact_or(*p, pp);
    else if (!paper) c->fail("particle", "missing required table [contact.particle] (no series to take it from)");
    if (auto w = c->optional_table("wall")) pw = contact_or(*w, pw);
    c->finish();
  } else if (!paper) {
    root.fail("contact", "missing required table [contact.particle] (no series to take it from)");
  }
  s.particle_contact = pp;
  s.wall_contact = pw;

  if (auto t = root.optional_table("bonds")) {
    const auto strength = NumberRange::positive().described_as("a strength > 0 (Pa)");
    s.bonds.sigma_c_Pa = t->number_or("sigma_c_Pa", s.bonds.sigma_c_Pa, strength);
    s.bonds.tau_c_Pa = t->number_or("tau_c_Pa", s.bonds.tau_c_Pa, strength);
    s.bonds.radius_factor = t->number_or(
        "radius_factor", s.bonds.radius_factor,
        NumberRange{0.0, false, 1.0, true, "a bond-radius coefficient l in (0, 1]"});
    s.bonds.strength_scale = t->number_or(
        "strength_scale", s.bonds.strength_scale,
        NumberRange{0.0, false, 1e6, true, "a factor on sigma_c_Pa and tau_c_Pa in (0, 1e6]"});
    t->finish();
  }
  if (flow)
    read_flow_table(root, s);
  else {
    if (auto t = root.optional_table("beaker")) {
      s.beaker.inner_diameter_m =
          mm * t->number_or("inner_diameter_mm", 85.0, NumberRange::positive().described_as("a diameter > 0 (mm)"));
      t->finish();
    }
    // a viscometer scene says which rotor it has ([rotor] may be empty: the #3 disc's defaults)
    if (!root.contains("rotor"))
      root.fail("rotor", "missing required table [rotor] of a viscometer scene; expected [rotor] "
                         "(empty for the #3 disc: diameter_mm = 34.9, thickness_mm = 1.6, "
                         "elements = 32, immersion_mm = 25)");
    if (auto t = root.optional_table("rotor")) {
      const auto len = NumberRange::positive().described_as("a length > 0 (mm)");
      s.rotor.diameter_m = mm * t->number_or("diameter_mm", 34.9, len);
      s.rotor.thickness_m = mm * t->number_or("thickness_mm", 1.6, len);
      const std::int64_t e = t->integer_or(
          "elements", 32, NumberRange::closed(12, 4096).described_as("a multiple of 4 in [12, 4096] (4 per side of the disc)"));
      if (e % 4 != 0) t->fail("elements", "expected a multiple of 4 (top, bottom and two rim facets per side), got " + std::to_string(e));
      s.rotor.elements = static_cast<int>(e);
      s.rotor.immersion_m = mm * t->number_or("immersion_mm", 25.0, len);
      t->finish();
    }
    if (s.rotor.diameter_m >= s.beaker.inner_diameter_m - 4.0 * s.sample.r_max_m)
      root.fail("rotor", "the rotor (" + std::to_string(s.rotor.diameter_m / mm) +
                             " mm) must leave a gap of at least two particle diameters to the beaker (" +
                             std::to_string(s.beaker.inner_diameter_m / mm) + " mm)");

    // [protocol]
    {
      s.protocol.steady.min_angle_rad = 5.0 * deg;
      s.protocol.steady.window_angle_rad = 10.0 * deg;
      s.protocol.steady.batch_angle_rad = 10.0 * deg;
      s.protocol.steady.rel_tol = 0.05;
      s.protocol.steady.max_window_s = 4.0;
      if (auto t = root.optional_table("protocol")) {
        if (t->has("rpm")) {
          s.protocol.up_rpm = t->numbers("rpm", NumberRange::positive().described_as("a rotor speed > 0 (rpm)"));
          for (std::size_t k = 1; k < s.protocol.up_rpm.size(); ++k)
            if (!(s.protocol.up_rpm[k] > s.protocol.up_rpm[k - 1]))
              t->fail("rpm", "expected the up speeds in strictly increasing order (the down curve mirrors them)");
        }
        s.protocol.level_duration_s = t->number_or(
            "level_duration_s", s.protocol.level_duration_s,
            NumberRange::positive().described_as("a physical time per level > 0 (s)"));
        s.protocol.dem_min_rpm = t->number_or(
            "dem_min_rpm", 0.0, NumberRange::non_negative().described_as("a rotor speed >= 0 (rpm; 0: off)"));
        if (auto st = t->optional_table("steady")) {
          s.protocol.steady.test = st->string_or("test", "drift", {"drift", "sem", "whole"});
          const auto angle = NumberRange::non_negative().described_as("an angle >= 0 (degrees)");
          s.protocol.steady.min_angle_rad = deg * st->number_or("min_angle_deg", 5.0, angle);
          s.protocol.steady.window_angle_rad =
              deg * st->number_or("window_angle_deg", 10.0, NumberRange::positive().described_as("an angle > 0 (degrees)"));
          s.protocol.steady.batch_angle_rad =
              deg * st->number_or("batch_angle_deg", 10.0, NumberRange::positive().described_as("an angle > 0 (degrees)"));
          s.protocol.steady.min_batches = static_cast<int>(st->integer_or(
              "min_batches", 10, NumberRange::closed(2, 100000).described_as("a batch count in [2, 100000]")));
          s.protocol.steady.rel_tol =
              st->number_or("rel_tol", 0.05, NumberRange{0.0, false, 1.0, false, "a relative tolerance in (0, 1)"});
          s.protocol.steady.max_window_s = st->number_or(
              "max_window_s", 4.0, NumberRange::positive().described_as("a DEM time > 0 (s)"));
          st->finish();
        }
        t->finish();
      }
    }
  }
  if (auto t = root.optional_table("coupling")) {
    s.coupling.macro_step_s = t->number_or(
        "macro_step_s", s.coupling.macro_step_s, NumberRange::positive().described_as("a DEM time > 0 (s)"));
    s.coupling.strain_neighbour_factor = t->number_or(
        "strain_neighbour_factor", s.coupling.strain_neighbour_factor,
        NumberRange{0.5, false, 5.0, true, "a factor in (0.5, 5] of r_i + r_j"});
    t->finish();
  }
  if (auto t = root.optional_table("dem")) {
    s.dem.dt_safety = t->number_or("dt_safety", s.dem.dt_safety,
                                   NumberRange{0.0, false, 1.0, true, "a fraction of the critical step in (0, 1]"});
    s.dem.density_scale = t->number_or(
        "density_scale", s.dem.density_scale,
        NumberRange{1.0, true, 1e6, true, "an inertia scale in [1, 1e6] (1 = none)"});
    s.dem.skin_m = mm * t->number_or("skin_mm", 0.0, NumberRange::non_negative());
    t->finish();
  }
  if (auto t = root.optional_table("settle")) {
    const auto time = NumberRange::positive().described_as("a DEM time > 0 (s)");
    s.settle.min_s = t->number_or("min_s", s.settle.min_s, time);
    s.settle.max_s = t->number_or("max_s", s.settle.max_s, time);
    if (s.settle.max_s < s.settle.min_s) t->fail("max_s", "expected max_s >= min_s");
    s.settle.kinetic_energy_ratio = t->number_or(
        "kinetic_energy_ratio", s.settle.kinetic_energy_ratio,
        NumberRange{0.0, false, 1.0, false, "a ratio in (0, 1)"});
    s.settle.cache = t->string_or("cache", "on", {"on", "off"}) == "on";
    s.settle.cache_dir = t->string_or("cache_dir", "");
    s.settle.dt_safety = t->optional_number(
        "dt_safety", NumberRange{0.0, false, 1.0, true, "a fraction of the critical step in (0, 1]"});
    if (auto c = t->optional_table("contact")) {
      if (auto w = c->optional_table("wall")) s.settle.wall_contact = contact_or(*w, s.wall_contact);
      c->finish();
    }
    t->finish();
  }
  if (auto t = root.optional_table("output")) {
    s.output.checkpoint_interval_s = t->number_or(
        "checkpoint_interval_s", s.output.checkpoint_interval_s,
        NumberRange::non_negative().described_as("a wall-clock interval >= 0 (s; 0 = only when stopped)"));
    if (flow && t->contains("snapshot_every_levels"))
      t->fail("snapshot_every_levels", "a viscometer key; expected snapshot_every_s (DEM seconds) in a flow-table scene");
    if (!flow && t->contains("snapshot_every_s"))
      t->fail("snapshot_every_s", "a flow-table key; expected snapshot_every_levels in a viscometer scene");
    if (flow)
      s.output.snapshot_every_s = t->number_or(
          "snapshot_every_s", s.output.snapshot_every_s,
          NumberRange::positive().described_as("a DEM time between snapshots > 0 (s)"));
    else
      s.output.snapshot_every_levels = static_cast<int>(t->integer_or(
          "snapshot_every_levels", 1, NumberRange::closed(1, 1000).described_as("an integer in [1, 1000]")));
    t->finish();
  }
  if (flow && s.drops.count > 0) {
    // a drop falls freely under the run's gravity (g / density_scale): the period must hold
    // the fall and a rise at least as long (driver/flowtable_run.hpp)
    const double fall_s = std::sqrt(2.0 * s.drops.height_m * s.dem.density_scale / 9.81);
    if (s.drops.period_s < 2.0 * fall_s) {
      char b[200];
      std::snprintf(b, sizeof b,
                    "expected a period of at least twice the free fall from drops.height_mm (%g s at "
                    "the scene's gravity), got %g s",
                    2.0 * fall_s, s.drops.period_s);
      root.table("drops").fail("period_s", b);
    }
  }
  if (const std::string why = rest_times_problem(s); !why.empty()) root.fail("rest_min", why);
  root.finish();
  return s;
}

CoupledScene read_coupled_scene(const std::filesystem::path& path) {
  const TomlDocument doc = TomlDocument::from_file(path);
  return parse_coupled_scene(doc.text(), doc.source_name());
}

std::string rest_times_problem(const CoupledScene& s) {
  if (s.test == CoupledTest::flow_table) return "";  // a fresh cone for each test time
  // one sample, one history: a test must end before the next begins
  const std::size_t levels = 2 * s.protocol.up_rpm.size() - 1;
  const double test_min = static_cast<double>(levels) * s.protocol.level_duration_s / 60.0;
  for (std::size_t k = 1; k < s.rest_min.size(); ++k)
    if (s.rest_min[k] < s.rest_min[k - 1] + test_min - 1e-9) {
      char b[320];
      std::snprintf(b, sizeof b,
                    "test %zu at %g min would start before test %zu ends (%g + %g min: %zu levels "
                    "of protocol.level_duration_s); expected test times at least %g min apart",
                    k + 1, s.rest_min[k], k, s.rest_min[k - 1], test_min, levels, test_min);
      return b;
    }
  return "";
}

std::vector<double> parse_rest_min_list(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(x) || x < 0.0)
      throw InputError("--rest-min", 0, "rest-min",
                       "expected a comma-separated list of times >= 0 in minutes (\"0,5,10\"), got '" +
                           text + "'");
    if (!v.empty() && !(x > v.back()))
      throw InputError("--rest-min", 0, "rest-min",
                       "expected test times that increase strictly, got '" + text + "'");
    v.push_back(x);
  }
  if (v.empty())
    throw InputError("--rest-min", 0, "rest-min", "expected at least one test time in minutes");
  return v;
}

}  // namespace thixodem::io
