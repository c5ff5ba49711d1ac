// Checks every environment family must pass, run over the examples that
// `seac envs` lists: same seed gives the same trajectory, different seeds
// differ, observations stay inside the declared bounds over long random
// runs, the state JSON round-trips, and `step` does not allocate.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/registry.h"
#include "sim/rng.h"

#include "tests/counting_allocator.h"

namespace {

using seac::sim::Env;

// An id and its overrides ("control=continuous"), shown as "id k=v".
struct Case {
  std::string id;
  std::vector<std::string> args;
  std::string name() const {
    std::string n = id;
    for (const auto& a : args) n += " " + a;
    return n;
  }
  std::unique_ptr<Env> make() const { return seac::sim::make_env(id, args); }
};

std::vector<Case> contract_cases() {
  std::vector<Case> cases;
  for (const auto& f : seac::sim::env_families())
    if (f.family == "lbf" || f.family == "rware")
      for (const auto& id : f.examples) cases.push_back({id, {}});
  // Variants the examples do not cover, and the physics worlds in both control modes.
  cases.push_back({"Foraging-grid-3s-9x9-3p-3f-coop-v3", {}});
  cases.push_back({"rware-imgdict-Nd-tiny-3ag-v2", {}});
  cases.push_back({"mj-predator-prey-v1", {"prey=random"}});
  cases.push_back({"mj-predator-prey-v1", {"prey=scripted", "control=continuous"}});
  cases.push_back({"mj-rware-tiny-2ag-v1", {}});
  cases.push_back({"mj-rware-tiny-2ag-v1", {"control=continuous"}});
  cases.push_back({"mpe-simple-tag-v0", {}});
  return cases;
}

// Physics worlds step in hundreds of microseconds: fewer steps for them.
int steps_for(const Case& c, int grid_steps) {
  return c.id.rfind("mj-", 0) == 0 ? grid_steps / 10 : grid_steps;
}

// Uniform random actions of the world's kind; Box actions reach 20% beyond
// the bounds on either side, so clipping is exercised too.
void random_actions(seac::sim::Rng& rng, const Env& env, seac::sim::ActionBuffer& out) {
  const auto& space = env.action_space();
  const int dims = space.dims();
  if (out.size() != static_cast<std::size_t>(env.num_agents() * dims))
    out.resize(space, static_cast<std::size_t>(env.num_agents()));
  for (int a = 0; a < env.num_agents(); ++a)
    for (int d = 0; d < dims; ++d) {
      const auto k = static_cast<std::size_t>(d);
      if (out.is_float()) {
        const double w = space.high[k] - space.low[k];
        out.floats()[a * dims + d] = static_cast<float>(space.low[k] - 0.2 * w + 1.4 * w * rng.uniform());
      } else {
        out.ints()[a * dims + d] = static_cast<int>(rng.below(static_cast<std::uint64_t>(space.nvec[k])));
      }
    }
}

bool ended(const Env& env) { return env.done() || env.truncated(); }

// Runs `steps` random steps (auto reset) and returns everything observed.
std::vector<float> trajectory(Env& env, std::uint64_t seed, int steps) {
  seac::sim::Rng rng(seed * 7 + 1);
  seac::sim::ActionBuffer actions;
  std::vector<float> out;
  env.reset(seed);
  for (int t = 0; t < steps; ++t) {
    random_actions(rng, env, actions);
    env.step(actions);
    out.insert(out.end(), env.obs_all(), env.obs_all() + env.num_agents() * env.obs_size());
    out.insert(out.end(), env.rewards(), env.rewards() + env.num_agents());
    if (ended(env)) env.reset();
  }
  return out;
}

}  // namespace

TEST_CASE("same seed, same trajectory; different seeds differ", "[env]") {
  for (const auto& c : contract_cases()) {
    INFO(c.name());
    auto a = c.make();
    auto b = c.make();
    const int n = steps_for(c, 300);
    CHECK(trajectory(*a, 11, n) == trajectory(*b, 11, n));
    CHECK(trajectory(*a, 11, n) != trajectory(*b, 12, n));
  }
}

TEST_CASE("observations stay inside the declared bounds", "[env]") {
  for (const auto& c : contract_cases()) {
    INFO(c.name());
    auto env = c.make();
    const auto& box = env->observation_space();
    REQUIRE(box.size() == env->obs_size());
    seac::sim::Rng rng(5);
    seac::sim::ActionBuffer actions;
    env->reset(3);
    int violations = 0;
    for (int t = 0; t < steps_for(c, 5000); ++t) {
      random_actions(rng, *env, actions);
      env->step(actions);
      for (int i = 0; i < env->num_agents(); ++i)
        for (int k = 0; k < env->obs_size(); ++k) {
          const float v = env->obs(i)[k];
          if (!(v >= box.low[static_cast<std::size_t>(k)] && v <= box.high[static_cast<std::size_t>(k)])) ++violations;
        }
      if (ended(*env)) env->reset();
    }
    CHECK(violations == 0);
  }
}

TEST_CASE("state JSON round trip continues identically", "[env]") {
  for (const auto& c : contract_cases()) {
    INFO(c.name());
    auto a = c.make();
    seac::sim::Rng rng(9);
    seac::sim::ActionBuffer actions;
    a->reset(4);
    for (int t = 0; t < 37; ++t) {
      random_actions(rng, *a, actions);
      a->step(actions);
      if (ended(*a)) a->reset();
    }
    const nlohmann::json s = a->state();
    auto b = seac::sim::make_env_from_state(nlohmann::json::parse(s.dump()));
    CHECK(b->state() == s);
    for (int k = 0; k < a->num_agents() * a->obs_size(); ++k) REQUIRE(a->obs_all()[k] == b->obs_all()[k]);
    b->set_rng(a->rng());
    for (int t = 0; t < steps_for(c, 200); ++t) {
      random_actions(rng, *a, actions);
      a->step(actions);
      b->step(actions);
      for (int k = 0; k < a->num_agents() * a->obs_size(); ++k) REQUIRE(a->obs_all()[k] == b->obs_all()[k]);
      REQUIRE(a->done() == b->done());
      REQUIRE(a->truncated() == b->truncated());
      if (ended(*a)) {
        a->reset();
        b->reset();
      }
    }
  }
}

TEST_CASE("step does not allocate after the first reset", "[env]") {
  for (const auto& c : contract_cases()) {
    INFO(c.name());
    auto env = c.make();
    seac::sim::Rng rng(2);
    seac::sim::ActionBuffer actions(env->action_space(), static_cast<std::size_t>(env->num_agents()));
    env->reset(1);
    g_allocations = 0;
    g_counting = true;
    for (int t = 0; t < steps_for(c, 2000); ++t) {
      random_actions(rng, *env, actions);
      env->step(actions);
      if (ended(*env)) env->reset();
    }
    g_counting = false;
    CHECK(g_allocations.load() == 0);
  }
}
