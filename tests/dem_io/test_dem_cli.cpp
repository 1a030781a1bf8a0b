// End-to-end runs of the built `thixodem` (path from CMake: THIXODEM_EXE): `thixodem dem` on a
// good and on bad scenes (exit 2, file:line:key on stderr, nothing written) and
// `thixodem bench dem --json` with a tiny --steps (the JSON contract keys).
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "bench/support/standard_scene.hpp"
#include "dem_io_support.hpp"
#include "tests/support/cli_process.hpp"

using namespace dem_io_test;

namespace {

using test_support::has;
using test_support::Run;
using test_support::slurp;

Run run_thixodem(const std::string& args, const fs::path& cwd) {
  return test_support::run_program(THIXODEM_EXE, args, cwd);
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

}  // namespace

TEST_CASE("thixodem dem runs a scene and writes dem.h5 dem.xdmf and dem_timeseries.csv") {
  const fs::path d = scratch("cli_ok");
  write(d / "tiny.toml", tiny_scene());
  const Run r = run_thixodem("dem tiny.toml -o out --steps 20 --threads 1", d);
  INFO(r.out << r.err);
  CHECK(r.status == 0);
  CHECK(has(r.out, "dt = 1e-05 s (given)"));
  CHECK(has(r.out, "dt/dt_crit = "));
  CHECK(has(r.out, "wall beaker"));
  CHECK(fs::exists(d / "out" / "dem.h5"));
  CHECK(fs::exists(d / "out" / "dem.xdmf"));
  CHECK(fs::exists(d / "out" / "dem_timeseries.csv"));
}

TEST_CASE("thixodem dem exits 2 on a negative radius and writes nothing") {
  const fs::path d = scratch("cli_bad_radius");
  const std::string text = replaced(tiny_scene(), "r_mm = 2.0", "r_mm = -1.0");
  write(d / "bad.toml", text);
  const Run r = run_thixodem("dem bad.toml -o out", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "bad.toml:" + std::to_string(line_of(text, "r_mm = -1.0")) + ": key 'sphere[1].r_mm'"));
  CHECK_FALSE(fs::exists(d / "out"));
}

TEST_CASE("thixodem dem exits 2 on a dt above critical naming dt_s") {
  const fs::path d = scratch("cli_bad_dt");
  const std::string text = replaced(tiny_scene(), "dt_s = 1e-5", "dt_s = 0.05");
  write(d / "bad.toml", text);
  const Run r = run_thixodem("dem bad.toml -o out", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "bad.toml:" + std::to_string(line_of(text, "dt_s = 0.05")) + ": key 'dt_s'"));
  CHECK(has(r.err, "critical"));
  CHECK_FALSE(fs::exists(d / "out" / "dem.h5"));
}

TEST_CASE("thixodem dem exits 2 on overlapping spheres and on a missing scene file") {
  const fs::path d = scratch("cli_bad_overlap");
  write(d / "bad.toml", replaced(tiny_scene(), "x_mm = [10.0, 0.0, 10.0]", "x_mm = [1.0, 0.0, 10.0]"));
  const Run r = run_thixodem("dem bad.toml -o out", d);
  CHECK(r.status == 2);
  CHECK(has(r.err, "key 'sphere[2]'"));
  CHECK(has(r.err, "overlap"));
  const Run missing = run_thixodem("dem nowhere.toml", d);
  CHECK(missing.status == 2);
}

namespace {
// `thixodem bench dem --json ARGS` in directory d: it must succeed; its one JSON object.
nlohmann::json bench_json(const std::string& args, const fs::path& d) {
  const Run r = run_thixodem("bench dem --json " + args, d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  return nlohmann::json::parse(r.out);
}
}  // namespace

TEST_CASE("bench dem --json prints one object with the contract keys") {
  const nlohmann::json j = bench_json("--steps 2 --threads 1", scratch("cli_bench"));
  for (const char* k : {"particles", "steps", "threads", "wall_s", "particle_steps_per_s",
                        "peak_rss_kb", "top_z_mm", "rebuilds"})
    CHECK(j.contains(k));
  CHECK(j["particles"] == 5903);  // shared/notes/bench-scene.md
  CHECK(j["steps"] == 2);
  CHECK(j["threads"] == 1);
  CHECK(j["wall_s"].get<double>() > 0.0);
  CHECK(j["particle_steps_per_s"].get<double>() > 0.0);
  CHECK(j["peak_rss_kb"].get<long>() > 0);
  // the fill reaches z = 159 mm (whole spheres): the top centre is below 159 - 1.5 mm
  CHECK(j["top_z_mm"].get<double>() > 100.0);
  CHECK(j["top_z_mm"].get<double>() < 157.5);
  CHECK(j["dt_s"].get<double>() == 1e-4);
}

TEST_CASE("bench dem --pin-threads says what it did and refuses an unknown word with status 2") {
  const fs::path d = scratch("cli_bench_pin");
  const nlohmann::json j_off = bench_json("--steps 2 --threads 2 --pin-threads off", d);
  CHECK(j_off["threads_pinned"] == false);
  CHECK(j_off["pinning"].get<std::string>().find("off") != std::string::npos);
  CHECK(j_off.contains("build_cpu"));
  const nlohmann::json j_on = bench_json("--steps 2 --threads 2 --pin-threads on", d);
  if (j_on["pinning"].get<std::string>().find("usable CPUs") == std::string::npos &&
      j_on["pinning"].get<std::string>().find("OMP_") == std::string::npos)  // 2 CPUs, no runtime binding
    CHECK(j_on["threads_pinned"] == true);
  const Run bad = run_thixodem("bench dem --json --steps 2 --pin-threads maybe", d);
  CHECK(bad.status == 2);
  CHECK(bad.err.find("--pin-threads") != std::string::npos);
}

TEST_CASE("bench dem --balance reports the thread shares and refuses an unknown word with status 2") {
  const fs::path d = scratch("cli_bench_balance");
  for (const std::string balance : {"measured", "cost"}) {
    INFO(balance);
    // 300 steps: three measured intervals of 100 steps
    const nlohmann::json j = bench_json("--steps 300 --threads 2 --balance " + balance, d);
    CHECK(j["balance"] == balance);
    const auto shares = j["range_shares"].get<std::vector<double>>();
    REQUIRE(shares.size() == 2);
    CHECK(shares[0] + shares[1] == Approx(1.0).epsilon(1e-12));
    CHECK(shares[0] > 0.0);
    CHECK(shares[1] > 0.0);
    if (balance == "cost") {
      CHECK(j["rebalances"] == 0);
      CHECK(shares[0] == 0.5);
    }
  }
  const Run bad = run_thixodem("bench dem --json --steps 2 --balance fastest", d);
  CHECK(bad.status == 2);
  CHECK(bad.err.find("--balance") != std::string::npos);
}

TEST_CASE("bench dem --write-lammps-data writes the standard packing for the peers") {
  const fs::path d = scratch("cli_lammps_data");
  const Run r = run_thixodem("bench dem --write-lammps-data packing.data", d);
  REQUIRE(r.status == 0);
  std::ifstream in(d / "packing.data");
  std::string line;
  std::size_t atoms = 0, lines_after = 0;
  bool in_atoms = false;
  namespace dem = thixodem::dem;
  const thixodem::bench::StandardScene s;
  const auto ref = dem::random_loose_packing(thixodem::bench::standard_packing(s));
  double max_dx = 0.0;
  while (std::getline(in, line)) {
    if (line.find(" atoms") != std::string::npos && !in_atoms) atoms = std::stoul(line);
    if (line.rfind("Atoms # sphere", 0) == 0) {
      in_atoms = true;
      continue;
    }
    if (!in_atoms || line.empty()) continue;
    std::stringstream ls(line);
    std::size_t id = 0, type = 0;
    double diameter = 0, density = 0, x = 0, y = 0, z = 0;
    ls >> id >> type >> diameter >> density >> x >> y >> z;
    REQUIRE(id >= 1);
    REQUIRE(id <= ref.size());
    const auto& q = ref[id - 1];
    max_dx = std::max({max_dx, std::abs(x - q.x.x()), std::abs(y - q.x.y()), std::abs(z - q.x.z()),
                       std::abs(diameter - 2.0 * q.radius)});
    CHECK(density == s.density_kg_m3);
    ++lines_after;
  }
  CHECK(atoms == 5903);
  CHECK(lines_after == 5903);
  CHECK(max_dx == 0.0);  // %.17g round-trips
}
