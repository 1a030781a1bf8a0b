#include <catch2/catch.hpp>

#include "coupling/dem_targets.hpp"
#include "kinetics/paper_series.hpp"
#include "kinetics/rates.hpp"
#include "kinetics/rest_state.hpp"

using namespace thixodem;
TEST_CASE("Eq 15 and Eqs 16-17 targets at rest match P10 and P11 (series 1, t0 = 10 min)") {
  const auto p = kinetics::paper_series(1);
  const auto rs = kinetics::rest_state(kinetics::derive_rates(p), 600.0);
  kinetics::PopulationState st;
  st.x_h = rs.x_h;
  st.x_d = rs.x_d;
  st.x_f = rs.x_f;
  const auto t = coupling::dem_targets(p, st, 5903);
  CHECK(t.counts.clumped == 164);
  CHECK(t.counts.flocculated == 5737);
  CHECK(t.counts.dispersed == 2);
  CHECK(t.bond.k_nt_N_per_m == Approx(4854.61).margin(0.01));
  CHECK(t.bond.k_st_N_per_m == Approx(1668.35).margin(0.01));
}

