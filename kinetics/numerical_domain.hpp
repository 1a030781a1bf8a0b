#pragma once
// The domain in which the kinetics' numerics are verified: inputs outside it are refused
// (std::invalid_argument in the library, exit status 2 naming the key and the limit in the
// scenario reader and the command line) instead of being integrated into nonsense. Reasons and
// the verification in docs/KINETICS.md ("Numerical domain"); the corners of the rate domain are
// integrated in tests/kinetics/test_numerical_domain.cpp.
//
// The population ODE's numerics depend on three rates (population_rhs.hpp): the Brownian rate
// aN (fractions, 1/s; 5.4 for the paper's mortars), the hydration rate β (4.6e-5 1/s) and the
// shear rate of deflocculation c = κ γ̇ / cos θ_cm0 (6.25e-5 1/s per 1/s of shear), and on the
// tolerances. Measured over the corners (aN 0 – 1e3, β 1e-10 – 1, c 0 – 100, from mixing and
// from rest, with and without reflocculation, both draws, closed forms on and off, through
// saturation, up to 1e7 s): with rtol in [1e-13, 1e-6] and atol in [1e-20, 1e-14], CVODE never
// fails, the largest negative it leaves (clamped and counted) is 7.4e-10 and so is the largest
// defect of the fractions' sum, with at most 15 674 steps per run. Beyond: with atol 1e-10 the
// state is off by 18; with aN = 1e4 and c = 1e3 CVODE fails or loses 1e-3 of the mass; at
// c = 1e8 it fails; at c ≈ 6e15 even its Newton matrix no longer conserves the sum (a 1e60 1/s
// shear rate once ended as x_h = 1, every floc "hydrated", with no clamp reported).
namespace thixodem::kinetics::domain {

// Rates (derived from the inputs; the library checks them).
inline constexpr double max_brownian_rate_per_s = 1e3;  // aN: Brownian time τ_B ≥ 1 ms
inline constexpr double max_hydration_rate_per_s = 1.0; // β: saturation no sooner than 1 s
inline constexpr double max_shear_c_per_s = 100.0;      // c: a floc broken in no less than 10 ms

// Time after mixing (s): 116 days, far past setting (t_i = 6 h at 20 °C); the spacing of doubles
// there (1.9e-9 s) stays far below the shortest scenario segment.
inline constexpr double max_time_after_mixing_s = 1e7;

// Integrator tolerances of a scenario (PopulationOptions; atol on fractions): the measured
// domain above. atol ≤ 1e-14 is also what keeps x_d ~ 1e-4 to its relative accuracy (audit D8);
// atol 1e-25 made CVODE fail at aN = 1e3, β = 1 from mixing. (The library itself accepts any
// rtol in (0, 1) and atol > 0 — the work–precision sweep goes to rtol 1e-4 — and refuses, as a
// numerical failure, a state whose sum it has to correct by more than max_sum_defect.)
inline constexpr double min_rtol = 1e-13, max_rtol = 1e-6;
inline constexpr double min_atol = 1e-20, max_atol = 1e-14;

// The largest |Σx − 1| (after clamping negatives) the output projection may remove: 1000 times
// the worst case inside the domain. Larger means the integration went wrong: std::runtime_error.
inline constexpr double max_sum_defect = 1e-6;

// Inputs (KineticParameters and the schedule), each with a range that keeps the derived rates
// above finite and in their domain for the paper's other values.
inline constexpr double max_N_per_m3 = 1e30;            // number concentration (paper 5e17)
inline constexpr double min_eta_Pa_s = 1e-6, max_eta_Pa_s = 1e3;  // paper 1e-3 (water)
inline constexpr double min_t_i_min = 1e-2, max_t_i_min = 1e6;    // paper 360 min
inline constexpr double max_E_J_per_mol = 2e5;          // paper 45–54 kJ/mol
inline constexpr double max_kappa = 100.0;              // paper 5e-5–6.7e-5 (λ/A_cm)
inline constexpr double min_cos_theta_cm0 = 1e-3;
inline constexpr double max_stiffness_N_per_m = 1e12;   // Table 4: 1e3–1e4 N/m
inline constexpr double max_shear_rate_per_s = 1e6;     // fresh concrete: ≤ 1e3 1/s
inline constexpr double min_segment_duration_s = 1e-6;  // a scenario segment
inline constexpr double max_blaine_m2_per_kg = 1e4;     // cements: 300–600 m²/kg

// Output rows of `thixodem kinetics` (the schedule start, every interval inside each segment,
// every segment end, the extra times): about 0.4 kB each in memory and on disk.
inline constexpr double max_output_rows = 1e6;
inline constexpr double bytes_per_output_row = 400.0;

}  // namespace thixodem::kinetics::domain
