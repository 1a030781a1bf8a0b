#pragma once
// The shear rate the kinetics see, measured from the DEM (the "shear rate ← DEM" half of the
// macro step): the local strain rate of each particle from its neighbours' displacements over
// the macro step, and the sample's mass-weighted mean of it.
//
// Local estimator (Falk & Langer's best affine fit, 1998, as used for D²_min in granular and
// glassy flows): for particle i and its neighbours j in the configuration at the start of the
// window (|x_j − x_i| < neighbour_factor · (r_i + r_j)), the deformation gradient F that best
// maps the separations d_ij onto their values at the end, d'_ij ≈ F d_ij, in least squares:
//     F = (Σ d'_ij d_ijᵀ)(Σ d_ij d_ijᵀ)⁻¹.
// Its rotation is removed by the polar decomposition (right stretch U = √(FᵀF)), so a rigid
// rotation — the bed turning with the rotor — measures zero at any angle; the Biot strain
// E = U − 1 over the window length Δt gives the strain-rate tensor D = E/Δt, and the scalar
//     γ̇_i = √(2 D′:D′),   D′ = D − tr(D)/3 · 1   (deviatoric part),
// which is the shear rate γ̇ of a simple shear v_x = γ̇ z (the convention of Eqs 6–9: the
// shear strain rate of the material).
//
// Why displacements over the window, not instantaneous velocities: rattling particles in a
// packing carry velocity fluctuations far larger than the mean flow gradient at viscometer
// speeds; over a window they average out (the displacement of a rattler is bounded), so the
// estimate converges as the window grows instead of measuring the granular temperature.
//
// Why the sample mean (mass-weighted over every fitted particle): the kinetics are a
// mean-field model of the whole sample's counts, and the shear term of Eq 9 is linear in γ̇, so
// the sample's total deflocculation rate Σ_i κ γ̇_i N_f,i / N equals κ · mean(γ̇) when the flocs
// are spread evenly. A sheared-zone mean would apply the rotor's local rate to the whole
// sample. The 90th percentile of γ̇_i is reported beside it as a sheared-zone figure.
//
// Particles with fewer than min_neighbours neighbours, or whose separations do not span three
// dimensions (condition of Σ d dᵀ below min_condition), are not fitted: their local value is
// NaN, they are left out of the mean and counted.
#include <cstddef>
#include <span>
#include <vector>

#include "dem/vec3.hpp"

namespace thixodem::coupling {

struct StrainRateOptions {
  double neighbour_factor = 1.5;   // neighbours: centre distance < factor · (r_i + r_j)
  std::size_t min_neighbours = 6;  // fewer: not fitted
  double min_condition = 1e-3;     // λ_min / λ_max of Σ d dᵀ; below: not fitted (coplanar)
};

struct StrainRateField {
  std::vector<double> shear_rate_per_s;  // γ̇_i per particle, input order; NaN = not fitted
  double mean_per_s = 0.0;               // mass-weighted mean over the fitted particles
  double p90_per_s = 0.0;                // 90th percentile (by mass) of the fitted γ̇_i
  std::size_t fitted = 0;
  std::size_t not_fitted = 0;
};

// x_begin, x_end: centres at the start and the end of the window (same order, same particles);
// radius, mass per particle; window_s > 0. Throws std::invalid_argument for mismatched sizes,
// a window ≤ 0, non-finite positions or options out of range.
StrainRateField strain_rate_from_displacements(std::span<const dem::Vec3> x_begin,
                                               std::span<const dem::Vec3> x_end,
                                               std::span<const double> radius,
                                               std::span<const double> mass, double window_s,
                                               const StrainRateOptions& options = {});

// The scalar shear rate of a strain-rate tensor D (1/s): √(2 D′:D′) with D′ its deviatoric part.
double shear_rate_magnitude(const Eigen::Matrix3d& D);

}  // namespace thixodem::coupling
