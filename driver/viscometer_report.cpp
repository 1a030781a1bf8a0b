#include "driver/viscometer_report.hpp"

#include "driver/coupled_section.hpp"

#include <cmath>
#include <cstdio>


namespace thixodem::driver {

nlohmann::json viscometer_summary(const io::CoupledScene& s, const std::vector<TestResult>& tests,
                                  const ViscometerRunInfo& info) {
  using nlohmann::json;
  json j = summary_head(s, info, {{"torque", "N m"}, {"speed", "rpm"}, {"area", "N m rpm"},
                                 {"grid", "50 uN m x 0.5 rpm = 25 uN m rpm"}});
  j["geometry"] = {{"beaker_inner_diameter_mm", s.beaker.inner_diameter_m * 1e3},
                   {"rotor_diameter_mm", s.rotor.diameter_m * 1e3},
                   {"rotor_thickness_mm", s.rotor.thickness_m * 1e3},
                   {"rotor_elements", s.rotor.elements},
                   {"disc_height_mm", info.geometry.disc_z_m * 1e3},
                   {"bed_surface_mm", info.bed_surface_m * 1e3},
                   {"immersion_mm", (info.bed_surface_m - info.geometry.disc_z_m) * 1e3},
                   {"immersion_requested_mm", s.rotor.immersion_m * 1e3}};
  json loops = json::array();
  for (const TestResult& t : tests) {
    json levels = json::array();
    for (const LevelResult& l : t.levels)
      levels.push_back({{"rpm", l.rpm},
                        {"direction", to_string(l.direction)},
                        {"torque_Nm", l.torque_Nm},
                        {"torque_std_Nm", l.torque_std_Nm},
                        {"torque_sem_Nm", std::isfinite(l.torque_sem_Nm) ? json(l.torque_sem_Nm) : json(nullptr)},
                        {"dem_rpm", l.dem_rpm},
                        {"shear_rate_dem_per_s", l.shear_rate_dem_per_s},
                        {"shear_rate_analytic_per_s", l.shear_rate_analytic_per_s},
                        {"dem_window_s", l.dem_window_s},
                        {"steady", l.steady}});
    loops.push_back({{"rest_min", t.rest_min},
                     {"t_start_min", t.t_start_min},
                     {"levels", levels},
                     {"area_up_Nm_rpm", t.areas.up_Nm_rpm},
                     {"area_down_Nm_rpm", t.areas.down_Nm_rpm},
                     {"loop_area_Nm_rpm", t.areas.loop_Nm_rpm},
                     {"loop_area_grids", t.areas.loop_grids}});
  }
  j["loops"] = loops;
  return j;
}

std::string viscometer_torque_table(const std::vector<TestResult>& tests) {
  std::string out;
  char b[160];
  out += "torque (uN m) per level +- its standard error (batch means; ? = too short a window to say)\n"
         "columns: rest time\n   rpm  dir ";
  for (const TestResult& t : tests) {
    std::snprintf(b, sizeof b, " %10.0f min", t.rest_min);
    out += b;
  }
  out += "\n";
  const std::size_t n = tests.empty() ? 0 : tests.front().levels.size();
  for (std::size_t k = 0; k < n; ++k) {
    const LevelResult& l0 = tests.front().levels[k];
    std::snprintf(b, sizeof b, "%6.1f %4s ", l0.rpm, to_string(l0.direction));
    out += b;
    for (const TestResult& t : tests) {
      const LevelResult& l = t.levels.at(k);
      if (std::isfinite(l.torque_sem_Nm))
        std::snprintf(b, sizeof b, " %8.1f%s±%-5.0f", l.torque_Nm * 1e6, l.steady ? " " : "*",
                      l.torque_sem_Nm * 1e6);
      else
        std::snprintf(b, sizeof b, " %8.1f%s±%-5s", l.torque_Nm * 1e6, l.steady ? " " : "*", "?");
      out += b;
    }
    out += "\n";
  }
  out += "loop area (uN m rpm) ";
  for (const TestResult& t : tests) {
    std::snprintf(b, sizeof b, " %14.1f", t.areas.loop_Nm_rpm * 1e6);
    out += b;
  }
  out += "\nloop area (grids)    ";
  for (const TestResult& t : tests) {
    std::snprintf(b, sizeof b, " %14.2f", t.areas.loop_grids);
    out += b;
  }
  out += "\n(* = the torque was not steady within the level's DEM window)\n";
  return out;
}

}  // namespace thixodem::driver
