#include "io/scenario_kinetics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "io/input_error.hpp"
#include "io/toml_reader.hpp"
#include "kinetics/paper_series.hpp"

namespace thixodem::io {
namespace {

using kinetics::KineticParameters;
using kinetics::MixDesign;
using kinetics::Segment;
using kinetics::UnitReading;

// Temperatures: the hydration law uses 273 + T (°C) and the Brownian term kT; water must be
// liquid, so the admissible range is above freezing and below boiling.
const NumberRange temperature_range =
    NumberRange{0.0, false, 100.0, false, "a temperature above freezing and below boiling (0 < T_C < 100 °C)"};

// A top-level key written after a [table] header lands in that table (TOML rule): say so,
// instead of a bare "unknown key".
void reject_top_level_keys(const TableReader& t) {
  for (const char* k : {"series", "units", "t_start_s", "t_start_min", "schedule"})
    if (t.contains(k))
      t.fail(k, "'" + std::string(k) + "' is a top-level key, but it comes after the " + t.header() +
                    " header, so TOML puts it into that table; move it above the first [table] header");
}

void read_mix(TableReader& t, MixDesign& mix, bool have_defaults) {
  reject_top_level_keys(t);
  const auto frac = NumberRange::fraction().described_as("a mass fraction in [0, 1] (9 % -> 0.09)");
  const auto pos_frac =
      NumberRange{0.0, false, 1.0, true, "a mass fraction in (0, 1] (9 % -> 0.09)"};
  if (have_defaults) {
    mix.P_C3A = t.number_or("P_C3A", mix.P_C3A, pos_frac);
    mix.P_C4AF = t.number_or("P_C4AF", mix.P_C4AF, pos_frac);
    mix.B_m2_per_kg = t.number_or("B_m2_per_kg", mix.B_m2_per_kg, NumberRange::positive());
  } else {
    mix.P_C3A = t.number("P_C3A", pos_frac);
    mix.P_C4AF = t.number("P_C4AF", pos_frac);
    mix.B_m2_per_kg = t.number("B_m2_per_kg", NumberRange::positive());
  }
  mix.P_FA = t.number_or("P_FA", mix.P_FA, frac);
  mix.P_FA_CaO = t.number_or("P_FA_CaO", mix.P_FA_CaO, frac);
  mix.P_slag = t.number_or("P_slag", mix.P_slag, frac);
  if (mix.P_FA + mix.P_slag > 1.0)
    t.fail("P_slag", "expected P_FA + P_slag <= 1 (replacement ratios of the binder), got " +
                         std::to_string(mix.P_FA + mix.P_slag));
  t.finish();
}

// [mortar]: with a series, every key is an optional override; without, the physical inputs are
// required and only the documented conventions have defaults (N_d0 = N, cos θ_cm0 = 1).
void read_mortar(TableReader& m, KineticParameters& p, bool from_series) {
  reject_top_level_keys(m);
  const auto pos = NumberRange::positive();
  const auto nonneg = NumberRange::non_negative();
  auto req_or = [&](std::string_view key, double current, const NumberRange& r) {
    return from_series ? m.number_or(key, current, r) : m.number(key, r);
  };
  p.name = m.string_or("name", p.name.empty() ? std::string("custom mortar") : p.name);
  if (auto E = m.optional_number("E_J_per_mol", pos)) p.E_J_per_mol = *E;
  p.t_i_min = req_or("t_i_min", p.t_i_min, pos);
  p.T_C = req_or("T_C", p.T_C, temperature_range);
  p.N = req_or("N", p.N, pos.described_as("a number of particles > 0 (a concentration, m^-3)"));
  // N_d0: dispersed particles when the rest starts; = N right after mixing (text after Eq 3).
  // With a series, an overridden N carries N_d0 along unless N_d0 is given too.
  const bool N_given = from_series && m.has("N");
  char nd0_text[96];
  std::snprintf(nd0_text, sizeof nd0_text, "a number in (0, N] (N = %g)", p.N);
  const auto nd0 = NumberRange{0.0, false, p.N, true, nd0_text};
  if (auto v = m.optional_number("N_d0", nd0)) {
    p.N_d0 = *v;
  } else if (!from_series || N_given) {
    p.N_d0 = p.N;
  }
  if (p.N_d0 > p.N) m.fail("N", "expected N >= N_d0 (" + std::to_string(p.N_d0) + ")");
  p.eta_Pa_s = req_or("eta_Pa_s", p.eta_Pa_s, pos.described_as("a viscosity > 0 (Pa·s)"));
  p.kappa = req_or("kappa", p.kappa, nonneg.described_as("a number >= 0 (kappa = lambda/A_cm, same length unit)"));
  p.cos_theta_cm0 =
      m.number_or("cos_theta_cm0", from_series ? p.cos_theta_cm0 : 1.0,
                  NumberRange{0.0, false, 1.0, true, "a cosine in (0, 1]"});
  p.k_n0_N_per_m = req_or("k_n0_N_per_m", p.k_n0_N_per_m, nonneg);
  p.k_s0_N_per_m = req_or("k_s0_N_per_m", p.k_s0_N_per_m, nonneg);
  p.dk_n_N_per_m = req_or("dk_n_N_per_m", p.dk_n_N_per_m, nonneg);
  p.dk_s_N_per_m = req_or("dk_s_N_per_m", p.dk_s_N_per_m, nonneg);
  if (auto mix = m.optional_table("mix")) {
    MixDesign d = p.mix.value_or(MixDesign{});
    read_mix(*mix, d, from_series && p.mix.has_value());
    p.mix = d;
  }
  if (!p.E_J_per_mol && !p.mix)
    throw InputError(m.file(), m.line(), m.key_path("E_J_per_mol"),
                     "missing required key in [mortar]; expected an activation energy > 0 (J/mol) "
                     "or a [mortar.mix] table to compute it with Eq 2");
  m.finish();
}

Segment read_segment(TableReader& s, std::vector<std::string>& assumptions) {
  Segment seg;
  const auto pos = NumberRange::positive().described_as("a duration > 0");
  const std::string dkey = s.exactly_one_of({"duration_s", "duration_min"});
  seg.duration_s = dkey == "duration_s" ? s.number("duration_s", pos)
                                        : 60.0 * s.number("duration_min", pos);
  const auto rate = NumberRange::non_negative().described_as("a shear rate >= 0 (1/s)");
  const auto rpm = NumberRange::non_negative().described_as("a rotor speed >= 0 (rpm)");
  const auto start_key = s.which_of({"shear_rate_per_s", "rotor_rpm"});
  const auto end_key = s.which_of({"shear_rate_end_per_s", "rotor_rpm_end"});
  std::string label_default;
  if (start_key == "shear_rate_per_s") {
    seg.shear_rate_start_per_s = s.number("shear_rate_per_s", rate);
  } else if (start_key == "rotor_rpm") {
    const double r = s.number("rotor_rpm", rpm);
    seg.shear_rate_start_per_s = shear_rate_from_rpm(r);
    if (std::find(assumptions.begin(), assumptions.end(), rpm_assumption) == assumptions.end())
      assumptions.emplace_back(rpm_assumption);
  }
  seg.shear_rate_end_per_s = seg.shear_rate_start_per_s;
  if (end_key) {
    if (!start_key)
      s.fail(*end_key, "a ramp end needs its start: give " +
                           std::string(*end_key == "rotor_rpm_end" ? "rotor_rpm" : "shear_rate_per_s") +
                           " too");
    const bool end_is_rpm = *end_key == "rotor_rpm_end";
    const bool start_is_rpm = *start_key == "rotor_rpm";
    if (end_is_rpm != start_is_rpm)
      s.fail(*end_key, "expected the ramp end in the same unit as its start (" + *start_key +
                           " -> " + (start_is_rpm ? "rotor_rpm_end" : "shear_rate_end_per_s") + ")");
    seg.shear_rate_end_per_s = end_is_rpm ? shear_rate_from_rpm(s.number(*end_key, rpm))
                                          : s.number(*end_key, rate);
  }
  if (!start_key) {
    label_default = "rest";
  } else {
    char buf[96];
    if (*start_key == "rotor_rpm")
      std::snprintf(buf, sizeof buf, "%g rpm", s.number("rotor_rpm", rpm));
    else
      std::snprintf(buf, sizeof buf, "%g 1/s", seg.shear_rate_start_per_s);
    label_default = buf;
    if (end_key) label_default += " ramp";
  }
  seg.label = s.string_or("label", label_default);
  s.finish();
  return seg;
}

}  // namespace

kinetics::KineticParameters read_kinetic_parameters(TableReader& root, std::optional<int>& series) {
  KineticParameters p;
  // series = 1|2|3: start from the paper's mortar (Tables 2 and 4); [mortar] keys override.
  if (auto s = root.optional_integer("series",
                                     NumberRange::closed(1, 3).described_as("1, 2 or 3 (Tables 2-4)"))) {
    series = static_cast<int>(*s);
    p = kinetics::paper_series(*series);
  }
  const std::string units = root.string_or("units", "si", {"si", "paper-table"});
  p.units = units == "si" ? UnitReading::si : UnitReading::paper_table;

  if (auto m = root.optional_table("mortar")) {
    read_mortar(*m, p, series.has_value());
  } else if (!series) {
    throw InputError(root.file(), root.line(), "mortar",
                     "missing required table [mortar]; expected a [mortar] table or series = 1, 2 or 3");
  }
  return p;
}

double shear_rate_from_rpm(double rpm) { return 2.0 * (2.0 * std::numbers::pi * rpm / 60.0); }

KineticsScenario parse_kinetics_scenario(std::string text, std::string source_name) {
  const TomlDocument doc = TomlDocument::from_string(std::move(text), std::move(source_name));
  KineticsScenario sc;
  sc.source_name = doc.source_name();
  sc.text = doc.text();
  TableReader root = doc.root();
  // Misplaced top-level keys first (e.g. `schedule = [...]` written after [output]), so the
  // message names the real mistake rather than a "missing schedule".
  for (const char* name : {"mortar", "ode", "output"}) {
    if (auto t = root.optional_table(name)) {
      reject_top_level_keys(*t);
      if (auto mix = std::string(name) == "mortar" ? t->optional_table("mix") : std::nullopt)
        reject_top_level_keys(*mix);
    }
  }

  sc.parameters = read_kinetic_parameters(root, sc.series);

  if (auto ode = root.optional_table("ode")) {
    reject_top_level_keys(*ode);
    sc.ode.reflocculate = ode->boolean_or("reflocculate", sc.ode.reflocculate);
    sc.ode.hydration_draw =
        ode->string_or("hydration_draw", sc.ode.hydration_draw, {"flocculated", "proportional"});
    sc.ode.rtol = ode->number_or("rtol", sc.ode.rtol, NumberRange{0.0, false, 1.0, false, "a relative tolerance in (0, 1)"});
    sc.ode.closed_form_rests = ode->boolean_or("closed_form_rests", sc.ode.closed_form_rests);
    sc.ode.closed_form_shear = ode->boolean_or("closed_form_shear", sc.ode.closed_form_shear);
    sc.ode.atol = ode->number_or("atol", sc.ode.atol, NumberRange{0.0, false, 1.0, false, "an absolute tolerance in (0, 1) (on fractions N_x/N)"});
    ode->finish();
  }

  // The schedule starts at t_start after mixing (0: right after mixing, N_d = N_d0).
  const auto tkey = root.which_of({"t_start_s", "t_start_min"});
  const auto nonneg_t = NumberRange::non_negative().described_as("a time >= 0 after mixing");
  if (tkey == "t_start_s") sc.schedule.t_start_s = root.number("t_start_s", nonneg_t);
  if (tkey == "t_start_min") sc.schedule.t_start_s = 60.0 * root.number("t_start_min", nonneg_t);

  auto segments = root.tables("schedule");
  for (std::size_t i = 0; i < segments.size(); ++i)
    sc.schedule.segments.push_back(read_segment(segments[i], sc.assumptions));

  if (auto out = root.optional_table("output")) {
    reject_top_level_keys(*out);
    if (auto iv = out->optional_number("interval_s", NumberRange::positive().described_as("an interval > 0 (s)")))
      sc.output.interval_s = *iv;
    const double t_end = sc.schedule.t_end_s();
    char span[128];
    std::snprintf(span, sizeof span, "times within the schedule [%g, %g] s after mixing",
                  sc.schedule.t_start_s, t_end);
    const auto within = NumberRange::closed(sc.schedule.t_start_s, t_end).described_as(span);
    const auto within_min = NumberRange::closed(sc.schedule.t_start_s / 60.0, t_end / 60.0)
                                .described_as(std::string(span) + " (given in min)");
    const auto times_key = out->which_of({"times_s", "times_min"});
    if (times_key == "times_s") sc.output.times_s = out->numbers("times_s", within);
    if (times_key == "times_min") {
      for (double t : out->numbers("times_min", within_min)) sc.output.times_s.push_back(60.0 * t);
    }
    sc.output.N_star = out->integer_or(
        "N_star", sc.output.N_star,
        NumberRange{1.0, true, 2147483647.0, true,
                    "a number of discrete particles, an integer in [1, 2147483647]"});
    out->finish();
  }
  root.finish();
  return sc;
}

KineticsScenario read_kinetics_scenario(const std::filesystem::path& file) {
  const TomlDocument doc = TomlDocument::from_file(file);
  return parse_kinetics_scenario(doc.text(), doc.source_name());
}

std::vector<double> kinetics_output_times(const KineticsScenario& sc) {
  std::vector<double> t{sc.schedule.t_start_s};
  double t0 = sc.schedule.t_start_s;
  for (const auto& seg : sc.schedule.segments) {
    if (sc.output.interval_s) {
      const double dt = *sc.output.interval_s;
      // k·dt from the segment start; integer counting avoids accumulated round-off.
      for (long k = 1; static_cast<double>(k) * dt < seg.duration_s - 1e-9; ++k)
        t.push_back(t0 + static_cast<double>(k) * dt);
    }
    t0 += seg.duration_s;
    t.push_back(t0);
  }
  t.insert(t.end(), sc.output.times_s.begin(), sc.output.times_s.end());
  std::sort(t.begin(), t.end());
  std::vector<double> out;
  for (double x : t)
    if (out.empty() || x - out.back() > 1e-9) out.push_back(x);
  return out;
}

}  // namespace thixodem::io
