// The port against upstream SMAClite's own trajectories
// (tests/data/smaclite-upstream, written by scripts/smaclite_upstream.py):
// from the same seed and the same actions, every unit's position, velocity
// (and its numpy dtype), health, shield, energy, cooldowns and target, every
// observation, state, available-action mask and reward, and the generator's
// state, after every step of every map.
#include <catch2/catch.hpp>

#include <cmath>
#include <iomanip>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/smaclite/smaclite_env.h"

using nlohmann::json;
using seac::sim::SmacliteConfig;
using seac::sim::SmacliteEnv;
using seac::sim::SmacReward;

namespace {

json read_json(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  return json::parse(in);
}

// Exact: float32 values as stored, float64 ones as upstream computed them.
bool close(double a, double b) { return a == b; }

// The first difference between the env and a record, "" if none.
std::string compare(const SmacliteEnv& env, const json& rec, const json& header) {
  std::ostringstream why;
  const auto& w = env.world();
  const int na = w.n_agents(), nact = w.n_actions();
  // units
  const json& units = rec.at("units");
  if (units.size() != w.units().size()) return "unit count " + std::to_string(w.units().size());
  for (std::size_t i = 0; i < units.size(); ++i) {
    const json& r = units[i];
    const auto& u = w.units()[i];
    auto num = [&](int col, double mine, const char* name) {
      const double theirs = r[static_cast<std::size_t>(col)].get<double>();
      if (!close(mine, theirs)) why << std::setprecision(17) << "unit " << i << " " << name << ": " << mine << " vs upstream " << theirs << "; ";
    };
    num(1, u.pos.x, "x");
    num(2, u.pos.y, "y");
    num(3, u.velocity.x, "vx");
    num(4, u.velocity.y, "vy");
    if ((u.velocity.f32 ? 32 : 64) != r[5].get<int>()) why << "unit " << i << " velocity dtype " << (u.velocity.f32 ? 32 : 64) << "; ";
    num(6, u.hp, "hp");
    num(7, u.shield, "shield");
    num(8, u.energy, "energy");
    num(9, u.cooldown, "cooldown");
    num(10, u.shield_cooldown, "shield_cooldown");
    num(11, u.healing_available, "healing_available");
    const int target = r[12].is_null() ? -1 : r[12].get<int>();
    if (target != u.target) why << "unit " << i << " target " << u.target << " vs upstream " << target << "; ";
    if (!why.str().empty()) return why.str();
  }
  // masks
  const json& avail = rec.at("avail");
  for (int a = 0; a < na; ++a) {
    const std::string s = avail[static_cast<std::size_t>(a)].get<std::string>();
    const std::uint8_t* m = env.action_mask(a);
    for (int k = 0; k < nact; ++k)
      if ((s[static_cast<std::size_t>(k)] == '1') != (m[k] != 0))
        return "agent " + std::to_string(a) + " avail[" + std::to_string(k) + "]";
  }
  // observations and state (sparse in the file)
  if (!rec.at("obs").is_null()) {
    for (int a = 0; a < na; ++a) {
      std::vector<double> expect(static_cast<std::size_t>(w.obs_size()), 0.0);
      for (const auto& e : rec.at("obs")[static_cast<std::size_t>(a)]) expect[e[0].get<std::size_t>()] = e[1].get<double>();
      const float* o = env.obs(a);
      for (int k = 0; k < w.obs_size(); ++k)
        if (!close(o[k], expect[static_cast<std::size_t>(k)]))
          return "agent " + std::to_string(a) + " obs[" + std::to_string(k) + "] " + std::to_string(o[k]) + " vs upstream " +
                 std::to_string(expect[static_cast<std::size_t>(k)]);
    }
    std::vector<double> expect(static_cast<std::size_t>(w.state_size()), 0.0);
    for (const auto& e : rec.at("state")) expect[e[0].get<std::size_t>()] = e[1].get<double>();
    std::vector<float> st(static_cast<std::size_t>(w.state_size()));
    env.global_state(st.data());
    for (int k = 0; k < w.state_size(); ++k)
      if (!close(st[static_cast<std::size_t>(k)], expect[static_cast<std::size_t>(k)]))
        return "state[" + std::to_string(k) + "] " + std::to_string(st[static_cast<std::size_t>(k)]) + " vs upstream " +
               std::to_string(expect[static_cast<std::size_t>(k)]);
  }
  // generator
  json rng = w.np_random().to_json();
  const json& theirs = rec.at("rng");
  if (rng.at("state").at("state") != theirs.at("state") || rng.at("state").at("inc") != theirs.at("inc") ||
      rng.at("has_uint32") != theirs.at("has_uint32") || rng.at("uinteger") != theirs.at("uinteger"))
    return "generator state " + rng.dump() + " vs upstream " + theirs.dump();
  (void)header;
  return "";
}

struct Replay {
  int steps = 0, episodes = 0, records = 0;
  std::string first_difference;  // "" if the whole file agrees
};

Replay replay(const std::string& map) {
  const json d = read_json(std::string(SEAC_TEST_DATA) + "/smaclite-upstream/" + map + ".json");
  SmacliteConfig c;
  c.map = map;
  c.reward = SmacReward::kDense;
  c.time_limit = 0;
  SmacliteEnv env(c);
  Replay out;
  for (const json& rec : d.at("records")) {
    const std::string kind = rec.at("kind");
    std::string where = "record " + std::to_string(out.records) + " (" + kind + ")";
    if (kind == "reset") {
      if (rec.at("seed").is_null()) env.reset();
      else env.reset(rec.at("seed").get<std::uint64_t>());
      ++out.episodes;
    } else {
      const std::vector<int> actions = rec.at("actions").get<std::vector<int>>();
      env.step(actions.data());
      ++out.steps;
      if (!close(env.dense_reward(), rec.at("reward").get<double>()))
        out.first_difference = where + ": reward " + std::to_string(env.dense_reward()) + " vs upstream " + rec.at("reward").dump();
      else if (env.done() != rec.at("done").get<bool>())
        out.first_difference = where + ": done";
      else if (env.battle_won() != rec.at("battle_won").get<bool>())
        out.first_difference = where + ": battle_won";
    }
    if (out.first_difference.empty()) {
      const std::string diff = compare(env, rec, d);
      if (!diff.empty()) out.first_difference = where + ": " + diff;
    }
    if (!out.first_difference.empty()) return out;
    ++out.records;
  }
  return out;
}

}  // namespace

TEST_CASE("smaclite: every map replays upstream's trajectory exactly", "[smaclite]") {
  for (const std::string map : {"3m", "2s3z", "3s5z", "mmm", "mmm2", "10m_vs_11m", "27m_vs_30m", "3s5z_vs_3s6z",
                                "3s_vs_5z", "2s_vs_1sc", "bane_vs_bane", "corridor", "2c_vs_64zg"}) {
    DYNAMIC_SECTION(map) {
      const Replay r = replay(map);
      INFO(map << ": " << r.first_difference);
      CHECK(r.first_difference.empty());
      CHECK(r.steps >= 60);
    }
  }
}
