#include <catch2/catch.hpp>
#include <map>
#include <numeric>
#include <vector>

#include "coupling/dem_targets.hpp"
#include "kinetics/paper_series.hpp"
#include "kinetics/rates.hpp"
#include "kinetics/rest_state.hpp"

using namespace thixodem;
using coupling::plan_reclassification;
using dem::ParticleClass;

namespace {
struct Pop {
  std::vector<std::uint8_t> cls;
  std::vector<std::uint32_t> id;
};
Pop population(long d, long f, long c) {
  Pop p;
  for (long k = 0; k < d + f + c; ++k) {
    p.cls.push_back(static_cast<std::uint8_t>(k < d ? 0 : (k < d + f ? 1 : 2)));
    p.id.push_back(static_cast<std::uint32_t>(1000 + 7 * k));  // ids need not be dense
  }
  return p;
}
kinetics::DiscreteCounts apply(Pop& p, const coupling::ReclassificationPlan& plan) {
  std::map<std::uint32_t, std::size_t> index;
  for (std::size_t k = 0; k < p.id.size(); ++k) index[p.id[k]] = k;
  for (const auto& ch : plan.changes) {
    auto& c = p.cls.at(index.at(ch.id));
    REQUIRE(c == static_cast<std::uint8_t>(ch.from));  // the plan knows each particle's class
    c = static_cast<std::uint8_t>(ch.to);
  }
  kinetics::DiscreteCounts n;
  for (auto c : p.cls) (c == 0 ? n.dispersed : c == 1 ? n.flocculated : n.clumped)++;
  return n;
}
}  // namespace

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

TEST_CASE("reclassification reaches the target with the fewest changes, clumps from flocs first") {
  Pop p = population(5903, 0, 0);  // right after mixing: all dispersed
  // rest: most flocculate, a few clump — clumps must come from the dispersed (no flocs yet)
  auto plan = plan_reclassification(p.cls, p.id, {164, 5737, 2}, 42);
  CHECK(plan.changes.size() == 164 + 5737);
  CHECK(plan.clumped_excess == 0);
  auto n = apply(p, plan);
  CHECK(n.clumped == 164);
  CHECK(n.flocculated == 5737);
  CHECK(n.dispersed == 2);
  // further rest: 10 more clumped, taken from the flocs; dispersed unchanged
  plan = plan_reclassification(p.cls, p.id, {174, 5727, 2}, 42);
  REQUIRE(plan.changes.size() == 10);
  for (const auto& ch : plan.changes) {
    CHECK(ch.from == ParticleClass::flocculated);
    CHECK(ch.to == ParticleClass::clumped);
  }
  n = apply(p, plan);
  CHECK(n.clumped == 174);
  CHECK(n.dispersed == 2);
  // shear disperses 20 flocs
  plan = plan_reclassification(p.cls, p.id, {174, 5707, 22}, 42);
  CHECK(plan.changes.size() == 20);
  n = apply(p, plan);
  CHECK(n.flocculated == 5707);
  CHECK(n.dispersed == 22);
}

TEST_CASE("clumps never split: a lower clumped target is reported, not applied") {
  Pop p = population(10, 80, 10);
  const auto plan = plan_reclassification(p.cls, p.id, {4, 86, 10}, 1);
  CHECK(plan.clumped_excess == 6);
  for (const auto& ch : plan.changes) CHECK(ch.from != ParticleClass::clumped);
  const auto n = apply(p, plan);
  CHECK(n.clumped == 10);
  CHECK(n.flocculated == 80);  // 86 wanted, 6 of them stay clumped
  CHECK(n.dispersed == 10);
  CHECK(plan.achieved.clumped == 10);
  CHECK(plan.achieved.flocculated == 80);
}

TEST_CASE("reclassification is reproducible, seed-dependent and independent of particle order") {
  Pop a = population(100, 0, 0);
  const auto p1 = plan_reclassification(a.cls, a.id, {0, 50, 50}, 7);
  const auto p2 = plan_reclassification(a.cls, a.id, {0, 50, 50}, 7);
  const auto p3 = plan_reclassification(a.cls, a.id, {0, 50, 50}, 8);
  auto ids = [](const coupling::ReclassificationPlan& pl) {
    std::vector<std::uint32_t> v;
    for (const auto& c : pl.changes) v.push_back(c.id);
    std::sort(v.begin(), v.end());
    return v;
  };
  CHECK(ids(p1) == ids(p2));
  CHECK(ids(p1) != ids(p3));
  // same particles listed in reverse order: the same ids move
  Pop r = a;  // (reversed copies, not std::reverse: GCC 12 -march=native warns falsely on it)
  r.cls.assign(a.cls.rbegin(), a.cls.rend());
  r.id.assign(a.id.rbegin(), a.id.rend());
  CHECK(ids(plan_reclassification(r.cls, r.id, {0, 50, 50}, 7)) == ids(p1));
  // the chosen half is not the first or last half of the insertion order
  const auto chosen = ids(p1);
  const auto below_median =
      std::count_if(chosen.begin(), chosen.end(), [](std::uint32_t v) { return v < 1000 + 7 * 50; });
  CHECK(below_median > 10);
  CHECK(below_median < 40);
}

TEST_CASE("reclassification rejects targets that do not sum to the particle count") {
  Pop p = population(3, 0, 0);
  CHECK_THROWS_AS(plan_reclassification(p.cls, p.id, {0, 2, 2}, 0), std::invalid_argument);
  CHECK_THROWS_AS(plan_reclassification(p.cls, p.id, {-1, 2, 2}, 0), std::invalid_argument);
}
