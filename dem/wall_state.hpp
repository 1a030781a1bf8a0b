#pragma once
// The walls at the current time: each set's pose, surface motion, law constants and the loads
// the particles put on it in the last contact pass; and every element in world coordinates (a
// flat array the contact pass indexes by global element number).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "dem/contact_law_viscous.hpp"
#include "dem/walls.hpp"

namespace thixodem::dem {

enum class WallElementKind : std::uint8_t { plane, profile_segment, triangle };

struct WallElementWorld {
  WallElementKind kind = WallElementKind::plane;
  std::uint32_t set = 0;
  Vec3 a = Vec3::Zero();  // plane: point; triangle: vertex a
  Vec3 b = Vec3::Zero();  // plane: unit normal; triangle: vertex b
  Vec3 c = Vec3::Zero();  // triangle: vertex c
  ProfileSegment segment;  // profile segment (meridian coordinates of the set's axis)
};

struct WallSetState {
  ContactParams params;
  ViscousCoefficients coeffs;
  // pose relative to the reference pose: x = axis_point_ref + offset + R (x_ref − axis_point_ref)
  Vec3 offset = Vec3::Zero();
  double angle = 0.0;  // rad about motion.axis
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Vec3 axis_point = Vec3::Zero();  // current (torques are taken about it)
  Vec3 axis = Vec3::UnitZ();
  Vec3 velocity = Vec3::Zero();   // translation velocity over the current step, m/s
  double omega = 0.0;             // angular speed over the current step, rad/s
  Vec3 omega_vec = Vec3::Zero();  // omega · axis
  bool omega_override = false;    // set_wall_angular_speed replaced the schedule
  double omega_override_value = 0.0;
  bool velocity_override = false;
  Vec3 velocity_override_value = Vec3::Zero();
  Vec3 profile_origin = Vec3::Zero();
  Vec3 profile_axis = Vec3::UnitZ();
  double rotation_extent = 0.0;  // largest distance of a non-axisymmetric point from the axis
  Vec3 offset_at_build = Vec3::Zero();
  double angle_at_build = 0.0;
  // loads from the last contact pass (on the wall), and the work done by the wall
  Vec3 force = Vec3::Zero();   // N
  Vec3 torque = Vec3::Zero();  // N·m about axis_point
  double power = 0.0;          // W, work rate of the wall on the particles
  double work = 0.0;           // J, since the start
  std::uint32_t contacts = 0;

  // Surface velocity of the set at point p.
  Vec3 surface_velocity(const Vec3& p) const { return velocity + omega_vec.cross(p - axis_point); }
  // Upper bound of how far any wall point moved since the last list build.
  double displacement_since_build() const {
    return (offset - offset_at_build).norm() + std::abs(angle - angle_at_build) * rotation_extent;
  }
};

// The closest point on a cylinder band (a profile segment of constant radius: the beaker's wall,
// a rotor's side) when x lies between the band's ends and off its surface and axis: straight
// across, one square root and one division instead of the general segment's two of each (the
// general case as an out-of-line call was a visible share of the benchmark's time,
// bench/RESULTS.md "Figures behind the code's design"). Returns false
// when the general case must decide (an end, the surface itself, the axis).
inline bool cylinder_band_closest_point(const WallElementWorld& e, const WallSetState& s,
                                        const Vec3& x, Vec3& point, Vec3& normal,
                                        double& distance) {
  const double R = e.segment.rho0;
  if (e.segment.rho1 != R) return false;
  const Vec3 d = x - s.profile_origin;
  const double z = d.dot(s.profile_axis);
  if (!(z > std::min(e.segment.z0, e.segment.z1) && z < std::max(e.segment.z0, e.segment.z1)))
    return false;
  const Vec3 radial = d - z * s.profile_axis;
  const double rho = radial.norm();
  if (!(rho > 0.0) || rho == R) return false;
  const Vec3 e_rho = radial / rho;
  point = s.profile_origin + z * s.profile_axis + R * e_rho;
  distance = std::abs(rho - R);
  normal = rho > R ? e_rho : Vec3(-e_rho);
  return true;
}

// The general closest-point code of every element kind, without the cylinder-band shortcut (for
// the contact pass, which tried cylinder_band_closest_point inline first).
inline void wall_closest_point_general(const WallElementWorld& e, const WallSetState& s,
                                       const Vec3& x, Vec3& point, Vec3& normal,
                                       double& distance) {
  switch (e.kind) {
    case WallElementKind::plane: {
      distance = (x - e.a).dot(e.b);
      normal = e.b;
      point = x - distance * e.b;
      return;
    }
    case WallElementKind::profile_segment: {
      const Vec3 d = x - s.profile_origin;
      const double z = d.dot(s.profile_axis);
      const Vec3 radial = d - z * s.profile_axis;
      const double rho = radial.norm();
      Vec3 e_rho;
      if (rho > 0.0) {
        e_rho = radial / rho;
      } else {
        const Vec3 t = std::abs(s.profile_axis.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
        e_rho = (t - t.dot(s.profile_axis) * s.profile_axis).normalized();
      }
      double rc, zc;
      closest_point_on_segment_2d(rho, z, e.segment, rc, zc);
      point = s.profile_origin + zc * s.profile_axis + rc * e_rho;
      break;
    }
    case WallElementKind::triangle:
      point = closest_point_on_triangle(x, e.a, e.b, e.c);
      break;
  }
  const Vec3 d = x - point;
  distance = d.norm();
  if (distance > 0.0) {
    normal = d / distance;
  } else if (e.kind == WallElementKind::triangle) {
    normal = (e.b - e.a).cross(e.c - e.a).normalized();
  } else {  // on a profile segment: the segment's in-plane normal
    const double dr = e.segment.rho1 - e.segment.rho0, dz = e.segment.z1 - e.segment.z0;
    const Vec3 radial = (x - s.profile_origin) - (x - s.profile_origin).dot(s.profile_axis) * s.profile_axis;
    const Vec3 e_rho = radial.norm() > 0.0 ? Vec3(radial.normalized()) : Vec3::UnitX();
    normal = (dz * e_rho - dr * s.profile_axis).normalized();
  }
}

// Closest-point geometry of particle centre x against element e: the contact point on the wall,
// the unit normal from the wall to the particle and the (signed, for planes) distance.
inline void wall_closest_point(const WallElementWorld& e, const WallSetState& s, const Vec3& x,
                               Vec3& point, Vec3& normal, double& distance) {
  if (e.kind == WallElementKind::profile_segment &&
      cylinder_band_closest_point(e, s, x, point, normal, distance))
    return;
  wall_closest_point_general(e, s, x, point, normal, distance);
}

}  // namespace thixodem::dem
