#include "driver/coupled_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "driver/dem_run_session.hpp"
#include "driver/coupled_section.hpp"
#include "driver/settle_cache.hpp"
#include "driver/viscometer_sample.hpp"
#include "io/atomic_file.hpp"
#include "io/bonds_clumps_h5.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/dem_output.hpp"
#include "io/hdf5_writer.hpp"
#include "io/input_error.hpp"
#include "io/scene_coupled_domain.hpp"

namespace thixodem::driver {
namespace fs = std::filesystem;
namespace {

using clock = std::chrono::steady_clock;
constexpr const char* section_name = "coupled";

// A NaN/Inf in the DEM, seen by the session inside a unit: unwinds the unit.
struct RunFaulted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string g(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}

double attr(const H5::Group& g, const char* name) { return io::read_number_attribute(g, name); }
void put(H5::Group& g, const char* name, double v) { io::write_attribute(g, name, v); }

// ---- the section "coupled" of the checkpoint: everything the run needs besides the world,
// the bonds and the clumps -------------------------------------------------------------------

void write_levels(H5::Group& g, const std::vector<LevelResult>& levels) {
  std::vector<double> rpm, dem_rpm, up, torque, sd, sem, rate, analytic, window, steady;
  for (const LevelResult& l : levels) {
    rpm.push_back(l.rpm);
    dem_rpm.push_back(l.dem_rpm);
    sem.push_back(l.torque_sem_Nm);
    up.push_back(l.direction == SweepDirection::up ? 1.0 : 0.0);
    torque.push_back(l.torque_Nm);
    sd.push_back(l.torque_std_Nm);
    rate.push_back(l.shear_rate_dem_per_s);
    analytic.push_back(l.shear_rate_analytic_per_s);
    window.push_back(l.dem_window_s);
    steady.push_back(l.steady ? 1.0 : 0.0);
  }
  io::write_dataset(g, "rpm", rpm);
  io::write_dataset(g, "up", up);
  io::write_dataset(g, "torque_Nm", torque);
  io::write_dataset(g, "torque_std_Nm", sd);
  io::write_dataset(g, "torque_sem_Nm", sem);
  io::write_dataset(g, "dem_rpm", dem_rpm);
  io::write_dataset(g, "shear_rate_dem_per_s", rate);
  io::write_dataset(g, "shear_rate_analytic_per_s", analytic);
  io::write_dataset(g, "dem_window_s", window);
  io::write_dataset(g, "steady", steady);
}

std::vector<LevelResult> read_levels(const H5::Group& g) {
  const auto rpm = io::read_dataset(g, "rpm"), up = io::read_dataset(g, "up"),
             torque = io::read_dataset(g, "torque_Nm"), sd = io::read_dataset(g, "torque_std_Nm"),
             rate = io::read_dataset(g, "shear_rate_dem_per_s"),
             analytic = io::read_dataset(g, "shear_rate_analytic_per_s"),
             window = io::read_dataset(g, "dem_window_s"), steady = io::read_dataset(g, "steady"),
             sem = io::read_dataset(g, "torque_sem_Nm"), dem_rpm = io::read_dataset(g, "dem_rpm");
  std::vector<LevelResult> out(rpm.size());
  for (std::size_t k = 0; k < rpm.size(); ++k) {
    out[k].rpm = rpm.at(k);
    out[k].direction = up.at(k) != 0.0 ? SweepDirection::up : SweepDirection::down;
    out[k].torque_Nm = torque.at(k);
    out[k].torque_std_Nm = sd.at(k);
    out[k].torque_sem_Nm = sem.at(k);
    out[k].dem_rpm = dem_rpm.at(k);
    out[k].shear_rate_dem_per_s = rate.at(k);
    out[k].shear_rate_analytic_per_s = analytic.at(k);
    out[k].dem_window_s = window.at(k);
    out[k].steady = steady.at(k) != 0.0;
  }
  return out;
}

struct SavedRun {
  ViscometerProgress progress;
  CoupledSampleState sample;
  std::vector<double> local_shear;
  ViscometerRunInfo info;  // wall_s: of the run before the checkpoint
};

void write_section(H5::Group& g, const SavedRun& s) {
  write_sample_state(g, s.sample);
  const ViscometerProgress& r = s.progress;
  put(g, "test", r.test);
  put(g, "level", r.level);
  put(g, "in_level", r.in_level ? 1.0 : 0.0);
  put(g, "finished", r.finished ? 1.0 : 0.0);
  put(g, "level_start_dem_s", r.level_start_dem_s);
  put(g, "level_physical_s", r.level_physical_s);
  io::write_dataset(g, "level_t", r.level_t);
  io::write_dataset(g, "level_torque", r.level_torque);
  io::write_dataset(g, "level_macro_end_t", r.level_macro_end_t);
  io::write_dataset(g, "level_macro_rate", r.level_macro_rate);
  io::write_dataset(g, "local_shear_by_id", s.local_shear);
  H5::Group done = g.createGroup("levels_done");
  write_levels(done, r.levels_done);
  H5::Group tests = g.createGroup("tests_done");
  put(tests, "count", static_cast<double>(r.tests_done.size()));
  for (std::size_t k = 0; k < r.tests_done.size(); ++k) {
    H5::Group t = tests.createGroup(std::to_string(k));
    put(t, "rest_min", r.tests_done[k].rest_min);
    put(t, "t_start_min", r.tests_done[k].t_start_min);
    write_levels(t, r.tests_done[k].levels);
  }
  const ViscometerRunInfo& i = s.info;
  put(g, "wall_s", i.wall_s);
  write_settle_fields(g, i.settling, i.settle_from_cache);
  put(g, "bed_surface_m", i.bed_surface_m);
}

SavedRun read_section(const H5::Group& g) {
  SavedRun s;
  s.sample = read_sample_state(g);
  ViscometerProgress& r = s.progress;
  r.test = static_cast<int>(attr(g, "test"));
  r.level = static_cast<int>(attr(g, "level"));
  r.in_level = attr(g, "in_level") != 0.0;
  r.finished = attr(g, "finished") != 0.0;
  r.level_start_dem_s = attr(g, "level_start_dem_s");
  r.level_physical_s = attr(g, "level_physical_s");
  r.level_t = io::read_dataset(g, "level_t");
  r.level_torque = io::read_dataset(g, "level_torque");
  r.level_macro_end_t = io::read_dataset(g, "level_macro_end_t");
  r.level_macro_rate = io::read_dataset(g, "level_macro_rate");
  s.local_shear = io::read_dataset(g, "local_shear_by_id");
  r.levels_done = read_levels(g.openGroup("levels_done"));
  const H5::Group tests = g.openGroup("tests_done");
  const auto n = static_cast<std::size_t>(attr(tests, "count"));
  for (std::size_t k = 0; k < n; ++k) {
    const H5::Group t = tests.openGroup(std::to_string(k));
    TestResult tr;
    tr.rest_min = attr(t, "rest_min");
    tr.t_start_min = attr(t, "t_start_min");
    tr.levels = read_levels(t);
    tr.areas = loop_areas(tr.levels);
    r.tests_done.push_back(tr);
  }
  ViscometerRunInfo& i = s.info;
  i.wall_s = attr(g, "wall_s");
  i.settling = read_settle_fields(g, i.settle_from_cache);
  i.bed_surface_m = attr(g, "bed_surface_m");
  return s;
}

}  // namespace

CoupledRunResult run_viscometer(const io::CoupledScene& scene, const CoupledRunOptions& opt) {
  const auto wall0 = clock::now();
  auto log = [&](const std::string& line) {
    if (opt.log) opt.log(line);
  };
  CoupledRunResult result;
  result.checkpoint = opt.dir / "checkpoint.h5";
  io::check_coupled_domain(scene);  // limits no key's own range expresses (InputError)

  // a restart: its checkpoint must be readable and of this scene before anything is written
  std::optional<io::DemCheckpoint> ck;
  std::optional<SavedRun> saved;
  fs::path ck_file;
  if (opt.restart_from) {
    ck_file = *opt.restart_from / "checkpoint.h5";
    ck = io::read_dem_checkpoint(ck_file);
    if (ck->meta.scene_text != scene.text)
      throw io::InputError(ck_file.string(), std::nullopt, "checkpoint",
                           "it was written for another scene text (" + ck->meta.scene_source +
                               "): restart with the scene the run was started with");
    if (std::find(ck->sections.begin(), ck->sections.end(), section_name) == ck->sections.end())
      throw io::InputError(ck_file.string(), std::nullopt, "checkpoint",
                           "it is not the checkpoint of a coupled run (no section 'coupled')");
    io::read_checkpoint_section(ck_file, section_name,
                                [&](const H5::Group& g) { saved = read_section(g); });
  }

  const CoupledSampleOptions so = coupled_sample_options_for(scene);
  CachedSettle cached;
  auto settle_or_restore = [&](dem::World& w) -> SettleResult {
    io::check_coupled_steps(scene, w.dt_s());  // step counts, now that dt is known
    if (ck) {
      if (const std::string why = dem::checkpoint_mismatch(w, ck->world); !why.empty())
        throw io::InputError(ck_file.string(), std::nullopt, "checkpoint",
                             "it does not fit the scene's sample: " + why);
      w.restore(ck->world);
      return saved->info.settling;
    }
    log("settling " + std::to_string(w.particles().size()) + " particles (dt = " + g(w.dt_s()) +
        " s, limited by the " + w.time_step().limited_by + ")");
    int checks = 0;
    cached = settle_with_cache(w, scene, log, [&](double t, double e, double thr) {
      if (++checks % 10 == 0)
        log("  settle t = " + g(t) + " s, E_kin = " + g(e) + " J (at rest below " + g(thr) + " J)");
    });
    return cached.result;
  };
  auto a = assemble_viscometer(scene, settle_or_restore, so);
  dem::World& world = *a->world;
  ViscometerRun run(scene, *a->sample, a->rotor_set);
  ViscometerRunInfo info;
  info.particles = world.particles().size();
  info.geometry = a->geometry;
  info.threads = world.threads();
  result.info.threads = info.threads;  // for the restart hint of an interrupted run
  if (ck) {
    if (ck->extensions.bonds) a->bonds->restore(world, *ck->extensions.bonds);
    if (ck->extensions.clumps) a->clumps->restore(world, *ck->extensions.clumps);
    a->sample->restore(saved->sample, saved->local_shear);
    run.restore(saved->progress);
    info.settling = saved->info.settling;
    info.settle_from_cache = saved->info.settle_from_cache;
    info.bed_surface_m = saved->info.bed_surface_m;
    log("restart from " + ck_file.string() + ": test " + std::to_string(saved->progress.test + 1) +
        ", t = " + g(saved->sample.population.t_s) + " s after mixing, DEM step " +
        std::to_string(world.step_count()));
  } else {
    info.settling = a->settling;
    info.settle_from_cache = cached.from_cache;
    info.bed_surface_m = a->bed_surface_m;
  }

  // the outputs and the session
  io::DemOutputInfo oi;
  oi.scene_text = scene.text;
  oi.scene_source = scene.source_name;
  oi.scene_name = scene.name;
  oi.extra_series = {{"coupled", viscometer_row_columns()}};
  std::unique_ptr<io::DemOutput> out;
  try {
    out = ck ? std::make_unique<io::DemOutput>(opt.dir, world, oi, ck->output, *opt.restart_from)
             : std::make_unique<io::DemOutput>(opt.dir, world, oi);
  } catch (const io::DirectoryBusy& e) {
    throw io::InputError(opt.dir.string(), std::nullopt, "output-dir", e.what());
  }
  io::remove_stale_temporaries(opt.dir / "summary.json");  // a killed run's (DIR is locked now)
  io::BondsClumpsSnapshotHook hook(a->bonds.get(), a->clumps.get());
  out->add_hook(&hook);
  DemSchedule schedule;
  schedule.record_every = ck ? ck->meta.record_every : run.macro_steps_now();
  schedule.snapshot_every = 0;  // snapshots at level ends, below
  schedule.resumed = ck.has_value();
  DemCheckpointPlan plan;
  plan.file = result.checkpoint;
  plan.meta.scene_text = scene.text;
  plan.meta.scene_source = scene.source_name;
  plan.meta.scene_name = scene.name;
  plan.meta.record_every = schedule.record_every;
  plan.bonds = a->bonds.get();
  plan.clumps = a->clumps.get();
  const double wall_before = ck ? saved->info.wall_s : 0.0;
  plan.sections.push_back({section_name, [&](H5::Group& g) {
                             SavedRun s;
                             s.progress = run.progress();
                             s.sample = a->sample->state();
                             s.local_shear = a->sample->local_shear_by_id();
                             s.info = info;
                             s.info.wall_s = wall_before + std::chrono::duration<double>(clock::now() - wall0).count();
                             write_section(g, s);
                           }});
  ck.reset();
  DemRunSession session(world, *out, schedule, plan);
  a->sample->set_stepper([&](std::uint64_t n) {
    if (session.advance_to(world.step_count() + n) == DemAdvance::faulted)
      throw RunFaulted(session.result().run.fault_message);
  });

  const double interval = scene.output.checkpoint_interval_s;
  auto last_checkpoint = clock::now();
  std::size_t levels_done = 0;
  try {
    while (!run.finished()) {
      if (opt.stop_requested && *opt.stop_requested) {
        session.stop();
        result.interrupted = true;
        return result;
      }
      const ViscometerRow row = run.next();
      out->record(1, viscometer_row_values(row));
      if (row.kind == UnitKind::level_end &&
          ++levels_done % static_cast<std::size_t>(scene.output.snapshot_every_levels) == 0 &&
          out->last_snapshot_step() != world.step_count())
        out->snapshot(world);
      if (opt.after_unit && !opt.after_unit(row)) {
        session.stop();
        result.interrupted = true;
        return result;
      }
      if (interval > 0.0 && std::chrono::duration<double>(clock::now() - last_checkpoint).count() >= interval) {
        session.checkpoint();
        last_checkpoint = clock::now();
      }
    }
  } catch (const RunFaulted& e) {
    result.faulted = true;
    result.fault_message = e.what();
    return result;
  }
  session.checkpoint();  // the end state, whatever the last DEM step was
  session.finish();
  result.finished = true;
  result.tests = run.progress().tests_done;
  info.dt_s = world.dt_s();
  info.wall_s = wall_before + std::chrono::duration<double>(clock::now() - wall0).count();
  result.info = info;
  result.summary = opt.dir / "summary.json";
  io::write_text_atomically(result.summary, viscometer_summary(scene, result.tests, info).dump(2) + "\n");
  return result;
}

}  // namespace thixodem::driver
