#include "io/scenario_kinetics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <system_error>

#include "io/input_error.hpp"
#include "io/toml_reader.hpp"
#include "kinetics/numerical_domain.hpp"
#include "kinetics/paper_series.hpp"
#include "kinetics/rates.hpp"

namespace thixodem::io {
namespace {

using kinetics::KineticParameters;
using kinetics::MixDesign;
using kinetics::Segment;
using kinetics::UnitReading;
namespace dom = kinetics::domain;

// "%g" of x (messages).
std::string g(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

// A closed range [lo, hi] with its description, e.g. "a viscosity in [1e-06, 1000] Pa·s".
NumberRange closed_range(double lo, double hi, const std::string& noun, const std::string& unit) {
  return NumberRange::closed(lo, hi).described_as(noun + " in [" + g(lo) + ", " + g(hi) + "]" + unit);
}
NumberRange open_closed_range(double lo, double hi, const std::string& noun, const std::string& unit) {
  return NumberRange{lo, false, hi, true, noun + " in (" + g(lo) + ", " + g(hi) + "]" + unit};
}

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
  const auto blaine =
      open_closed_range(0.0, dom::max_blaine_m2_per_kg, "a specific surface", " m^2/kg");
  if (have_defaults) {
    mix.P_C3A = t.number_or("P_C3A", mix.P_C3A, pos_frac);
    mix.P_C4AF = t.number_or("P_C4AF", mix.P_C4AF, pos_frac);
    mix.B_m2_per_kg = t.number_or("B_m2_per_kg", mix.B_m2_per_kg, blaine);
  } else {
    mix.P_C3A = t.number("P_C3A", pos_frac);
    mix.P_C4AF = t.number("P_C4AF", pos_frac);
    mix.B_m2_per_kg = t.number("B_m2_per_kg", blaine);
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
  auto req_or = [&](std::string_view key, double current, const NumberRange& r) {
    return from_series ? m.number_or(key, current, r) : m.number(key, r);
  };
  p.name = m.string_or("name", p.name.empty() ? std::string("custom mortar") : p.name);
  if (auto E = m.optional_number(
          "E_J_per_mol", open_closed_range(0.0, dom::max_E_J_per_mol, "an activation energy", " J/mol")))
    p.E_J_per_mol = *E;
  p.t_i_min = req_or("t_i_min", p.t_i_min,
                     closed_range(dom::min_t_i_min, dom::max_t_i_min, "an initial setting time", " min"));
  p.T_C = req_or("T_C", p.T_C, temperature_range);
  p.N = req_or("N", p.N,
               open_closed_range(0.0, dom::max_N_per_m3,
                                 "a number of particles (a concentration)", " m^-3"));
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
  p.eta_Pa_s = req_or("eta_Pa_s", p.eta_Pa_s,
                      closed_range(dom::min_eta_Pa_s, dom::max_eta_Pa_s, "a viscosity", " Pa·s"));
  p.kappa = req_or("kappa", p.kappa,
                   closed_range(0.0, dom::max_kappa, "a number",
                                " (kappa = lambda/A_cm, same length unit)"));
  p.cos_theta_cm0 = m.number_or("cos_theta_cm0", from_series ? p.cos_theta_cm0 : 1.0,
                                closed_range(dom::min_cos_theta_cm0, 1.0, "a cosine", ""));
  const auto stiffness = closed_range(0.0, dom::max_stiffness_N_per_m, "a stiffness", " N/m");
  p.k_n0_N_per_m = req_or("k_n0_N_per_m", p.k_n0_N_per_m, stiffness);
  p.k_s0_N_per_m = req_or("k_s0_N_per_m", p.k_s0_N_per_m, stiffness);
  p.dk_n_N_per_m = req_or("dk_n_N_per_m", p.dk_n_N_per_m, stiffness);
  p.dk_s_N_per_m = req_or("dk_s_N_per_m", p.dk_s_N_per_m, stiffness);
  if (auto mix = m.optional_table("mix")) {
    MixDesign d = p.mix.value_or(MixDesign{});
    read_mix(*mix, d, from_series && p.mix.has_value());
    p.mix = d;
  }
  if (!p.E_J_per_mol && !p.mix)
    throw InputError(m.file(), m.line(), m.key_path("E_J_per_mol"),
                     "missing required key in [mortar]; expected an activation energy > 0 (J/mol) "
                     "or a [mortar.mix] table to compute it with Eq 2");
  // Values valid one by one but not together: the derived rates (Brownian aN from N, eta_Pa_s
  // and T_C; hydration beta from t_i_min, E and T_C) and Eq 2's E, named by the key to change.
  if (const auto problems = kinetics::parameter_problems(p); !problems.empty()) {
    const std::string& first = problems.front();
    const auto colon = first.find(": ");
    const std::string key = colon == std::string::npos ? std::string() : first.substr(0, colon);
    const std::string what = colon == std::string::npos ? first : first.substr(colon + 2);
    m.fail(key, "expected values whose rates are in the verified numerical domain: " + what);
  }
  m.finish();
}

// t: the time after mixing where this segment starts (s); kappa_over_cos: κ/cos θ_cm0 of the
// mortar, for the shear rate's c = κ γ̇ / cos θ_cm0.
Segment read_segment(TableReader& s, std::vector<std::string>& assumptions, double t,
                     double kappa_over_cos) {
  Segment seg;
  const std::string dkey = s.exactly_one_of({"duration_s", "duration_min"});
  seg.duration_s =
      dkey == "duration_s"
          ? s.number("duration_s", closed_range(dom::min_segment_duration_s,
                                                dom::max_time_after_mixing_s, "a duration", " s"))
          : 60.0 * s.number("duration_min",
                            closed_range(dom::min_segment_duration_s / 60.0,
                                         dom::max_time_after_mixing_s / 60.0, "a duration", " min"));
  if (!(t + seg.duration_s <= dom::max_time_after_mixing_s))
    s.fail(dkey, "expected a schedule within " + g(dom::max_time_after_mixing_s) +
                     " s after mixing (the verified numerical domain); this segment would end at " +
                     g(t + seg.duration_s) + " s");
  const auto rate = closed_range(0.0, dom::max_shear_rate_per_s, "a shear rate", " 1/s");
  const double max_rpm = dom::max_shear_rate_per_s / shear_rate_from_rpm(1.0);
  const auto rpm = closed_range(0.0, max_rpm, "a rotor speed", " rpm (a shear rate up to " +
                                                                g(dom::max_shear_rate_per_s) + " 1/s)");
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
  // c = κ γ̇ / cos θ_cm0 beyond the verified domain: named at the larger end of a ramp.
  for (const auto& [key, value] : {std::pair{start_key, seg.shear_rate_start_per_s},
                                   std::pair{end_key, seg.shear_rate_end_per_s}}) {
    const double c = kappa_over_cos * value;
    if (key && !(c <= dom::max_shear_c_per_s))
      s.fail(*key, "expected a shear rate whose deflocculation rate c = kappa * shear_rate / "
                   "cos_theta_cm0 is at most " + g(dom::max_shear_c_per_s) +
                   " 1/s (the verified numerical domain: every floc broken within " +
                   g(1.0 / dom::max_shear_c_per_s) + " s); " + g(value) + " 1/s gives c = " +
                   g(c) + " 1/s with kappa/cos_theta_cm0 = " + g(kappa_over_cos) +
                   "; lower the shear rate (at most " + g(dom::max_shear_c_per_s / kappa_over_cos) +
                   " 1/s for this mortar) or kappa");
  }
  seg.label = s.string_or("label", label_default);
  s.finish();
  return seg;
}

// The number of output rows (kinetics_output_times) and their memory, estimated before any is
// made: a row every interval_s would otherwise grow without bound (duration_min = 1e300) or end
// in bad_alloc (interval_s = 1e-6 over hours).
void check_output_rows(const KineticsScenario& sc, TableReader& where) {
  double rows = 1.0 + static_cast<double>(sc.output.times_s.size());
  for (const auto& seg : sc.schedule.segments)
    rows += sc.output.interval_s ? std::ceil(seg.duration_s / *sc.output.interval_s) : 1.0;
  if (rows <= dom::max_output_rows) return;
  const double gb = rows * dom::bytes_per_output_row / 1e9;
  const std::string problem =
      "expected at most " + g(dom::max_output_rows) + " output rows (about " +
      g(dom::max_output_rows * dom::bytes_per_output_row / 1e9) + " GB in memory and on disk); "
      "this scenario would make " + g(rows) + " rows (about " + g(gb) + " GB)";
  // Rows without any interval: the start, one per segment end and the extra times.
  const double base = 1.0 + static_cast<double>(sc.schedule.segments.size()) +
                      static_cast<double>(sc.output.times_s.size());
  if (sc.output.interval_s && base < dom::max_output_rows) {
    const double total = sc.schedule.t_end_s() - sc.schedule.t_start_s;
    where.fail("interval_s",
               problem + "; use interval_s >= " + g(total / (dom::max_output_rows - base)) + " s");
  }
  if (!sc.output.times_s.empty() && static_cast<double>(sc.schedule.segments.size()) + 1.0 < dom::max_output_rows)
    where.fail(where.has("times_s") ? "times_s" : "times_min", problem);
  where.fail("schedule", problem + " (one per [[schedule]] entry)");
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
    sc.ode.rtol = ode->number_or(
        "rtol", sc.ode.rtol,
        closed_range(dom::min_rtol, dom::max_rtol, "a relative tolerance", " (the verified numerical domain)"));
    sc.ode.closed_form_rests = ode->boolean_or("closed_form_rests", sc.ode.closed_form_rests);
    sc.ode.closed_form_shear = ode->boolean_or("closed_form_shear", sc.ode.closed_form_shear);
    sc.ode.atol = ode->number_or(
        "atol", sc.ode.atol,
        closed_range(dom::min_atol, dom::max_atol, "an absolute tolerance",
                     " on fractions N_x/N (the verified numerical domain; audit D8: <= 1e-14)"));
    ode->finish();
  }

  // The schedule starts at t_start after mixing (0: right after mixing, N_d = N_d0).
  const auto tkey = root.which_of({"t_start_s", "t_start_min"});
  if (tkey == "t_start_s")
    sc.schedule.t_start_s = root.number(
        "t_start_s", closed_range(0.0, dom::max_time_after_mixing_s, "a time after mixing", " s"));
  if (tkey == "t_start_min")
    sc.schedule.t_start_s =
        60.0 * root.number("t_start_min", closed_range(0.0, dom::max_time_after_mixing_s / 60.0,
                                                       "a time after mixing", " min"));

  auto segments = root.tables("schedule");
  const double kappa_over_cos = sc.parameters.kappa / sc.parameters.cos_theta_cm0;
  double t_segment = sc.schedule.t_start_s;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    sc.schedule.segments.push_back(
        read_segment(segments[i], sc.assumptions, t_segment, kappa_over_cos));
    t_segment += sc.schedule.segments.back().duration_s;
  }

  if (auto out = root.optional_table("output")) {
    reject_top_level_keys(*out);
    if (auto iv = out->optional_number(
            "interval_s", closed_range(dom::min_segment_duration_s, dom::max_time_after_mixing_s,
                                       "an interval", " s")))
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
    check_output_rows(sc, *out);
    out->finish();
  } else {
    check_output_rows(sc, root);
  }
  root.finish();
  return sc;
}

KineticsScenario read_kinetics_scenario(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    std::string found;
    for (const auto& e : std::filesystem::directory_iterator(file, ec))
      if (e.path().extension() == ".toml") found += (found.empty() ? "" : ", ") + e.path().filename().string();
    throw InputError(file.string(), std::nullopt, "",
                     "is a directory, not a scenario file; give a TOML scenario file (docs/SCENARIO.md)" +
                         (found.empty() ? std::string(", e.g. scenes/default.toml")
                                        : "; this directory holds " + found));
  }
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

kinetics::PopulationOptions population_options(const KineticsOdeSettings& s) {
  kinetics::PopulationOptions o;
  o.reflocculate = s.reflocculate;
  o.hydration_draw = s.hydration_draw == "proportional" ? kinetics::HydrationDraw::proportional
                                                       : kinetics::HydrationDraw::flocculated;
  o.rtol = s.rtol;
  o.atol = s.atol;
  o.closed_form_rests = s.closed_form_rests;
  o.closed_form_shear = s.closed_form_shear;
  return o;
}

}  // namespace thixodem::io
