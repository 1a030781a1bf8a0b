#pragma once
// Shared shapes for the clump tests.
#include "dem/clump_body.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <numbers>
#include <vector>

namespace clump_test {

using Eigen::Vector3d;
using thixodem::dem::SphereState;

inline constexpr double r = 1.5e-3;  // m
inline double mass_of(double radius) {
  return 2897.0 * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
}

inline SphereState sphere(std::uint32_t id, const Vector3d& x, double radius = r) {
  SphereState s;
  s.id = id;
  s.x = x;
  s.radius = radius;
  s.mass = mass_of(radius);
  return s;
}

// An arbitrary fixed rotation, so that no test relies on axis-aligned shapes.
inline Eigen::Matrix3d tilt() {
  return (Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()) *
          Eigen::AngleAxisd(-0.4, Vector3d::UnitZ()))
      .toRotationMatrix();
}

// A flat cross of 7 equal spheres: a chain of 5 along y (±2r, ±4r) and 2 along x (±2r).
// Principal moments (m r² units): I_y = 10.8, I_x = 42.8, I_z = 50.8 — three distinct values,
// the intermediate one about x.
inline std::vector<SphereState> cross_of_seven(const Vector3d& centre, const Eigen::Matrix3d& R) {
  const Vector3d offsets[7] = {{0, 0, 0},      {0, 2 * r, 0}, {0, -2 * r, 0}, {0, 4 * r, 0},
                               {0, -4 * r, 0}, {2 * r, 0, 0}, {-2 * r, 0, 0}};
  std::vector<SphereState> s;
  for (std::uint32_t k = 0; k < 7; ++k) s.push_back(sphere(10 + k, centre + R * offsets[k]));
  return s;
}

}  // namespace clump_test
