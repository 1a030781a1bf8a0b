#pragma once
// The two ways the engine fails.
//  * SetupError: the world as described cannot be simulated (zero/negative radius, density or
//    stiffness, overlapping initial particles beyond the tolerance, a particle outside the
//    walls that contain it, a time step above the critical one). Thrown before the first
//    step. The command line maps it to exit status 2 (bad input), like io::InputError.
//  * SimulationError: the run went wrong (a NaN/Inf in a particle state, a particle that left
//    the domain). Carries the step, the particle and a multi-line diagnostic (its last
//    contacts) so the cause can be found without a debugger.
#include <cstdint>
#include <stdexcept>
#include <string>

namespace thixodem::dem {

class SetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class SimulationError : public std::runtime_error {
 public:
  SimulationError(std::string summary, std::uint64_t step, std::uint32_t particle_id,
                  std::string details)
      : std::runtime_error(summary + "\n" + details),
        step_(step),
        particle_id_(particle_id),
        details_(std::move(details)) {}

  std::uint64_t step() const noexcept { return step_; }
  std::uint32_t particle_id() const noexcept { return particle_id_; }  // persistent id
  const std::string& details() const noexcept { return details_; }

 private:
  std::uint64_t step_;
  std::uint32_t particle_id_;
  std::string details_;
};

}  // namespace thixodem::dem
