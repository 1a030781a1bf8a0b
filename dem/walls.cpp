#include "dem/walls.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "dem/errors.hpp"

namespace thixodem::dem {

double WallMotion::omega_at(double t) const {
  const std::size_t n = omega_t_s.size();
  if (n == 0) return 0.0;
  if (t <= omega_t_s.front()) return omega_rad_s.front();
  if (t >= omega_t_s.back()) return omega_rad_s.back();
  // last k with t_k <= t (a repeated time is a step: the later value wins from t_k on)
  const auto it = std::upper_bound(omega_t_s.begin(), omega_t_s.end(), t);
  const std::size_t k = static_cast<std::size_t>(it - omega_t_s.begin()) - 1;
  const double t0 = omega_t_s[k], t1 = omega_t_s[k + 1];
  if (t1 <= t0) return omega_rad_s[k + 1];
  const double s = (t - t0) / (t1 - t0);
  return omega_rad_s[k] + s * (omega_rad_s[k + 1] - omega_rad_s[k]);
}

Vec3 WallMotion::velocity_at(double t) const {
  return (t >= start_s && t < stop_s) ? velocity : Vec3::Zero();
}

bool WallMotion::rotates() const {
  return std::any_of(omega_rad_s.begin(), omega_rad_s.end(), [](double w) { return w != 0.0; });
}

WallSet make_plane(std::string name, const Vec3& point, const Vec3& normal) {
  WallSet w;
  w.name = std::move(name);
  const double len = normal.norm();
  if (!(len > 0.0)) throw SetupError("wall '" + w.name + "': plane normal must not be zero");
  w.planes.push_back({point, normal / len});
  return w;
}

namespace {
Vec3 unit_axis(const Vec3& axis, const std::string& name) {
  const double len = axis.norm();
  if (!(len > 0.0) || !std::isfinite(len))
    throw SetupError("wall '" + name + "': axis must be a non-zero finite vector");
  return axis / len;
}
}  // namespace

WallSet make_cylinder(std::string name, const Vec3& origin, const Vec3& axis, double radius,
                      double z_min, double z_max, bool bottom_cap, bool top_cap,
                      Containment containment) {
  WallSet w;
  w.name = std::move(name);
  if (!(radius > 0.0)) throw SetupError("wall '" + w.name + "': cylinder radius must be > 0");
  if (!(z_max > z_min)) throw SetupError("wall '" + w.name + "': cylinder needs z_max > z_min");
  w.profile_origin = origin;
  w.profile_axis = unit_axis(axis, w.name);
  w.motion.axis_point = origin;
  w.motion.axis = w.profile_axis;
  w.containment = containment;
  if (bottom_cap) w.profile.push_back({0.0, z_min, radius, z_min});
  w.profile.push_back({radius, z_min, radius, z_max});
  if (top_cap) w.profile.push_back({radius, z_max, 0.0, z_max});
  return w;
}

WallSet make_cone(std::string name, const Vec3& origin, const Vec3& axis, double r_bottom,
                  double r_top, double z_bottom, double z_top) {
  WallSet w;
  w.name = std::move(name);
  if (!(r_bottom > 0.0 && r_top > 0.0))
    throw SetupError("wall '" + w.name + "': cone radii must be > 0");
  if (!(z_top > z_bottom)) throw SetupError("wall '" + w.name + "': cone needs z_top > z_bottom");
  w.profile_origin = origin;
  w.profile_axis = unit_axis(axis, w.name);
  w.motion.axis_point = origin;
  w.motion.axis = w.profile_axis;
  w.containment = Containment::inside;
  w.profile.push_back({r_bottom, z_bottom, r_top, z_top});
  return w;
}

WallSet make_facets(std::string name, const std::vector<Vec3>& vertices,
                    const std::vector<std::array<std::uint32_t, 3>>& triangles) {
  WallSet w;
  w.name = std::move(name);
  for (const auto& t : triangles) {
    for (auto k : t)
      if (k >= vertices.size())
        throw SetupError("wall '" + w.name + "': triangle vertex index " + std::to_string(k) +
                         " out of range (" + std::to_string(vertices.size()) + " vertices)");
    const Vec3 &a = vertices[t[0]], &b = vertices[t[1]], &c = vertices[t[2]];
    if (!((b - a).cross(c - a).norm() > 0.0))
      throw SetupError("wall '" + w.name + "': degenerate (zero-area) triangle");
    w.triangles.push_back({a, b, c});
  }
  return w;
}

WallSet make_disc_rotor(std::string name, const Vec3& centre, const Vec3& axis, double radius,
                        double thickness, int sides) {
  if (sides < 3) throw SetupError("wall '" + name + "': a disc rotor needs at least 3 sides");
  if (!(radius > 0.0 && thickness > 0.0))
    throw SetupError("wall '" + name + "': disc radius and thickness must be > 0");
  const Vec3 a = unit_axis(axis, name);
  const Vec3 trial = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 e1 = (trial - trial.dot(a) * a).normalized();
  const Vec3 e2 = a.cross(e1);
  std::vector<Vec3> v;
  const Vec3 top = centre + 0.5 * thickness * a, bottom = centre - 0.5 * thickness * a;
  v.push_back(top);     // 0
  v.push_back(bottom);  // 1
  const auto n = static_cast<std::uint32_t>(sides);
  for (std::uint32_t k = 0; k < n; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / n;
    const Vec3 r = radius * (std::cos(phi) * e1 + std::sin(phi) * e2);
    v.push_back(top + r);     // 2 + 2k
    v.push_back(bottom + r);  // 3 + 2k
  }
  std::vector<std::array<std::uint32_t, 3>> t;
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t k1 = (k + 1) % n;
    const std::uint32_t tk = 2 + 2 * k, bk = 3 + 2 * k, tk1 = 2 + 2 * k1, bk1 = 3 + 2 * k1;
    t.push_back({0, tk, tk1});
    t.push_back({1, bk1, bk});
    t.push_back({tk, bk, bk1});
    t.push_back({tk, bk1, tk1});
  }
  WallSet w = make_facets(std::move(name), v, t);
  w.motion.axis_point = centre;
  w.motion.axis = a;
  return w;
}

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

void closest_point_on_segment_2d(double rho, double z, const ProfileSegment& s, double& rho_c,
                                 double& z_c) {
  const double dr = s.rho1 - s.rho0, dz = s.z1 - s.z0;
  const double len2 = dr * dr + dz * dz;
  const double t = len2 > 0.0 ? ((rho - s.rho0) * dr + (z - s.z0) * dz) / len2 : 0.0;
  if (t <= 0.0) {
    rho_c = s.rho0;
    z_c = s.z0;
  } else if (t >= 1.0) {
    rho_c = s.rho1;
    z_c = s.z1;
  } else {
    rho_c = s.rho0 + t * dr;
    z_c = s.z0 + t * dz;
  }
}

bool inside_profile(const std::vector<ProfileSegment>& profile, double rho, double z) {
  if (profile.empty()) return false;
  // polygon: the profile polyline closed through the axis (ρ = 0) at both ends
  std::vector<std::pair<double, double>> poly;
  poly.emplace_back(0.0, profile.front().z0);
  for (const auto& s : profile) {
    poly.emplace_back(s.rho0, s.z0);
    poly.emplace_back(s.rho1, s.z1);
  }
  poly.emplace_back(0.0, profile.back().z1);
  bool in = false;  // even-odd rule
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto [ri, zi] = poly[i];
    const auto [rj, zj] = poly[j];
    if ((zi > z) != (zj > z)) {
      const double r_cross = ri + (z - zi) / (zj - zi) * (rj - ri);
      if (rho < r_cross) in = !in;
    }
  }
  return in;
}

}  // namespace thixodem::dem
