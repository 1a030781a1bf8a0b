#pragma once
// Output of a DEM run (docs/DEM_IO.md "Output"), appended as the run goes:
//
//   DIR/dem.h5               the index: root attributes thixodem_version, git_hash, scene_source,
//                            scene_name, status ("running" | "complete" | "faulted" |
//                            "interrupted"), units, particle_rows, layout, run_id, particles,
//                            dt_s, dt_crit_s, dt_ratio, dt_limited_by, threads, steps, t_end_s,
//                            snapshot_count, publications (+ fault_* attributes on a fault);
//                            the dataset scenario (the scene text, any size)
//     /timeseries/<column>   one 1-D dataset per CSV column (dem_timeseries_columns): a virtual
//                            dataset over the row files
//     /walls/<name>/         t_s, force_N (n×3), torque_Nm (n×3), torque_axis_Nm, omega_rad_s,
//                            contacts, work_J (virtual, the same rows), axis; attributes name,
//                            index, elements
//     /snapshots/NNNNNN      an external link to the group in the part that holds it:
//                            position_m (N×3), velocity_m_s (N×3), omega_rad_s (N×3), radius_m,
//                            class_id, id, clump (rows by persistent id), attributes time_s,
//                            step; walls/ vertices_m (V×3), triangles (T×3), wall_set
//     /<series>/<column>     a further series (DemOutputInfo::extra_series), virtual as well
//   DIR/dem_parts/RUN-NNNNNN.h5   the parts: the snapshots taken between two publications
//   DIR/dem_parts/RUN-rows-NNNNNN.h5   the time-series rows, in O(log publications) files
//                            (merged as the run goes); every file of dem_parts/ complete and
//                            never changed once it has its name
//   DIR/dem.xdmf             XDMF 2 over dem.h5: a Temporal collection with, per snapshot, a
//                            Spatial collection of the particles (Polyvertex), the walls
//                            (Triangle) and any hook grids
//   DIR/dem_timeseries.csv   the same columns as /timeseries, appended at each publication
//                            (DIR/<series>.csv for a further series)
//
// Safety (why the output is made of parts; docs/DEM_IO.md "Safety"): HDF5 1.10 does not keep a
// file that is being changed in place readable when the process dies (its metadata cache
// writes dirty entries at any time, a flush is not atomic, and SWMR, which orders the writes,
// leaves a flag that refuses a plain open until h5clear). So no HDF5 file under its final name
// is ever changed in place: snapshots go into the live part under a temporary name; publish()
// closes it and renames it into place, writes the new rows as a row file the same way, then
// writes the small index (links and virtual-dataset mappings only, no data) and the XDMF under
// temporary names and renames them, and appends the new rows to the CSV. A kill at any moment
// leaves the files of the last publication, each complete (the CSV at most with a torn line
// after them, which a restart removes). The directory is locked for the run
// (io::DirectoryLock): the temporaries a killed run left there are removed by the next one.
//
// A run that throws before its first publication leaves no result file. A NaN/Inf fault
// (dem::SimulationError) is a result: finish_faulted() publishes up to the last good row and
// snapshot with the fault diagnostic and status = "faulted".
#include <H5Cpp.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dem/errors.hpp"
#include "dem/world.hpp"
#include "io/atomic_file.hpp"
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

// A further time series a driver appends beside the DEM one (a coupled loop: one row per macro
// step). It lives in dem.h5 as /<name>/<column> and in DIR/<name>.csv. `name`: [A-Za-z0-9_].
struct DemSeriesSpec {
  std::string name;
  std::vector<std::string> columns;
};

struct DemOutputInfo {
  std::string scene_text;    // stored as the dataset `scenario` (io::write_provenance)
  std::string scene_source;  // file name
  std::string scene_name;
  bool write_wall_geometry = true;  // tessellated walls in every snapshot (for ParaView)
  std::vector<DemSeriesSpec> extra_series;
};

// Names of the files of a run in DIR.
struct DemOutputFiles {
  std::filesystem::path h5, xdmf, csv, parts;
};
DemOutputFiles dem_output_files(const std::filesystem::path& dir);

// Where a run's outputs stood (stored in each checkpoint): which run wrote them, the snapshot
// count and the row count of each series (0: the DEM time series, then
// DemOutputInfo::extra_series in order). A restart cuts the outputs back to it.
struct DemOutputPosition {
  std::uint64_t run_id = 0;
  std::uint64_t snapshots = 0;
  std::vector<std::uint64_t> series_rows;
};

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
  // A new run in DIR: creates DIR, takes its lock (DirectoryBusy when another run holds it),
  // removes the temporaries a killed run left, and tries the index writer in memory, so that a
  // problem shows now and not at the first publication. The outputs of an earlier run in DIR
  // stay until this run's first publication replaces them. Throws std::runtime_error on I/O
  // errors.
  DemOutput(const std::filesystem::path& dir, const dem::World& world, DemOutputInfo info);
  // A restarted run: the outputs the run had published in `source_dir` (the checkpoint's
  // directory; read through its dem.h5), cut back to `at`, become this output's start in DIR
  // (the same directory, or another one: the snapshot parts are linked or copied there);
  // dem.h5, dem.xdmf and the CSVs are rewritten at once. InputError (naming the file) when
  // the outputs are missing, of another run, or hold less than `at` says.
  DemOutput(const std::filesystem::path& dir, const dem::World& world, DemOutputInfo info,
            const DemOutputPosition& at, const std::filesystem::path& source_dir);
  ~DemOutput();  // unfinished: the live part's temporary is removed; what was published stays
  DemOutput(const DemOutput&) = delete;
  DemOutput& operator=(const DemOutput&) = delete;

  void add_hook(DemSnapshotHook* hook);  // not owned; must outlive the output

  void record(const dem::World& world);    // one DEM time-series row (the current state)
  // One row of series `series` (1, 2, ...: DemOutputInfo::extra_series in order), in its
  // columns' order. std::invalid_argument for a wrong length or series.
  void record(std::size_t series, const std::vector<double>& row);
  void snapshot(const dem::World& world);  // one snapshot group in the live part

  // Where the outputs stand now (published or not): what a checkpoint written after the next
  // publish() stores.
  DemOutputPosition position() const;
  // The rows and snapshots so far into their final files, status "running".
  void publish(const dem::World& world);
  // The same with status "interrupted" (a stop request; the checkpoint follows).
  void publish_interrupted(const dem::World& world);
  // Publishes with status "complete" and ends the output.
  DemOutputFiles finish(const dem::World& world);
  DemOutputFiles finish_faulted(const dem::World& world, const dem::SimulationError& fault);

  const Table& timeseries() const { return series_.front(); }  // every DEM row of the run
  const Table& series(std::size_t k) const { return series_.at(k); }
  std::size_t snapshot_count() const { return snapshots_.size(); }
  std::uint64_t last_snapshot_step() const { return snapshots_.empty() ? 0 : snapshots_.back().step; }
  std::uint64_t last_record_step() const { return last_record_step_; }
  bool has_records() const { return series_.front().rows() > 0; }
  std::size_t publications() const { return publications_; }
  std::size_t row_files() const { return pieces_.size(); }  // files the index's rows come from
  std::uint64_t run_id() const { return run_id_; }
  const std::filesystem::path& temporary_h5() const { return live_tmp_; }  // the live part's
  const DemOutputFiles& files() const { return files_; }

 private:
  struct SeriesState {
    std::string group;     // HDF5 group in the index and the row files ("timeseries": the DEM's)
    std::filesystem::path csv;
    std::size_t published = 0;  // rows in published row files
    std::size_t in_csv = 0;     // rows in the CSV file
    bool csv_started = false;   // this run's CSV exists (later rows are appended)
  };
  struct SnapshotRecord {
    std::string name;  // "000003"
    std::string file;  // its part, relative to DIR ("" while in the live part)
    double t = 0.0;
    std::uint64_t step = 0;
    std::string xdmf;  // the snapshot's <Grid> of the temporal collection
  };
  // A file of rows: for each series s the rows [first[s], first[s] + rows[s]). Published row
  // files are merged like a binary counter (two of the same level into one of the next), so
  // that the index maps O(log publications) files per column, each row being rewritten
  // O(log publications) times over the run.
  struct RowFile {
    std::string file;  // relative to DIR
    unsigned level = 0;
    std::vector<std::uint64_t> first, rows;
  };
  void init_series(const dem::World& world);
  void open_live_part();
  void close_live_part();
  void publish_rows(std::vector<std::string>& superseded);
  void publish_with(const dem::World& world, const std::string& status, const dem::SimulationError* fault,
                    bool cut_back = false);
  void write_index(H5::H5File& f, const dem::World& world, const std::string& status,
                   const dem::SimulationError* fault) const;
  void write_csvs();
  std::string xdmf_text() const;
  std::string file_name(const char* kind, std::size_t k) const;
  void resume_from_index(const DemOutputPosition& at, const std::filesystem::path& source_dir);

  std::filesystem::path dir_;
  DemOutputFiles files_;
  std::unique_ptr<DirectoryLock> lock_;
  DemOutputInfo info_;
  std::uint64_t run_id_ = 0;
  std::vector<SeriesState> state_;
  std::vector<Table> series_;  // every row of the run, per series
  std::vector<RowFile> pieces_;
  std::vector<SnapshotRecord> snapshots_;
  std::size_t next_part_ = 0, next_rows_ = 0;  // numbers of the next snapshot part and row file
  std::size_t publications_ = 0;
  std::unique_ptr<H5::H5File> live_;
  std::filesystem::path live_tmp_;
  bool replaces_earlier_run_ = true;  // the first publication removes an earlier run's files
  std::uint64_t last_record_step_ = 0;
  std::vector<DemSnapshotHook*> hooks_;
  bool done_ = false;
};

}  // namespace thixodem::io
