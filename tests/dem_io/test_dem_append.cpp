// Outputs appended as the run goes (io/dem_output.hpp) and checkpoints that hold only the state
// (io/dem_checkpoint.hpp), driven by driver/: a `thixodem dem` killed with SIGKILL at several
// moments leaves files that open and hold at least everything up to the checkpoint, and its
// restarts end with the uninterrupted run's outputs bit for bit; a directory in use is refused
// and a dead run's temporaries are removed; the checkpoint's size does not depend on the
// snapshots taken; a scene of more than 64 KiB runs; a loop of macro steps appends its own
// series and state through the same session and restarts to the uninterrupted content.
#include <catch2/catch.hpp>

#include <H5Cpp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "dem_io_support.hpp"
#include "dem_run_compare.hpp"
#include "driver/dem_run.hpp"
#include "driver/dem_run_session.hpp"
#include "io/dem_checkpoint.hpp"
#include "io/dem_output.hpp"
#include "io/hdf5_writer.hpp"
#include "io/scene_dem.hpp"
#include "tests/support/cli_process.hpp"

using namespace dem_io_test;
namespace io = thixodem::io;
namespace driver = thixodem::driver;

namespace {

using test_support::has;
using test_support::Run;

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

Run run_cli(const std::string& args, const fs::path& cwd) {
  return test_support::run_program(THIXODEM_EXE, args, cwd, "OMP_WAIT_POLICY=passive");
}

// `thixodem dem ARGS` started in the background in `cwd` (stdout, stderr to files beside it).
pid_t start_cli(const std::vector<std::string>& args, const fs::path& cwd) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(cwd.c_str()) != 0) ::_exit(127);
    ::setenv("OMP_WAIT_POLICY", "passive", 1);
    if (!std::freopen("../bg.out", "w", stdout) || !std::freopen("../bg.err", "w", stderr)) ::_exit(127);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(THIXODEM_EXE));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(THIXODEM_EXE, argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits until `file` exists (at most 60 s), then `delay`, then SIGKILL; true when the process
// was killed (false: it had ended before).
bool kill_after(pid_t pid, const fs::path& file, std::chrono::milliseconds delay) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(file) && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::this_thread::sleep_for(delay);
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

std::size_t temporaries_in(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) ++n;
  return n;
}

// What a killed run left in `dir`, checked as a reader would: every file under its final name
// opens and reads completely (the index with all its links and virtual datasets, the XDMF's
// every data item, the checkpoint), and the outputs hold at least what the checkpoint says.
void require_readable_after_kill(const fs::path& dir) {
  INFO("directory " << dir);
  const io::DemCheckpoint ck = io::read_dem_checkpoint(dir / "checkpoint.h5");
  REQUIRE(ck.output.series_rows.size() == 1);
  H5::H5File f((dir / "dem.h5").string(), H5F_ACC_RDONLY);
  const std::string status = io::read_string_attribute(f, "status");
  CHECK((status == "running" || status == "complete"));
  const H5::Group ts = f.openGroup("/timeseries");
  std::size_t rows = 0;
  for (hsize_t k = 0; k < ts.getNumObjs(); ++k) {
    const std::vector<double> v = io::read_dataset(ts, ts.getObjnameByIdx(k));
    if (k == 0) rows = v.size();
    CHECK(v.size() == rows);
    for (double x : v) REQUIRE(std::isfinite(x));  // a missing source would read as NaN
  }
  CHECK(rows >= ck.output.series_rows[0]);
  for (const char* d : {"force_N", "torque_Nm", "work_J"})
    for (double x : io::read_dataset(f.openGroup("/walls/rotor"), d)) REQUIRE(std::isfinite(x));
  const H5::Group snaps = f.openGroup("/snapshots");
  const hsize_t snapshots = snaps.getNumObjs();
  CHECK(snapshots >= ck.output.snapshots);
  for (hsize_t k = 0; k < snapshots; ++k) {
    const std::string g = "/snapshots/" + snaps.getObjnameByIdx(k);
    CHECK(io::read_dataset(f.openGroup(g), "position_m").size() == 3 * 120);
  }
  // the XDMF names only datasets that exist (it is published after the index)
  const std::string xdmf = slurp(dir / "dem.xdmf");
  CHECK(xdmf.size() > 10);
  CHECK(xdmf.substr(xdmf.size() - 8) == "</Xdmf>\n");
  for (std::size_t at = xdmf.find("dem.h5:"); at != std::string::npos; at = xdmf.find("dem.h5:", at + 1)) {
    const std::string path = xdmf.substr(at + 7, xdmf.find('<', at) - at - 7);
    INFO(path);
    REQUIRE_NOTHROW(f.openDataSet(path));  // through the snapshot's link into its part
  }
  // and as h5dump reads them (every object, the external links followed), where it is installed
  if (std::system("command -v h5dump >/dev/null 2>&1") == 0)
    for (const char* file : {"dem.h5", "checkpoint.h5"}) {
      const std::string cmd = "cd '" + dir.string() + "' && h5dump " + file + " >/dev/null 2>&1";
      CHECK(std::system(cmd.c_str()) == 0);
    }
  // the CSV: its header and at least the checkpoint's rows as complete lines
  const std::string csv = slurp(dir / "dem_timeseries.csv");
  CHECK(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')) >= ck.output.series_rows[0] + 1);
}

}  // namespace

TEST_CASE("a thixodem dem killed with SIGKILL leaves readable outputs and its restarts end as the uninterrupted run") {
  const fs::path d = scratch("append_kill");
  // 6000 steps, a checkpoint (and so a publication) every 50 steps, a snapshot every 100
  std::string text = replaced(restart_scene(), "steps = 300", "steps = 6000");
  text = replaced(text, "velocity_mm_per_s = [0.0, 0.0, 10.0]", "velocity_mm_per_s = [0.0, 0.0, 0.0]");
  text = replaced(text, "z_max_mm = 30.0", "z_max_mm = 300.0");
  text = replaced(text, "snapshot_interval_s = 1e-3", "snapshot_interval_s = 2e-3");
  write(d / "scene.toml", text);
  fs::create_directories(d / "work");
  REQUIRE(run_cli("dem scene.toml -o whole --threads 1 -q", d).status == 0);

  // the first run, killed a while after its first checkpoint; meanwhile a second run into the
  // same directory is refused without touching it
  const pid_t first = start_cli({"dem", "../scene.toml", "-o", "run", "--threads", "1", "-q"}, d / "work");
  const fs::path run = d / "work" / "run";
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(run / "checkpoint.h5") && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  // a temporary under the live run's pid that it does not touch again (its CSV is appended in
  // place after the first publication): the cleaner of a run that got the lock would remove it
  const fs::path planted = run / (".dem_timeseries.csv.tmp." + std::to_string(first));
  write(planted, "x");
  const Run second = run_cli("dem ../scene.toml -o run --threads 1 -q", d / "work");
  CHECK(second.status == 2);
  CHECK(has(second.err, "is being written by another running thixodem"));
  CHECK(fs::exists(planted));
  REQUIRE(kill_after(first, run / "checkpoint.h5", std::chrono::milliseconds(40)));
  require_readable_after_kill(run);

  // restarts killed at other moments, then one that runs to the end
  for (const int delay_ms : {0, 7, 90}) {
    const pid_t again = start_cli({"dem", "../scene.toml", "--restart", "run/checkpoint.h5", "--threads", "1", "-q"},
                                  d / "work");
    // the restart rewrites the index at once: wait for a checkpoint newer than the one it read
    const auto before = fs::last_write_time(run / "checkpoint.h5");
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (fs::last_write_time(run / "checkpoint.h5") == before && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    INFO("restart killed " << delay_ms << " ms after its first checkpoint");
    REQUIRE(kill_after(again, run / "checkpoint.h5", std::chrono::milliseconds(delay_ms)));
    require_readable_after_kill(run);
  }
  write(run / ".checkpoint.h5.tmp.999999", "stale");
  const Run rest = run_cli("dem ../scene.toml --restart run/checkpoint.h5 --threads 1", d / "work");
  INFO(rest.out << rest.err);
  REQUIRE(rest.status == 0);
  require_same_outputs(d / "whole", run, 601, 61);
  CHECK(temporaries_in(run) == 0);  // the dead runs' (and the planted ones) were removed
}

TEST_CASE("the checkpoint's size does not grow with the number of snapshots taken") {
  const fs::path d = scratch("append_size");
  write(d / "few.toml", restart_scene());                                                            // 7 snapshots
  write(d / "many.toml", replaced(restart_scene(), "snapshot_interval_s = 1e-3", "snapshot_interval_s = 2e-5"));  // 301
  REQUIRE(run_cli("dem few.toml -o few --threads 1 -q", d).status == 0);
  REQUIRE(run_cli("dem many.toml -o many --threads 1 -q", d).status == 0);
  H5::H5File many((d / "many" / "dem.h5").string(), H5F_ACC_RDONLY);
  REQUIRE(many.openGroup("/snapshots").getNumObjs() == 301);
  // the same world state: the same size to the byte (the snapshots, 43 times as many, are in
  // the outputs only)
  CHECK(fs::file_size(d / "few" / "checkpoint.h5") == fs::file_size(d / "many" / "checkpoint.h5"));
  CHECK(fs::file_size(d / "many" / "checkpoint.h5") < 200000);
}

TEST_CASE("a DEM scene of more than 64 KiB (900 sphere tables) runs, checkpoints and restarts") {
  const fs::path d = scratch("append_big");
  std::string text = replaced(tiny_scene(), "steps = 10", "steps = 20");
  text = text.substr(0, text.find("[[sphere]]"));
  std::string walls = tiny_scene().substr(tiny_scene().find("[[walls]]"));
  walls = replaced(walls, "radius_mm = 30.0", "radius_mm = 80.0");
  walls = replaced(walls, "z_max_mm = 50.0", "z_max_mm = 100.0");
  char line[200];
  for (int k = 0; k < 900; ++k) {
    std::snprintf(line, sizeof line,
                  "[[sphere]]\nx_mm = [%.1f, %.1f, %.1f]\nr_mm = 2.0\ndensity_kg_per_m3 = 2500\nv_m_per_s = [0.0, 0.0, 0.0]\n\n",
                  -45.0 + 10.0 * (k % 10), -45.0 + 10.0 * ((k / 10) % 10), 5.0 + 10.0 * (k / 100));
    text += line;
  }
  text += walls;
  REQUIRE(text.size() > 65536 + 10000);
  write(d / "big.toml", text);
  const Run r = run_cli("dem big.toml -o out --threads 1 -q", d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  {
    H5::H5File f((d / "out" / "dem.h5").string(), H5F_ACC_RDONLY);
    CHECK(io::read_text(f, "scenario") == text);
    CHECK(io::read_string_attribute(f, "status") == "complete");
  }
  const io::DemCheckpoint ck = io::read_dem_checkpoint(d / "out" / "checkpoint.h5");
  CHECK(ck.meta.scene_text == text);
  CHECK(ck.world.size() == 900);
  const Run more = run_cli("dem big.toml --restart out/checkpoint.h5 --steps 5 --threads 1 -q", d);
  INFO(more.err);
  CHECK(more.status == 0);
}

namespace {

// A loop of macro steps over the DEM, as the coupled loop will be: 60 DEM steps, then a row of
// its own series ("macro": the step and a value of its own state) between steps, the state in
// the checkpoint's section "macro". `stop_after`: the process dies (the objects are dropped
// unfinished) after that macro step's DEM steps; `resume`: continue from the checkpoint in dir.
struct MacroRun {
  int macro_done = 0;
};

void macro_loop(const fs::path& dir, int stop_after, bool resume) {
  const io::DemScene scene = io::parse_dem_scene(restart_scene(), "scene.toml");
  auto world = io::build_dem_world(scene, 1);
  io::DemOutputInfo info;
  info.scene_text = scene.text;
  info.scene_name = scene.name;
  info.extra_series = {{"macro", {"step", "state"}}};
  MacroRun state;
  std::unique_ptr<io::DemOutput> out;
  if (resume) {
    const io::DemCheckpoint ck = io::read_dem_checkpoint(dir / "checkpoint.h5");
    REQUIRE(ck.sections == std::vector<std::string>{"macro"});
    io::read_checkpoint_section(dir / "checkpoint.h5", "macro", [&](const H5::Group& g) {
      double m = 0.0;
      g.openAttribute("macro_done").read(H5::PredType::NATIVE_DOUBLE, &m);
      state.macro_done = static_cast<int>(m);
    });
    out = driver::resume_dem_run(*world, ck, dir / "checkpoint.h5", dir, info);
  } else {
    out = std::make_unique<io::DemOutput>(dir, *world, info);
  }
  driver::DemSchedule schedule;
  schedule.record_every = 10;
  schedule.snapshot_every = 50;
  schedule.end_step = 300;
  schedule.resumed = resume;
  driver::DemCheckpointPlan ck;
  ck.file = dir / "checkpoint.h5";
  ck.every_steps = 50;  // periodic checkpoints fall inside macro steps too
  ck.meta.scene_text = scene.text;
  ck.meta.record_every = 10;
  ck.meta.snapshot_every = 50;
  ck.sections.push_back({"macro", [&state](H5::Group& g) {
                           io::write_attribute(g, "macro_done", static_cast<double>(state.macro_done));
                         }});
  driver::DemRunSession session(*world, *out, schedule, ck);
  // the loop's own state changes only between macro steps, so a checkpoint taken inside one
  // (a periodic one) restarts it: the restart goes on to the same macro step's end
  for (int m = state.macro_done; m < 5; ++m) {
    const std::uint64_t end = static_cast<std::uint64_t>(60 * (m + 1));
    REQUIRE(session.advance_to(end) == driver::DemAdvance::reached);
    if (m == stop_after) return;  // dies here: nothing after the last checkpoint is kept
    // "kinetics" between steps: a value of the loop's own, then its row
    state.macro_done = m + 1;
    out->record(1, {static_cast<double>(world->step_count()), 0.5 * m + world->particles().x[0].z()});
    session.checkpoint();
  }
  session.finish();
}

}  // namespace

TEST_CASE("a loop of macro steps appends its own series and state and restarts to the uninterrupted content") {
  const fs::path d = scratch("append_macro");
  macro_loop(d / "whole", -1, false);
  macro_loop(d / "cut", 2, false);  // dies at the end of the third macro step's DEM steps
  {
    const io::DemCheckpoint ck = io::read_dem_checkpoint(d / "cut" / "checkpoint.h5");
    CHECK(ck.world.step == 150);  // the periodic one inside the third macro step...
    REQUIRE(ck.output.series_rows.size() == 2);
    CHECK(ck.output.series_rows[1] == 2);  // ...after the loop's rows of the first two
  }
  macro_loop(d / "cut", -1, true);
  CHECK(slurp(d / "whole" / "macro.csv") == slurp(d / "cut" / "macro.csv"));
  CHECK(slurp(d / "whole" / "dem_timeseries.csv") == slurp(d / "cut" / "dem_timeseries.csv"));
  CHECK(slurp(d / "whole" / "dem.xdmf") == slurp(d / "cut" / "dem.xdmf"));
  H5::H5File a((d / "whole" / "dem.h5").string(), H5F_ACC_RDONLY);
  H5::H5File b((d / "cut" / "dem.h5").string(), H5F_ACC_RDONLY);
  CHECK(io::read_dataset(b.openGroup("/macro"), "step") == std::vector<double>{60, 120, 180, 240, 300});
  CHECK(io::read_dataset(b.openGroup("/macro"), "state") == io::read_dataset(a.openGroup("/macro"), "state"));
}
