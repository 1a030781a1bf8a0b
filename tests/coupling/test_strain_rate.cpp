#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "coupling/strain_rate.hpp"
#include "dem/packing.hpp"

using namespace thixodem;
using coupling::strain_rate_from_displacements;
using dem::Vec3;

namespace {
// A dense-ish random cloud of spheres in a box (radii 1.5–3 mm, as the paper's), with masses.
struct Cloud {
  std::vector<Vec3> x;
  std::vector<double> r, m;
};
Cloud cloud(std::size_t count, std::uint64_t seed) {
  dem::PackingSpec spec;
  spec.count = count;
  spec.r_min = 1.5e-3;
  spec.r_max = 3.0e-3;
  spec.seed = seed;
  spec.region.shape = dem::PackingRegion::Shape::box;
  spec.region.box_min = Vec3(0, 0, 0);
  spec.region.box_max = Vec3(0.06, 0.06, 0.06);
  Cloud c;
  for (const auto& s : dem::random_loose_packing(spec)) {
    c.x.push_back(s.x);
    c.r.push_back(s.radius);
    c.m.push_back(2897.0 * 4.0 / 3.0 * M_PI * s.radius * s.radius * s.radius);
  }
  return c;
}
// Neighbours reach 2.5 (r_i + r_j) in these loose clouds (solid fraction ~0.3): enough of them.
coupling::StrainRateOptions loose() {
  coupling::StrainRateOptions o;
  o.neighbour_factor = 2.5;
  return o;
}
}  // namespace

TEST_CASE("strain rate: an imposed simple shear v_x = g z is measured as g in every fitted particle") {
  const Cloud c = cloud(1500, 3);
  const double g = 2.0, dt = 1e-3;  // shear strain 2e-3 over the window
  std::vector<Vec3> x1 = c.x;
  for (Vec3& p : x1) p.x() += g * dt * p.z();
  const auto f = strain_rate_from_displacements(c.x, x1, c.r, c.m, dt, loose());
  REQUIRE(f.fitted > 1400);
  // affine field: every fit is exact up to the Biot strain's second-order term (γ²/8 relative)
  CHECK(f.mean_per_s == Approx(g).epsilon(1e-5));
  CHECK(f.p90_per_s == Approx(g).epsilon(1e-5));
  for (double v : f.shear_rate_per_s)
    if (std::isfinite(v)) CHECK(v == Approx(g).epsilon(1e-5));
}

TEST_CASE("strain rate: a rigid rotation and translation of any size measures zero") {
  const Cloud c = cloud(800, 5);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(0.3, -0.2, 1.0).normalized()).toRotationMatrix();
  std::vector<Vec3> x1;
  for (const Vec3& p : c.x) x1.push_back(R * p + Vec3(0.01, -0.02, 0.005));
  const auto f = strain_rate_from_displacements(c.x, x1, c.r, c.m, 0.05, loose());
  REQUIRE(f.fitted > 700);
  CHECK(f.mean_per_s < 1e-9);
  CHECK(f.p90_per_s < 1e-9);
}

TEST_CASE("strain rate: a planar extension e (x stretched, y compressed) gives 2e; a pure dilation gives 0") {
  const Cloud c = cloud(800, 9);
  const double e = 0.5, dt = 1e-3;
  std::vector<Vec3> x1 = c.x, x2 = c.x;
  for (Vec3& p : x1) {
    p.x() *= 1.0 + e * dt;
    p.y() *= 1.0 - e * dt;
  }
  for (Vec3& p : x2) p *= 1.0 + e * dt;  // isotropic: no deviatoric part
  // Biot strain of diag(1 ± ε): exactly ±ε, so D′ = diag(e, −e, 0) and √(2 D′:D′) = 2e
  const auto f1 = strain_rate_from_displacements(c.x, x1, c.r, c.m, dt, loose());
  CHECK(f1.mean_per_s == Approx(2.0 * e).epsilon(1e-9));
  const auto f2 = strain_rate_from_displacements(c.x, x2, c.r, c.m, dt, loose());
  CHECK(f2.mean_per_s < 1e-9);
}

TEST_CASE("strain rate: rattling noise on top of a shear averages out as the window grows") {
  const Cloud c = cloud(1500, 11);
  const double g = 0.1;  // strains up to 0.1: the Biot strain's second-order bias stays ~1e-4
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 1e-6);  // 1 µm rattling, independent of the window
  double previous_error = 1e300;
  for (double dt : {0.01, 0.1, 1.0}) {
    std::vector<Vec3> x1 = c.x;
    for (Vec3& p : x1) p += Vec3(g * dt * p.z() + noise(rng), noise(rng), noise(rng));
    const auto f = strain_rate_from_displacements(c.x, x1, c.r, c.m, dt, loose());
    const double error = std::abs(f.mean_per_s - g) / g;
    CHECK(error < previous_error);  // the noise's share shrinks like 1/window
    previous_error = error;
  }
  CHECK(previous_error < 0.01);
}

TEST_CASE("strain rate: lone particles are not fitted and leave the mean") {
  std::vector<Vec3> x = {Vec3(0, 0, 0), Vec3(1, 1, 1)};
  std::vector<double> r = {1e-3, 1e-3}, m = {1e-5, 1e-5};
  const auto f = strain_rate_from_displacements(x, x, r, m, 0.1);
  CHECK(f.fitted == 0);
  CHECK(f.not_fitted == 2);
  CHECK(std::isnan(f.shear_rate_per_s[0]));
  CHECK(f.mean_per_s == 0.0);
}

TEST_CASE("strain rate: mismatched arrays, a window <= 0 and non-finite positions are refused") {
  std::vector<Vec3> x = {Vec3(0, 0, 0)}, bad = {Vec3(NAN, 0, 0)};
  std::vector<double> r = {1e-3}, m = {1e-5}, none;
  CHECK_THROWS_AS(strain_rate_from_displacements(x, x, none, m, 0.1), std::invalid_argument);
  CHECK_THROWS_AS(strain_rate_from_displacements(x, x, r, m, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(strain_rate_from_displacements(x, x, r, m, -1.0), std::invalid_argument);
  CHECK_THROWS_AS(strain_rate_from_displacements(x, bad, r, m, 0.1), std::invalid_argument);
}
