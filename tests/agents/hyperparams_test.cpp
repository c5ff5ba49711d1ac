#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "agents/hyperparams.h"

using seac::agents::Algo;
using seac::agents::Backend;
using seac::agents::Hyperparams;
using Catch::Matchers::Contains;

TEST_CASE("hyperparams: defaults are upstream's a2c.py config", "[agents][hyperparams]") {
  const Hyperparams hp;
  CHECK(hp.algo == Algo::kSeac);
  CHECK(hp.lr == 3e-4);
  CHECK(hp.adam_eps == 1e-3);
  CHECK(hp.gamma == 0.99);
  CHECK_FALSE(hp.use_gae);
  CHECK(hp.entropy_coef == 0.01);
  CHECK(hp.value_loss_coef == 0.5);
  CHECK(hp.max_grad_norm == 0.5);
  CHECK(hp.use_proper_time_limits);
  CHECK(hp.seac_coef == 1.0);
  CHECK_FALSE(hp.seac_own_critic_targets);
  CHECK(hp.num_processes == 4);
  CHECK(hp.num_steps == 5);
  CHECK(hp.hidden == 64);
  CHECK_NOTHROW(hp.validate());
}

TEST_CASE("hyperparams: JSON round trip", "[agents][hyperparams]") {
  Hyperparams hp;
  hp.algo = Algo::kSnac;
  hp.backend = Backend::kTorch;
  hp.lr = 1e-3;
  hp.use_gae = true;
  hp.num_steps = 7;
  const nlohmann::json j = hp.to_json();
  CHECK(j.at("algo") == "snac");
  CHECK(j.at("backend") == "torch");
  CHECK(j.size() == 29);
  Hyperparams back;
  back.update_from_json(j);
  CHECK(back.to_json() == j);
  CHECK(back.algo == Algo::kSnac);
  CHECK(back.num_steps == 7);
}

TEST_CASE("hyperparams: IQL and SEQL start from upstream seql's defaults", "[agents][hyperparams]") {
  const Hyperparams q = Hyperparams::for_algo(Algo::kSeql);
  CHECK(q.algo == Algo::kSeql);
  CHECK(q.lr == 1e-4);
  CHECK(q.adam_eps == 1e-8);
  CHECK(q.hidden == 128);
  CHECK(q.num_processes == 1);
  CHECK(q.num_steps == 1);
  CHECK(q.targets == "simple");
  CHECK(q.tau == 0.05);
  CHECK(q.buffer_capacity == 1000000);
  CHECK(q.batch_size == 128);
  CHECK(q.epsilon == 1.0);
  CHECK(q.goal_epsilon == 0.01);
  CHECK(q.warmup == 5000);
  CHECK_FALSE(q.done_mask);
  CHECK(q.seac_coef == 1.0);
  CHECK(q.max_grad_norm == 0.5);
  // the actor-critics keep theirs
  const Hyperparams a = Hyperparams::for_algo(Algo::kIac);
  CHECK(a.lr == 3e-4);
  CHECK(a.hidden == 64);
  CHECK(a.num_processes == 4);
  CHECK(seac::agents::parse_algo("iql") == Algo::kIql);
  CHECK(seac::agents::algo_name(Algo::kSeql) == "seql");
}

TEST_CASE("hyperparams: the Q-learners' keys are checked", "[agents][hyperparams]") {
  Hyperparams hp = Hyperparams::for_algo(Algo::kIql);
  CHECK_THROWS_WITH(hp.set("targets", "triple"), Contains("targets") && Contains("'triple'"));
  hp.set("targets", "our-clipped");
  CHECK(hp.targets == "our-clipped");
  CHECK_THROWS_WITH(hp.update_from_json({{"targets", "dueling"}}), Contains("targets") && Contains("dueling"));
  hp.buffer_capacity = 100;
  hp.batch_size = 128;
  CHECK_THROWS_WITH(hp.validate(), Contains("batch_size") && Contains("buffer_capacity (100)") && Contains("128"));
  hp.buffer_capacity = 1000;
  CHECK_NOTHROW(hp.validate());
  hp.tau = 0;
  CHECK_THROWS_WITH(hp.validate(), Contains("tau"));
  hp.tau = 0.05;
  hp.epsilon = 1.5;
  CHECK_THROWS_WITH(hp.validate(), Contains("epsilon") && Contains("1.5"));
}

TEST_CASE("hyperparams: update_from_json errors name key and value", "[agents][hyperparams]") {
  Hyperparams hp;
  CHECK_THROWS_WITH(hp.update_from_json({{"learning_rate", 0.1}}), Contains("learning_rate"));
  CHECK_THROWS_WITH(hp.update_from_json({{"lr", "fast"}}), Contains("lr") && Contains("\"fast\""));
  CHECK_THROWS_WITH(hp.update_from_json({{"num_steps", 2.5}}), Contains("num_steps") && Contains("2.5"));
  CHECK_THROWS_WITH(hp.update_from_json({{"use_gae", 1}}), Contains("use_gae"));
  CHECK_THROWS_WITH(hp.update_from_json({{"algo", "ppo"}}), Contains("algo") && Contains("ppo"));
  CHECK_THROWS_WITH(hp.update_from_json({{"hidden", 5000000000LL}}), Contains("hidden"));
  CHECK_THROWS(hp.update_from_json(nlohmann::json::array()));
  // A failed update leaves every field unchanged, even keys before the bad one.
  CHECK_THROWS(hp.update_from_json({{"gamma", 0.5}, {"zzz", 1}}));
  CHECK(hp.gamma == 0.99);
  // Integers are accepted for doubles.
  hp.update_from_json({{"seac_coef", 2}});
  CHECK(hp.seac_coef == 2.0);
}

TEST_CASE("hyperparams: set() parses by the key's type", "[agents][hyperparams]") {
  Hyperparams hp;
  hp.set("lr", "1e-3");
  CHECK(hp.lr == 1e-3);
  hp.set("num_steps", "10");
  CHECK(hp.num_steps == 10);
  hp.set("use_gae", "true");
  CHECK(hp.use_gae);
  hp.set("use_gae", "0");
  CHECK_FALSE(hp.use_gae);
  hp.set("algo", "iac");
  CHECK(hp.algo == Algo::kIac);
  hp.set("backend", "torch");
  CHECK(hp.backend == Backend::kTorch);
  CHECK_THROWS_WITH(hp.set("nope", "1"), Contains("nope"));
  CHECK_THROWS_WITH(hp.set("lr", "abc"), Contains("lr") && Contains("abc"));
  CHECK_THROWS_WITH(hp.set("lr", "1e-3x"), Contains("1e-3x"));
  CHECK_THROWS_WITH(hp.set("lr", "nan"), Contains("lr"));
  CHECK_THROWS_WITH(hp.set("num_steps", "3.5"), Contains("num_steps") && Contains("3.5"));
  CHECK_THROWS_WITH(hp.set("use_gae", "yes"), Contains("use_gae") && Contains("yes"));
  CHECK_THROWS_WITH(hp.set("algo", "dqn"), Contains("dqn"));
  CHECK_THROWS_WITH(hp.set("backend", "gpu"), Contains("gpu"));
}

TEST_CASE("hyperparams: validate() rejects out-of-range values", "[agents][hyperparams]") {
  auto bad = [](const char* key, const char* value) {
    Hyperparams hp;
    hp.set(key, value);
    CHECK_THROWS_WITH(hp.validate(), Contains(key) && Contains(value));
  };
  bad("lr", "0");
  bad("adam_eps", "-1");
  bad("gamma", "1.5");
  bad("gae_lambda", "-0.5");
  bad("entropy_coef", "-1");
  bad("max_grad_norm", "0");
  bad("seac_coef", "-2");
  bad("num_processes", "0");
  bad("num_steps", "-3");
  bad("hidden", "0");
}

#include "agents/blas_info.h"

TEST_CASE("blas_description names the BLAS", "[agents]") {
  const std::string d = seac::agents::blas_description();
  CHECK((d.rfind("OpenBLAS", 0) == 0 || d == "BLAS (not OpenBLAS)"));
  if (d.rfind("OpenBLAS", 0) == 0) CHECK_THAT(d, Contains(", core "));
}

// Fuzz findings (tests/fuzz/hyperparams_fuzz.cpp): keys and values are quoted
// in the error, and a line break in them made the error several lines.
TEST_CASE("hyperparams: errors quoting a value stay one line", "[agents][hyperparams][fuzz]") {
  const auto message = [](const std::string& key, const std::string& value) {
    Hyperparams hp;
    try {
      hp.set(key, value);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    FAIL("no error for " << key << "=" << value);
    return std::string();
  };
  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
           {"l\trlog_interv\r", "0"}, {"lr", "1\n2"}, {"algo", "seac\r\n"}, {"backend", "torch\n"},
           {"use_gae", std::string("1\0", 2)}, {"hidden", "64\n"}}) {
    const std::string m = message(key, value);
    INFO(m);
    CHECK(m.find('\n') == std::string::npos);
    CHECK(m.find('\r') == std::string::npos);
  }
  CHECK_THAT(message("lr", "1\n2"), Contains("'1\\n2'"));
  CHECK_THAT(message("x\ry", "1"), Contains("'x\\ry'"));
}

// Fuzz finding (tests/fuzz/checkpoint_fuzz.cpp): a trainer.json asking for a
// million environment copies built them all before anything else was checked.
TEST_CASE("hyperparams: absurd rollout sizes are refused", "[agents][hyperparams][fuzz]") {
  Hyperparams hp;
  hp.set("num_processes", "1000000");
  CHECK_THROWS_WITH(hp.validate(), Contains("num_processes") && Contains("1024") && Contains("1000000"));
  hp.set("num_processes", "1024");
  CHECK_NOTHROW(hp.validate());
  hp.set("num_steps", "10001");
  CHECK_THROWS_WITH(hp.validate(), Contains("num_steps") && Contains("10000"));
}

TEST_CASE("hyperparams: is_clip (SEAC importance-weight clip) defaults off, round-trips, must be >= 0", "[agents][hyperparams]") {
  Hyperparams hp;
  CHECK(hp.is_clip == 0.0);
  CHECK(hp.to_json().at("is_clip") == 0.0);
  hp.set("is_clip", "2.5");
  CHECK(hp.is_clip == 2.5);
  CHECK_NOTHROW(hp.validate());
  Hyperparams back;
  back.update_from_json(hp.to_json());
  CHECK(back.is_clip == 2.5);
  // Files written before is_clip existed keep the default.
  nlohmann::json old = Hyperparams{}.to_json();
  old.erase("is_clip");
  back.update_from_json(old);
  CHECK(back.is_clip == 2.5);
  Hyperparams fresh;
  fresh.update_from_json(old);
  CHECK(fresh.is_clip == 0.0);
  hp.set("is_clip", "-1");
  CHECK_THROWS_WITH(hp.validate(), Contains("is_clip") && Contains("-1"));
  CHECK_THROWS_WITH(hp.set("is_clip", "inf"), Contains("is_clip"));
  CHECK_THROWS_WITH(hp.update_from_json({{"is_clip", "big"}}), Contains("is_clip"));
}
