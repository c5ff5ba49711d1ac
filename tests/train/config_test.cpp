#include <catch2/catch.hpp>

#include <fstream>
#include <stdexcept>

#include "sim/registry.h"
#include "tests/train/test_util.h"
#include "train/cli_common.h"
#include "train/config.h"
#include "train/plot.h"
#include "train/presets.h"

using namespace seac::train;

TEST_CASE("presets are the paper's tasks with upstream budgets", "[train][config]") {
  REQUIRE(presets().size() == 14);  // the nine reference configs (foraging1-5, rware1-4), two predator-prey, SMAC 3m, two continuous
  const Preset& p = find_preset("lbf-10x10-3p-3f");
  CHECK(p.env_id == "Foraging-10x10-3p-3f-v3");
  CHECK(p.time_limit == 25);
  CHECK(p.steps == 50'000'000);
  CHECK(find_preset("rware-small-4ag").steps == 150'000'000);
  CHECK(find_preset("rware-tiny-2ag-hard").time_limit == 0);
  for (const auto& q : presets()) {
    INFO(q.name);
    const auto spec = seac::sim::parse_env_id(q.env_id);
    if (spec.family == "rware") CHECK(spec.params["max_steps"] == 500);
    if (spec.family == "lbf") CHECK(spec.params["max_episode_steps"] == 50);
  }
  for (const char* name : {"mj-pp-continuous", "mj-rware-tiny-2ag-continuous"}) {
    INFO(name);
    const Preset& c = find_preset(name);
    CHECK(c.env_args == std::vector<std::string>{"control=continuous"});
    CHECK(c.sets.front() == "entropy_coef=0");
    auto env = seac::sim::make_env(c.env_id, c.env_args);
    CHECK_FALSE(env->action_space().discrete());
  }
  // Every predator-prey preset treats the 25-step end as the end (its
  // episodes never end otherwise) and plays the trained prey.
  for (const char* name : {"pp-sparse", "mj-pp-sparse", "mj-pp-continuous"}) {
    INFO(name);
    const Preset& c = find_preset(name);
    CHECK(c.sets.back() == "use_proper_time_limits=false");
    CHECK(c.steps == 10'000'000);
    auto env = seac::sim::make_env(c.env_id, c.env_args);
    CHECK(env->state()["params"]["prey"] == "trained");
    CHECK(env->num_agents() == 3);
  }
  // SMAC 3m: SMAClite's 3m with the sparse reward and SMAC's 60-step limit,
  // the paper's hyperparameters, masks on.
  {
    const Preset& c = find_preset("smac-3m-sparse");
    CHECK(c.env_id == "smaclite-3m-v0");
    CHECK(c.time_limit == 0);
    CHECK(c.sets.empty());
    auto env = seac::sim::make_env(c.env_id, c.env_args);
    CHECK(env->state()["params"]["reward"] == "sparse");
    CHECK(env->num_agents() == 3);
    CHECK(env->action_mask() != nullptr);
  }
  CHECK_THROWS_WITH(find_preset("lbf-10x10"), Catch::Contains("unknown preset 'lbf-10x10'") &&
                                                  Catch::Contains("rware-tiny-4ag"));
}

TEST_CASE("integer fields accept plain and scientific integers only", "[train][config]") {
  CHECK(parse_int_field("steps", "1000") == 1000);
  CHECK(parse_int_field("steps", "5e7") == 50'000'000);
  CHECK(parse_int_field("steps", "1.5e3") == 1500);
  CHECK_THROWS_WITH(parse_int_field("steps", "1.5"), Catch::Contains("steps") && Catch::Contains("'1.5'"));
  CHECK_THROWS_WITH(parse_int_field("steps", "12abc"), Catch::Contains("'12abc'"));
  CHECK_THROWS_WITH(parse_int_field("steps", ""), Catch::Contains("integer"));
  CHECK_THROWS(parse_int_field("steps", "inf"));
}

TEST_CASE("trainer keys and hyperparameters are set by name", "[train][config]") {
  TrainConfig c = test::tiny_config();
  c.set("log_interval", "1e4");
  c.set("eval_episodes", "3");
  c.set("lr", "0.001");
  c.set("num_processes", "2");
  CHECK(c.log_interval == 10'000);
  CHECK(c.eval_episodes == 3);
  CHECK(c.hp.lr == Approx(0.001));
  CHECK(c.steps_per_update() == 10);
  CHECK(c.num_updates() == 40);
  CHECK_THROWS_WITH(c.set("no_such_key", "1"), Catch::Contains("no_such_key") && Catch::Contains("log_interval"));
  CHECK_THROWS_WITH(c.set("eval_episodes", "-1"), Catch::Contains("eval_episodes"));
  CHECK_THROWS_WITH(c.set("num_steps", "five"), Catch::Contains("num_steps"));
  c.log_interval = 0;
  CHECK_THROWS_WITH(c.validate(), Catch::Contains("log_interval"));
}

TEST_CASE("config JSON round-trips and rejects unknown keys and types", "[train][config]") {
  TrainConfig c = test::tiny_config(9);
  c.env_args = {"sight=3"};
  c.hp.algo = seac::agents::Algo::kIac;
  const auto j = c.to_json();
  CHECK(j["env"]["params"]["sight"] == 3);
  CHECK(j["algo"] == "iac");
  const TrainConfig back = TrainConfig::from_json(j);
  CHECK(back.to_json() == j);
  CHECK(back.seed == 9);

  auto bad = j;
  bad["colour"] = "red";
  CHECK_THROWS_WITH(TrainConfig::from_json(bad), Catch::Contains("unknown key 'colour'"));
  bad = j;
  bad["seed"] = "nine";
  CHECK_THROWS_WITH(TrainConfig::from_json(bad), Catch::Contains("config"));
  bad = j;
  bad["algo"] = "seac";
  CHECK_THROWS_WITH(TrainConfig::from_json(bad), Catch::Contains("differs from hyperparams.algo"));
  bad = j;
  bad["env"]["params"]["sight"] = 4;
  CHECK_THROWS_WITH(TrainConfig::from_json(bad), Catch::Contains("differ from what the registry now builds"));
}

namespace {
void fake_run(const std::string& dir, const std::string& algo, const std::vector<std::pair<int, double>>& rows) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/config.json") << R"({"algo": ")" << algo << R"(", "env": {"id": "Foraging-5x5-2p-1f-v3"}})";
  std::ofstream m(dir + "/metrics.csv");
  m << "timesteps,return_mean,timesteps_per_second\n";
  for (const auto& [t, r] : rows) m << t << "," << r << ",1000\n";
  m << "500,,1000\n";  // a row without a value is skipped
}
}  // namespace

TEST_CASE("plot curves average runs of one algorithm on their common range", "[train][plot]") {
  test::TempDir dir;
  fake_run(dir / "a1", "seac", {{100, 0.0}, {200, 1.0}, {300, 2.0}});
  fake_run(dir / "a2", "seac", {{150, 1.0}, {300, 4.0}});
  fake_run(dir / "b1", "iac", {{100, 5.0}});
  PlotOptions o;
  o.runs = {dir / "a1", dir / "a2", dir / "b1"};
  const auto groups = load_curves(o);
  REQUIRE(groups.size() == 2);
  const CurveGroup& iac = groups[0];
  const CurveGroup& seac = groups[1];
  CHECK(iac.label == "iac");
  CHECK(iac.runs == 1);
  REQUIRE(iac.x == std::vector<double>{100});
  CHECK(iac.std[0] == 0.0);
  CHECK(seac.label == "seac");
  // Common range [150, 300]; a1 at 150 interpolates to 0.5, a2 at 200 to 2.
  REQUIRE(seac.x == std::vector<double>{150, 200, 300});
  CHECK(seac.mean[0] == Approx(0.75));
  CHECK(seac.std[0] == Approx(0.25));
  CHECK(seac.mean[1] == Approx(1.5));
  CHECK(seac.mean[2] == Approx(3.0));
  CHECK(seac.std[2] == Approx(1.0));

  o.metric = "eval/return_mean";
  CHECK_THROWS_WITH(load_curves(o), Catch::Contains("no column 'eval/return_mean'"));
  o.runs = {dir / "missing"};
  CHECK_THROWS_WITH(load_curves(o), Catch::Contains("missing/config.json"));
}

// Fuzz findings (tests/fuzz/hyperparams_fuzz.cpp, train_config_fuzz.cpp):
// errors quoting a --set value or a config key stay one line.
TEST_CASE("config: errors quoting input stay one line", "[train][config][fuzz]") {
  const auto one_line = [](const std::string& m) {
    INFO(m);
    CHECK_FALSE(m.empty());
    CHECK(m.find('\n') == std::string::npos);
    CHECK(m.find('\r') == std::string::npos);
  };
  TrainConfig c;
  for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
           {"log_interval", "1\n0"}, {"eval_episodes", "-1\r"}, {"eval_episodes", "2000000\n"}, {"lr\n", "1"}}) {
    try {
      c.set(k, v);
      FAIL("accepted " << k << "=" << v);
    } catch (const std::runtime_error& e) {
      one_line(e.what());
    }
  }
  nlohmann::json j = nlohmann::json::object();
  j["for\nmat"] = 1;
  try {
    TrainConfig::from_json(j);
    FAIL("accepted");
  } catch (const std::runtime_error& e) {
    one_line(e.what());
  }
}

// Fuzz finding (tests/fuzz/train_config_fuzz.cpp, checkpoint_fuzz.cpp): an
// integer field holding a float out of range (get<uint64_t>() of 1e40) is an
// out-of-range cast, undefined behaviour; it is now an error naming the field.
TEST_CASE("config: integer fields out of range are an error naming them", "[train][config][fuzz]") {
  TrainConfig c;
  c.env_id = "Foraging-5x5-2p-1f-v3";
  c.steps = 1000;
  const nlohmann::json good = c.to_json();
  CHECK_NOTHROW(TrainConfig::from_json(good));
  for (const char* key : {"seed", "steps", "time_limit", "log_interval", "eval_interval", "eval_episodes", "save_interval"}) {
    for (const nlohmann::json& v : {nlohmann::json(7.8705e39), nlohmann::json(-1e300), nlohmann::json(2.5)}) {
      nlohmann::json j = good;
      j[key] = v;
      INFO(key << " = " << v.dump());
      CHECK_THROWS_WITH(TrainConfig::from_json(j), Catch::Contains(key));
    }
  }
}

TEST_CASE("config: --env gets SEAC's 25-step time limit for foraging and MPE ids, none otherwise", "[train][config]") {
  seac::cli::RunOptions o;
  o.steps = "1000";
  for (const auto& [id, limit] : std::vector<std::pair<std::string, int>>{
           {"Foraging-8x8-2p-2f-v3", 25}, {"mpe-simple-tag-v0", 25}, {"rware-tiny-2ag-v2", 0},
           {"mj-predator-prey-v1", 0}}) {
    INFO(id);
    o.env = id;
    o.time_limit = -1;
    CHECK(seac::cli::make_config(o).time_limit == limit);
    o.time_limit = 7;
    CHECK(seac::cli::make_config(o).time_limit == 7);
  }
}
