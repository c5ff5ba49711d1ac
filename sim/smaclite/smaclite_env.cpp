#include "sim/smaclite/smaclite_env.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

namespace seac::sim {

using nlohmann::json;
using smaclite::Faction;
using smaclite::Unit;
using smaclite::World;

namespace {

smaclite::MapInfo load(const SmacliteConfig& c) {
  return c.map_file.empty() ? smaclite::load_map(c.map) : smaclite::load_map_file(c.map_file);
}

const char* reward_name(SmacReward r) { return r == SmacReward::kSparse ? "sparse" : "dense"; }

}  // namespace

SmacliteConfig SmacliteConfig::from_json(const json& p) {
  if (!p.is_object()) throw Error("smaclite: params must be an object, got " + p.dump());
  SmacliteConfig c;
  for (auto it = p.begin(); it != p.end(); ++it) {
    const std::string& k = it.key();
    const json& v = it.value();
    if (k == "map") {
      if (!v.is_string() || v.get<std::string>().empty()) throw Error("smaclite: map must be a map name, got " + v.dump());
      c.map = v.get<std::string>();
    } else if (k == "map_file") {
      if (v.is_null()) c.map_file.clear();
      else if (v.is_string()) c.map_file = v.get<std::string>();
      else throw Error("smaclite: map_file must be a path or null, got " + v.dump());
    } else if (k == "reward") {
      if (v == "sparse") c.reward = SmacReward::kSparse;
      else if (v == "dense") c.reward = SmacReward::kDense;
      else throw Error("smaclite: reward must be \"sparse\" or \"dense\", got " + v.dump());
    } else if (k == "time_limit") {
      if (!v.is_number_integer() || v.get<long long>() < -1 || v.get<long long>() > 100000000)
        throw Error("smaclite: time_limit must be an integer >= 0 (or -1 for SMAC's limit), got " + v.dump());
      c.time_limit = v.get<int>();
    } else {
      throw Error("smaclite: unknown parameter \"" + k + "\" (map, map_file, reward, time_limit)");
    }
  }
  return c;
}

json SmacliteConfig::to_json() const {
  return json{{"map", map},
              {"map_file", map_file.empty() ? json(nullptr) : json(map_file)},
              {"reward", reward_name(reward)},
              {"time_limit", time_limit}};
}

SmacliteEnv::SmacliteEnv(SmacliteConfig config) : config_(std::move(config)), world_(load(config_)) {
  time_limit_ = config_.time_limit >= 0 ? config_.time_limit : smaclite::smac_time_limit(world_.map().name);
  BoxSpace obs;
  obs.low.assign(static_cast<std::size_t>(world_.obs_size()), -1.0f);
  obs.high.assign(static_cast<std::size_t>(world_.obs_size()), 1.0f);
  ActionSpace actions;
  actions.nvec = {world_.n_actions()};
  init_buffers(world_.n_agents(), std::move(obs), std::move(actions));
  enable_action_mask();
  world_.np_random().seed(0);
  reset();
}

void SmacliteEnv::seed(std::uint64_t seed) { world_.np_random().seed(seed); }

void SmacliteEnv::reset() {
  world_.reset();
  steps_ = 0;
  dense_reward_ = 0;
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  set_done(false);
  set_truncated(false);
  write_observations();
}

void SmacliteEnv::write_observations() {
  world_.obs(obs_mut(0));
  world_.avail_actions(action_mask_mut(0));  // the mask is [agent][n_actions], as upstream's list
}

void SmacliteEnv::step_discrete(const int* actions) {
  dense_reward_ = world_.step(actions, action_mask());  // Env::step checked the actions against it
  ++steps_;
  const bool won = world_.all_enemies_dead();
  const bool lost = !won && world_.all_agents_dead();
  const bool end = won || lost;
  float r = 0;
  if (config_.reward == SmacReward::kDense) r = static_cast<float>(dense_reward_);
  else if (won) r = 1.0f;
  else if (lost) r = -1.0f;
  std::fill(rewards_mut(), rewards_mut() + num_agents(), r);
  set_done(end);
  set_truncated(!end && time_limit_ > 0 && steps_ >= time_limit_);
  write_observations();
}

json SmacliteEnv::step_info() const {
  return json{{"battle_won", world_.all_enemies_dead()}, {"dense_reward", dense_reward_}};
}

// ---------------------------------------------------------------------------
// State JSON (shared/spec/env-state.md, "SMAClite")

json SmacliteEnv::state() const {
  json units = json::array();
  for (const Unit& u : world_.units()) {
    units.push_back(json{
        {"id", u.id},
        {"type", world_.type_of(u).key},
        {"faction", u.faction == Faction::kAlly ? "ALLY" : "ENEMY"},
        {"id_in_faction", u.id_in_faction},
        {"alive", u.alive},
        {"pos", {u.pos.x, u.pos.y}},
        {"velocity", {u.velocity.x, u.velocity.y}},
        {"velocity_dtype", u.velocity.f32 ? "float32" : "float64"},
        {"hp", u.hp},
        {"shield", u.shield},
        {"energy", u.energy},
        {"cooldown", u.cooldown},
        {"shield_cooldown", u.shield_cooldown},
        {"healing_available", u.healing_available},
        {"target", u.target >= 0 ? json(u.target) : json(nullptr)},
    });
  }
  json last = json::array();
  for (int a : world_.last_actions()) last.push_back(a >= 0 ? json(a) : json(nullptr));
  return json{{"env", "smaclite"},
              {"params", config_.to_json()},
              {"step", steps_},
              {"max_reward", world_.max_reward()},
              {"last_actions", last},
              {"np_random", world_.np_random().to_json()},
              {"units", units}};
}

void SmacliteEnv::set_state(const json& s) {
  const std::string ctx = "smaclite state";
  if (!s.is_object()) throw Error(ctx + ": expected an object");
  for (auto it = s.begin(); it != s.end(); ++it) {
    static const char* known[] = {"env", "params", "step", "max_reward", "last_actions", "np_random", "units"};
    if (std::none_of(std::begin(known), std::end(known), [&](const char* k) { return it.key() == k; }))
      throw Error(ctx + ": unknown field \"" + it.key() + "\"");
  }
  for (const char* req : {"env", "params", "step", "max_reward", "last_actions", "np_random", "units"})
    if (!s.contains(req)) throw Error(ctx + ": missing field \"" + std::string(req) + "\"");
  if (s.at("env") != "smaclite") throw Error(ctx + ": env is " + s.at("env").dump() + ", this environment is smaclite");
  check_state_params(ctx, config_.to_json(), SmacliteConfig::from_json(s.at("params")).to_json());

  const json& step = s.at("step");
  if (!step.is_number_integer() || step.get<long long>() < 0 || step.get<long long>() > 100000000)
    throw Error(ctx + ": step must be a non-negative integer, got " + step.dump());
  const json& mr = s.at("max_reward");
  if (!mr.is_number() || !(mr.get<double>() > 0) || !std::isfinite(mr.get<double>()))
    throw Error(ctx + ": max_reward must be a positive number, got " + mr.dump());

  const json& last = s.at("last_actions");
  if (!last.is_array() || static_cast<int>(last.size()) != world_.n_agents())
    throw Error(ctx + ": last_actions must list " + std::to_string(world_.n_agents()) + " actions (null before any step)");
  std::vector<int> last_actions;
  for (std::size_t i = 0; i < last.size(); ++i) {
    if (last[i].is_null()) {
      last_actions.push_back(-1);
      continue;
    }
    if (!last[i].is_number_integer() || last[i].get<long long>() < 0 || last[i].get<long long>() >= world_.n_actions())
      throw Error(ctx + ": last_actions[" + std::to_string(i) + "] must be an action 0.." +
                  std::to_string(world_.n_actions() - 1) + " or null, got " + last[i].dump());
    last_actions.push_back(last[i].get<int>());
  }

  smaclite::NpRandom rng = world_.np_random();
  rng.from_json(s.at("np_random"));

  const json& units = s.at("units");
  std::vector<Unit> placed = world_.placed_units();
  if (!units.is_array() || units.size() != placed.size())
    throw Error(ctx + ": units must list the map's " + std::to_string(placed.size()) + " units by id, got " +
                (units.is_array() ? std::to_string(units.size()) : units.dump()));
  auto number = [&](const json& u, const char* field, std::size_t i) {
    const std::string f = "units[" + std::to_string(i) + "]." + field;
    if (!u.contains(field)) throw Error(ctx + ": " + f + " missing");
    const json& v = u.at(field);
    if (!v.is_number() || !std::isfinite(v.get<double>())) throw Error(ctx + ": " + f + " must be a finite number, got " + v.dump());
    return v.get<double>();
  };
  auto pair = [&](const json& u, const char* field, std::size_t i, bool f32) {
    const std::string f = "units[" + std::to_string(i) + "]." + field;
    if (!u.contains(field) || !u.at(field).is_array() || u.at(field).size() != 2 || !u.at(field)[0].is_number() ||
        !u.at(field)[1].is_number())
      throw Error(ctx + ": " + f + " must be [x, y]");
    const double x = u.at(field)[0].get<double>(), y = u.at(field)[1].get<double>();
    if (!std::isfinite(x) || !std::isfinite(y)) throw Error(ctx + ": " + f + " must be finite, got " + u.at(field).dump());
    if (f32 && (smaclite::round32(x) != x || smaclite::round32(y) != y))
      throw Error(ctx + ": " + f + " " + u.at(field).dump() + " is not a pair of float32 values");
    return smaclite::Vec{x, y, f32};
  };
  for (std::size_t i = 0; i < units.size(); ++i) {
    const json& u = units[i];
    const std::string at = ctx + ": units[" + std::to_string(i) + "]";
    if (!u.is_object()) throw Error(at + " must be an object");
    for (auto it = u.begin(); it != u.end(); ++it) {
      static const char* known[] = {"id", "type", "faction", "id_in_faction", "alive", "pos", "velocity", "velocity_dtype",
                                    "hp", "shield", "energy", "cooldown", "shield_cooldown", "healing_available", "target"};
      if (std::none_of(std::begin(known), std::end(known), [&](const char* k) { return it.key() == k; }))
        throw Error(at + ": unknown field \"" + it.key() + "\"");
    }
    Unit& p = placed[i];
    const smaclite::UnitType& t = world_.type_of(p);
    if (u.value("id", json(-1)) != json(p.id)) throw Error(at + ".id must be " + std::to_string(p.id));
    if (u.value("type", json()) != json(t.key))
      throw Error(at + ".type is " + u.value("type", json()).dump() + ", the map places " + t.key + " there");
    const char* fac = p.faction == Faction::kAlly ? "ALLY" : "ENEMY";
    if (u.value("faction", json()) != json(fac)) throw Error(at + ".faction must be " + std::string(fac) + " (the map's)");
    if (u.value("id_in_faction", json(-1)) != json(p.id_in_faction))
      throw Error(at + ".id_in_faction must be " + std::to_string(p.id_in_faction) + " (the map's)");
    if (!u.contains("alive") || !u.at("alive").is_boolean()) throw Error(at + ".alive must be true or false");
    p.alive = u.at("alive").get<bool>();
    p.pos = pair(u, "pos", i, true);
    const std::string dtype = u.value("velocity_dtype", std::string());
    if (dtype != "float32" && dtype != "float64")
      throw Error(at + ".velocity_dtype must be \"float32\" or \"float64\", got " + u.value("velocity_dtype", json()).dump());
    p.velocity = pair(u, "velocity", i, dtype == "float32");
    auto bounded = [&](const char* field, double hi) {
      const double v = number(u, field, i);
      if (v < 0 || v > hi)
        throw Error(at + "." + field + " " + u.at(field).dump() + " outside 0.." + json(hi).dump());
      return v;
    };
    p.hp = bounded("hp", t.hp);
    p.shield = bounded("shield", t.shield);
    p.energy = bounded("energy", t.energy > t.starting_energy ? t.energy : t.starting_energy);
    p.cooldown = bounded("cooldown", t.cooldown);
    p.shield_cooldown = bounded("shield_cooldown", 10);
    p.healing_available = bounded("healing_available", 1e9);
    if (p.alive && p.hp == 0) throw Error(at + ": a living unit (alive true) with hp 0");
    const json& target = u.contains("target") ? u.at("target") : json();
    if (!u.contains("target")) throw Error(at + ".target missing (null for none)");
    if (target.is_null()) {
      p.target = -1;
    } else {
      if (!target.is_number_integer() || target.get<long long>() < 0 || target.get<long long>() >= static_cast<long long>(placed.size()))
        throw Error(at + ".target must be a unit id or null, got " + target.dump());
      p.target = target.get<int>();
      if (p.target == p.id) throw Error(at + ".target is the unit itself");
    }
  }

  // Everything valid: load it.
  World& w = world_;
  w.units_mut() = std::move(placed);
  w.last_actions_mut() = last_actions;
  w.set_max_reward(mr.get<double>());
  w.np_random() = rng;
  w.rebuild_after_load();
  steps_ = step.get<int>();
  dense_reward_ = 0;
  std::fill(rewards_mut(), rewards_mut() + num_agents(), 0.0f);
  const bool won = world_.all_enemies_dead();
  set_done(won || world_.all_agents_dead());
  set_truncated(false);
  write_observations();
}

}  // namespace seac::sim
