// IQL and SEQL through the trainer and the CLI: a resumed run (replay buffer
// included) equals an uninterrupted one, metrics columns, presets' defaults,
// eval/plot, and one-line errors.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "tests/train/test_util.h"
#include "train/cli_common.h"
#include "train/metrics.h"
#include "train/run_dir.h"
#include "train/trainer.h"

using namespace seac::train;
namespace fs = std::filesystem;

namespace {

struct Crash : std::runtime_error {
  Crash() : std::runtime_error("simulated crash") {}
};

// 400 timesteps of IQL/SEQL on a small foraging task: learning starts after
// 60 transitions, every interval short.
TrainConfig tiny_q(seac::agents::Algo algo) {
  TrainConfig c = test::tiny_config();
  c.hp = seac::agents::Hyperparams::for_algo(algo);
  c.hp.hidden = 16;
  c.hp.batch_size = 16;
  c.hp.buffer_capacity = 300;  // wraps around within the run
  c.hp.warmup = 60;
  c.hp.num_steps = 2;
  c.resolve_defaults();
  return c;
}

const char* kTinyQ =
    " --env Foraging-8x8-2p-1f-v3 --steps 300 --set log_interval=60 --set eval_interval=150 --set eval_episodes=2"
    " --set save_interval=150 --set hidden=16 --set batch_size=16 --set warmup=50 --set buffer_capacity=500 --quiet";

}  // namespace

TEST_CASE("IQL/SEQL: a resumed run equals an uninterrupted one", "[train][dqn][resume]") {
  const auto algo = GENERATE(seac::agents::Algo::kIql, seac::agents::Algo::kSeql);
  INFO(seac::agents::algo_name(algo));
  test::TempDir dir;
  TrainOptions full;
  full.out_dir = dir / "full";
  train(tiny_q(algo), full);
  const auto want = test::metrics_without_wall_clock(full.out_dir + "/metrics.csv");

  TrainOptions opt;
  opt.out_dir = dir / "crashed";
  opt.on_update = [](std::int64_t ts) {
    if (ts == 260) throw Crash();
  };
  CHECK_THROWS_AS(train(tiny_q(algo), opt), Crash);
  CHECK(fs::path(resolve_checkpoint(opt.out_dir)).filename() == "step-000000000200");
  const TrainSummary s = resume(opt.out_dir, std::nullopt, TrainOptions{});
  CHECK(s.timesteps == 400);
  CHECK(test::metrics_without_wall_clock(opt.out_dir + "/metrics.csv") == want);
  CHECK(test::slurp(resolve_checkpoint(opt.out_dir) + "/learner.bin") ==
        test::slurp(resolve_checkpoint(full.out_dir) + "/learner.bin"));
}

TEST_CASE("IQL/SEQL: metrics have the TD losses and leave the actor-critic columns empty", "[train][dqn]") {
  const auto algo = GENERATE(seac::agents::Algo::kIql, seac::agents::Algo::kSeql);
  test::TempDir dir;
  TrainOptions opt;
  opt.out_dir = dir / "run";
  train(tiny_q(algo), opt);
  const MetricsTable t = read_metrics_csv(opt.out_dir + "/metrics.csv");
  const auto col = [&](const std::string& name) {
    const int c = t.column(name);
    REQUIRE(c >= 0);
    return static_cast<std::size_t>(c);
  };
  REQUIRE(t.rows.size() == 10);  // every 40 timesteps
  // Row 0 (timesteps 40): 40 transitions, still within the 60-transition warm-up.
  CHECK_FALSE(t.rows[0][col("agent0/value_loss")]);
  CHECK_FALSE(t.rows[0][col("agent0/grad_norm")]);
  CHECK_FALSE(t.rows[0][col("importance_weight/mean")]);
  for (std::size_t r = 2; r < t.rows.size(); ++r) {
    for (const char* a : {"agent0/", "agent1/"}) {
      const std::string p = a;
      CHECK(t.rows[r][col(p + "value_loss")]);
      CHECK(t.rows[r][col(p + "grad_norm")]);
      CHECK_FALSE(t.rows[r][col(p + "policy_loss")]);
      CHECK_FALSE(t.rows[r][col(p + "entropy")]);
      CHECK_FALSE(t.rows[r][col(p + "seac_policy_loss")]);
      const auto other = t.rows[r][col(p + "seac_value_loss")];
      REQUIRE(other);
      if (algo == seac::agents::Algo::kIql)
        CHECK(*other == 0.0);
      else
        CHECK(*other > 0.0);
    }
  }
}

TEST_CASE("seac train --algo iql|seql: presets give upstream's settings, then eval and plot", "[train][dqn][cli]") {
  test::TempDir dir;
  // The presets' defaults, as config.json records them (a run of 1 update only).
  test::Result r = test::run_seac(dir, "train --preset rware-tiny-2ag --algo seql --steps 1 --quiet --set eval_interval=0 --out '" +
                                           (dir / "rw") + "'");
  REQUIRE(r.code == 0);
  nlohmann::json c = read_json_file(dir / "rw/config.json");
  CHECK(c["algo"] == "seql");
  CHECK(c["hyperparams"]["lr"] == 5e-5);
  CHECK(c["hyperparams"]["hidden"] == 128);
  CHECK(c["hyperparams"]["num_processes"] == 1);
  CHECK(c["hyperparams"]["epsilon_steps"] == 1);
  r = test::run_seac(dir, "train --preset lbf-12x12-2p-1f --algo iql --steps 1 --quiet --set eval_interval=0 --out '" +
                              (dir / "lbf") + "'");
  REQUIRE(r.code == 0);
  c = read_json_file(dir / "lbf/config.json");
  CHECK(c["hyperparams"]["lr"] == 1e-4);
  CHECK(c["hyperparams"]["adam_eps"] == 1e-8);
  CHECK(c["time_limit"] == 25);
  r = test::run_seac(dir, "train --preset lbf-12x12-2p-1f --algo iql --steps 1 --set lr=3e-3 --quiet --set eval_interval=0 --out '" +
                              (dir / "lbf2") + "'");
  REQUIRE(r.code == 0);
  CHECK(read_json_file(dir / "lbf2/config.json")["hyperparams"]["lr"] == 3e-3);  // --set wins

  // A small run end to end, then eval (upstream's evaluation epsilon 0.01), greedy eval and a plot.
  const std::string run = dir / "run";
  r = test::run_seac(dir, std::string("train") + kTinyQ + " --algo seql --seed 1 --out '" + run + "'");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("finished at 300 timesteps"));
  CHECK(read_json_file(run + "/config.json")["hyperparams"]["epsilon_steps"] == 300);
  r = test::run_seac(dir, "eval '" + run + "' --episodes 4 --json");
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["episodes"] == 4);
  CHECK(j["timesteps"] == 300);
  const test::Result again = test::run_seac(dir, "eval '" + run + "' --episodes 4 --json");
  CHECK(nlohmann::json::parse(again.out)["mean"] == j["mean"]);
  r = test::run_seac(dir, "eval '" + run + "' --episodes 2 --greedy");
  REQUIRE(r.code == 0);
  REQUIRE(test::run_seac(dir, std::string("train") + kTinyQ + " --algo iql --out '" + (dir / "iql") + "'").code == 0);
  r = test::run_seac(dir, "plot '" + run + "' '" + (dir / "iql") + "' --metric agent0/value_loss --out '" +
                              (dir / "q.png") + "'");
  REQUIRE(r.code == 0);
  CHECK(test::slurp(dir / "q.png").substr(1, 3) == "PNG");
  // A rendered greedy episode of the learned Q-networks, and the speed benchmark.
  r = test::run_seac(dir, "render --env Foraging-8x8-2p-1f-v3 --checkpoint '" + run + "' --out '" + (dir / "q.mp4") + "'");
  REQUIRE(r.code == 0);
  CHECK(fs::file_size(dir / "q.mp4") > 1000);
  r = test::run_seac(dir, "bench train --env Foraging-8x8-2p-1f-v3 --algo seql --steps 400 --set warmup=128 --json");
  REQUIRE(r.code == 0);
  CHECK(nlohmann::json::parse(r.out)["timesteps_per_second"].get<double>() > 0);
  // Resume to a longer budget continues the run.
  r = test::run_seac(dir, "train --resume '" + run + "' --steps 360 --quiet");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("finished at 360 timesteps"));
  // Export covers the actor-critics only, and says so in one line.
  r = test::run_seac(dir, "export '" + run + "' --out '" + (dir / "p.pt") + "'");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("seql learns Q-networks"));
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK_FALSE(fs::exists(dir / "p.pt"));
}

TEST_CASE("IQL/SEQL presets: upstream seql's budgets, epsilon over the whole run", "[train][dqn][cli]") {
  seac::cli::RunOptions o;
  o.preset = "lbf-12x12-2p-1f";
  o.algo = "seql";
  TrainConfig c = seac::cli::make_config(o);
  CHECK(c.steps == 2'400'000);
  CHECK(c.hp.epsilon_steps == 2'400'000);
  CHECK(c.hp.lr == 1e-4);
  o.preset = "rware-tiny-2ag";
  c = seac::cli::make_config(o);
  CHECK(c.steps == 60'000'000);
  CHECK(c.hp.lr == 5e-5);
  o.sets = {"num_processes=4", "epsilon_steps=0"};
  c = seac::cli::make_config(o);
  CHECK(c.hp.epsilon_steps == 15'000'000);  // act() calls: steps / num_processes
  o.sets = {"epsilon_steps=1000"};
  CHECK(seac::cli::make_config(o).hp.epsilon_steps == 1000);
  // the actor-critics keep the paper's budgets and settings
  o.algo = "seac";
  o.sets.clear();
  c = seac::cli::make_config(o);
  CHECK(c.steps == 80'000'000);
  CHECK(c.hp.lr == 3e-4);
  CHECK(c.hp.epsilon_steps == 0);
}

TEST_CASE("seac train --algo iql|seql refuses bad settings with one clear line", "[train][dqn][errors]") {
  test::TempDir dir;
  const std::string out = " --out '" + (dir / "run") + "'";
  struct Case {
    std::string args, message;
  };
  const std::string base = "train --env Foraging-8x8-2p-1f-v3 --steps 100";
  const std::vector<Case> cases = {
      {base + " --algo iql --set targets=triple", "'triple'"},
      {base + " --algo seql --set batch_size=127", "divisible by 2, got 127"},
      {base + " --algo iql --set buffer_capacity=64", "batch_size: must be <= buffer_capacity (64), got 128"},
      {base + " --algo iql --set tau=2", "tau"},
      {"train --env mj-rware-tiny-2ag-v1 --env-arg control=continuous --steps 100 --algo iql", "Discrete"},
  };
  for (const auto& c : cases) {
    INFO(c.args);
    const test::Result r = test::run_seac(dir, c.args + out);
    CHECK(r.code != 0);
    CHECK_THAT(r.err, Catch::Contains(c.message));
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(dir / "run"));
  }
}
