#pragma once
// The domains of a contact table's values, shared by the DEM scene reader (io/scene_dem.cpp) and
// the coupled scene reader (io/scene_coupled.cpp), so that both refuse the same values with the
// same words.
#include "io/toml_reader.hpp"

namespace thixodem::io {

// C_n, C_s, rolling_damping: fractions of critical damping; the engine's stability limit
// (dem/timestep.hpp) is derived for 0 <= C < 1 (an over-damped contact never rebounds).
inline NumberRange damping_fraction() {
  return NumberRange{0.0, true, 1.0, false, {}}.described_as("a fraction of critical damping in [0, 1)");
}

// rolling_friction μ_r (dem/contact_law_rolling.hpp): above 1 the rolling moment could exceed the
// moment R* f_n of the normal force about the contact's edge, which no physical contact resists.
inline NumberRange rolling_friction_range() {
  return NumberRange{0.0, true, 1.0, true, {}}.described_as("a rolling resistance coefficient in [0, 1] (0: none)");
}

}  // namespace thixodem::io
