// libFuzzer target: the scene of a coupled run (`thixodem run`, docs/COUPLING.md) read from
// arbitrary text, then its numerical domain (check_coupled_domain, and check_coupled_steps for a
// range of time steps). Any input must end in a scene or an io::InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "io/input_error.hpp"
#include "io/scene_coupled.hpp"
#include "io/scene_coupled_domain.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace thixodem;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const io::CoupledScene scene = io::parse_coupled_scene(text, "fuzz.toml");
    (void)io::rest_times_problem(scene);
    io::check_coupled_domain(scene);
    for (double dt : {1e-9, 1e-6, 1e-4}) io::check_coupled_steps(scene, dt);
  } catch (const io::InputError&) {
  }
  return 0;
}
