// The train/eval/plot/bench-train commands through the built binary.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "agents/learner.h"
#include "sim/mpe/prey.h"
#include "sim/mpe/simple_tag.h"
#include "sim/registry.h"
#include "tests/train/test_util.h"
#include "train/metrics.h"
#include "train/presets.h"
#include "train/trainer.h"

namespace fs = std::filesystem;
using seac::train::test::Result;
using seac::train::test::run_seac;
using seac::train::test::slurp;
using seac::train::test::TempDir;

namespace {

const char* kTiny =
    " --env Foraging-8x8-2p-1f-v3 --steps 200 --set log_interval=40 --set eval_interval=100"
    " --set eval_episodes=2 --set save_interval=100 --quiet";

}  // namespace

TEST_CASE("seac train, eval and plot work end to end", "[train][cli]") {
  TempDir dir;
  const std::string run = dir / "run";
  Result r = run_seac(dir, std::string("train") + kTiny + " --seed 1 --out '" + run + "'");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("finished at 200 timesteps"));
  CHECK(fs::exists(run + "/metrics.csv"));

  r = run_seac(dir, "eval '" + run + "' --episodes 5 --json");
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["episodes"] == 5);
  CHECK(j["greedy"] == false);
  CHECK(j["mean"].get<double>() >= 0.0);
  CHECK(j["std"].get<double>() >= 0.0);
  CHECK(j["timesteps"] == 200);
  // Same checkpoint and seed: same answer; the checkpoint directory works too.
  const Result again = run_seac(dir, "eval '" + run + "/checkpoints/step-000000000200' --episodes 5 --json");
  REQUIRE(again.code == 0);
  CHECK(nlohmann::json::parse(again.out)["mean"] == j["mean"]);
  r = run_seac(dir, "eval '" + run + "' --episodes 3 --greedy --best");
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Catch::Contains("over 3 greedy episodes"));

  // A second seed and an IAC run, then the plot.
  REQUIRE(run_seac(dir, std::string("train") + kTiny + " --seed 2 --out '" + (dir / "run2") + "'").code == 0);
  REQUIRE(run_seac(dir, std::string("train") + kTiny + " --algo iac --out '" + (dir / "iac") + "'").code == 0);
  r = run_seac(dir, "plot '" + run + "' '" + (dir / "run2") + "' '" + (dir / "iac") + "' --metric agent0/value_loss --out '" +
                        (dir / "curves.png") + "'");
  REQUIRE(r.code == 0);
  const std::string png = slurp(dir / "curves.png");
  REQUIRE(png.size() > 1000);
  CHECK(png.substr(1, 3) == "PNG");
  r = run_seac(dir, "plot '" + run + "' --metric no_such_column --out '" + (dir / "x.png") + "'");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("no column 'no_such_column'"));
}

TEST_CASE("seac train refuses bad input with one clear line", "[train][cli][errors]") {
  TempDir dir;
  const std::string out = " --out '" + (dir / "run") + "'";
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"train --preset lbf-99x99 --steps 100", "unknown preset 'lbf-99x99'"},
      {"train --env Foraging-8x8-2p-1f-v3 --steps 100 --algo qmix", "qmix"},
      {"train --env Foraging-8x8-2p-1f-v3 --steps 100 --set learning_rate=1", "learning_rate"},
      {"train --env Foraging-8x8-2p-1f-v3 --steps 100 --set lr=fast", "lr"},
      {"train --env Foraging-8x8-2p-1f-v3 --steps 100 --set num_steps=2.5", "num_steps"},
      {"train --env Foraging-8x8-2p-1f-v3 --steps 100 --set log_interval=often", "log_interval"},
      {"train --env Foraging-8x8-2p-1f-v3 --steps 100 --set lr", "expected key=value"},
      {"train --env Foraging-8x8-2p-1f-v3 --steps lots", "--steps"},
      {"train --env Foraging-8x8-2p-1f-v3 --steps 10", "less than one update"},
      {"train --env Foraging-8x8-2p-1f-v3", "--steps: required"},
      {"train --env Foraging-99-v3 --steps 100", "Foraging-99-v3"},
      {"train --env Foraging-8x8-2p-1f-v3 --steps 100 --env-arg no_such_param=3", "no_such_param"},
      {"train --steps 100", "--preset"},
  };
  for (const auto& c : cases) {
    INFO(c.args);
    const Result r = run_seac(dir, c.args + out);
    CHECK(r.code != 0);
    CHECK_THAT(r.err, Catch::Contains(c.message));
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(dir / "run"));
  }
  // --resume takes no task options.
  const Result r = run_seac(dir, "train --resume '" + (dir / "run") + "' --seed 3");
  CHECK(r.code != 0);
  CHECK_THAT(r.err + r.out, Catch::Contains("excludes"));
}

TEST_CASE("every preset names an environment the registry builds", "[train][cli]") {
  TempDir dir;
  for (const auto& p : seac::train::presets()) {
    INFO(p.name);
    const Result b = run_seac(dir, "bench train --preset " + p.name + " --steps 20 --json");
    REQUIRE(b.code == 0);
    const auto j = nlohmann::json::parse(b.out);
    CHECK(j["env"] == p.env_id);
    CHECK(j["timesteps"] == 20);
    CHECK(j["timesteps_per_second"].get<double>() > 0);
    CHECK(j["peak_rss_mib"].get<double>() > 0);
  }
}

TEST_CASE("SIGINT stops seac train with a checkpoint and --resume finishes it identically", "[train][cli][resume]") {
  TempDir dir;
  const std::string run = dir / "run", full = dir / "full";
  const std::string args = " --env Foraging-8x8-2p-1f-v3 --steps 60000 --seed 4 --set log_interval=1000"
                           " --set save_interval=50000 --set eval_interval=20000 --set eval_episodes=2 --quiet";
  const std::string cmd = std::string("exec '") + SEAC_BINARY + "' train" + args + " --out '" + run + "' >'" +
                          (dir / "int.out") + "' 2>&1";
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Interrupt once a few metrics rows are on disk.
  for (int i = 0; i < 600; ++i) {
    if (fs::exists(run + "/metrics.csv") && seac::train::read_metrics_csv(run + "/metrics.csv").rows.size() >= 3) break;
    usleep(20'000);
  }
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFEXITED(status));
  const std::string said = slurp(dir / "int.out");
  INFO(said);
  if (WEXITSTATUS(status) == 0) {
    WARN("the run finished before SIGINT arrived; nothing to resume");
  } else {
    CHECK(WEXITSTATUS(status) == 130);
    CHECK_THAT(said, Catch::Contains("interrupted at") && Catch::Contains("--resume"));
    REQUIRE(run_seac(dir, "train --resume '" + run + "' --quiet").code == 0);
  }
  REQUIRE(run_seac(dir, "train" + args + " --out '" + full + "'").code == 0);
  CHECK(seac::train::test::metrics_without_wall_clock(run + "/metrics.csv") ==
        seac::train::test::metrics_without_wall_clock(full + "/metrics.csv"));
}

TEST_CASE("seac train --video-every records evaluation videos into the run directory", "[train][cli][video]") {
  TempDir dir;
  const std::string run = dir / "run";
  Result r = run_seac(dir, std::string("train") + kTiny + " --video-every 100 --out '" + run + "'");
  REQUIRE(r.code == 0);
  for (const char* name : {"/videos/step-100.mp4", "/videos/step-200.mp4"}) {
    INFO(name);
    REQUIRE(fs::exists(run + name));
    const std::string mp4 = slurp(run + name);
    CHECK(mp4.size() > 1000);
    CHECK(mp4.find("ftyp") != std::string::npos);  // an MP4 container
  }
  // Nothing half-written is left beside the videos.
  int files = 0;
  for (const auto& e : fs::directory_iterator(run + "/videos")) {
    CHECK(e.path().extension() == ".mp4");
    ++files;
  }
  CHECK(files == 2);

  r = run_seac(dir, std::string("train") + kTiny + " --video-every -5 --out '" + (dir / "bad") + "'");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("--video-every"));
  CHECK_FALSE(fs::exists(dir / "bad"));
}

TEST_CASE("seac train refuses --set algo (the algorithm is --algo)", "[train][cli]") {
  TempDir dir;
  Result r = run_seac(dir, std::string("train") + kTiny + " --algo seac --set algo=iac --out '" + (dir / "run") + "'");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("--algo"));
  CHECK_FALSE(fs::exists(dir / "run"));
}

TEST_CASE("continuous control end to end: train, resume, eval, eval on another world, render, video, bench",
          "[train][cli][continuous]") {
  TempDir dir;
  const std::string base = " --preset mj-pp-continuous --env-arg prey=random --seed 2 --set log_interval=400"
                           " --set eval_interval=2000"
                           " --set eval_episodes=2 --set save_interval=1000 --quiet";
  const std::string full = dir / "full", part = dir / "part";
  REQUIRE(run_seac(dir, "train" + base + " --steps 4000 --video-every 4000 --out '" + full + "'").code == 0);
  CHECK(fs::exists(full + "/videos/step-4000.mp4"));
  const auto cfg = nlohmann::json::parse(slurp(full + "/config.json"));
  INFO(cfg.dump());
  CHECK(cfg.dump().find("\"entropy_coef\":0.0") != std::string::npos);  // the preset's setting
  CHECK(cfg.dump().find("control=continuous") != std::string::npos);
  // A resumed run equals the uninterrupted one.
  REQUIRE(run_seac(dir, "train" + base + " --steps 2000 --out '" + part + "'").code == 0);
  REQUIRE(run_seac(dir, "train --resume '" + part + "' --steps 4000 --quiet").code == 0);
  CHECK(seac::train::test::metrics_without_wall_clock(part + "/metrics.csv") ==
        seac::train::test::metrics_without_wall_clock(full + "/metrics.csv"));
  const auto table = seac::train::read_metrics_csv(full + "/metrics.csv");
  CHECK(table.column("importance_weight/frac_above_10") >= 0);

  Result r = run_seac(dir, "eval '" + full + "' --episodes 4 --json");
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["episodes"] == 4);
  CHECK(j["mean_length"] == 25);
  const Result again = run_seac(dir, "eval '" + full + "' --episodes 4 --json");
  CHECK(nlohmann::json::parse(again.out)["mean"] == j["mean"]);

  // The same world in discrete mode does not fit: one line naming both shapes.
  r = run_seac(dir, "eval '" + full + "' --env mj-predator-prey-v1 --env-arg prey=random --episodes 2");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("the policy (3 agents, 16 observation features, Box(2))") &&
                        Catch::Contains("the environment (3 agents, 16 observation features, Discrete(5))"));
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  // A discrete policy's checkpoint does not load into the continuous world either.
  const std::string disc = dir / "disc";
  REQUIRE(run_seac(dir, "train --env mj-predator-prey-v1 --env-arg prey=random --steps 400 --set eval_episodes=0 "
                        "--quiet --out '" +
                            disc + "'").code == 0);
  r = run_seac(dir, "eval '" + disc +
                        "' --env mj-predator-prey-v1 --env-arg prey=random --env-arg control=continuous --episodes 2");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("Discrete(5))") && Catch::Contains("Box(2))"));

  r = run_seac(dir, "render --checkpoint '" + full + "' --episodes 1 --width 64 --height 48 --out '" +
                        (dir / "pp.mp4") + "'");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(fs::file_size(dir / "pp.mp4") > 1000);

  r = run_seac(dir, "envs --show mj-rware-tiny-2ag-v1 --env-arg control=continuous");
  REQUIRE(r.code == 0);
  const auto shown = nlohmann::json::parse(r.out);
  CHECK(shown["action_space"]["type"] == "Box");
  CHECK(shown["action_space"]["low"] == std::vector<float>{-1.5f, -2.5f, -1.0f});  // m/s, rad/s, lift
  CHECK(shown["action_space"]["high"] == std::vector<float>{1.5f, 2.5f, 1.0f});
  CHECK(shown["params"]["control"] == "continuous");
  CHECK(shown["obs_size"] == 56);
  r = run_seac(dir, "envs --show mj-rware-tiny-2ag-v1 --env-arg control=analog");
  CHECK(r.code != 0);
  CHECK_THAT(r.err, Catch::Contains("control must be \"discrete\" or \"continuous\", got \"analog\""));

  r = run_seac(dir, "bench train --preset mj-pp-continuous --env-arg prey=random --steps 400 --json");
  REQUIRE(r.code == 0);
  CHECK(nlohmann::json::parse(r.out)["timesteps"] == 400);
}

TEST_CASE("seac export --actor writes a prey policy that computes the learner's logits", "[train][cli][export]") {
  TempDir dir;
  const std::string run = dir / "run";
  REQUIRE(run_seac(dir, "train --env mpe-simple-tag-v0 --env-arg learners=all --env-arg reward=dense --algo iac"
                        " --steps 2000 --set log_interval=400 --set eval_interval=2000 --set eval_episodes=2"
                        " --set save_interval=1000 --quiet --out '" + run + "'")
              .code == 0);
  const std::string file = dir / "prey.json";
  Result r = run_seac(dir, "export '" + run + "' --actor 3 --inputs 14 --out '" + file + "'");
  REQUIRE(r.code == 0);
  CHECK(r.out.find("agent 3") != std::string::npos);
  seac::sim::MlpPrey prey(nlohmann::json::parse(slurp(file)), file);
  REQUIRE(prey.obs_size() == 14);

  // The learner on the padded observations of a learners=all world gives the
  // same logits for the prey (agent 3) as the exported 14-input network.
  seac::train::LoadedPolicy p = seac::train::load_policy(run);
  auto env = seac::sim::make_env("mpe-simple-tag-v0", {"learners=all", "reward=dense"});
  auto& tag = dynamic_cast<seac::sim::MpeSimpleTagEnv&>(*env);
  std::vector<float> head(4 * 5), values(4);
  const int acts[] = {1, 3, 0, 2};
  for (int t = 0; t < 10; ++t) {
    p.learner->forward_eval(env->obs_all(), 1, head.data(), values.data());
    float z[5];
    prey.logits(tag.world_obs(3), z);
    for (int a = 0; a < 5; ++a) CHECK(z[a] == Approx(head[3 * 5 + a]).margin(1e-5));
    env->step(acts);
  }

  // Bad requests: one line each, nothing written.
  const std::string bad = dir / "bad.json";
  r = run_seac(dir, "export '" + run + "' --actor 4 --out '" + bad + "'");
  CHECK(r.code != 0);
  CHECK(r.err.find("agent 4 is out of range") != std::string::npos);
  r = run_seac(dir, "export '" + run + "' --actor 3 --inputs 17 --out '" + bad + "'");
  CHECK(r.code != 0);
  CHECK(r.err.find("--inputs must be in [1, 16]") != std::string::npos);
  CHECK_FALSE(fs::exists(bad));
  r = run_seac(dir, "export '" + run + "' --inputs 14 --out '" + bad + "'");
  CHECK(r.code != 0);
  CHECK(r.err.find("--actor") != std::string::npos);
}

TEST_CASE("seac train notes when every episode ends by the time limit with upstream's bootstrapping",
          "[train][cli]") {
  TempDir dir;
  const std::string base = "train --env mpe-simple-tag-v0 --env-arg prey=random --steps 3000 --set log_interval=1000"
                           " --set eval_interval=0 --set save_interval=3000 --quiet";
  Result r = run_seac(dir, base + " --out '" + dir / "a" + "'");
  REQUIRE(r.code == 0);
  CHECK(r.err.find("all ended by the time limit") != std::string::npos);
  CHECK(r.err.find("use_proper_time_limits=false") != std::string::npos);
  r = run_seac(dir, base + " --set use_proper_time_limits=false --out '" + dir / "b" + "'");
  REQUIRE(r.code == 0);
  CHECK(r.err.find("time limit") == std::string::npos);
}
