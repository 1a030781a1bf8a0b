#pragma once
// The flow table's spread measured as a person with a ruler measures it (paper §3.1: "final
// diameters were measured"; the standards EN 1015-3, ASTM C1437 take two perpendicular
// diameters and their mean):
//
//   1. every particle is projected on the table plane (its centre's x, y; its radius kept);
//   2. the deposit is the connected group of particles with the largest solid volume, two
//      particles being linked when their projected discs are at most `gap_m` apart (edge to
//      edge; the run uses one mean particle diameter): a lone particle or a small group that
//      rolled away from the deposit is not where a ruler is put, one touching the deposit's
//      edge, or within a particle of it, is;
//   3. the deposit's extent along x and along y — from the farthest disc edge on one side to
//      the farthest on the other, a ruler's reading — gives the two diameters, and the spread
//      is their mean.
// The directions are the table's fixed x and y axes, not a principal-axes fit: the person
// measuring has no fit either, the fill's randomness has no preferred direction, and a fit
// would make the reading jump between two near-equal axes of an almost round deposit.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "dem/vec3.hpp"

namespace thixodem::driver {

struct SpreadMeasurement {
  double diameter_m = 0.0;                 // mean of the two diameters
  std::array<double, 2> diameters_m{};     // along x, along y
  std::array<double, 2> centre_m{};        // the middle of the two extents (x, y)
  std::size_t deposit_particles = 0;
  std::size_t strays = 0;                  // particles not in the deposit
  double height_m = 0.0;                   // the deposit's top (max z + r) above z = 0
};

// The spread of the particles at `x` (centres, m) with radii `r` (m): the rule above with
// strays farther than `gap_m` (edge to edge, in the plane) from the deposit. Empty input: all 0.
// `in_deposit`, when given, gets 1 for the deposit's particles and 0 for the strays.
SpreadMeasurement measure_spread(const std::vector<dem::Vec3>& x, const std::vector<double>& r,
                                 double gap_m, std::vector<std::uint8_t>* in_deposit = nullptr);

// When the ruler's reading stops changing. A deposit whose particles are all in place can keep
// a kinetic energy just above the at-rest threshold for seconds (bond springs without damping,
// rolling springs at their cap, a creeping edge of a few µm/s), while no reading a person would
// take changes: the test may then end on the reading itself. `update` takes the two diameters
// (mm) at DEM time t (s) and returns how long both have stayed within `tol_mm` of the values
// they had when the current still stretch began (0 when a diameter moved more than that: a
// new stretch starts there). A drift below tol_mm per stretch is thus not accumulated.
struct SpreadStillness {
  double since_s = -1.0;              // the stretch's start (< 0: none yet)
  std::array<double, 2> reference_mm{};  // the diameters at its start
  double update(double t_s, const std::array<double, 2>& diameters_mm, double tol_mm);
};

}  // namespace thixodem::driver
