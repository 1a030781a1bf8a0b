#pragma once
// What the checkpoint section and the summary of every coupled test (the viscometer, the flow
// table) hold alike: the coupled sample's state (the population and its macro-step count) and
// the settling's result. Each test's own progress is written by its run (coupled_run.cpp,
// flowtable_run.cpp) beside these fields, in the same HDF5 group.
#include <H5Cpp.h>

#include <nlohmann/json.hpp>

#include "driver/coupled_sample.hpp"
#include "driver/settle.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

// Attributes t_s, x_h, x_d, x_f, x_d_inert, macro_steps.
void write_sample_state(H5::Group& g, const CoupledSampleState& s);
CoupledSampleState read_sample_state(const H5::Group& g);

// Attributes settle_t_s, settle_steps, settle_kinetic_energy_J, settle_threshold_J,
// settle_converged, settle_wall_s, settle_from_cache.
void write_settle_fields(H5::Group& g, const SettleResult& r, bool from_cache);
SettleResult read_settle_fields(const H5::Group& g, bool& from_cache);

// summary.json's "settle" object: dem_s, steps, converged, from_cache, wall_s,
// kinetic_energy_J, threshold_J.
nlohmann::json settle_summary(const SettleResult& r, bool from_cache);

// What every coupled run knows of itself (each test's run information extends it), and what
// summary.json opens with for every coupled test: test, name, series, units (kinetics,
// shear_model, then `test_units`, the test's own), thixodem_version, git_hash, wall_s,
// particles, threads, dt_s, settle.
struct CoupledRunInfo {
  double wall_s = 0.0;
  std::size_t particles = 0;
  int threads = 1;
  double dt_s = 0.0;
  SettleResult settling;
  bool settle_from_cache = false;
};
nlohmann::json summary_head(const io::CoupledScene& scene, const CoupledRunInfo& info,
                            const nlohmann::json& test_units);

}  // namespace thixodem::driver
