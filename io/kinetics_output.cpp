#include "io/kinetics_output.hpp"

#include <H5Cpp.h>

#include <cmath>
#include <string>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/hdf5_writer.hpp"

namespace thixodem::io {
namespace {

std::vector<double> as_double(const std::vector<int>& v) { return {v.begin(), v.end()}; }

void check_lengths(const KineticsSeries& s) {
  const std::size_t n = s.rows();
  const bool ok = s.x_h.size() == n && s.x_d.size() == n && s.x_f.size() == n &&
                  s.k_nt_N_per_m.size() == n && s.k_st_N_per_m.size() == n &&
                  s.shear_rate_per_s.size() == n && s.n_clumped.size() == n &&
                  s.n_flocculated.size() == n && s.n_dispersed.size() == n &&
                  s.segment.size() == n;
  if (!ok) throw std::logic_error("KineticsSeries: columns of different lengths");
}

void write_h5(H5::H5File& file, const KineticsSeries& s, const kinetics::Schedule& schedule,
              const KineticsRunInfo& info) {
  write_provenance(file, info.scenario_text);
  write_attribute(file, "scenario_source", info.scenario_source);
  write_attribute(file, "units", info.units);
  write_attribute(file, "mortar", info.mortar_name);
  write_attribute(file, "series", static_cast<double>(info.series));
  write_attribute(file, "N_star", static_cast<double>(info.N_star));
  write_attribute(file, "ode_reflocculate", info.reflocculate ? std::string("true") : "false");
  write_attribute(file, "ode_hydration_draw", info.hydration_draw);
  write_attribute(file, "ode_rtol", info.rtol);
  write_attribute(file, "ode_atol", info.atol);
  write_attribute(file, "E_used_J_per_mol", info.E_used_J_per_mol);
  std::string assumptions;
  for (const auto& a : info.assumptions) assumptions += (assumptions.empty() ? "" : "\n") + a;
  write_attribute(file, "assumptions", assumptions);

  H5::Group ts = file.createGroup("/timeseries");
  const Table t = kinetics_table(s);
  for (std::size_t i = 0; i < t.names.size(); ++i) {
    const std::string& name = t.names[i];
    if (name == "segment") {
      write_dataset(ts, name, s.segment);
    } else if (name == "n_clumped") {
      write_dataset(ts, name, s.n_clumped);
    } else if (name == "n_flocculated") {
      write_dataset(ts, name, s.n_flocculated);
    } else if (name == "n_dispersed") {
      write_dataset(ts, name, s.n_dispersed);
    } else {
      write_dataset(ts, name, t.columns[i]);
    }
  }

  H5::Group seg = file.createGroup("/segments");
  std::vector<double> start, end, g0, g1;
  std::string labels;
  double t0 = schedule.t_start_s;
  for (const auto& sg : schedule.segments) {
    start.push_back(t0);
    t0 += sg.duration_s;
    end.push_back(t0);
    g0.push_back(sg.shear_rate_start_per_s);
    g1.push_back(sg.shear_rate_end_per_s);
    labels += (labels.empty() ? "" : "\n") + sg.label;
  }
  write_dataset(seg, "t_start_s", start);
  write_dataset(seg, "t_end_s", end);
  write_dataset(seg, "shear_rate_start_per_s", g0);
  write_dataset(seg, "shear_rate_end_per_s", g1);
  write_text(seg, "labels", labels);  // one label per line, in segment order (a dataset: any size)
}

}  // namespace

Table kinetics_table(const KineticsSeries& s) {
  check_lengths(s);
  Table t;
  std::vector<double> t_min(s.t_s.size());
  for (std::size_t i = 0; i < s.t_s.size(); ++i) t_min[i] = s.t_s[i] / 60.0;
  t.add_column("t_s", s.t_s);
  t.add_column("t_min", t_min);
  t.add_column("segment", as_double(s.segment));
  t.add_column("shear_rate_per_s", s.shear_rate_per_s);
  t.add_column("x_h", s.x_h);
  t.add_column("x_d", s.x_d);
  t.add_column("x_f", s.x_f);
  t.add_column("k_nt_N_per_m", s.k_nt_N_per_m);
  t.add_column("k_st_N_per_m", s.k_st_N_per_m);
  t.add_column("n_clumped", as_double(s.n_clumped));
  t.add_column("n_flocculated", as_double(s.n_flocculated));
  t.add_column("n_dispersed", as_double(s.n_dispersed));
  return t;
}

std::vector<std::filesystem::path> write_kinetics_outputs(const std::filesystem::path& dir,
                                                          const KineticsSeries& series,
                                                          const kinetics::Schedule& schedule,
                                                          const KineticsRunInfo& info) {
  const auto csv = dir / "kinetics.csv";
  const auto h5 = dir / "kinetics.h5";
  const Table table = kinetics_table(series);
  // No non-finite number reaches a result file (the integrator refuses to produce one; this is
  // the last line): nothing is written then.
  for (std::size_t c = 0; c < table.names.size(); ++c)
    for (std::size_t r = 0; r < table.columns[c].size(); ++r)
      if (!std::isfinite(table.columns[c][r]))
        throw std::runtime_error("kinetics output: " + table.names[c] + " in row " +
                                 std::to_string(r + 1) + " is not finite; nothing written to " +
                                 dir.string());
  const std::string text = to_csv(table);
  std::filesystem::create_directories(dir);
  // Nested: the HDF5 file is completed and renamed inside the CSV's write, so a failure in
  // either removes both temporaries and leaves no result file of this run.
  write_atomically(csv, [&](const std::filesystem::path& tmp_csv) {
    write_file_checked(tmp_csv, text.data(), text.size());
    write_h5_atomically(h5, [&](H5::H5File& file) { write_h5(file, series, schedule, info); });
  });
  return {csv, h5};
}

void trial_kinetics_outputs(const std::filesystem::path& dir, const kinetics::Schedule& schedule,
                            const KineticsRunInfo& info) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path probe = temporary_name_for(dir / "kinetics.csv");
  write_file_checked(probe, "", 0);  // the directory takes files (WriteError names why not)
  std::filesystem::remove(probe);
  try {
    H5::Exception::dontPrint();
    H5::H5File file = in_memory_file("trial_kinetics_" + probe.filename().string() + ".h5");
    write_h5(file, KineticsSeries{}, schedule, info);
    file.close();
  } catch (const H5::Exception& e) {
    throw std::runtime_error("HDF5 error in a trial write of " + (dir / "kinetics.h5").string() +
                             " (before the run): " + e.getDetailMsg());
  }
}

}  // namespace thixodem::io
