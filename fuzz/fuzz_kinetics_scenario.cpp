// libFuzzer target: a kinetics scenario (docs/SCENARIO.md) read from arbitrary text, then
// everything `thixodem kinetics` checks before it integrates: the library's parameter check, the
// rates and the output rows. Any input must end in a scenario or an io::InputError; anything
// else (another exception, a crash, a sanitizer report, a hang) is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "io/input_error.hpp"
#include "io/scenario_kinetics.hpp"
#include "kinetics/parameters.hpp"
#include "kinetics/rates.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto sc = thixodem::io::parse_kinetics_scenario(text, "fuzz.toml");
    if (!thixodem::kinetics::parameter_problems(sc.parameters).empty()) return 0;
    (void)thixodem::kinetics::derive_rates(sc.parameters);
    (void)thixodem::io::kinetics_output_times(sc);
  } catch (const thixodem::io::InputError&) {
  }
  return 0;
}
