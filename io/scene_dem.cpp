#include "io/scene_dem.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <utility>

#include "io/contact_ranges.hpp"
#include "io/hdf5_writer.hpp"
#include "io/toml_reader.hpp"

namespace thixodem::io {
namespace {
namespace fs = std::filesystem;
using dem::Vec3;

constexpr double mm = 1e-3;                                     // m per mm
constexpr double rpm_to_rad_s = 2.0 * std::numbers::pi / 60.0;  // rad/s per rpm

Vec3 vec3(const std::vector<double>& v, double scale = 1.0) {
  return Vec3(v[0] * scale, v[1] * scale, v[2] * scale);
}

std::string fmt(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

dem::ContactParams read_contact(TableReader& t) {
  dem::ContactParams p;
  const NumberRange stiff = NumberRange::positive().described_as("a stiffness > 0 (N/m)");
  p.k_n = t.number("k_n_N_per_m", stiff);
  p.k_s = t.number("k_s_N_per_m", stiff);
  p.C_n = t.number_or("C_n", 0.0, damping_fraction());
  p.C_s = t.number_or("C_s", 0.0, damping_fraction());
  p.friction = t.number("friction", NumberRange::non_negative());
  p.rolling_friction = t.number_or("rolling_friction", 0.0, rolling_friction_range());
  p.rolling_damping = t.number_or("rolling_damping", p.rolling_damping, damping_fraction());
  t.finish();
  return p;
}

Vec3 read_axis(TableReader& t, std::string_view key) {
  const Vec3 v = vec3(t.numbers(key, NumberRange::any(), 3));
  if (!(v.norm() > 0.0)) t.fail(key, "expected a non-zero direction vector, got [0, 0, 0]");
  return v.normalized();
}

Vec3 read_axis_or(TableReader& t, std::string_view key, const Vec3& fallback) {
  if (!t.has(key)) return fallback;
  return read_axis(t, key);
}

// A point in mm (SI out), the origin when absent.
Vec3 point_mm_or_origin(TableReader& t, std::string_view key) {
  if (auto v = t.optional_numbers(key, NumberRange::any(), 3)) return vec3(*v, mm);
  return Vec3::Zero();
}

// Rotation about the set's own axis: `rpm = 10` or
// `speed_schedule = [{ t_s = 0, rpm = 0.5 }, { t_s = 30, rpm = 1 }]` (piecewise linear in time,
// constant outside; a repeated t_s is a step). Positive = right-handed about `axis`.
void read_rotation(TableReader& w, dem::WallMotion& m) {
  const auto which = w.which_of({"rpm", "speed_schedule"});
  if (!which) return;
  if (*which == "rpm") {
    const double rpm = w.number("rpm");
    m.omega_t_s = {0.0};
    m.omega_rad_s = {rpm * rpm_to_rad_s};
    return;
  }
  auto entries = w.tables("speed_schedule");
  double last_t = -std::numeric_limits<double>::infinity();
  for (auto& e : entries) {
    const double t = e.number("t_s", NumberRange::non_negative());
    const double rpm = e.number("rpm");
    if (t < last_t)
      e.fail("t_s", "expected times that do not decrease, got " + fmt(t) + " after " + fmt(last_t));
    last_t = t;
    e.finish();
    m.omega_t_s.push_back(t);
    m.omega_rad_s.push_back(rpm * rpm_to_rad_s);
  }
}

// Translation: velocity_mm_per_s = [vx, vy, vz] over [motion_start_s, motion_stop_s).
void read_translation(TableReader& w, dem::WallMotion& m) {
  if (auto v = w.optional_numbers("velocity_mm_per_s", NumberRange::any(), 3)) m.velocity = vec3(*v, mm);
  m.start_s = w.number_or("motion_start_s", 0.0, NumberRange::non_negative());
  m.stop_s = w.number_or("motion_stop_s", std::numeric_limits<double>::infinity(),
                         NumberRange::non_negative());
  if (m.stop_s <= m.start_s) w.fail("motion_stop_s", "expected a time after motion_start_s");
}

dem::WallSet read_wall(TableReader& w, std::map<std::string, std::string>& names) {
  const std::string name = w.string("name");
  if (name.empty()) w.fail("name", "expected a non-empty name");
  // unique as written and as the outputs write it (HDF5 groups /walls/<name>, columns <name>_F_x_N)
  const std::string safe = hdf5_safe_name(name);
  if (const auto it = names.find(safe); it != names.end())
    w.fail("name", it->second == name
                       ? "expected a unique wall name, got \"" + name + "\" twice"
                       : "expected a wall name that differs from \"" + it->second + "\" in its letters, digits "
                         "and underscores: the outputs write \"" + name + "\" and \"" + it->second + "\" alike, as \"" +
                         safe + "\" (every other character becomes _); rename one");
  names.emplace(safe, name);
  const std::string kind = w.string("kind", {"plane", "cylinder", "cone", "rotor"});
  const NumberRange length = NumberRange::positive().described_as("a length > 0 (mm)");
  dem::WallSet set;
  if (kind == "plane") {
    const Vec3 point = vec3(w.numbers("point_mm", NumberRange::any(), 3), mm);
    const Vec3 normal = read_axis(w, "normal");
    set = dem::make_plane(name, point, normal);
    for (const char* k : {"rpm", "speed_schedule"})
      if (w.contains(k)) w.fail(k, "a plane cannot rotate (it may translate: velocity_mm_per_s)");
    read_translation(w, set.motion);
  } else if (kind == "cylinder") {
    const Vec3 origin = point_mm_or_origin(w, "axis_origin_mm");
    const Vec3 axis = read_axis_or(w, "axis", Vec3::UnitZ());
    const double radius = w.number("radius_mm", length) * mm;
    const double z_min = w.number("z_min_mm") * mm;
    const double z_max = w.number("z_max_mm") * mm;
    if (!(z_max > z_min)) w.fail("z_max_mm", "expected z_max_mm > z_min_mm");
    const std::string side = w.string("side", {"inside", "outside"});
    const bool bottom = w.boolean_or("bottom_cap", false);
    const bool top = w.boolean_or("top_cap", false);
    set = dem::make_cylinder(name, origin, axis, radius, z_min, z_max, bottom, top,
                             side == "inside" ? dem::Containment::inside : dem::Containment::outside);
    read_rotation(w, set.motion);
    read_translation(w, set.motion);
  } else if (kind == "cone") {
    const Vec3 origin = point_mm_or_origin(w, "axis_origin_mm");
    const Vec3 axis = read_axis_or(w, "axis", Vec3::UnitZ());
    const double r_bottom = w.number("r_bottom_mm", length) * mm;
    const double r_top = w.number("r_top_mm", length) * mm;
    const double z_bottom = w.number("z_bottom_mm") * mm;
    const double z_top = w.number("z_top_mm") * mm;
    if (!(z_top > z_bottom)) w.fail("z_top_mm", "expected z_top_mm > z_bottom_mm");
    set = dem::make_cone(name, origin, axis, r_bottom, r_top, z_bottom, z_top);
    read_rotation(w, set.motion);
    // lift (the flow cone) along its axis, or a general translation: not both
    if (w.has("lift_speed_mm_per_s")) {
      for (const char* k : {"velocity_mm_per_s", "motion_start_s", "motion_stop_s"})
        if (w.contains(k))
          w.fail(k, "conflicts with lift_speed_mm_per_s; a lifting cone takes lift_speed_mm_per_s, "
                    "lift_start_s and lift_stop_s");
      set.motion.velocity = w.number("lift_speed_mm_per_s") * mm * axis;
      set.motion.start_s = w.number_or("lift_start_s", 0.0, NumberRange::non_negative());
      set.motion.stop_s = w.number_or("lift_stop_s", std::numeric_limits<double>::infinity(),
                                      NumberRange::non_negative());
      if (set.motion.stop_s <= set.motion.start_s)
        w.fail("lift_stop_s", "expected a time after lift_start_s");
    } else {
      for (const char* k : {"lift_start_s", "lift_stop_s"})
        if (w.contains(k)) w.fail(k, "needs lift_speed_mm_per_s");
      w.allow({"lift_start_s", "lift_stop_s"});
      read_translation(w, set.motion);
    }
  } else {  // rotor: a disc of `elements` facets (dem::make_disc_rotor: 4 facets per side)
    const Vec3 centre = vec3(w.numbers("centre_mm", NumberRange::any(), 3), mm);
    const Vec3 axis = read_axis_or(w, "axis", Vec3::UnitZ());
    const double radius = w.number("radius_mm", length) * mm;
    const double thickness = w.number("thickness_mm", length) * mm;
    const std::int64_t elements = w.integer_or(
        "elements", 32,
        NumberRange::closed(12, dem_domain::max_rotor_elements)
            .described_as("a multiple of 4 in [12, 4096] (4 facets per side)"));
    if (elements % 4 != 0)
      w.fail("elements", "expected a multiple of 4 (top, bottom and two rim facets per side), got " +
                             std::to_string(elements));
    set = dem::make_disc_rotor(name, centre, axis, radius, thickness, static_cast<int>(elements / 4));
    read_rotation(w, set.motion);
    read_translation(w, set.motion);
  }
  if (auto c = w.optional_table("contact")) set.params = read_contact(*c);
  w.finish();
  return set;
}

// Which scene entry a particle id belongs to (packed particles first, then the spheres).
DemSceneLocation particle_location(const DemScene& s, std::uint64_t id) {
  const std::size_t packed = s.packing ? s.packing->count : 0;
  if (id >= packed && id - packed < s.spheres.size()) {
    const auto k = static_cast<std::size_t>(id - packed);
    return {"sphere[" + std::to_string(k + 1) + "]", s.spheres[k].line};
  }
  return s.particles_loc;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

DemScene read_dem_scene(const fs::path& path) { return read_dem_scene(TomlDocument::from_file(path)); }

DemScene parse_dem_scene(const std::string& text, const std::string& source_name) {
  return read_dem_scene(TomlDocument::from_string(text, source_name));
}

DemScene read_dem_scene(const TomlDocument& doc) {
  DemScene s;
  s.source_name = doc.source_name();
  s.text = doc.text();
  TableReader root = doc.root();
  s.name = root.string_or("name", fs::path(s.source_name).stem().string());

  // ---- run control ----
  dem::WorldConfig& c = s.config;
  if (root.has("dt_s")) {
    c.dt_s = root.number("dt_s", NumberRange::positive().described_as("a time step > 0 (s)"));
    s.dt_loc = {root.key_path("dt_s"), root.line_of("dt_s")};
  }
  c.dt_safety = root.number_or("dt_safety", 0.2,
                               NumberRange{0.0, false, 1.0, true, {}}.described_as(
                                   "a fraction of the critical step in (0, 1]"));
  if (root.contains("dt_safety") && c.dt_s > 0.0)
    root.fail("dt_safety", "applies only to the automatic step: give dt_s or dt_safety, not both");
  const std::string run = root.exactly_one_of({"steps", "duration_s"});
  if (run == "steps")
    s.steps = static_cast<std::uint64_t>(root.integer(
        "steps", NumberRange::closed(1, dem_domain::max_steps).described_as("a step count in [1, 1e12]")));
  else
    s.duration_s = root.number("duration_s", NumberRange::positive());
  s.snapshot_interval_s = root.optional_number("snapshot_interval_s", NumberRange::positive());
  s.timeseries_interval_s = root.optional_number("timeseries_interval_s", NumberRange::positive());
  if (auto o = root.optional_table("output")) {
    // checkpoints of the whole state (io/dem_checkpoint.hpp): simulated time between two
    s.checkpoint_interval_s = o->optional_number(
        "checkpoint_interval_s", NumberRange::positive().described_as("a simulated time > 0 (s)"));
    o->finish();
  }
  c.threads = static_cast<int>(root.integer_or(
      "threads", 0, NumberRange::closed(0, 64).described_as("0 (all cores) to 64")));
  // how the particles are split between the threads (dem::WorldConfig::balance); a scene
  // runs with the cost balance (bit-identical repeats) unless it asks for the measured one
  c.balance = dem::parse_range_balance(
      root.string_or("thread_balance", "cost", {"cost", "measured"}));
  const auto seed = static_cast<std::uint64_t>(root.integer_or("seed", 1, NumberRange::non_negative()));
  c.gravity = vec3(root.optional_numbers("gravity_m_per_s2", NumberRange::any(), 3)
                       .value_or(std::vector<double>{0.0, 0.0, -9.81}));
  c.skin_m = root.number_or("skin_mm", 0.0,
                            NumberRange::non_negative().described_as(
                                "a length >= 0 (mm; 0 = automatic)")) *
             mm;
  c.overlap_tolerance = root.number_or("overlap_tolerance", c.overlap_tolerance,
                                       NumberRange::non_negative().described_as(
                                           "a fraction of the smaller radius >= 0"));
  c.reorder_interval_steps = static_cast<std::uint64_t>(
      root.integer_or("reorder_interval_steps", static_cast<std::int64_t>(c.reorder_interval_steps),
                      NumberRange::at_least(1)));
  const auto dmin = root.optional_numbers("domain_min_mm", NumberRange::any(), 3);
  const auto dmax = root.optional_numbers("domain_max_mm", NumberRange::any(), 3);
  if (dmin.has_value() != dmax.has_value())
    root.fail(dmin ? "domain_min_mm" : "domain_max_mm",
              "give both domain_min_mm and domain_max_mm, or neither");
  if (dmin) {
    c.domain_min = vec3(*dmin, mm);
    c.domain_max = vec3(*dmax, mm);
    if (!((*c.domain_max - *c.domain_min).minCoeff() > 0.0))
      root.fail("domain_max_mm", "expected domain_max_mm > domain_min_mm on every axis");
  }

  // ---- particles ----
  const NumberRange radius = NumberRange::positive().described_as("a radius > 0 (mm)");
  const NumberRange density = NumberRange::positive().described_as("a density > 0 (kg/m3)");
  if (auto p = root.optional_table("particles")) {
    s.particles_loc = {"particles", p->line()};
    dem::PackingSpec spec;
    spec.seed = seed;
    spec.count = static_cast<std::size_t>(p->integer(
        "count", NumberRange::closed(1, dem_domain::max_particles)
                     .described_as("a particle count in [1, 2000000] (about 1 kB of memory each)")));
    spec.r_min = p->number("r_min_mm", radius) * mm;
    spec.r_max = p->number("r_max_mm", radius) * mm;
    if (spec.r_max < spec.r_min)
      p->fail("r_max_mm", "expected r_max_mm >= r_min_mm (" + fmt(spec.r_min / mm) + ")");
    s.packing_density = p->number("density_kg_per_m3", density);
    spec.clearance = p->number_or("clearance_mm", 0.0, NumberRange::non_negative()) * mm;
    if (auto v = p->optional_numbers("velocity_m_per_s", NumberRange::any(), 3))
      s.packing_velocity = vec3(*v);
    const std::string region = p->string("region", {"annulus", "cylinder", "box"});
    dem::PackingRegion& r = spec.region;
    if (region == "box") {
      r.shape = dem::PackingRegion::Shape::box;
      r.box_min = vec3(p->numbers("min_mm", NumberRange::any(), 3), mm);
      r.box_max = vec3(p->numbers("max_mm", NumberRange::any(), 3), mm);
      if (!((r.box_max - r.box_min).minCoeff() > 2.0 * spec.r_max))
        p->fail("max_mm", "expected a box wider than the largest particle diameter (" +
                              fmt(2.0 * spec.r_max / mm) + " mm) on every axis");
    } else {
      r.shape = dem::PackingRegion::Shape::annulus;
      r.axis_origin = point_mm_or_origin(*p, "axis_origin_mm");
      r.rho_min = region == "annulus" ? p->number("rho_min_mm", NumberRange::non_negative()) * mm : 0.0;
      r.rho_max = p->number("rho_max_mm", NumberRange::positive()) * mm;
      r.z_min = p->number("z_min_mm") * mm;
      r.z_max = p->number("z_max_mm") * mm;
      if (!(r.rho_max - r.rho_min > 2.0 * spec.r_max))
        p->fail("rho_max_mm", "expected rho_max_mm - rho_min_mm > the largest particle diameter (" +
                                  fmt(2.0 * spec.r_max / mm) + " mm)");
      if (!(r.z_max - r.z_min > 2.0 * spec.r_max))
        p->fail("z_max_mm", "expected z_max_mm - z_min_mm > the largest particle diameter (" +
                                fmt(2.0 * spec.r_max / mm) + " mm)");
    }
    p->finish();
    s.packing = spec;
  }
  for (auto& e : root.optional_tables("sphere")) {
    DemSceneSphere q;
    q.line = e.line();
    q.x = vec3(e.numbers("x_mm", NumberRange::any(), 3), mm);
    q.radius = e.number("r_mm", radius) * mm;
    if (e.has("density_kg_per_m3"))
      q.density = e.number("density_kg_per_m3", density);
    else if (s.packing)
      q.density = s.packing_density;
    else
      e.fail("density_kg_per_m3", "missing: expected " + density.describe() +
                                      " (there is no [particles] density to inherit)");
    if (auto v = e.optional_numbers("v_m_per_s", NumberRange::any(), 3)) q.v = vec3(*v);
    if (auto w = e.optional_numbers("omega_rad_per_s", NumberRange::any(), 3)) q.omega = vec3(*w);
    e.finish();
    s.spheres.push_back(q);
  }
  if (!s.packing && s.spheres.empty())
    throw InputError(s.source_name, 1, "particles",
                     "the scene has no particles: expected a [particles] table or [[sphere]] entries");

  // ---- contacts ----
  TableReader contact = root.table("contact");
  {
    TableReader pp = contact.table("particle");
    s.contact_particle_loc = {pp.path(), pp.line()};
    s.particle_contact = read_contact(pp);
  }
  auto walls = root.optional_tables("walls");
  if (auto pw = contact.optional_table("wall")) {
    s.contact_wall_loc = {pw->path(), pw->line()};
    s.wall_contact = read_contact(*pw);
  } else if (!walls.empty()) {
    contact.fail("wall", "missing [contact.wall]: the scene has walls, so the particle-wall "
                         "parameters (k_n_N_per_m, k_s_N_per_m, C_n, C_s, friction) are needed");
  }
  contact.finish();

  // ---- walls ----
  std::map<std::string, std::string> names;  // the name as the outputs write it -> as given
  for (std::size_t k = 0; k < walls.size(); ++k) {
    s.wall_locs.push_back({"walls[" + std::to_string(k + 1) + "]", walls[k].line()});
    try {
      s.walls.push_back(read_wall(walls[k], names));
    } catch (const dem::SetupError& e) {  // a factory refused the geometry
      throw InputError(s.source_name, walls[k].line(), s.wall_locs.back().key, e.what());
    }
  }
  root.finish();
  return s;
}

// ---------------------------------------------------------------------------------------------

void populate_dem_world(dem::World& world, const DemScene& s) {
  if (s.packing) {
    std::vector<dem::PackedSphere> packed;
    try {
      packed = dem::random_loose_packing(*s.packing);
    } catch (const dem::SetupError& e) {
      throw InputError(s.source_name, s.particles_loc.line, s.particles_loc.key + ".count", e.what());
    }
    for (const auto& q : packed) world.add_particle(q.x, q.radius, s.packing_density, s.packing_velocity);
  }
  for (const auto& q : s.spheres) world.add_particle(q.x, q.radius, q.density, q.v, q.omega);
  for (const auto& w : s.walls) world.add_wall_set(w);
}

std::unique_ptr<dem::World> build_dem_world(const DemScene& s, std::optional<int> threads) {
  dem::WorldConfig c = s.config;
  if (threads) c.threads = *threads;
  auto world = std::make_unique<dem::World>(c, s.particle_contact, s.wall_contact);
  try {
    populate_dem_world(*world, s);
    world->initialize();
  } catch (const dem::SetupError& e) {
    throw setup_error_to_input_error(s, e);
  }
  check_dem_run_domain(s, *world);
  return world;
}

namespace {
std::string gnum(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", x);
  return b;
}

std::string vec_text(const dem::Vec3& v) { return "[" + gnum(v.x()) + ", " + gnum(v.y()) + ", " + gnum(v.z()) + "]"; }

InputError domain_error(const DemScene& s, std::string_view table, std::string_view key, const std::string& what) {
  const std::string path = table.empty() ? std::string(key) : std::string(table) + "." + std::string(key);
  return InputError(s.source_name, line_of_key(s.text, s.source_name, table, key), path, what);
}
}  // namespace

void check_dem_run_domain(const DemScene& s, const dem::World& world) {
  const double dt = world.dt_s();
  if (s.duration_s && *s.duration_s / dt > dem_domain::max_steps)
    throw domain_error(s, "", "duration_s",
                       "expected at most " + gnum(dem_domain::max_steps) + " time steps: " + gnum(*s.duration_s) +
                           " s at dt = " + gnum(dt) + " s is " + gnum(*s.duration_s / dt) +
                           " steps; give duration_s <= " + gnum(dem_domain::max_steps * dt) + " s");
  const auto travel = [&](double speed, double radius) { return speed * dt / radius; };
  for (std::size_t k = 0; k < s.spheres.size(); ++k) {
    const DemSceneSphere& q = s.spheres[k];
    const std::string entry = "sphere[" + std::to_string(k + 1) + "]";
    if (!(travel(q.v.norm(), q.radius) <= dem_domain::max_step_travel_radii))
      throw InputError(s.source_name, q.line, entry + ".v_m_per_s",
                       "expected a speed of at most " + gnum(dem_domain::max_step_travel_radii * q.radius / dt) +
                           " m/s (one radius per time step of " + gnum(dt) + " s), got " + vec_text(q.v) +
                           ": faster, contacts are stepped over");
    if (!(q.omega.norm() * dt <= dem_domain::max_step_turn_rad))
      throw InputError(s.source_name, q.line, entry + ".omega_rad_per_s",
                       "expected a spin of at most " + gnum(dem_domain::max_step_turn_rad / dt) +
                           " rad/s (one radian per time step of " + gnum(dt) + " s), got " + vec_text(q.omega) +
                           ": faster, the rotation is not resolved and the energies overflow");
  }
  if (s.packing && !(travel(s.packing_velocity.norm(), s.packing->r_min) <= dem_domain::max_step_travel_radii))
    throw domain_error(s, "particles", "velocity_m_per_s",
                       "expected a speed of at most " +
                           gnum(dem_domain::max_step_travel_radii * s.packing->r_min / dt) +
                           " m/s (the smallest radius per time step of " + gnum(dt) + " s), got " +
                           vec_text(s.packing_velocity));
}

void check_dem_output_domain(const DemScene& s, double dt, std::uint64_t steps, std::uint64_t checkpoint_every) {
  const auto n = static_cast<double>(steps);
  const double snapshots = n / static_cast<double>(snapshot_every_steps(s, dt));
  if (snapshots > dem_domain::max_snapshots)
    throw domain_error(s, "", "snapshot_interval_s",
                       "expected at most " + gnum(dem_domain::max_snapshots) + " snapshots in the run, got " +
                           gnum(snapshots) + " (" + gnum(n) + " steps of " + gnum(dt) +
                           " s); give snapshot_interval_s >= " + gnum(n * dt / dem_domain::max_snapshots) + " s");
  const double rows = n / static_cast<double>(timeseries_every_steps(s, dt));
  if (rows > dem_domain::max_timeseries_rows)
    throw domain_error(s, "", "timeseries_interval_s",
                       "expected at most " + gnum(dem_domain::max_timeseries_rows) +
                           " time-series rows in the run (they are held in memory), got " + gnum(rows) +
                           "; give timeseries_interval_s >= " + gnum(n * dt / dem_domain::max_timeseries_rows) + " s");
  if (checkpoint_every > 0 && n / static_cast<double>(checkpoint_every) > dem_domain::max_checkpoints)
    throw domain_error(s, "output", "checkpoint_interval_s",
                       "expected at most " + gnum(dem_domain::max_checkpoints) + " checkpoints in the run, got " +
                           gnum(n / static_cast<double>(checkpoint_every)) + "; give an interval >= " +
                           gnum(n * dt / dem_domain::max_checkpoints) + " s");
}

namespace {

// The number that `msg` holds at `at` (digits only), and where it ends; nullopt when none.
// Plain scanning, not std::regex: libstdc++'s matcher recurses once per character and overflows
// the stack on a message that quotes a long wall name from the scene.
std::optional<std::pair<std::uint64_t, std::size_t>> number_at(const std::string& msg, std::size_t at) {
  std::size_t end = at;
  while (end < msg.size() && end - at < 19 && msg[end] >= '0' && msg[end] <= '9') ++end;
  if (end == at) return std::nullopt;
  return std::make_pair(std::stoull(msg.substr(at, end - at)), end);
}

// The name quoted after the first (or the last) "wall '" of `msg`, up to the next quote.
std::optional<std::string> quoted_wall(const std::string& msg, bool last) {
  static const std::string open = "wall '";
  std::size_t at = last ? msg.rfind(open) : msg.find(open);
  while (at != std::string::npos) {
    const std::size_t close = msg.find('\'', at + open.size());
    if (close != std::string::npos) return msg.substr(at + open.size(), close - at - open.size());
    if (!last || at == 0) break;
    at = msg.rfind(open, at - 1);
  }
  return std::nullopt;
}

bool is_word_char(char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}

}  // namespace

InputError setup_error_to_input_error(const DemScene& s, const dem::SetupError& e) {
  const std::string msg = e.what();
  auto wall_location = [&](const std::string& name) -> std::optional<DemSceneLocation> {
    for (std::size_t k = 0; k < s.walls.size() && k < s.wall_locs.size(); ++k)
      if (s.walls[k].name == name) return s.wall_locs[k];
    return std::nullopt;
  };
  // the time step
  if (msg.find("time step") != std::string::npos)
    return InputError(s.source_name, s.dt_loc.line, s.dt_loc.key, msg);
  // "particle N ...": the particle's index, when the message names one
  std::optional<std::pair<std::uint64_t, std::size_t>> particle;
  if (msg.rfind("particle ", 0) == 0) particle = number_at(msg, 9);
  // a particle outside / overlapping a wall ("particle N ... wall 'NAME'"): at the particle's
  // entry, naming the wall's line
  if (particle && particle->second < msg.size() && msg[particle->second] == ' ') {
    if (const auto name = quoted_wall(msg.substr(particle->second + 1), true)) {
      const auto loc = particle_location(s, particle->first);
      std::string text = msg;
      if (auto w = wall_location(*name)) text += " (wall '" + *name + "' is " + w->key + ", line " + std::to_string(w->line) + ")";
      if (loc.key == s.particles_loc.key)
        text += "; the [particles] region must lie inside the walls that contain the particles";
      return InputError(s.source_name, loc.line, loc.key, text);
    }
  }
  // two particles overlapping at the start ("particles A and B overlap"): at the later entry
  if (msg.rfind("particles ", 0) == 0) {
    const auto a = number_at(msg, 10);
    if (a && msg.compare(a->second, 5, " and ") == 0) {
      const auto b = number_at(msg, a->second + 5);
      if (b && msg.compare(b->second, 8, " overlap") == 0) {
        const auto loc = particle_location(s, std::max(a->first, b->first));
        return InputError(s.source_name, loc.line, loc.key, msg);
      }
    }
  }
  // a single particle (radius, density, domain): "particle N" and a word's end
  if (particle && (particle->second == msg.size() || !is_word_char(msg[particle->second]))) {
    const auto loc = particle_location(s, particle->first);
    return InputError(s.source_name, loc.line, loc.key, msg);
  }
  if (msg.rfind("particle-wall", 0) != 0)
    if (const auto name = quoted_wall(msg, false))
      if (auto w = wall_location(*name)) return InputError(s.source_name, w->line, w->key, msg);
  if (msg.find("particle-particle contact") != std::string::npos)
    return InputError(s.source_name, s.contact_particle_loc.line, s.contact_particle_loc.key, msg);
  if (msg.find("particle-wall contact") != std::string::npos)
    return InputError(s.source_name, s.contact_wall_loc.line, s.contact_wall_loc.key, msg);
  if (msg.rfind("packing", 0) == 0)
    return InputError(s.source_name, s.particles_loc.line, s.particles_loc.key, msg);
  return InputError(s.source_name, std::nullopt, "", msg);
}

// ---------------------------------------------------------------------------------------------

std::uint64_t steps_for(const DemScene& s, double dt) {
  if (s.steps) return *s.steps;
  const double n = std::round(*s.duration_s / dt);
  if (!(n <= dem_domain::max_steps)) return static_cast<std::uint64_t>(dem_domain::max_steps);  // refused before
  return n < 1.0 ? 1 : static_cast<std::uint64_t>(n);
}

namespace {
std::uint64_t every(double interval_s, double dt) {
  const double n = std::round(interval_s / dt);
  if (!(n <= dem_domain::max_steps)) return static_cast<std::uint64_t>(dem_domain::max_steps);  // past any run's end
  return n < 1.0 ? 1 : static_cast<std::uint64_t>(n);
}
}  // namespace

std::uint64_t snapshot_every_steps(const DemScene& s, double dt) {
  if (s.snapshot_interval_s) return every(*s.snapshot_interval_s, dt);
  return std::max<std::uint64_t>(1, steps_for(s, dt) / 10);  // default: 10 snapshots
}

std::uint64_t checkpoint_every_steps(const DemScene& s, double dt, std::optional<double> interval_s) {
  if (!interval_s) interval_s = s.checkpoint_interval_s;
  if (interval_s) return *interval_s > 0.0 ? every(*interval_s, dt) : 0;
  return std::max<std::uint64_t>(1, steps_for(s, dt) / 20);  // default: every 5 % of the run
}

std::uint64_t timeseries_every_steps(const DemScene& s, double dt) {
  if (s.timeseries_interval_s) return every(*s.timeseries_interval_s, dt);
  return std::max<std::uint64_t>(1, snapshot_every_steps(s, dt) / 10);
}

}  // namespace thixodem::io
