// Checkpoint and restart of `thixodem dem` end to end (io/dem_checkpoint.hpp,
// driver/dem_run.hpp, app/cmd_dem.cpp). The reference is always the UNINTERRUPTED run of the
// same scene: a run stopped early with --steps and restarted with --restart, and a run that
// died after a periodic checkpoint and was restarted from it, must leave the same
// dem_timeseries.csv and dem.xdmf (text equality: the CSV holds every value in round-trip
// precision), the same snapshots (every position, velocity and angular velocity bit for bit)
// in dem.h5. A damaged, foreign or mismatched checkpoint gives exit status 2 and a message
// naming the file and the problem.
#include <catch2/catch.hpp>

#include <H5Cpp.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "bench/support/bonding.hpp"
#include "dem/bond_network.hpp"
#include "tests/support/cli_process.hpp"
#include "tests/support/sealed_files.hpp"
#include "dem/clump_system.hpp"
#include "dem_io_support.hpp"
#include "dem_run_compare.hpp"
#include "driver/dem_run.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/dem_output.hpp"
#include "io/hdf5_writer.hpp"
#include "io/scene_dem.hpp"

using namespace dem_io_test;
namespace io = thixodem::io;
namespace driver = thixodem::driver;

namespace {

using test_support::has;
using test_support::Run;
using test_support::slurp;

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

Run run_cli(const std::string& args, const fs::path& cwd) {
  // passive OpenMP waits: the same results, but no spinning on shared cores (2-thread runs)
  return test_support::run_program(THIXODEM_EXE, args, cwd, "OMP_WAIT_POLICY=passive");
}

}  // namespace

TEST_CASE("a run stopped early with --steps and restarted writes the outputs of the uninterrupted run") {
  const fs::path d = scratch("restart_steps");
  write(d / "scene.toml", restart_scene());
  const Run whole = run_cli("dem scene.toml -o whole --threads 1 -q", d);
  REQUIRE(whole.status == 0);
  // 137: neither a row (10) nor a snapshot (50) nor a checkpoint step
  const Run part = run_cli("dem scene.toml -o part --threads 1 --steps 137", d);
  INFO(part.out << part.err);
  REQUIRE(part.status == 0);
  CHECK(has(part.out, "checkpoint part/checkpoint.h5 at step 137"));
  const Run rest = run_cli("dem scene.toml --restart part/checkpoint.h5 --threads 1", d);
  INFO(rest.out << rest.err);
  REQUIRE(rest.status == 0);
  CHECK(has(rest.out, "restart from part/checkpoint.h5: step 137"));
  CHECK(has(rest.out, "run: 163 steps"));
  require_same_outputs(d / "whole", d / "part", 31, 7);
}

TEST_CASE("a run that died after a periodic checkpoint restarts from it to the uninterrupted outputs") {
  const fs::path d = scratch("restart_crash");
  write(d / "scene.toml", restart_scene());
  REQUIRE(run_cli("dem scene.toml -o whole --threads 2 -q", d).status == 0);
  {
    // the same run as `thixodem dem scene.toml -o crashed --threads 2`, killed at step 123:
    // the periodic checkpoint of step 100 is what is left
    const io::DemScene scene = io::read_dem_scene(d / "scene.toml");
    auto world = io::build_dem_world(scene, 2);
    const double dt = world->dt_s();
    io::DemOutputInfo info;
    info.scene_text = scene.text;
    info.scene_source = scene.source_name;
    info.scene_name = scene.name;
    io::DemOutput out(d / "crashed", *world, info);
    driver::DemRunPlan plan{io::steps_for(scene, dt), io::snapshot_every_steps(scene, dt),
                            io::timeseries_every_steps(scene, dt)};
    driver::DemCheckpointPlan ck;
    ck.file = d / "crashed" / "checkpoint.h5";
    ck.every_steps = io::checkpoint_every_steps(scene, dt);
    REQUIRE(ck.every_steps == 50);
    ck.meta.scene_text = scene.text;
    ck.meta.scene_source = scene.source_name;
    ck.meta.scene_name = scene.name;
    ck.meta.record_every = plan.record_every;
    ck.meta.snapshot_every = plan.snapshot_every;
    driver::DemRunCallbacks cb;
    cb.before_step = [](thixodem::dem::World& w) {
      if (w.step_count() == 123) throw std::runtime_error("killed");
    };
    CHECK_THROWS_WITH(driver::run_dem_with_checkpoints(*world, out, plan, ck, cb), "killed");
  }
  {
    // what the failed run left: the outputs as published with the checkpoint of step 100
    H5::H5File f((d / "crashed" / "dem.h5").string(), H5F_ACC_RDONLY);
    CHECK(io::read_string_attribute(f, "status") == "running");
    CHECK(f.openGroup("/snapshots").getNumObjs() == 3);  // steps 0, 50, 100
    CHECK(dataset(f, "/timeseries/step").back() == 100.0);
  }
  REQUIRE(fs::exists(d / "crashed" / "checkpoint.h5"));
  const Run rest = run_cli("dem scene.toml --restart crashed/checkpoint.h5 --threads 2", d);
  INFO(rest.out << rest.err);
  REQUIRE(rest.status == 0);
  CHECK(has(rest.out, "restart from crashed/checkpoint.h5: step 100"));
  require_same_outputs(d / "whole", d / "crashed", 31, 7);
}

TEST_CASE("the checkpoint file round-trips the world state bit for bit") {
  const fs::path d = scratch("checkpoint_file");
  const io::DemScene scene = io::parse_dem_scene(restart_scene(), "scene.toml");
  auto world = io::build_dem_world(scene, 1);
  world->advance(77);
  io::DemCheckpointMeta meta;
  meta.scene_text = scene.text;
  meta.scene_name = "restart";
  meta.record_every = 10;
  meta.snapshot_every = 50;
  meta.checkpoint_every = 50;
  meta.end_step = 300;
  const io::DemOutputPosition position{0x1234abcd5678ef00ULL, 2, {8, 5}};
  io::write_dem_checkpoint(d / "c.h5", *world, meta, position);
  const io::DemCheckpoint back = io::read_dem_checkpoint(d / "c.h5");
  const thixodem::dem::WorldCheckpoint now = world->checkpoint();
  const auto& p = back.world.particles;
  REQUIRE(p.size() == now.particles.size());
  CHECK(std::memcmp(p.x.data(), now.particles.x.data(), p.size() * sizeof(p.x[0])) == 0);
  CHECK(std::memcmp(p.force.data(), now.particles.force.data(), p.size() * sizeof(p.force[0])) == 0);
  CHECK(p.id == now.particles.id);
  CHECK(back.world.pairs.j == now.pairs.j);
  CHECK(back.world.pairs.touching == now.pairs.touching);
  REQUIRE(back.world.pairs.xi.size() == now.pairs.xi.size());
  CHECK(std::memcmp(back.world.pairs.xi.data(), now.pairs.xi.data(), now.pairs.xi.size() * sizeof(now.pairs.xi[0])) == 0);
  CHECK(back.world.wall_contacts.element == now.wall_contacts.element);
  CHECK(back.world.walls.at(2).angle == now.walls.at(2).angle);
  CHECK(back.world.walls.at(2).name == "rotor");
  CHECK(back.world.step == 77);
  CHECK(back.world.time_step.limited_by == now.time_step.limited_by);
  CHECK(back.meta.scene_text == scene.text);
  CHECK(back.meta.scene_name == "restart");
  CHECK(back.meta.record_every == 10);
  CHECK(back.meta.snapshot_every == 50);
  CHECK(back.meta.checkpoint_every == 50);
  CHECK(back.meta.end_step == 300);
  CHECK(back.output.run_id == position.run_id);
  CHECK(back.output.snapshots == 2);
  CHECK(back.output.series_rows == position.series_rows);
  // every field of the world along its description, compared as stored
  CHECK(back.world.pass_begin == now.pass_begin);
  CHECK(back.world.index_of_id == now.index_of_id);
  CHECK(back.world.particle_particle == now.particle_particle);
  CHECK(back.world.rebuilds == now.rebuilds);
  CHECK(back.world.pairs.max_per_particle == now.pairs.max_per_particle);
  CHECK(back.world.pairs.special == now.pairs.special);
  CHECK(back.world.pairs.state == now.pairs.state);
  CHECK(back.world.walls.at(2).R == now.walls.at(2).R);
  CHECK(back.world.walls.at(2).params == now.walls.at(2).params);
  CHECK(back.world.walls.at(1).omega_override == now.walls.at(1).omega_override);
  CHECK(back.world.walls.at(0).velocity == now.walls.at(0).velocity);
  CHECK(back.world.walls.at(0).contacts == now.walls.at(0).contacts);
  CHECK(back.world.threads == now.threads);
  CHECK(back.world.time_step.automatic == now.time_step.automatic);
  // the checkpoint file holds no outputs: its size does not depend on them
  H5::H5File f((d / "c.h5").string(), H5F_ACC_RDONLY);
  CHECK_FALSE(f.nameExists("run"));
}

TEST_CASE("a damaged foreign or mismatched checkpoint is refused with exit status 2") {
  const fs::path d = scratch("restart_bad");
  write(d / "scene.toml", restart_scene());
  REQUIRE(run_cli("dem scene.toml -o run --threads 1 --steps 20 -q", d).status == 0);
  REQUIRE(fs::exists(d / "run" / "checkpoint.h5"));

  write(d / "garbage.h5", "this is not HDF5\n");
  const Run garbage = run_cli("dem scene.toml --restart garbage.h5", d);
  CHECK(garbage.status == 2);
  CHECK(has(garbage.err, "garbage.h5: key 'checkpoint': not a file thixodem wrote"));

  // the HDF5 file of the run's results is HDF5 but no checkpoint
  const Run foreign = run_cli("dem scene.toml --restart run/dem.h5", d);
  CHECK(foreign.status == 2);
  CHECK(has(foreign.err, "run/dem.h5: key 'checkpoint': not a thixodem DEM checkpoint"));

  // a dataset removed: refused by the seal (the file changed after thixodem wrote it) and,
  // sealed again, by the reader's own check beneath
  fs::copy_file(d / "run" / "checkpoint.h5", d / "cut.h5");
  {
    H5::H5File f((d / "cut.h5").string(), H5F_ACC_RDWR);
    f.unlink("/world/pairs/xi_m");
  }
  const Run changed = run_cli("dem scene.toml --restart cut.h5", d);
  CHECK(changed.status == 2);
  CHECK(has(changed.err, "cut.h5: key 'checkpoint': its contents do not match their SHA-256 in the seal"));
  test_support::reseal(d / "cut.h5");
  const Run cut = run_cli("dem scene.toml --restart cut.h5", d);
  CHECK(cut.status == 2);
  CHECK(has(cut.err, "cut.h5: key 'checkpoint': /world/pairs/xi_m is missing"));

  // a truncated file
  const std::string bytes = slurp(d / "run" / "checkpoint.h5");
  write(d / "truncated.h5", bytes.substr(0, bytes.size() / 2));
  const Run truncated = run_cli("dem scene.toml --restart truncated.h5", d);
  CHECK(truncated.status == 2);
  CHECK(has(truncated.err, "truncated.h5: key 'checkpoint': the file holds "));
  CHECK(has(truncated.err, "it was cut short or appended to after it was written"));

  // another scene (another packing seed): its text differs
  write(d / "other.toml", restart_scene(9));
  const Run other = run_cli("dem other.toml --restart run/checkpoint.h5", d);
  CHECK(other.status == 2);
  CHECK(has(other.err, "run/checkpoint.h5: key 'checkpoint': it was written for another scene text"));
  CHECK(has(other.err, "first difference at line 7"));
  for (const Run* r : {&garbage, &foreign, &changed, &cut, &truncated, &other}) CHECK(r->out.empty());
}

TEST_CASE("the checkpoint interval is read from the scene and the command line") {
  const io::DemScene with = io::parse_dem_scene(restart_scene(), "scene.toml");
  CHECK(io::checkpoint_every_steps(with, 2e-5) == 50);           // [output] 1 ms
  CHECK(io::checkpoint_every_steps(with, 2e-5, 2e-3) == 100);    // --checkpoint-interval-s 2e-3
  CHECK(io::checkpoint_every_steps(with, 2e-5, 0.0) == 0);       // only at the end
  const std::string without_text =
      replaced(restart_scene(), "[output]\ncheckpoint_interval_s = 1e-3\n", "");
  const io::DemScene without = io::parse_dem_scene(without_text, "scene.toml");
  CHECK(io::checkpoint_every_steps(without, 2e-5) == 15);  // 5 % of 300 steps
  try {
    io::parse_dem_scene(replaced(restart_scene(), "checkpoint_interval_s = 1e-3", "checkpoint_interval_s = -1"),
                        "scene.toml");
    FAIL("a negative interval was accepted");
  } catch (const io::InputError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("scene.toml:10: key 'output.checkpoint_interval_s'"));
  }
}

TEST_CASE("a bonded and clumped world restarts bit-identically through checkpoint.h5") {
  using namespace thixodem::dem;
  const fs::path d = scratch("restart_bonds");
  const io::DemScene scene = io::parse_dem_scene(restart_scene(), "scene.toml");
  // Table 4 series-1 stiffness, unbreakable (bonds made during the violent pour would all break
  // in their first step): the bond forces act through the whole compared window
  const double never = std::numeric_limits<double>::infinity();
  const BondLaw law{1000.0, 400.0, never, never, 0.5};
  struct Run {
    std::unique_ptr<World> w;
    std::unique_ptr<BondNetwork> net;
    std::unique_ptr<ClumpSystem> clumps;
    std::size_t bonded = 0;
  };
  auto start = [&](bool bond) {
    Run r;
    r.w = io::build_dem_world(scene, 1);
    r.net = std::make_unique<BondNetwork>(law);
    r.clumps = std::make_unique<ClumpSystem>();
    r.w->set_bonded_law(r.net.get());
    r.w->add_extension(r.clumps.get());
    if (bond) {
      r.w->advance(150);  // the pour makes contacts
      r.bonded = thixodem::bench::bond_all_touching_pairs(*r.w, *r.net);
      for (const ContactInfo& c : r.w->contacts())
        if (c.overlap > 0.0) {
          const std::uint32_t ids[2] = {c.id_i, c.id_j};
          r.clumps->merge(*r.w, ids);
          break;
        }
    }
    return r;
  };
  constexpr std::uint64_t N = 80;
  Run whole = start(true);
  whole.w->advance(2 * N);
  Run first = start(true);
  first.w->advance(N);
  const std::size_t bonds_at_checkpoint = first.net->bonds().size();
  INFO("bonded " << first.bonded << ", bonds at the checkpoint " << bonds_at_checkpoint << ", log "
                  << first.net->break_log().size());
  REQUIRE(bonds_at_checkpoint > 10);
  REQUIRE(first.clumps->size() == 1);
  io::DemCheckpointMeta meta;
  meta.scene_text = scene.text;
  io::write_dem_checkpoint(d / "checkpoint.h5", *first.w, meta, {}, first.net.get(), first.clumps.get());
  const io::DemCheckpoint ck = io::read_dem_checkpoint(d / "checkpoint.h5");
  REQUIRE(ck.extensions.bonds);
  REQUIRE(ck.extensions.clumps);
  Run resumed = start(false);  // fresh world and fresh extensions, state only from the file
  resumed.w->restore(ck.world);
  resumed.net->restore(*resumed.w, *ck.extensions.bonds);
  resumed.clumps->restore(*resumed.w, *ck.extensions.clumps);
  resumed.w->advance(N);
  INFO("bonds at the checkpoint " << bonds_at_checkpoint << ", breaks " << whole.net->break_log().size());
  const Particles& a = whole.w->particles();
  const Particles& b = resumed.w->particles();
  REQUIRE(a.size() == b.size());
  CHECK(a.id == b.id);
  CHECK(std::memcmp(a.x.data(), b.x.data(), a.size() * sizeof(a.x[0])) == 0);
  CHECK(std::memcmp(a.v.data(), b.v.data(), a.size() * sizeof(a.v[0])) == 0);
  CHECK(std::memcmp(a.omega.data(), b.omega.data(), a.size() * sizeof(a.omega[0])) == 0);
  CHECK(a.clump == b.clump);
  CHECK(whole.net->break_log() == resumed.net->break_log());
  CHECK(whole.net->bonds().size() == resumed.net->bonds().size());
}

TEST_CASE("periodic checkpoints follow the interval and the default skips those within a minute") {
  const fs::path d = scratch("checkpoint_count");
  const io::DemScene scene = io::parse_dem_scene(restart_scene(), "scene.toml");
  for (const double min_wall_s : {0.0, 60.0}) {
    auto world = io::build_dem_world(scene, 1);
    const double dt = world->dt_s();
    io::DemOutputInfo info;
    info.scene_text = scene.text;
    io::DemOutput out(d / "out", *world, info);
    const driver::DemRunPlan plan{io::steps_for(scene, dt), io::snapshot_every_steps(scene, dt),
                                  io::timeseries_every_steps(scene, dt)};
    driver::DemCheckpointPlan ck;
    ck.file = d / "out" / "checkpoint.h5";
    ck.every_steps = 50;
    ck.min_wall_s_between = min_wall_s;
    const driver::DemCheckpointRunResult r = driver::run_dem_with_checkpoints(*world, out, plan, ck);
    REQUIRE_FALSE(r.run.faulted);
    // steps 50, 100, ..., 300 (the last is also the end: written once); with the minute rule
    // this sub-second run writes only its final one
    CHECK(r.checkpoints_written == (min_wall_s > 0.0 ? 1u : 6u));
    CHECK(r.last_checkpoint_step == 300);
    CHECK(io::read_dem_checkpoint(ck.file).world.step == 300);
    // the outputs are published with every checkpoint, and once more at the end (status
    // complete); with the minute rule only at the end, before the final checkpoint
    CHECK(out.publications() == (min_wall_s > 0.0 ? 1u : 7u));
  }
}

TEST_CASE("a stop request writes a checkpoint of the state reached and the restart completes the run") {
  const fs::path d = scratch("restart_stop");
  write(d / "scene.toml", restart_scene());
  REQUIRE(run_cli("dem scene.toml -o whole --threads 1 -q", d).status == 0);
  std::uint64_t stopped_at = 0;
  {
    const io::DemScene scene = io::read_dem_scene(d / "scene.toml");
    auto world = io::build_dem_world(scene, 1);
    const double dt = world->dt_s();
    io::DemOutputInfo info;
    info.scene_text = scene.text;
    io::DemOutput out(d / "stopped", *world, info);
    const driver::DemRunPlan plan{io::steps_for(scene, dt), io::snapshot_every_steps(scene, dt),
                                  io::timeseries_every_steps(scene, dt)};
    driver::DemCheckpointPlan ck;
    ck.file = d / "stopped" / "checkpoint.h5";
    ck.every_steps = 0;  // no periodic ones: the checkpoint left is the stop's
    ck.meta.scene_text = scene.text;
    ck.meta.scene_source = scene.source_name;
    ck.meta.scene_name = scene.name;
    ck.meta.record_every = plan.record_every;
    ck.meta.snapshot_every = plan.snapshot_every;
    volatile std::sig_atomic_t stop = 0;  // what the SIGINT handler of `thixodem dem` sets
    ck.stop_requested = &stop;
    driver::DemRunCallbacks cb;
    cb.before_step = [&stop](thixodem::dem::World& w) {
      if (w.step_count() == 117) stop = 2;
    };
    const driver::DemCheckpointRunResult r = driver::run_dem_with_checkpoints(*world, out, plan, ck, cb);
    CHECK(r.interrupted);
    CHECK(r.checkpoints_written == 1);
    stopped_at = r.last_checkpoint_step;
    CHECK(stopped_at > 117);
    CHECK(stopped_at < 300);
  }
  {
    // the outputs up to the stop are published, marked as such
    H5::H5File f((d / "stopped" / "dem.h5").string(), H5F_ACC_RDONLY);
    CHECK(io::read_string_attribute(f, "status") == "interrupted");
    CHECK(dataset(f, "/timeseries/step").back() <= static_cast<double>(stopped_at));
  }
  const Run rest = run_cli("dem scene.toml --restart stopped/checkpoint.h5 --threads 1", d);
  INFO(rest.out << rest.err);
  REQUIRE(rest.status == 0);
  CHECK(has(rest.out, "restart from stopped/checkpoint.h5: step " + std::to_string(stopped_at)));
  require_same_outputs(d / "whole", d / "stopped", 31, 7);
}

TEST_CASE("SIGINT stops thixodem dem with a checkpoint and exit status 130") {
  const fs::path d = scratch("restart_sigint");
  // far too long to finish (hours): stopped by the signal; a floor at rest and a
  // tall beaker so that nothing can leave the domain meanwhile
  std::string text = replaced(restart_scene(), "steps = 300", "steps = 50000000");
  // a snapshot every 50 steps would be 1e6 of them, past the DEM domain's 1e5
  text = replaced(text, "snapshot_interval_s = 1e-3", "snapshot_interval_s = 1.0");
  text = replaced(text, "velocity_mm_per_s = [0.0, 0.0, 10.0]", "velocity_mm_per_s = [0.0, 0.0, 0.0]");
  text = replaced(text, "z_max_mm = 30.0", "z_max_mm = 300.0");
  write(d / "scene.toml", text);
  // started in the background; SIGINT once it has printed its plan (the handler is installed
  // before that) and stepped for 0.3 s more
  const std::string cmd =
      "cd '" + d.string() + "' && { OMP_WAIT_POLICY=passive '" + std::string(THIXODEM_EXE) +
      "' dem scene.toml -o run --threads 1 --checkpoint-interval-s 0 >out.txt 2>err.txt & pid=$!; "
      "n=0; while ! grep -q 'at the end' out.txt && [ $n -lt 400 ]; do sleep 0.05; n=$((n+1)); done; "
      "sleep 0.3; kill -INT $pid; wait $pid; echo $? >rc.txt; }";
  REQUIRE(std::system(cmd.c_str()) == 0);
  Run r;
  r.status = std::stoi(slurp(d / "rc.txt"));
  r.out = slurp(d / "out.txt");
  r.err = slurp(d / "err.txt");
  INFO(r.out << r.err);
  CHECK(r.status == 130);
  CHECK(has(r.err, "thixodem: interrupted (signal 2) at step "));
  CHECK(has(r.err, "continue with: thixodem dem scene.toml --restart run/checkpoint.h5 --threads 1"));
  {
    // what the run had reached is published (the restart completes it)
    H5::H5File f((d / "run" / "dem.h5").string(), H5F_ACC_RDONLY);
    CHECK(io::read_string_attribute(f, "status") == "interrupted");
  }
  const io::DemCheckpoint ck = io::read_dem_checkpoint(d / "run" / "checkpoint.h5");
  CHECK(ck.world.step > 0);
  CHECK(has(r.err, "at step " + std::to_string(ck.world.step) + " "));
}
