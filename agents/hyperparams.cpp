// Hyperparameters: JSON round trip, command-line `key=value` setting and
// validation, every error naming the key and the offending value.
#include "agents/hyperparams.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "agents/q_net.h"

namespace seac::agents {

// `s` with line breaks and other control characters as escapes, so that an
// error message quoting a command-line value stays one line.
std::string one_line(const std::string& s) {
  std::string out;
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

namespace {


[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw std::runtime_error(one_line("hyperparameter " + key + ": " + what));
}

double parse_double(const std::string& key, const std::string& s) {
  const char* begin = s.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (s.empty() || end != begin + s.size() || errno == ERANGE || !std::isfinite(v))
    fail(key, "expected a finite number, got '" + s + "'");
  return v;
}

int parse_int(const std::string& key, const std::string& s) {
  const char* begin = s.c_str();
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(begin, &end, 10);
  if (s.empty() || end != begin + s.size() || errno == ERANGE ||
      v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    fail(key, "expected an integer, got '" + s + "'");
  return static_cast<int>(v);
}

bool parse_bool(const std::string& key, const std::string& s) {
  if (s == "true" || s == "1") return true;
  if (s == "false" || s == "0") return false;
  fail(key, "expected true/false/1/0, got '" + s + "'");
}

double json_double(const std::string& key, const nlohmann::json& v) {
  if (!v.is_number()) fail(key, "expected a number, got " + v.dump());
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(key, "expected a finite number, got " + v.dump());
  return d;
}

int json_int(const std::string& key, const nlohmann::json& v) {
  if (!v.is_number_integer()) fail(key, "expected an integer, got " + v.dump());
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
      fail(key, "integer out of range: " + v.dump());
    return static_cast<int>(u);
  }
  const auto i = v.get<std::int64_t>();
  if (i < std::numeric_limits<int>::min() || i > std::numeric_limits<int>::max())
    fail(key, "integer out of range: " + v.dump());
  return static_cast<int>(i);
}

bool json_bool(const std::string& key, const nlohmann::json& v) {
  if (!v.is_boolean()) fail(key, "expected true or false, got " + v.dump());
  return v.get<bool>();
}

std::string json_string(const std::string& key, const nlohmann::json& v) {
  if (!v.is_string()) fail(key, "expected a string, got " + v.dump());
  return v.get<std::string>();
}

// One table drives to_json, update_from_json and set(): each entry knows its
// key and how to read/write its field.
enum class Kind { kDouble, kInt, kBool, kAlgo, kBackend, kTargets };
struct Field {
  const char* key;
  Kind kind;
  double Hyperparams::*d = nullptr;
  int Hyperparams::*i = nullptr;
  bool Hyperparams::*b = nullptr;
};

constexpr int kMaxProcesses = 1024;
constexpr int kMaxSteps = 10000;

const Field kFields[] = {
    {"algo", Kind::kAlgo},
    {"backend", Kind::kBackend},
    {"lr", Kind::kDouble, &Hyperparams::lr},
    {"adam_eps", Kind::kDouble, &Hyperparams::adam_eps},
    {"gamma", Kind::kDouble, &Hyperparams::gamma},
    {"use_gae", Kind::kBool, nullptr, nullptr, &Hyperparams::use_gae},
    {"gae_lambda", Kind::kDouble, &Hyperparams::gae_lambda},
    {"entropy_coef", Kind::kDouble, &Hyperparams::entropy_coef},
    {"value_loss_coef", Kind::kDouble, &Hyperparams::value_loss_coef},
    {"max_grad_norm", Kind::kDouble, &Hyperparams::max_grad_norm},
    {"use_proper_time_limits", Kind::kBool, nullptr, nullptr, &Hyperparams::use_proper_time_limits},
    {"seac_coef", Kind::kDouble, &Hyperparams::seac_coef},
    {"seac_own_critic_targets", Kind::kBool, nullptr, nullptr,
     &Hyperparams::seac_own_critic_targets},
    {"is_clip", Kind::kDouble, &Hyperparams::is_clip},
    {"reward_scale", Kind::kDouble, &Hyperparams::reward_scale},
    {"num_processes", Kind::kInt, nullptr, &Hyperparams::num_processes},
    {"num_steps", Kind::kInt, nullptr, &Hyperparams::num_steps},
    {"hidden", Kind::kInt, nullptr, &Hyperparams::hidden},
    {"targets", Kind::kTargets},
    {"tau", Kind::kDouble, &Hyperparams::tau},
    {"buffer_capacity", Kind::kInt, nullptr, &Hyperparams::buffer_capacity},
    {"batch_size", Kind::kInt, nullptr, &Hyperparams::batch_size},
    {"epsilon", Kind::kDouble, &Hyperparams::epsilon},
    {"goal_epsilon", Kind::kDouble, &Hyperparams::goal_epsilon},
    {"epsilon_decay", Kind::kDouble, &Hyperparams::epsilon_decay},
    {"epsilon_anneal_slow", Kind::kBool, nullptr, nullptr, &Hyperparams::epsilon_anneal_slow},
    {"epsilon_steps", Kind::kInt, nullptr, &Hyperparams::epsilon_steps},
    {"warmup", Kind::kInt, nullptr, &Hyperparams::warmup},
    {"done_mask", Kind::kBool, nullptr, nullptr, &Hyperparams::done_mask},
};

// The four target kinds of agents/q_net.h, by name.
std::string checked_targets(const std::string& s) { return targets_name(parse_targets(s)); }

const Field& find_field(const std::string& key) {
  for (const Field& f : kFields)
    if (key == f.key) return f;
  std::string known;
  for (const Field& f : kFields) known += std::string(known.empty() ? "" : ", ") + f.key;
  throw std::runtime_error(one_line("unknown hyperparameter '" + key + "' (known: " + known + ")"));
}

}  // namespace

std::string algo_name(Algo a) {
  switch (a) {
    case Algo::kSeac: return "seac";
    case Algo::kIac: return "iac";
    case Algo::kSnac: return "snac";
    case Algo::kIql: return "iql";
    case Algo::kSeql: return "seql";
  }
  return "?";
}

Algo parse_algo(const std::string& s) {
  if (s == "seac") return Algo::kSeac;
  if (s == "iac") return Algo::kIac;
  if (s == "snac") return Algo::kSnac;
  if (s == "iql") return Algo::kIql;
  if (s == "seql") return Algo::kSeql;
  throw std::runtime_error(one_line("hyperparameter algo: expected seac, iac, snac, iql or seql, got '" + s + "'"));
}

Hyperparams Hyperparams::for_algo(Algo a) {
  Hyperparams hp;
  hp.algo = a;
  if (is_q_learner(a)) {
    hp.lr = 1e-4;
    hp.adam_eps = 1e-8;
    hp.hidden = 128;
    hp.num_processes = 1;
    hp.num_steps = 1;
  }
  return hp;
}

std::string backend_name(Backend b) {
  switch (b) {
    case Backend::kFast: return "fast";
    case Backend::kTorch: return "torch";
  }
  return "?";
}

Backend parse_backend(const std::string& s) {
  if (s == "fast") return Backend::kFast;
  if (s == "torch") return Backend::kTorch;
  throw std::runtime_error(one_line("hyperparameter backend: expected fast or torch, got '" + s + "'"));
}

nlohmann::json Hyperparams::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const Field& f : kFields) {
    switch (f.kind) {
      case Kind::kDouble: j[f.key] = this->*f.d; break;
      case Kind::kInt: j[f.key] = this->*f.i; break;
      case Kind::kBool: j[f.key] = this->*f.b; break;
      case Kind::kAlgo: j[f.key] = algo_name(algo); break;
      case Kind::kBackend: j[f.key] = backend_name(backend); break;
      case Kind::kTargets: j[f.key] = targets; break;
    }
  }
  return j;
}

void Hyperparams::update_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw std::runtime_error("hyperparameters: expected a JSON object, got " + j.dump());
  // Parse into a copy so that a bad key leaves *this unchanged.
  Hyperparams next = *this;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const Field& f = find_field(it.key());
    switch (f.kind) {
      case Kind::kDouble: next.*f.d = json_double(f.key, it.value()); break;
      case Kind::kInt: next.*f.i = json_int(f.key, it.value()); break;
      case Kind::kBool: next.*f.b = json_bool(f.key, it.value()); break;
      case Kind::kAlgo: next.algo = parse_algo(json_string(f.key, it.value())); break;
      case Kind::kBackend: next.backend = parse_backend(json_string(f.key, it.value())); break;
      case Kind::kTargets: next.targets = checked_targets(json_string(f.key, it.value())); break;
    }
  }
  *this = next;
}

void Hyperparams::set(const std::string& key, const std::string& value) {
  const Field& f = find_field(key);
  switch (f.kind) {
    case Kind::kDouble: this->*f.d = parse_double(f.key, value); break;
    case Kind::kInt: this->*f.i = parse_int(f.key, value); break;
    case Kind::kBool: this->*f.b = parse_bool(f.key, value); break;
    case Kind::kAlgo: algo = parse_algo(value); break;
    case Kind::kBackend: backend = parse_backend(value); break;
    case Kind::kTargets: targets = checked_targets(value); break;
  }
}

void Hyperparams::validate() const {
  auto check = [](bool ok, const char* key, double v, const char* rule) {
    if (!ok) fail(key, std::string("must be ") + rule + ", got " + nlohmann::json(v).dump());
  };
  for (const Field& f : kFields)
    if (f.kind == Kind::kDouble) check(std::isfinite(this->*f.d), f.key, this->*f.d, "finite");
  check(lr > 0, "lr", lr, "> 0");
  check(adam_eps > 0, "adam_eps", adam_eps, "> 0");
  check(gamma >= 0 && gamma <= 1, "gamma", gamma, "in [0, 1]");
  check(gae_lambda >= 0 && gae_lambda <= 1, "gae_lambda", gae_lambda, "in [0, 1]");
  check(entropy_coef >= 0, "entropy_coef", entropy_coef, ">= 0");
  check(value_loss_coef >= 0, "value_loss_coef", value_loss_coef, ">= 0");
  check(max_grad_norm > 0, "max_grad_norm", max_grad_norm, "> 0");
  check(seac_coef >= 0, "seac_coef", seac_coef, ">= 0");
  check(is_clip >= 0, "is_clip", is_clip, ">= 0 (0 = off)");
  check(reward_scale > 0 && reward_scale <= 1e6, "reward_scale", reward_scale, "in (0, 1e6]");
  // Upper bounds keep a bad config or checkpoint from building millions of
  // environments or an absurd rollout buffer (upstream uses 4 and 5).
  check(num_processes >= 1 && num_processes <= kMaxProcesses, "num_processes", num_processes, "in [1, 1024]");
  check(num_steps >= 1 && num_steps <= kMaxSteps, "num_steps", num_steps, "in [1, 10000]");
  check(hidden >= 1 && hidden <= 4096, "hidden", hidden, "in [1, 4096]");
  checked_targets(targets);
  check(tau > 0 && tau <= 1, "tau", tau, "in (0, 1]");
  check(buffer_capacity >= 1 && buffer_capacity <= 100'000'000, "buffer_capacity", buffer_capacity,
        "in [1, 100000000]");
  check(batch_size >= 1 && batch_size <= 65536, "batch_size", batch_size, "in [1, 65536]");
  if (batch_size > buffer_capacity)
    fail("batch_size", "must be <= buffer_capacity (" + std::to_string(buffer_capacity) + "), got " +
                           std::to_string(batch_size));
  check(epsilon >= 0 && epsilon <= 1, "epsilon", epsilon, "in [0, 1]");
  check(goal_epsilon > 0 && goal_epsilon <= 1, "goal_epsilon", goal_epsilon, "in (0, 1]");
  check(epsilon_decay > 0, "epsilon_decay", epsilon_decay, "> 0");
  check(epsilon_steps >= 0, "epsilon_steps", epsilon_steps, ">= 0 (0: the run's)");
  check(warmup >= 0, "warmup", warmup, ">= 0");
}

}  // namespace seac::agents
