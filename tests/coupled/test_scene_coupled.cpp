#include <catch2/catch.hpp>
#include <string>

#include "io/input_error.hpp"
#include "driver/sample_assembly.hpp"
#include "io/scene_coupled.hpp"

using namespace thixodem;
using io::InputError;

namespace {
const std::string good = R"(test = "viscometer"
series = 1
rest_min = [0, 10]
[rotor]
[protocol]
rpm = [0.5, 1, 2.5, 5, 10]
)";

InputError error_for(const std::string& text) {
  try {
    io::parse_coupled_scene(text, "bad.toml");
  } catch (const InputError& e) {
    return e;
  }
  FAIL("scene accepted, expected an InputError:\n" << text);
  throw std::logic_error("unreachable");
}

void check(const InputError& e, long line, const std::string& key, const std::string& expectation) {
  INFO(e.what());
  CHECK(e.file() == "bad.toml");
  REQUIRE(e.line().has_value());
  CHECK(*e.line() == line);
  CHECK(e.key() == key);
  CHECK(std::string(e.what()).find(expectation) != std::string::npos);
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto k = s.find(from);
  REQUIRE(k != std::string::npos);
  return s.replace(k, from.size(), to);
}
}  // namespace

TEST_CASE("coupled scene: the paper's series fill every value; the defaults are the documented ones") {
  const io::CoupledScene s = io::parse_coupled_scene(good, "good.toml");
  CHECK(s.test == io::CoupledTest::viscometer);
  CHECK(*s.series == 1);
  CHECK(s.sample.particles == 5903);                    // §3.3
  CHECK(s.sample.density_kg_per_m3 == 2897.0);          // §3.2
  CHECK(s.particle_contact.k_n == 1200.0);              // Table 3
  CHECK(s.particle_contact.k_s == 200.0);
  CHECK(s.particle_contact.friction == 0.2);
  CHECK(s.wall_contact.friction == 0.4);
  CHECK(s.bonds.sigma_c_Pa == 550.0);                   // Table 4
  CHECK(s.bonds.tau_c_Pa == 22.0);
  CHECK(s.rotor.elements == 32);
  CHECK(s.beaker.inner_diameter_m == Approx(0.085));
  const io::CoupledScene s3 = io::parse_coupled_scene(
      replace(replace(good, "series = 1", "series = 3"), "rest_min = [0, 10]\n", ""), "s3.toml");
  CHECK(s3.particle_contact.k_n == 35.0);
  CHECK(s3.sample.density_kg_per_m3 == 2743.0);
  CHECK(s3.rest_min == std::vector<double>{0, 10, 20, 30});  // Table 2: Δt = 10 min
}

TEST_CASE("coupled scene: [bonds] strength_scale multiplies both strengths of the bond law, nothing else") {
  const io::CoupledScene plain = io::parse_coupled_scene(good, "good.toml");
  CHECK(plain.bonds.strength_scale == 1.0);
  const io::CoupledScene scaled =
      io::parse_coupled_scene(good + "[bonds]\nsigma_c_Pa = 500\ntau_c_Pa = 20\nstrength_scale = 250\n", "s.toml");
  const dem::BondLaw a = driver::bond_law_for(plain, 0.5);
  const dem::BondLaw b = driver::bond_law_for(scaled, 0.5);
  CHECK(b.sigma_c == 125000.0);
  CHECK(b.tau_c == 5000.0);
  CHECK(b.k_n == a.k_n);  // Eqs 16-17 do not depend on the strengths
  CHECK(b.k_s == a.k_s);
  CHECK(b.radius_coefficient == a.radius_coefficient);
  check(error_for(good + "[bonds]\nstrength_scale = 0\n"), 8, "bonds.strength_scale", "in (0, 1e6]");
  check(error_for(good + "[bonds]\nstrength_scale = -3\n"), 8, "bonds.strength_scale", "in (0, 1e6]");
}

TEST_CASE("coupled scene bad input: unknown test, missing rotor, rpm <= 0, empty protocol") {
  check(error_for(replace(good, "\"viscometer\"", "\"flow-tabel\"")), 1, "test", "viscometer");
  check(error_for(replace(good, "[rotor]\n", "")), 1, "rotor", "missing required table [rotor]");
  check(error_for(replace(good, "rpm = [0.5, 1, 2.5, 5, 10]", "rpm = [0, 1]")), 6, "protocol.rpm[1]",
        "a rotor speed > 0 (rpm)");
  check(error_for(replace(good, "rpm = [0.5, 1, 2.5, 5, 10]", "rpm = [-1]")), 6, "protocol.rpm[1]",
        "a rotor speed > 0 (rpm)");
  check(error_for(replace(good, "rpm = [0.5, 1, 2.5, 5, 10]", "rpm = []")), 6, "protocol.rpm", "empty");
  check(error_for(replace(good, "rpm = [0.5, 1, 2.5, 5, 10]", "rpm = [1, 0.5]")), 6, "protocol.rpm",
        "strictly increasing");
}

TEST_CASE("coupled scene bad input: test times that overlap the protocol, an unknown key, a bad rest list") {
  check(error_for(replace(good, "rest_min = [0, 10]", "rest_min = [0, 3]")), 3, "rest_min",
        "would start before test 1 ends");
  check(error_for(replace(good, "rest_min = [0, 10]", "rest_min = [10, 5]")), 3, "rest_min",
        "increase strictly");
  check(error_for(replace(good, "[rotor]\n", "[rotor]\ndiametre_mm = 30\n")), 5, "rotor.diametre_mm",
        "unknown key");
  CHECK_THROWS_AS(io::parse_rest_min_list("0,x"), InputError);
  CHECK_THROWS_AS(io::parse_rest_min_list("10,5"), InputError);
  CHECK_THROWS_AS(io::parse_rest_min_list(""), InputError);
  CHECK(io::parse_rest_min_list("0,5,10") == std::vector<double>{0, 5, 10});
}

TEST_CASE("coupled scene: the DEM's slowest speed and the standard-error test are read, bad values refused") {
  const std::string sem = good + "dem_min_rpm = 10\n[protocol.steady]\ntest = \"sem\"\nmin_angle_deg = 30\n"
                                 "batch_angle_deg = 12\nmin_batches = 6\nrel_tol = 0.04\n";
  const io::CoupledScene s = io::parse_coupled_scene(sem, "sem.toml");
  CHECK(s.protocol.dem_min_rpm == 10.0);
  CHECK(s.protocol.steady.test == "sem");
  CHECK(s.protocol.steady.batch_angle_rad == Approx(12.0 * 3.14159265358979 / 180.0));
  CHECK(s.protocol.steady.min_batches == 6);
  CHECK(s.protocol.steady.rel_tol == 0.04);
  const io::CoupledScene d = io::parse_coupled_scene(good, "good.toml");
  CHECK(d.protocol.dem_min_rpm == 0.0);  // off unless asked for
  CHECK(d.protocol.steady.test == "drift");
  check(error_for(replace(sem, "dem_min_rpm = 10", "dem_min_rpm = -1")), 7, "protocol.dem_min_rpm",
        "a rotor speed >= 0");
  check(error_for(replace(sem, "test = \"sem\"", "test = \"batch\"")), 9, "protocol.steady.test", "sem");
  check(error_for(replace(sem, "batch_angle_deg = 12", "batch_angle_deg = 0")), 11,
        "protocol.steady.batch_angle_deg", "an angle > 0");
  check(error_for(replace(sem, "min_batches = 6", "min_batches = 1")), 12, "protocol.steady.min_batches",
        "a batch count in [2, 100000]");
  check(error_for(replace(sem, "min_batches = 6", "min_batches = 6.5")), 12, "protocol.steady.min_batches",
        "got a floating-point number");
}
