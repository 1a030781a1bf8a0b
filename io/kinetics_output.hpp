#pragma once
// Output of `thixodem kinetics`: the time series of the population model over a schedule,
// written as DIR/kinetics.csv (one row per output time) and DIR/kinetics.h5 (the same columns
// as datasets under /timeseries, the schedule under /segments (its labels as the text dataset
// /segments/labels), and the provenance — thixodem version and git hash as root attributes, the
// full scenario text as the root dataset `scenario`, of any size). Both files are written
// under temporary names and renamed only once both are complete, so a failure never leaves a
// partial result (io::write_atomically).
#include <filesystem>
#include <string>
#include <vector>

#include "io/table.hpp"
#include "kinetics/schedule.hpp"

namespace thixodem::io {

// One row per output time. Fractions x_• = N_•/N; stiffnesses from Eqs 16–17 on x_f; discrete
// counts from Eq 15 (integers summing to N*).
struct KineticsSeries {
  std::vector<double> t_s;
  std::vector<double> x_h, x_d, x_f;
  std::vector<double> k_nt_N_per_m, k_st_N_per_m;
  std::vector<double> shear_rate_per_s;   // shear rate at that time (end of the interval)
  std::vector<int> n_clumped, n_flocculated, n_dispersed;  // Eq 15, sum = N_star
  std::vector<int> segment;  // 1-based index of the segment the row lies in (0: schedule start)
  std::size_t rows() const { return t_s.size(); }
};

// Metadata stored beside the series (HDF5 root attributes).
struct KineticsRunInfo {
  std::string scenario_source;   // file name or "<default scene>"
  std::string scenario_text;     // full text (provenance)
  std::string units;             // "si" | "paper-table"
  std::string mortar_name;
  int series = 0;                // 0: custom mortar
  long long N_star = 0;
  bool reflocculate = true;
  std::string hydration_draw;
  double rtol = 0.0, atol = 0.0;
  double E_used_J_per_mol = 0.0;
  std::vector<std::string> assumptions;
};

// CSV columns, in order: t_s, t_min, segment, shear_rate_per_s, x_h, x_d, x_f, k_nt_N_per_m,
// k_st_N_per_m, n_clumped, n_flocculated, n_dispersed.
Table kinetics_table(const KineticsSeries& series);

// Writes DIR/kinetics.csv and DIR/kinetics.h5 (creates DIR). Returns the two paths.
// trial_kinetics_outputs does at the start of a run what could otherwise only fail at its end:
// creates DIR, writes and removes a temporary there, and writes the HDF5 file of an empty series
// into memory (io::in_memory_file). Throws std::runtime_error (or the filesystem's error).
std::vector<std::filesystem::path> write_kinetics_outputs(const std::filesystem::path& dir,
                                                          const KineticsSeries& series,
                                                          const kinetics::Schedule& schedule,
                                                          const KineticsRunInfo& info);
void trial_kinetics_outputs(const std::filesystem::path& dir, const kinetics::Schedule& schedule,
                            const KineticsRunInfo& info);

}  // namespace thixodem::io
