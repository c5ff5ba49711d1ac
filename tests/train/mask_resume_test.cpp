// Action masks through the training loop's pieces: a world whose available
// actions change with the state, stepped by sim::VectorEnv and acted on by
// every learner as train/trainer.cpp drives them (start with the masks,
// observe with the next and final masks), never takes an unavailable
// action, and a checkpoint of the two (VectorEnv::save's JSON, the
// learner's bytes, the trainer's checkpoint contents) loaded into fresh
// objects continues exactly as the uninterrupted run. Also the shape the
// trainer gives such a world's learner, evaluation's masked acting, and the
// trainer itself on SMAClite (a crashed run resumed equals the uninterrupted
// one).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agents/learner.h"
#include "sim/env.h"
#include "sim/vector_env.h"
#include "sim/registry.h"
#include "tests/train/test_util.h"
#include "train/evaluate.h"
#include "train/run_dir.h"
#include "train/trainer.h"

namespace {

using seac::agents::Algo;
using seac::agents::Hyperparams;
using seac::agents::Learner;
using seac::agents::LearnerShape;
using seac::sim::ActionSpace;
using seac::sim::BoxSpace;
using seac::sim::Env;
using seac::sim::VectorEnv;

// Two agents on a line of 10 cells with a target cell drawn at reset.
// Actions: 0 stay, 1 left, 2 right, 3 jump left 2, 4 jump right 2. Moving
// off the line is unavailable, and the jumps only exist on cells of the
// step's parity (x + t even), so the masks change with the state. A random
// gust (the world's generator) pushes a random agent one cell now and then.
// Reward 1 on the target; the episode ends when both agents are on it, or
// after 30 steps.
class LineEnv final : public Env {
 public:
  LineEnv() {
    init_buffers(2, BoxSpace{{0, 0, 0, 0}, {10, 10, 30, 1}}, ActionSpace{{5}, {}, {}});
    enable_action_mask();
  }
  std::string family() const override { return "line"; }
  void seed(std::uint64_t s) override { rng_.reseed(s); }
  using Env::reset;
  void reset() override {
    t_ = 0;
    target_ = static_cast<int>(rng_.below(10));
    for (int& x : x_) x = static_cast<int>(rng_.below(10));
    set_done(false);
    write_observations();
  }
  void step_discrete(const int* actions) override {
    static const int kMove[5] = {0, -1, 1, -2, 2};
    ++t_;
    for (int i = 0; i < 2; ++i) x_[i] += kMove[actions[i]];
    if (rng_.below(4) == 0) {
      const int i = static_cast<int>(rng_.below(2));
      x_[i] = std::min(9, std::max(0, x_[i] + (rng_.below(2) ? 1 : -1)));
    }
    for (int i = 0; i < 2; ++i) rewards_mut()[i] = x_[i] == target_ ? 1.f : 0.f;
    set_done((x_[0] == target_ && x_[1] == target_) || t_ >= 30);
    write_observations();
  }
  nlohmann::json state() const override {
    return {{"env", "line"}, {"t", t_}, {"target", target_}, {"x", {x_[0], x_[1]}}};
  }
  void set_state(const nlohmann::json& s) override {
    t_ = s.at("t").get<int>();
    target_ = s.at("target").get<int>();
    x_[0] = s.at("x").at(0).get<int>();
    x_[1] = s.at("x").at(1).get<int>();
    write_observations();
  }
  void write_observations() override {
    for (int i = 0; i < 2; ++i) {
      float* o = obs_mut(i);
      o[0] = static_cast<float>(x_[i]);
      o[1] = static_cast<float>(target_);
      o[2] = static_cast<float>(t_);
      o[3] = static_cast<float>((x_[i] + t_) % 2);
      std::uint8_t* m = action_mask_mut(i);
      const bool jumps = (x_[i] + t_) % 2 == 0;
      m[0] = 1;
      m[1] = x_[i] >= 1;
      m[2] = x_[i] <= 8;
      m[3] = jumps && x_[i] >= 2;
      m[4] = jumps && x_[i] <= 7;
    }
  }

 private:
  int t_ = 0, target_ = 0;
  int x_[2] = {0, 0};
};

std::unique_ptr<VectorEnv> make_venv(int n) {
  std::vector<std::unique_ptr<Env>> envs;
  for (int i = 0; i < n; ++i) envs.push_back(std::make_unique<LineEnv>());
  return std::make_unique<VectorEnv>(std::move(envs), 12);  // the time limit truncates most episodes
}

Hyperparams hp_for(Algo algo) {
  Hyperparams hp = Hyperparams::for_algo(algo);
  hp.hidden = 16;
  if (seac::agents::is_q_learner(algo)) {
    hp.num_processes = 2;
    hp.num_steps = 1;
    hp.batch_size = 8;
    hp.buffer_capacity = 40;
    hp.warmup = 10;
    hp.epsilon_steps = 100;
    hp.lr = 1e-3;
  } else {
    hp.num_processes = 3;
    hp.num_steps = 5;
  }
  return hp;
}

// The trainer's loop (train/trainer.cpp, Session::run) for `steps` steps;
// appends the actions taken and counts the unavailable ones.
void drive(VectorEnv& venv, Learner& learner, int steps, int* in_rollout, std::vector<int>& taken, long* bad) {
  std::vector<int> actions(static_cast<std::size_t>(venv.num_envs() * venv.num_agents()));
  const int n = venv.action_space().n();
  for (int s = 0; s < steps; ++s) {
    learner.act(actions.data());
    for (std::size_t r = 0; r < actions.size(); ++r)
      if (!venv.action_mask()[r * static_cast<std::size_t>(n) + static_cast<std::size_t>(actions[r])]) ++*bad;
    taken.insert(taken.end(), actions.begin(), actions.end());
    venv.step(actions.data());
    learner.observe(venv.obs(), venv.rewards(), venv.ended(), venv.truncated(), venv.final_obs(), venv.action_mask(),
                    venv.final_action_mask());
    if (++*in_rollout == learner.hyperparams().num_steps) {
      learner.update();
      *in_rollout = 0;
    }
  }
}

}  // namespace

TEST_CASE("masks: the trainer's shape for a masked world, and masked evaluation acting", "[train][mask]") {
  LineEnv env;
  const LearnerShape shape = seac::train::learner_shape_for(env, 3, "test");
  CHECK(shape.action_masks);
  CHECK(shape.num_actions == 5);
  CHECK_NOTHROW(seac::train::check_env_fits(env, shape, "test"));
  auto learner = Learner::create(hp_for(Algo::kSeac), shape, 1);
  env.reset(4);
  seac::sim::ActionBuffer actions(env.action_space(), 2);
  learner->seed_eval(3);
  for (int t = 0; t < 200; ++t) {
    seac::train::act_eval(*learner, env.obs_all(), 1, actions, t % 2 == 0, env.action_mask());
    for (int i = 0; i < 2; ++i) REQUIRE(env.action_mask(i)[actions.ints()[i]] == 1);
    env.step(actions);  // refuses an unavailable action
    if (env.done()) env.reset();
  }
}

TEST_CASE("masks: a checkpoint (vector env + learner) resumes exactly as the uninterrupted run", "[train][mask][resume]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIac, Algo::kSnac, Algo::kIql, Algo::kSeql);
  const bool mid_rollout = GENERATE(false, true);
  const Hyperparams hp = hp_for(algo);
  if (mid_rollout && hp.num_steps == 1) return;  // the Q-learners' rollouts are one step
  INFO(seac::agents::algo_name(algo) << (mid_rollout ? " mid-rollout" : " at an update"));
  const int E = hp.num_processes;
  const int before = 6 * hp.num_steps + (mid_rollout ? 2 : 0), after = 9 * hp.num_steps + (mid_rollout ? 3 : 0);
  LineEnv probe;
  const LearnerShape shape = seac::train::learner_shape_for(probe, E, "test");
  REQUIRE(shape.action_masks);

  // Uninterrupted.
  auto venv_a = make_venv(E);
  auto a = Learner::create(hp, shape, 7);
  venv_a->reset(5);
  a->start(venv_a->obs(), venv_a->action_mask());
  std::vector<int> taken_a;
  long bad = 0;
  int in_a = 0;
  drive(*venv_a, *a, before, &in_a, taken_a, &bad);
  const std::string venv_json = venv_a->save().dump();
  const std::string learner_bytes = a->to_bytes();
  const std::size_t mark = taken_a.size();
  const int in_at_checkpoint = in_a;
  const std::size_t mask_size = static_cast<std::size_t>(E) * 2 * 5;
  const std::vector<std::uint8_t> mask_at_checkpoint(venv_a->action_mask(), venv_a->action_mask() + mask_size);
  drive(*venv_a, *a, after, &in_a, taken_a, &bad);

  // Checkpointed, then resumed into fresh objects (another seed; other states).
  auto venv_b = make_venv(E);
  venv_b->reset(999);
  auto b = Learner::create(hp, shape, 1234);
  venv_b->load(nlohmann::json::parse(venv_json));
  b->from_bytes(learner_bytes, "checkpoint");
  // The masks are not in the JSON: the loaded copies recompute them from their states.
  CHECK(std::vector<std::uint8_t>(venv_b->action_mask(), venv_b->action_mask() + mask_size) == mask_at_checkpoint);
  std::vector<int> taken_b;
  int in_b = in_at_checkpoint;
  drive(*venv_b, *b, after, &in_b, taken_b, &bad);

  CHECK(bad == 0);
  CHECK(std::vector<int>(taken_a.begin() + static_cast<long>(mark), taken_a.end()) == taken_b);
  CHECK(a->to_bytes() == b->to_bytes());
  CHECK(venv_a->save() == venv_b->save());
  CHECK(std::vector<std::uint8_t>(venv_a->action_mask(), venv_a->action_mask() + mask_size) ==
        std::vector<std::uint8_t>(venv_b->action_mask(), venv_b->action_mask() + mask_size));
}

TEST_CASE("masks: the trainer on SMAClite, crashed and resumed, equals the uninterrupted run", "[train][mask][resume]") {
  const Algo algo = GENERATE(Algo::kSeac, Algo::kIql);
  INFO(seac::agents::algo_name(algo));
  const std::string id = "smaclite-3m-v0";
  try {
    (void)seac::sim::parse_env_id(id);
  } catch (const seac::sim::Error&) {
    WARN("no SMAClite world in this build; skipped");
    return;
  }
  using namespace seac::train;
  TrainConfig c;
  c.env_id = id;
  c.seed = 4;
  c.hp = Hyperparams::for_algo(algo);
  c.hp.hidden = 16;
  if (algo == Algo::kIql) {
    c.hp.warmup = 100;
    c.hp.batch_size = 16;
    c.hp.buffer_capacity = 1000;
    c.hp.epsilon_steps = 400;  // (seac train sets it from the budget)
    c.steps = 400;
  } else {
    c.steps = 800;
  }
  c.log_interval = c.steps / 8;
  c.eval_interval = c.steps / 2;
  c.eval_episodes = 2;
  c.save_interval = c.steps / 4;
  test::TempDir dir;
  TrainOptions full;
  full.out_dir = dir / "full";
  train(c, full);
  const std::string ckpt = resolve_checkpoint(full.out_dir);
  CHECK(read_json_file(ckpt + "/trainer.json")["shape"]["action_masks"] == true);
  const std::string bytes = test::slurp(ckpt + "/learner.bin");
  // The masked layouts: actor-critic files are version 3 (agents/learner.cpp),
  // Q-learner files version 2 with format 2 after the algorithm's name.
  std::uint32_t version = 0, format = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  if (algo == Algo::kIql) {
    std::memcpy(&format, bytes.data() + 8 + 4 + 8 + 3, 4);  // after the name's length and "iql"
    CHECK(version == 2);
    CHECK(format == 2);
  } else {
    CHECK(version == 3);
  }

  struct Crash {};
  TrainOptions opt;
  opt.out_dir = dir / "crashed";
  const std::int64_t at = c.steps / 2 + c.steps / 8;  // past the checkpoint at steps / 2
  opt.on_update = [at](std::int64_t ts) {
    if (ts == at) throw Crash();
  };
  CHECK_THROWS_AS(train(c, opt), Crash);
  resume(opt.out_dir, std::nullopt, TrainOptions{});
  CHECK(test::metrics_without_wall_clock(opt.out_dir + "/metrics.csv") ==
        test::metrics_without_wall_clock(full.out_dir + "/metrics.csv"));
  CHECK(test::slurp(resolve_checkpoint(opt.out_dir) + "/learner.bin") == bytes);
}
