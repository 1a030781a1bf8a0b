#pragma once
// Output of a DEM run (docs/DEM_IO.md "Output"): per run ONE HDF5 file, an XDMF sidecar for
// ParaView and the time series as CSV, all three under DIR:
//
//   DIR/dem.h5               root attributes: thixodem_version, git_hash, scenario (the scene
//                            text), scene_source, scene_name, status ("complete" | "faulted"),
//                            units, particle_rows, particles, dt_s, dt_crit_s, dt_ratio,
//                            dt_limited_by, threads, steps, t_end_s, snapshot_count (+ fault_*
//                            attributes on a fault)
//     /timeseries/<column>   one 1-D dataset per CSV column (dem_timeseries_columns)
//     /walls/<name>/         t_s, force_N (n×3), torque_Nm (n×3), torque_axis_Nm, omega_rad_s,
//                            contacts, work_J, axis; attributes name, index, elements
//     /snapshots/NNNNNN/     position_m (N×3), velocity_m_s (N×3), omega_rad_s (N×3),
//                            radius_m, class_id, id, clump (rows by persistent id), attributes
//                            time_s, step;  walls/ vertices_m (V×3), triangles (T×3), wall_set
//                            (the walls tessellated for viewing)
//   DIR/dem.xdmf             XDMF 2: a Temporal collection with, per snapshot, a Spatial
//                            collection of the particles (Polyvertex, colourable by class_id,
//                            radius, velocity, ...), the walls (Triangle) and any hook grids
//   DIR/dem_timeseries.csv   the same columns as /timeseries
//
// Safety for long runs: during the run the HDF5 file lives under a temporary name in DIR
// (io::temporary_name_for) and is flushed after every snapshot; the three result files appear
// (renamed) only when the run ends. A run that throws (bad input, I/O error, interrupted)
// leaves no result file: the destructor removes the temporary. A NaN/Inf fault
// (dem::SimulationError) is a result, not a crash: finish_faulted() writes the time series up
// to the last good row and the fault diagnostic (step, particle, its last contacts), and
// renames the files with status = "faulted", so the last good snapshot stays on disk.
#include <H5Cpp.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dem/errors.hpp"
#include "dem/world.hpp"
#include "io/table.hpp"

namespace thixodem::io {

// A hook for what other modules add to each snapshot (bonds, clumps: io/bonds_clumps_h5.hpp).
// Particle rows in a snapshot are ordered by persistent id (io::ParticleRows::by_id there).
struct DemSnapshotXdmf {
  std::string particle_attributes;  // extra <Attribute Center="Node"> elements of the particle grid
  std::string grids;                // extra <Grid> elements of this time step ("" = none)
};
class DemSnapshotHook {
 public:
  virtual ~DemSnapshotHook() = default;
  // Write into `snapshot` (the group /snapshots/NNNNNN, already holding the particle datasets).
  // `h5_name` is how the XDMF names the HDF5 file, `snapshot_path` the group's HDF5 path
  // ("/snapshots/000003"), `particles` the particle row count.
  virtual DemSnapshotXdmf write(H5::Group& snapshot, const dem::World& world,
                                const std::string& h5_name, const std::string& snapshot_path,
                                std::size_t particles) = 0;
};

struct DemOutputInfo {
  std::string scene_text;    // stored as the `scenario` attribute (io::write_provenance)
  std::string scene_source;  // file name
  std::string scene_name;
  bool write_wall_geometry = true;  // tessellated walls in every snapshot (for ParaView)
};

// Names of the files of a run in DIR.
struct DemOutputFiles {
  std::filesystem::path h5, xdmf, csv;
};
DemOutputFiles dem_output_files(const std::filesystem::path& dir);

// The time-series columns: t_s, step, E_kin_translational_J, E_kin_rotational_J,
// E_gravitational_J, E_elastic_J, E_total_J, wall_work_J, E_total_minus_wall_work_J,
// contacts_particle_particle, contacts_particle_wall, max_overlap_ratio, z_top_m, rebuilds,
// and per wall set W (name with any character outside [A-Za-z0-9_] replaced by '_'):
// W_F_x_N, W_F_y_N, W_F_z_N, W_T_x_Nm, W_T_y_Nm, W_T_z_Nm, W_T_axis_Nm, W_omega_rad_s,
// W_contacts, W_work_J. Loads are those the particles put ON the wall in the last contact
// pass; torques about the set's axis point; T_axis = T · axis.
std::vector<std::string> dem_timeseries_columns(const dem::World& world);
std::vector<double> dem_timeseries_row(const dem::World& world);
inline constexpr std::size_t dem_timeseries_first_wall_column = 14;
inline constexpr std::size_t dem_timeseries_columns_per_wall = 10;

class DemOutput {
 public:
  // Creates DIR and opens the temporary HDF5 file. Throws std::runtime_error on I/O errors.
  DemOutput(const std::filesystem::path& dir, const dem::World& world, DemOutputInfo info);
  ~DemOutput();  // not finished: closes and removes the temporary
  DemOutput(const DemOutput&) = delete;
  DemOutput& operator=(const DemOutput&) = delete;

  void add_hook(DemSnapshotHook* hook);  // not owned; must outlive the output

  void record(const dem::World& world);    // one time-series row (the current state)
  // A restarted run (io/dem_checkpoint.hpp): the rows recorded before its checkpoint, given
  // before any record() of this output. std::invalid_argument if the columns are not this
  // world's; std::logic_error if rows exist. last_record_step() keeps counting this output's
  // own records only.
  void resume_rows(const Table& earlier);
  void snapshot(const dem::World& world);  // one snapshot group, then flush

  // Writes the time series and the closing attributes, renames the three files into place.
  DemOutputFiles finish(const dem::World& world);
  DemOutputFiles finish_faulted(const dem::World& world, const dem::SimulationError& fault);

  const Table& timeseries() const { return series_; }
  std::size_t snapshot_count() const { return snapshots_.size(); }
  std::uint64_t last_snapshot_step() const { return snapshots_.empty() ? 0 : snapshots_.back().step; }
  std::uint64_t last_record_step() const { return last_record_step_; }
  bool has_records() const { return series_.rows() > 0; }
  const std::filesystem::path& temporary_h5() const { return tmp_h5_; }
  const DemOutputFiles& files() const { return files_; }

 private:
  struct SnapshotEntry {
    std::string path;  // "/snapshots/000003"
    double t = 0.0;
    std::uint64_t step = 0;
    std::size_t particles = 0;
    std::size_t wall_vertices = 0, wall_triangles = 0;
    DemSnapshotXdmf extra;
  };
  DemOutputFiles close_and_publish(const dem::World& world, const std::string& status,
                                   const dem::SimulationError* fault);
  std::string xdmf_text() const;

  DemOutputFiles files_;
  std::filesystem::path tmp_h5_;
  DemOutputInfo info_;
  std::unique_ptr<H5::H5File> file_;
  Table series_;
  std::uint64_t last_record_step_ = 0;
  std::vector<SnapshotEntry> snapshots_;
  std::vector<DemSnapshotHook*> hooks_;
  bool done_ = false;
};

// ---- the run loop (used by `thixodem dem`; tests drive it with a fault injector) ----------

struct DemRunPlan {
  std::uint64_t steps = 0;           // steps to run from the world's current state
  std::uint64_t snapshot_every = 0;  // 0 = first and last only
  std::uint64_t record_every = 1;    // time-series row every this many steps
};

struct DemRunProgress {
  std::uint64_t steps_done = 0, steps_total = 0;
  double t_s = 0.0, t_end_s = 0.0;
  double wall_s = 0.0;  // of stepping since the start of the run
  double steps_per_s = 0.0;
  double eta_s = 0.0;
};

struct DemRunCallbacks {
  // Called about every `progress_interval_s` of stepping time, and at the end (never when null).
  std::function<void(const DemRunProgress&)> progress;
  double progress_interval_s = 1.0;
  // Called before every step when set (tests inject a NaN through World::particles()); the
  // loop then steps one step at a time.
  std::function<void(dem::World&)> before_step;
};

struct DemRunResult {
  bool faulted = false;
  std::string fault_message;  // SimulationError::what()
  std::uint64_t fault_step = 0;
  std::uint32_t fault_particle_id = 0;
  std::uint64_t steps_done = 0;
  double wall_s = 0.0;  // of stepping only (output excluded)
  DemOutputFiles files;
};

// Records the current state (row + snapshot), runs plan.steps steps writing rows and snapshots
// on schedule, records the final state, and finishes the output (finish_faulted on a NaN/Inf
// fault: the loop stops at once and reports it in the result instead of throwing).
// It is run_dem_with_checkpoints (io/dem_checkpoint.hpp) without checkpoints: one time loop.
DemRunResult run_dem(dem::World& world, DemOutput& output, const DemRunPlan& plan,
                     const DemRunCallbacks& callbacks = {});

}  // namespace thixodem::io
