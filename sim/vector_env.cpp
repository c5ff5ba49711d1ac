#include "sim/vector_env.h"

#include <algorithm>
#include <cstring>

#include <nlohmann/json.hpp>

#include "sim/json_int.h"

namespace seac::sim {

VectorEnv::VectorEnv(std::vector<std::unique_ptr<Env>> envs, int time_limit)
    : envs_(std::move(envs)), time_limit_(time_limit) {
  if (envs_.empty()) throw Error("vector env: needs at least one environment");
  if (time_limit_ < 0) throw Error("vector env: time limit must be >= 0, got " + std::to_string(time_limit_));
  const Env& first = *envs_[0];
  for (const auto& e : envs_) {
    if (!e || e->family() != first.family() || e->num_agents() != first.num_agents() ||
        e->obs_size() != first.obs_size() || e->action_space().nvec != first.action_space().nvec)
      throw Error("vector env: every copy must be the same environment");
    if ((e->action_mask() != nullptr) != (first.action_mask() != nullptr))
      throw Error("vector env: action masks in some copies but not in others");
  }
  const std::size_t n = envs_.size();
  const auto agents = static_cast<std::size_t>(first.num_agents());
  obs_.assign(n * agents * static_cast<std::size_t>(first.obs_size()), 0.0f);
  final_obs_.assign(obs_.size(), 0.0f);
  rewards_.assign(n * agents, 0.0f);
  returns_.assign(n * agents, 0.0f);
  ended_.assign(n, 0);
  truncated_.assign(n, 0);
  steps_.assign(n, 0);
  finished_.reserve(n);
  if (first.action_mask()) {
    masks_.assign(n * agents * static_cast<std::size_t>(first.action_space().n()), 1);
    final_masks_.assign(masks_.size(), 1);
  }
}

void VectorEnv::copy_obs(int i) {
  const Env& e = *envs_[static_cast<std::size_t>(i)];
  const std::size_t block = static_cast<std::size_t>(e.num_agents()) * e.obs_size();
  std::memcpy(obs_.data() + static_cast<std::size_t>(i) * block, e.obs_all(), block * sizeof(float));
  if (!masks_.empty()) {
    const std::size_t mblock = static_cast<std::size_t>(e.num_agents()) * e.action_space().n();
    std::memcpy(masks_.data() + static_cast<std::size_t>(i) * mblock, e.action_mask(), mblock);
  }
}

void VectorEnv::reset(std::uint64_t seed) {
  for (int i = 0; i < num_envs(); ++i) {
    envs_[static_cast<std::size_t>(i)]->reset(seed + static_cast<std::uint64_t>(i));
    copy_obs(i);
    steps_[static_cast<std::size_t>(i)] = 0;
  }
  std::fill(returns_.begin(), returns_.end(), 0.0f);
  std::fill(rewards_.begin(), rewards_.end(), 0.0f);
  std::fill(ended_.begin(), ended_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
  finished_.clear();
}

void VectorEnv::step(Actions actions) {
  finished_.clear();
  const int agents = num_agents();
  const int per_env = agents * action_space().dims();
  for (int i = 0; i < num_envs(); ++i) {
    const auto ui = static_cast<std::size_t>(i);
    Env& e = *envs_[ui];
    e.step(actions.advanced(static_cast<std::size_t>(i) * per_env));
    const float* r = e.rewards();
    float* out_r = rewards_.data() + ui * agents;
    float* ret = returns_.data() + ui * agents;
    for (int a = 0; a < agents; ++a) {
      out_r[a] = r[a];
      ret[a] += r[a];
    }
    const int steps = ++steps_[ui];
    const bool env_end = e.done();
    const bool limit = time_limit_ > 0 && steps >= time_limit_;
    ended_[ui] = (env_end || limit) ? 1 : 0;
    truncated_[ui] = ((limit && !env_end) || (e.truncated() && !env_end)) ? 1 : 0;
    if (ended_[ui] || e.truncated()) {
      ended_[ui] = 1;
      EpisodeStats s;
      s.env = i;
      s.length = steps;
      s.returns.assign(ret, ret + agents);
      finished_.push_back(std::move(s));
      std::fill(ret, ret + agents, 0.0f);
      steps_[ui] = 0;
      const std::size_t block = static_cast<std::size_t>(agents) * e.obs_size();
      std::memcpy(final_obs_.data() + ui * block, e.obs_all(), block * sizeof(float));
      if (!final_masks_.empty()) {
        const std::size_t mblock = static_cast<std::size_t>(agents) * e.action_space().n();
        std::memcpy(final_masks_.data() + ui * mblock, e.action_mask(), mblock);
      }
      e.reset();
    }
    copy_obs(i);
  }
}

nlohmann::json VectorEnv::save() const {
  nlohmann::json j;
  j["time_limit"] = time_limit_;
  j["envs"] = nlohmann::json::array();
  for (int i = 0; i < num_envs(); ++i) {
    const Env& e = env(i);
    nlohmann::json c;
    c["state"] = e.state();
    const auto& w = e.rng().words();
    c["rng"] = std::vector<std::uint64_t>(w.begin(), w.end());
    c["episode_step"] = steps_[static_cast<std::size_t>(i)];
    c["returns"] = std::vector<float>(running_returns(i), running_returns(i) + num_agents());
    j["envs"].push_back(std::move(c));
  }
  return j;
}

void VectorEnv::load(const nlohmann::json& j) {
  try {
    const auto& list = j.at("envs");
    if (!list.is_array() || static_cast<int>(list.size()) != num_envs())
      throw Error("vector env checkpoint: expected " + std::to_string(num_envs()) + " environments, got " +
                  (list.is_array() ? std::to_string(list.size()) : list.dump()));
    if (json_integer<int>(j.at("time_limit")) != time_limit_)
      throw Error("vector env checkpoint: time limit " + j.at("time_limit").dump() + " differs from " +
                  std::to_string(time_limit_));
    for (int i = 0; i < num_envs(); ++i) {
      const auto& c = list[static_cast<std::size_t>(i)];
      const auto& rng = c.at("rng");
      std::vector<std::uint64_t> words;
      if (rng.is_array())
        for (const auto& w : rng)
          if (const auto word = json_integer<std::uint64_t>(w)) words.push_back(*word);
      if (!rng.is_array() || rng.size() != 4 || words.size() != 4)
        throw Error("vector env checkpoint: rng of env " + std::to_string(i) + " must be 4 unsigned 64-bit integers");
      const auto returns = c.at("returns").get<std::vector<float>>();
      if (static_cast<int>(returns.size()) != num_agents())
        throw Error("vector env checkpoint: returns of env " + std::to_string(i) + " have the wrong agent count");
      Env& e = env(i);
      e.set_state(c.at("state"));
      Rng r;
      r.set_words({words[0], words[1], words[2], words[3]});
      e.set_rng(r);
      const auto episode_step = json_integer<int>(c.at("episode_step"));
      if (!episode_step || *episode_step < 0)
        throw Error("vector env checkpoint: episode_step of env " + std::to_string(i) + " must be an integer >= 0, got " +
                    c.at("episode_step").dump());
      steps_[static_cast<std::size_t>(i)] = *episode_step;
      std::copy(returns.begin(), returns.end(), returns_.begin() + static_cast<std::ptrdiff_t>(i) * num_agents());
      copy_obs(i);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("vector env checkpoint: ") + e.what());
  }
  std::fill(ended_.begin(), ended_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
  finished_.clear();
}

}  // namespace seac::sim
