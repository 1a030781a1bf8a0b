#pragma once
// Walls: rigid sets of elements that move by prescription and are unaffected by the particles
// (paper §2.1: "The positions of wall elements are updated according to the wall motion
// velocity, unrelated to the Newton's Second Law").
//
// A WallSet is what moves as one piece and what force and torque are reported for (the beaker,
// the flow cone, the viscometer rotor). Its elements are of three kinds:
//  * plane           — an infinite half-space boundary; particles live on the +normal side and
//                      a particle centre that crosses it is still pushed back along +normal;
//  * profile segment — one segment of a meridian polyline (ρ, z) revolved about the set's axis:
//                      a finite cylinder (ρ = R), a truncated cone (ρ linear in z), a disc or
//                      annulus (z = const); the surface is a two-sided shell;
//  * triangle        — a facet of a mesh (two-sided); a rotor blade, any CAD shape.
// Shell contacts are found by closest point; where two elements of one set give the same
// closest point (a shared edge or vertex at a convex corner) the contact is counted once.
//
// Motion (WallMotion): a translation velocity switched on over [start_s, stop_s] (the flow
// cone lifting at a given speed) and a rotation about an axis at a time-dependent angular
// speed ω(t) (piecewise linear table; the viscometer's speed levels). Sets with planes cannot
// rotate; sets with profile segments rotate only about their own axis of revolution (the
// surface then stays in place and only its surface velocity ω × r acts, through friction).
//
// Units SI (m, m/s, rad/s). Factory helpers take SI too; the scene reader converts mm.
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "dem/contact_params.hpp"
#include "dem/vec3.hpp"

namespace thixodem::dem {

struct PlaneElement {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();  // unit, pointing to the particles' side
};

// Segment from (rho0, z0) to (rho1, z1) in the meridian coordinates of the set's axis
// (z measured along the axis from the axis origin, ρ ≥ 0 the distance from it).
struct ProfileSegment {
  double rho0 = 0.0, z0 = 0.0, rho1 = 0.0, z1 = 0.0;
};

struct TriangleElement {
  Vec3 a = Vec3::Zero(), b = Vec3::Zero(), c = Vec3::Zero();
};

// Which side of a closed-by-the-axis profile the particles must start on (the start-up check
// "particle outside the walls"); planes always require the +normal side.
enum class Containment : std::uint8_t { none, inside, outside };

struct WallMotion {
  Vec3 velocity = Vec3::Zero();  // translation, m/s, active on [start_s, stop_s]
  double start_s = 0.0;
  double stop_s = std::numeric_limits<double>::infinity();
  Vec3 axis_point = Vec3::Zero();  // rotation axis in the reference pose (moves with the set)
  Vec3 axis = Vec3::UnitZ();       // unit
  // ω(t) in rad/s about `axis` (right-hand rule), linear between table points, constant
  // outside; a repeated time gives a step. Empty = no rotation.
  std::vector<double> omega_t_s;
  std::vector<double> omega_rad_s;

  double omega_at(double t) const;
  Vec3 velocity_at(double t) const;
  bool rotates() const;
};

struct WallSet {
  std::string name;
  std::optional<ContactParams> params;  // default: the world's particle–wall parameters
  WallMotion motion;
  Containment containment = Containment::none;  // for the profile
  // reference pose (t = 0)
  std::vector<PlaneElement> planes;
  Vec3 profile_origin = Vec3::Zero();  // axis of revolution of the profile segments
  Vec3 profile_axis = Vec3::UnitZ();   // unit
  std::vector<ProfileSegment> profile;
  std::vector<TriangleElement> triangles;

  std::size_t element_count() const { return planes.size() + profile.size() + triangles.size(); }
};

// ---- factories (SI) -----------------------------------------------------------------------
WallSet make_plane(std::string name, const Vec3& point, const Vec3& normal);
// Finite cylinder of radius R about axis (origin + s·axis, s in [z_min, z_max]); caps add the
// end discs. containment: inside = a beaker (particles at ρ < R), outside = a rotor/pillar.
WallSet make_cylinder(std::string name, const Vec3& origin, const Vec3& axis, double radius,
                      double z_min, double z_max, bool bottom_cap, bool top_cap,
                      Containment containment);
// Truncated cone: radius r_bottom at z_bottom, r_top at z_top (flow cone: 45 mm → 20 mm over
// 75 mm), open ends, particles inside.
WallSet make_cone(std::string name, const Vec3& origin, const Vec3& axis, double r_bottom,
                  double r_top, double z_bottom, double z_top);
// Triangle mesh from vertices and index triples.
WallSet make_facets(std::string name, const std::vector<Vec3>& vertices,
                    const std::vector<std::array<std::uint32_t, 3>>& triangles);
// A disc rotor (the B-type viscometer's #3 disc) as a closed prism of `sides` sides: top and
// bottom faces (sides triangles each) and the rim (2·sides triangles) = 4·sides facets; 8 sides
// give the viscometer rotor's 32 elements. Centred at `centre`, faces ⊥ axis, circumradius `radius`.
WallSet make_disc_rotor(std::string name, const Vec3& centre, const Vec3& axis, double radius,
                        double thickness, int sides);

// ---- geometry -------------------------------------------------------------------------------
// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection §5.1.5).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);
// Closest point of segment s to (rho, z) in the meridian plane; returns (rho_c, z_c).
void closest_point_on_segment_2d(double rho, double z, const ProfileSegment& s, double& rho_c,
                                 double& z_c);
// Whether (rho, z) lies inside the polygon closed by the profile and the axis.
bool inside_profile(const std::vector<ProfileSegment>& profile, double rho, double z);

}  // namespace thixodem::dem
