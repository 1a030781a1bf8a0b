#include "driver/sample_assembly.hpp"

#include <string>

#include "dem/errors.hpp"
#include "io/input_error.hpp"
#include "kinetics/bond_stiffness.hpp"
#include "kinetics/rates.hpp"

namespace thixodem::driver {

dem::BondLaw bond_law_for(const io::CoupledScene& s, double x_f) {
  const kinetics::BondStiffness k = kinetics::bond_stiffness_eq16_17(s.kinetics, x_f);
  dem::BondLaw law;
  law.k_n = k.k_nt_N_per_m;
  law.k_s = k.k_st_N_per_m;
  law.sigma_c = s.bonds.strength_scale * s.bonds.sigma_c_Pa;
  law.tau_c = s.bonds.strength_scale * s.bonds.tau_c_Pa;
  law.radius_coefficient = s.bonds.radius_factor;
  return law;
}

kinetics::PopulationOptions population_options_for(const io::CoupledScene& s) {
  kinetics::PopulationOptions o;
  o.reflocculate = s.shear_model == io::ShearModel::refloc;
  return o;
}

CoupledSampleOptions coupled_sample_options_for(const io::CoupledScene& s) {
  CoupledSampleOptions o;
  o.ode = population_options_for(s);
  o.seed = s.seed;
  o.strain.neighbour_factor = s.coupling.strain_neighbour_factor;
  return o;
}

CoupledParts attach_coupling(dem::World& world, const io::CoupledScene& s,
                             const CoupledSampleOptions& options) {
  CoupledParts c;
  c.bonds = std::make_unique<dem::BondNetwork>(bond_law_for(s, 0.0));
  c.bonds->set_break_log(false);  // the coupled series counts the ends per macro step
  c.clumps = std::make_unique<dem::ClumpSystem>();
  world.set_bonded_law(c.bonds.get());
  world.add_extension(c.clumps.get());
  const kinetics::Rates rates = kinetics::derive_rates(s.kinetics);
  c.sample = std::make_unique<CoupledSample>(world, *c.bonds, *c.clumps, s.kinetics, options,
                                             kinetics::initial_population_state(rates, 0.0));
  return c;
}

void initialize_sample(dem::World& world, const io::CoupledScene& scene) {
  try {
    world.initialize();
  } catch (const dem::SetupError& e) {
    throw io::InputError(scene.source_name, std::nullopt, "sample",
                         std::string("the sample cannot be set up: ") + e.what());
  }
}

}  // namespace thixodem::driver
