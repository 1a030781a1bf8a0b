// The bonded-pair law as the engine core sees it (dem/bonded_law.hpp): a law registered with
// World::set_bonded_law is asked for its kernel once per contact pass and its policy is applied
// to every bonded list entry, touching or not; without a law a bonded entry is an ordinary
// dispersed contact. The law here is a test law (a constant attraction), not the parallel bond:
// the engine core must work with any law behind the interface.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "dem/bonded_law.hpp"
#include "dem_test_support.hpp"

using namespace thixodem::dem;

namespace {

// Pulls j towards i with a constant force F0 along n; counts its calls per force buffer.
struct AttractionPolicy {
  static constexpr bool active = true;
  double F0 = 0.0;
  std::uint64_t* calls = nullptr;  // one counter per buffer
  double* last_overlap = nullptr;
  void apply(std::int32_t /*law_slot*/, const PairKinematics& k, int buffer, PairLoad& out) const {
    out.force_j -= F0 * k.n;
    ++calls[buffer];
    *last_overlap = k.overlap;
  }
};

class AttractionLaw final : public BondedLaw {
 public:
  explicit AttractionLaw(double F0, std::vector<std::string>* hook_log = nullptr, std::string name = "")
      : hook_log_(hook_log), name_(std::move(name)) {
    policy_.F0 = F0;
  }
  BondedPass begin_contact_pass(World& /*world*/, int buffers) override {
    ++passes;
    calls.resize(static_cast<std::size_t>(buffers), 0);
    policy_.calls = calls.data();
    policy_.last_overlap = &last_overlap;
    return {&bonded_range_kernel<AttractionPolicy>, &policy_};
  }
  void end_of_step(World& /*world*/) override {
    if (hook_log_) hook_log_->push_back(name_);
  }
  std::uint64_t total_calls() const {
    std::uint64_t n = 0;
    for (const std::uint64_t c : calls) n += c;
    return n;
  }
  std::uint64_t passes = 0;
  std::vector<std::uint64_t> calls;
  double last_overlap = 0.0;

 private:
  AttractionPolicy policy_;
  std::vector<std::string>* hook_log_;
  std::string name_;
};

class HookLogger final : public StepExtension {
 public:
  HookLogger(std::vector<std::string>& log, std::string name) : log_(log), name_(std::move(name)) {}
  void end_of_step(World& /*world*/) override { log_.push_back(name_); }
  bool wrote_force_buffers() const override { return false; }

 private:
  std::vector<std::string>& log_;
  std::string name_;
};

constexpr double r = 1e-3, gap = 2e-4;  // m: apart, within the Verlet skin

World two_apart(int threads = 1) {
  WorldConfig c = dem_test::quiet_config(1e-6, Vec3::Constant(-0.05), Vec3::Constant(0.05), threads);
  c.skin_m = 1e-3;
  World w(c, ContactParams{1000.0, 400.0, 0.1, 0.0, 0.3}, ContactParams{1000.0, 400.0, 0.1, 0.0, 0.3});
  w.add_particle(Vec3::Zero(), r, 2500.0);
  w.add_particle(Vec3(2.0 * r + gap, 0.0, 0.0), r, 2500.0);
  return w;
}

}  // namespace

TEST_CASE("bonded law: a registered law's policy acts on the bonded pair every step, touching or not") {
  World w = two_apart();
  AttractionLaw law(2e-3);
  w.set_bonded_law(&law);
  w.initialize();
  CHECK(law.passes == 1);  // the loads at t = 0
  CHECK(law.total_calls() == 0);  // nothing bonded yet
  REQUIRE(w.set_pair_state(0, 1, PairState::bonded, 0));
  w.step();
  CHECK(law.passes == 2);  // one call of the interface per contact pass
  CHECK(law.total_calls() == 1);  // the policy, once for the one bonded entry
  CHECK(law.last_overlap == Approx(-gap).epsilon(1e-9));
  const Particles& p = w.particles();
  const std::size_t i = w.index_of(0), j = w.index_of(1);
  const Vec3 n = (p.x[j] - p.x[i]).normalized();
  // no contact (they do not touch): the loads are the law's alone
  CHECK((p.force[j] + 2e-3 * n).norm() <= 1e-15);
  CHECK((p.force[i] - 2e-3 * n).norm() <= 1e-15);
  w.advance(9);
  CHECK(law.passes == 11);
  CHECK(law.total_calls() == 10);
}

TEST_CASE("bonded law: without a law, or when it is removed, a bonded entry is a plain contact") {
  World w = two_apart();
  AttractionLaw law(2e-3);
  w.set_bonded_law(&law);
  w.initialize();
  REQUIRE(w.set_pair_state(0, 1, PairState::bonded, 0));
  w.set_bonded_law(nullptr);
  CHECK(w.bonded_law() == nullptr);
  w.step();
  CHECK(law.passes == 1);  // not asked any more
  CHECK(w.particles().force[0].norm() == 0.0);  // apart: no contact force
  CHECK(w.particles().force[1].norm() == 0.0);
}

TEST_CASE("bonded law: a replaced law takes the old one's place among the step hooks") {
  std::vector<std::string> log;
  World w = two_apart();
  HookLogger first(log, "first"), last(log, "last");
  AttractionLaw old_law(1e-3, &log, "old"), new_law(1e-3, &log, "new");
  w.add_extension(&first);
  w.set_bonded_law(&old_law);
  w.add_extension(&last);
  w.initialize();
  w.step();
  w.set_bonded_law(&new_law);
  w.step();
  CHECK(log == std::vector<std::string>{"first", "old", "last", "first", "new", "last"});
  CHECK(old_law.passes == 2);  // initialize and the first step
  CHECK(new_law.passes == 1);
  // a law that is a plain extension already cannot be registered as the bonded law too
  World v = two_apart();
  AttractionLaw twice(1e-3);
  v.add_extension(static_cast<StepExtension*>(&twice));
  CHECK_THROWS_AS(v.set_bonded_law(&twice), SetupError);
}

TEST_CASE("bonded law: the policy sees each bonded pair once on two threads, in that range's buffer") {
  // a row of 40 spheres, each bonded to its right neighbour: the two ranges share one pair
  WorldConfig c = dem_test::quiet_config(1e-6, Vec3::Constant(-0.1), Vec3::Constant(0.1), 2);
  c.skin_m = 1e-3;
  World w(c, ContactParams{1000.0, 400.0, 0.1, 0.0, 0.3}, ContactParams{1000.0, 400.0, 0.1, 0.0, 0.3});
  for (int k = 0; k < 40; ++k) w.add_particle(Vec3(k * (2.0 * r + gap), 0.0, 0.0), r, 2500.0);
  AttractionLaw law(1e-3);
  w.set_bonded_law(&law);
  w.initialize();
  REQUIRE(w.threads() == 2);
  for (std::uint32_t id = 0; id + 1 < 40; ++id)
    REQUIRE(w.set_pair_state(w.index_of(id), w.index_of(id + 1), PairState::bonded, static_cast<std::int32_t>(id)));
  w.step();
  REQUIRE(law.calls.size() == 2);
  CHECK(law.total_calls() == 39);
  CHECK(law.calls[0] > 0);
  CHECK(law.calls[1] > 0);
  // inner spheres are pulled both ways: net zero; the end spheres inwards
  const Particles& p = w.particles();
  for (std::uint32_t id = 1; id + 1 < 40; ++id) CHECK(p.force[w.index_of(id)].norm() <= 1e-17);
  CHECK(p.force[w.index_of(0)].x() == Approx(1e-3).epsilon(1e-12));
  CHECK(p.force[w.index_of(39)].x() == Approx(-1e-3).epsilon(1e-12));
}
