// Reading the "params" object of the physics worlds: every key checked for
// type, unknown keys rejected, errors naming the field and value.
#pragma once

#include <initializer_list>
#include <string>

#include <mujoco/mujoco.h>
#include <nlohmann/json.hpp>

#include "sim/env.h"

namespace seac::sim::physics {

inline void reject_unknown(const nlohmann::json& p, std::initializer_list<const char*> known,
                           const std::string& family) {
  if (!p.is_object()) throw Error(family + " params: expected an object, got " + p.dump());
  for (auto it = p.begin(); it != p.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok) {
      std::string list;
      for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      throw Error(family + " params: unknown parameter \"" + it.key() + "\" (known: " + list + ")");
    }
  }
}

inline void read_int(const nlohmann::json& p, const char* key, int& out, const std::string& family) {
  if (!p.contains(key)) return;
  const auto& v = p.at(key);
  if (!v.is_number_integer())
    throw Error(family + " params: " + key + " must be an integer, got " + v.dump());
  out = v.get<int>();
}

inline void read_double(const nlohmann::json& p, const char* key, double& out, const std::string& family) {
  if (!p.contains(key)) return;
  const auto& v = p.at(key);
  if (!v.is_number()) throw Error(family + " params: " + key + " must be a number, got " + v.dump());
  out = v.get<double>();
}

inline void read_bool(const nlohmann::json& p, const char* key, bool& out, const std::string& family) {
  if (!p.contains(key)) return;
  const auto& v = p.at(key);
  if (!v.is_boolean()) throw Error(family + " params: " + key + " must be true or false, got " + v.dump());
  out = v.get<bool>();
}

// How a MuJoCo world is driven (`control=`): the discrete action set through
// the world's adapter, or its actuators' native controls as a Box.
enum class Control { kDiscrete, kContinuous };

inline const char* control_name(Control c) { return c == Control::kContinuous ? "continuous" : "discrete"; }

inline void read_control(const nlohmann::json& p, Control& out, const std::string& family) {
  if (!p.contains("control")) return;
  const auto& v = p.at("control");
  if (v == "discrete") {
    out = Control::kDiscrete;
  } else if (v == "continuous") {
    out = Control::kContinuous;
  } else {
    throw Error(family + " params: control must be \"discrete\" or \"continuous\", got " + v.dump());
  }
}

// The Box of one agent's native controls: the ctrlrange of `count`
// consecutive actuators from `first` (every one must be ctrllimited).
inline ActionSpace actuator_box(const mjModel* m, int first, int count, const std::string& family) {
  ActionSpace a;
  for (int k = first; k < first + count; ++k) {
    if (!m->actuator_ctrllimited[k])
      throw Error(family + " model: actuator " + std::to_string(k) + " has no ctrlrange");
    a.low.push_back(static_cast<float>(m->actuator_ctrlrange[2 * k]));
    a.high.push_back(static_cast<float>(m->actuator_ctrlrange[2 * k + 1]));
  }
  return a;
}

}  // namespace seac::sim::physics
