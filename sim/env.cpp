#include "sim/env.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include <nlohmann/json.hpp>

namespace seac::sim {

nlohmann::json Env::step_info() const { return nlohmann::json::object(); }

std::string Error::one_line(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (u < 0x20 && c != '\t') {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

void check_state_params(const std::string& ctx, const nlohmann::json& mine, const nlohmann::json& theirs) {
  if (theirs == mine) return;
  std::string diff;
  for (auto it = mine.begin(); it != mine.end(); ++it)
    if (theirs[it.key()] != it.value()) {
      diff = it.key() + "\": " + theirs[it.key()].dump() + " in the state, " + it.value().dump() + " here";
      break;
    }
  throw Error(ctx + "\"params\" differ from this environment's (\"" + diff + ")");
}

void Env::step(Actions actions) {
  if (action_space_.discrete()) {
    if (actions.is_float())
      throw Error(family() + ": this world takes integer actions (" + std::to_string(action_space_.dims()) +
                  " per agent), got floats" +
                  (family().rfind("mj-", 0) == 0 ? "; make it with control=continuous for float controls" : ""));
    if (!mask_.empty()) {
      const int n = action_space_.n();
      const int* a = actions.ints();
      for (int i = 0; i < num_agents_; ++i)
        if (a[i] >= 0 && a[i] < n && !mask_[static_cast<std::size_t>(i) * n + a[i]])
          throw Error(family() + ": action " + std::to_string(a[i]) + " of agent " + std::to_string(i) +
                      " is unavailable in this state");
    }
    step_discrete(actions.ints());
  } else {
    if (!actions.is_float())
      throw Error(family() + ": this world takes float actions (control=continuous: a Box of " +
                  std::to_string(action_space_.dims()) + " per agent), got integers");
    step_box(actions.floats());
  }
}

void Env::step_box(const float* /*actions*/) {
  throw Error(family() + ": this world has no continuous controls");
}

void Env::clip_to_box(const float* actions, float* out) const {
  const int dims = action_space_.dims();
  for (int i = 0; i < num_agents_ * dims; ++i) {
    const float a = actions[i];
    const int c = i % dims;
    if (!std::isfinite(a))
      throw Error(family() + ": control " + std::to_string(c) + " of agent " + std::to_string(i / dims) +
                  " is " + (std::isnan(a) ? "NaN" : a > 0 ? "+infinity" : "-infinity"));
    const float lo = action_space_.low[static_cast<std::size_t>(c)];
    const float hi = action_space_.high[static_cast<std::size_t>(c)];
    out[i] = a < lo ? lo : a > hi ? hi : a;
  }
}

void Env::init_buffers(int num_agents, BoxSpace obs_space, ActionSpace action_space) {
  num_agents_ = num_agents;
  obs_size_ = obs_space.size();
  obs_space_ = std::move(obs_space);
  action_space_ = std::move(action_space);
  obs_.assign(static_cast<std::size_t>(num_agents_) * obs_size_, 0.0f);
  rewards_.assign(static_cast<std::size_t>(num_agents_), 0.0f);
  mask_.clear();
  done_ = false;
  truncated_ = false;
}

void Env::enable_action_mask() {
  if (!action_space_.discrete() || action_space_.dims() != 1)
    throw Error(family() + ": action masks need a Discrete action space");
  mask_.assign(static_cast<std::size_t>(num_agents_) * action_space_.n(), 1);
}

double Rng::normal() {
  double u1 = uniform();
  while (u1 <= 0.0) u1 = uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace seac::sim
