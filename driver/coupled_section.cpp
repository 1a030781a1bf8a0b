#include "driver/coupled_section.hpp"

#include "io/hdf5_writer.hpp"
#include "thixodem_version.hpp"

namespace thixodem::driver {
namespace {
double attr(const H5::Group& g, const char* name) { return io::read_number_attribute(g, name); }
void put(H5::Group& g, const char* name, double v) { io::write_attribute(g, name, v); }
}  // namespace

void write_sample_state(H5::Group& g, const CoupledSampleState& s) {
  const kinetics::PopulationState& p = s.population;
  put(g, "t_s", p.t_s);
  put(g, "x_h", p.x_h);
  put(g, "x_d", p.x_d);
  put(g, "x_f", p.x_f);
  put(g, "x_d_inert", p.x_d_inert);
  put(g, "macro_steps", static_cast<double>(s.macro_steps));
}

CoupledSampleState read_sample_state(const H5::Group& g) {
  CoupledSampleState s;
  kinetics::PopulationState& p = s.population;
  p.t_s = attr(g, "t_s");
  p.x_h = attr(g, "x_h");
  p.x_d = attr(g, "x_d");
  p.x_f = attr(g, "x_f");
  p.x_d_inert = attr(g, "x_d_inert");
  s.macro_steps = static_cast<std::uint64_t>(attr(g, "macro_steps"));
  return s;
}

void write_settle_fields(H5::Group& g, const SettleResult& r, bool from_cache) {
  put(g, "settle_t_s", r.t_s);
  put(g, "settle_steps", static_cast<double>(r.steps));
  put(g, "settle_kinetic_energy_J", r.kinetic_energy_J);
  put(g, "settle_threshold_J", r.threshold_J);
  put(g, "settle_converged", r.converged ? 1.0 : 0.0);
  put(g, "settle_wall_s", r.wall_s);
  put(g, "settle_from_cache", from_cache ? 1.0 : 0.0);
}

SettleResult read_settle_fields(const H5::Group& g, bool& from_cache) {
  SettleResult r;
  r.t_s = attr(g, "settle_t_s");
  r.steps = static_cast<std::uint64_t>(attr(g, "settle_steps"));
  r.kinetic_energy_J = attr(g, "settle_kinetic_energy_J");
  r.threshold_J = attr(g, "settle_threshold_J");
  r.converged = attr(g, "settle_converged") != 0.0;
  r.wall_s = attr(g, "settle_wall_s");
  from_cache = attr(g, "settle_from_cache") != 0.0;
  return r;
}

nlohmann::json settle_summary(const SettleResult& r, bool from_cache) {
  return {{"dem_s", r.t_s},
          {"steps", r.steps},
          {"converged", r.converged},
          {"from_cache", from_cache},
          {"wall_s", r.wall_s},
          {"kinetic_energy_J", r.kinetic_energy_J},
          {"threshold_J", r.threshold_J}};
}

nlohmann::json summary_head(const io::CoupledScene& s, const CoupledRunInfo& h, const nlohmann::json& test_units) {
  using nlohmann::json;
  json j;
  j["test"] = to_string(s.test);
  j["name"] = s.name;
  j["series"] = s.series ? json(*s.series) : json(nullptr);
  j["units"] = {{"kinetics", s.kinetics.units == kinetics::UnitReading::si ? "si" : "paper-table"},
                {"shear_model", io::to_string(s.shear_model)}};
  for (const auto& [k, v] : test_units.items()) j["units"][k] = v;
  j["thixodem_version"] = version;
  j["git_hash"] = git_hash;
  j["wall_s"] = h.wall_s;
  j["particles"] = h.particles;
  j["threads"] = h.threads;
  j["dt_s"] = h.dt_s;
  j["settle"] = settle_summary(h.settling, h.settle_from_cache);
  return j;
}

}  // namespace thixodem::driver
