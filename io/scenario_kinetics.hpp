#pragma once
// The kinetics scenario format (TOML; specification and examples in docs/SCENARIO.md): a mortar
// (Tables 2 and 4, or one of the paper's three series with overrides), the unit reading, the ODE
// options, a piecewise rest/shear schedule and what to write. read_kinetics_scenario() checks
// everything a user can get wrong and throws io::InputError naming file, line, key and what was
// expected; the values it returns are then valid for the kinetics library.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "kinetics/parameters.hpp"
#include "kinetics/population_ode.hpp"
#include "kinetics/schedule.hpp"

namespace thixodem::io {

// [ode]: options of the population ODE (audit A4) integrated over the schedule.
struct KineticsOdeSettings {
  bool reflocculate = true;                   // shear-dispersed particles re-flocculate (default, A4)
  std::string hydration_draw = "flocculated"; // "flocculated" (reproduces Eqs 1/3/4) | "proportional"
  double rtol = 1e-8;
  double atol = 1e-14;                        // on fractions x = N_•/N (audit D8: <= 1e-14)
  // Exact segment solutions where they apply (fall back to CVODE where not; docs/KINETICS.md):
  bool closed_form_rests = true;    // rest segments: Brownian + hydration closed form
  bool closed_form_shear = false;   // constant-shear segments with reflocculation (Airy functions)
};

// [output]: which times get a row, and the discrete-particle total of Eq 15.
struct KineticsOutputSettings {
  std::optional<double> interval_s;  // a row every interval_s inside each segment (absent: none)
  std::vector<double> times_s;       // extra rows at these elapsed times after mixing, s
  std::int64_t N_star = 5903;        // total discrete particles (Eq 15; 5903 = §3.3 viscometer)
};

struct KineticsScenario {
  std::string source_name;            // the file as the user named it, or "<default scene>"
  std::string text;                   // the full scenario text (stored in kinetics.h5)
  std::optional<int> series;          // 1, 2 or 3 when the mortar started from paper_series()
  kinetics::KineticParameters parameters;
  kinetics::Schedule schedule;        // t_start_s + segments (>= 1, each duration > 0)
  KineticsOdeSettings ode;
  KineticsOutputSettings output;
  std::vector<std::string> assumptions;  // e.g. the rpm -> shear-rate conversion, when used
};

// The population ODE options of a scenario's [ode] table (how `thixodem kinetics` and the
// calibration's kinetics evaluator run it).
kinetics::PopulationOptions population_options(const KineticsOdeSettings& ode);

class TableReader;
// The mortar of a scenario's root table: `series` (1, 2, 3: the paper's Tables 2 and 4, then
// [mortar] keys override) and/or a [mortar] table, and `units`; sets `series` when given. Shared
// by kinetics scenarios and coupled scenes. Throws io::InputError.
kinetics::KineticParameters read_kinetic_parameters(TableReader& root, std::optional<int>& series);

// Reads and validates a scenario file. Throws io::InputError on any problem.
KineticsScenario read_kinetics_scenario(const std::filesystem::path& file);
// Same, from text; `source_name` names the "file" in messages.
KineticsScenario parse_kinetics_scenario(std::string text, std::string source_name);

// B-type viscometer rotor speed -> shear rate. ASSUMPTION (audit B4): the rotor turns in a wide
// beaker whose geometry the paper does not give, so the shear rate at the rotor is taken as
// gamma_dot ≈ 2·omega = 2 · (2π · rpm / 60) 1/s: 0.105 1/s at 0.5 rpm, 2.094 1/s at 10 rpm.
double shear_rate_from_rpm(double rpm);
inline constexpr const char* rpm_assumption =
    "rotor speed converted with gamma_dot = 2*omega = 4*pi*rpm/60 1/s (rotor in a wide beaker; "
    "the paper does not give the viscometer geometry; audit B4)";

// Elapsed times after mixing (s) that get an output row: the schedule start, every segment
// end, every interval_s inside each segment, and output.times_s; sorted, duplicates (within
// 1e-9 s) removed.
std::vector<double> kinetics_output_times(const KineticsScenario& scenario);

}  // namespace thixodem::io
