#pragma once
// What a viscometer run reports: summary.json (a stable format other scripts read; docs/CLI.md)
// and the torque table printed at the end of the run.
//
// summary.json: test, series, name, units {kinetics, shear_model, torque, speed, area},
// wall_s, particles, settle {...}, geometry {...}, and `loops`: one entry per test time with
// rest_min, t_start_min, levels [{rpm, direction, torque_Nm (positive magnitude),
// torque_std_Nm, shear_rate_dem_per_s, shear_rate_analytic_per_s, dem_window_s, steady}],
// area_up_Nm_rpm, area_down_Nm_rpm, loop_area_Nm_rpm, loop_area_grids.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "driver/coupled_section.hpp"
#include "driver/settle.hpp"
#include "driver/viscometer_run.hpp"
#include "driver/viscometer_sample.hpp"
#include "io/scene_coupled.hpp"

namespace thixodem::driver {

struct ViscometerRunInfo : CoupledRunInfo {
  ViscometerGeometry geometry;
  double bed_surface_m = 0.0;
};

nlohmann::json viscometer_summary(const io::CoupledScene& scene, const std::vector<TestResult>& tests,
                                  const ViscometerRunInfo& info);
// The torques of every level and test (rows: levels; columns: tests) and the loop areas.
std::string viscometer_torque_table(const std::vector<TestResult>& tests);

}  // namespace thixodem::driver
