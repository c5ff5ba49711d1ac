#include "train/config.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "sim/json_int.h"
#include "sim/registry.h"

namespace seac::train {

using nlohmann::json;

const std::vector<std::string>& trainer_keys() {
  static const std::vector<std::string> keys = {"log_interval", "eval_interval", "eval_episodes",
                                                "save_interval"};
  return keys;
}

std::int64_t parse_int_field(const std::string& field, const std::string& value) {
  const auto bad = [&](const std::string& why) {
    return std::runtime_error(sim::Error::one_line(field + ": " + why + ", got '" + value + "'"));
  };
  if (value.empty()) throw bad("expected an integer");
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == value.size()) return v;
  // Scientific notation for large budgets ("5e7"), integral values only.
  double d = 0;
  try {
    d = std::stod(value, &used);
  } catch (const std::exception&) {
    throw bad("expected an integer");
  }
  if (used != value.size() || !std::isfinite(d) || std::floor(d) != d || std::fabs(d) > 9.0e18)
    throw bad("expected an integer");
  return static_cast<std::int64_t>(d);
}

std::int64_t TrainConfig::steps_per_update() const {
  return static_cast<std::int64_t>(hp.num_processes) * hp.num_steps;
}

std::int64_t TrainConfig::num_updates() const {
  const auto spu = steps_per_update();
  return spu > 0 ? steps / spu : 0;
}

void TrainConfig::set(const std::string& key, const std::string& value) {
  if (key == "log_interval") {
    log_interval = parse_int_field(key, value);
  } else if (key == "eval_interval") {
    eval_interval = parse_int_field(key, value);
  } else if (key == "save_interval") {
    save_interval = parse_int_field(key, value);
  } else if (key == "eval_episodes") {
    const auto v = parse_int_field(key, value);
    if (v < 0 || v > 1'000'000) throw std::runtime_error(sim::Error::one_line("eval_episodes: must be in [0, 1000000], got '" + value + "'"));
    eval_episodes = static_cast<int>(v);
  } else {
    try {
      hp.set(key, value);
    } catch (const std::exception& e) {
      std::string keys;
      for (const auto& k : trainer_keys()) keys += (keys.empty() ? "" : ", ") + k;
      throw std::runtime_error(std::string(e.what()) + " (trainer keys: " + keys + ")");
    }
  }
}

void TrainConfig::resolve_defaults() {
  if (agents::is_q_learner(hp.algo) && hp.epsilon_steps == 0 && hp.num_processes > 0) {
    const std::int64_t calls = steps / hp.num_processes;
    hp.epsilon_steps = static_cast<int>(std::clamp<std::int64_t>(calls, 1, std::numeric_limits<int>::max()));
  }
}

void TrainConfig::validate() const {
  if (env_id.empty()) throw std::runtime_error("env: no environment given (use --preset or --env)");
  if (time_limit < 0) throw std::runtime_error("time_limit: must be >= 0, got " + std::to_string(time_limit));
  hp.validate();
  if (steps <= 0) throw std::runtime_error("steps: must be > 0, got " + std::to_string(steps));
  if (steps < steps_per_update())
    throw std::runtime_error("steps: " + std::to_string(steps) + " is less than one update of " +
                             std::to_string(steps_per_update()) + " timesteps (num_processes * num_steps)");
  if (log_interval <= 0) throw std::runtime_error("log_interval: must be > 0, got " + std::to_string(log_interval));
  if (eval_interval < 0) throw std::runtime_error("eval_interval: must be >= 0, got " + std::to_string(eval_interval));
  if (save_interval < 0) throw std::runtime_error("save_interval: must be >= 0, got " + std::to_string(save_interval));
  if (eval_episodes < 0) throw std::runtime_error("eval_episodes: must be >= 0, got " + std::to_string(eval_episodes));
}

json TrainConfig::to_json() const {
  const sim::EnvSpec spec = sim::parse_env_id(env_id, env_args);
  json j;
  j["format"] = "seac-train-config-1";
  j["preset"] = preset.empty() ? json(nullptr) : json(preset);
  j["env"] = {{"id", env_id}, {"args", env_args}, {"family", spec.family}, {"params", spec.params}};
  j["time_limit"] = time_limit;
  j["algo"] = agents::algo_name(hp.algo);
  j["hyperparams"] = hp.to_json();
  j["seed"] = seed;
  j["steps"] = steps;
  j["steps_per_update"] = steps_per_update();
  j["num_updates"] = num_updates();
  j["log_interval"] = log_interval;
  j["eval_interval"] = eval_interval;
  j["eval_episodes"] = eval_episodes;
  j["save_interval"] = save_interval;
  return j;
}

namespace {

// An integer field of config.json (get<T>() of an out-of-range float is
// undefined behaviour; see sim/json_int.h).
template <typename T>
T int_at(const json& j, const char* key) {
  const json& v = j.at(key);
  const std::optional<T> x = sim::json_integer<T>(v);
  if (!x) throw std::runtime_error(std::string("config: ") + key + " must be an integer in range, got " + v.dump());
  return *x;
}

}  // namespace

TrainConfig TrainConfig::from_json(const json& j) {
  static const std::vector<std::string> known = {
      "format", "preset", "env", "time_limit", "algo", "hyperparams", "seed", "steps", "steps_per_update",
      "num_updates", "log_interval", "eval_interval", "eval_episodes", "save_interval"};
  if (!j.is_object()) throw std::runtime_error("config: expected a JSON object");
  for (const auto& [k, v] : j.items()) {
    bool ok = false;
    for (const auto& n : known) ok = ok || n == k;
    if (!ok) throw std::runtime_error(sim::Error::one_line("config: unknown key '" + k + "'"));
  }
  TrainConfig c;
  try {
    if (j.at("format") != "seac-train-config-1")
      throw std::runtime_error("config: format " + j.at("format").dump() + " is not seac-train-config-1");
    c.preset = j.at("preset").is_null() ? "" : j.at("preset").get<std::string>();
    const json& env = j.at("env");
    c.env_id = env.at("id").get<std::string>();
    c.env_args = env.at("args").get<std::vector<std::string>>();
    c.time_limit = int_at<int>(j, "time_limit");
    c.hp.update_from_json(j.at("hyperparams"));
    if (agents::algo_name(c.hp.algo) != j.at("algo").get<std::string>())
      throw std::runtime_error("config: algo " + j.at("algo").dump() + " differs from hyperparams.algo");
    c.seed = int_at<std::uint64_t>(j, "seed");
    c.steps = int_at<std::int64_t>(j, "steps");
    c.log_interval = int_at<std::int64_t>(j, "log_interval");
    c.eval_interval = int_at<std::int64_t>(j, "eval_interval");
    c.eval_episodes = int_at<int>(j, "eval_episodes");
    c.save_interval = int_at<std::int64_t>(j, "save_interval");
    // The registry must still resolve the id to the same parameters.
    const sim::EnvSpec spec = sim::parse_env_id(c.env_id, c.env_args);
    if (env.contains("params") && spec.params != env.at("params"))
      throw std::runtime_error("config: env params of " + c.env_id + " differ from what the registry now builds (" +
                               spec.params.dump() + " vs " + env.at("params").dump() + ")");
  } catch (const json::exception& e) {
    throw std::runtime_error(std::string("config: ") + e.what());
  }
  c.validate();
  return c;
}

}  // namespace seac::train
