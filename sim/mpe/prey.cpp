#include "sim/mpe/prey.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>

#include "sim/env.h"
#include "sim/json_int.h"
#include "sim/model_files.h"

namespace seac::sim {
namespace {

using nlohmann::json;

constexpr int kActions = 5;
// Direction of each action (MPE's discrete set).
constexpr double kDir[kActions][2] = {{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}};

class RandomPrey final : public PreyPolicy {
 public:
  int act(int, const double*, int, Rng& rng) override { return static_cast<int>(rng.below(kActions)); }
};

class ScriptedPrey final : public PreyPolicy {
 public:
  explicit ScriptedPrey(const PreyObsLayout& l) : layout_(l) {}
  int act(int, const double* obs, int, Rng&) override {
    const double px = obs[2], py = obs[3];
    double fx = 0, fy = 0;
    // Landmarks, then the predators: relative positions (other - prey).
    auto flee = [&](const double* rel) {
      const double d2 = rel[0] * rel[0] + rel[1] * rel[1];
      if (d2 <= 0) return;
      fx -= rel[0] / d2;
      fy -= rel[1] / d2;
    };
    const double* rel = obs + 4;
    for (int l = 0; l < layout_.num_obstacles; ++l) flee(rel + 2 * l);
    rel += 2 * layout_.num_obstacles;
    for (int a = 0; a < layout_.num_adversaries; ++a) flee(rel + 2 * a);
    auto border = [](double x) { return 1 / std::max(1 + x, 0.05) - 1 / std::max(1 - x, 0.05); };
    fx += border(px);
    fy += border(py);
    int best = 0;
    double best_dot = 0;
    for (int a = 1; a < kActions; ++a) {
      const double dot = kDir[a][0] * fx + kDir[a][1] * fy;
      if (dot > best_dot) {
        best_dot = dot;
        best = a;
      }
    }
    return best;
  }

 private:
  PreyObsLayout layout_;
};

std::vector<float> float_list(const json& v, std::size_t n, const std::string& ctx) {
  if (!v.is_array() || v.size() != n)
    throw Error(ctx + " must be a list of " + std::to_string(n) + " numbers");
  std::vector<float> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!v[i].is_number()) throw Error(ctx + "[" + std::to_string(i) + "] must be a number, got " + v[i].dump());
    const double d = v[i].get<double>();
    if (!std::isfinite(d) || std::fabs(d) > 1e30)
      throw Error(ctx + "[" + std::to_string(i) + "] must be a finite float, got " + v[i].dump());
    out[i] = static_cast<float>(d);
  }
  return out;
}

int size_field(const json& f, const char* key, const std::string& what) {
  if (!f.contains(key)) throw Error(what + ": missing field \"" + key + "\"");
  const std::optional<int> v = json_integer<int>(f[key]);
  if (!v || *v < 1 || *v > 100000)
    throw Error(what + ": \"" + key + "\" must be an integer in [1, 100000], got " + f[key].dump());
  return *v;
}

}  // namespace

const char* prey_kind_name(PreyKind k) {
  switch (k) {
    case PreyKind::kTrained: return "trained";
    case PreyKind::kScripted: return "scripted";
    case PreyKind::kRandom: return "random";
    case PreyKind::kStill: return "still";
  }
  return "?";
}

std::optional<PreyKind> parse_prey_kind(const std::string& name) {
  for (PreyKind k : {PreyKind::kTrained, PreyKind::kScripted, PreyKind::kRandom, PreyKind::kStill})
    if (name == prey_kind_name(k)) return k;
  return std::nullopt;
}

const char* prey_kind_names() { return "\"trained\", \"scripted\", \"random\" or \"still\""; }

MlpPrey::MlpPrey(const json& f, const std::string& what) : what_(what) {
  if (!f.is_object()) throw Error(what + ": must be a JSON object");
  if (!f.contains("format") || f["format"] != "seac-actor-mlp-1")
    throw Error(what + ": \"format\" must be \"seac-actor-mlp-1\", got " +
                (f.contains("format") ? f["format"].dump() : std::string("nothing")));
  obs_size_ = size_field(f, "obs_size", what);
  actions_ = size_field(f, "actions", what);
  if (actions_ != kActions)
    throw Error(what + ": \"actions\" must be " + std::to_string(kActions) + " (MPE's discrete set), got " +
                std::to_string(actions_));
  if (!f.contains("hidden") || !f["hidden"].is_array())
    throw Error(what + ": \"hidden\" must be a list of layer sizes");
  std::vector<int> sizes{obs_size_};
  for (std::size_t i = 0; i < f["hidden"].size(); ++i) {
    const std::optional<int> h = json_integer<int>(f["hidden"][i]);
    if (!h || *h < 1 || *h > 100000)
      throw Error(what + ": \"hidden\"[" + std::to_string(i) + "] must be an integer in [1, 100000], got " +
                  f["hidden"][i].dump());
    sizes.push_back(*h);
  }
  sizes.push_back(actions_);
  if (!f.contains("layers") || !f["layers"].is_array() || f["layers"].size() != sizes.size() - 1)
    throw Error(what + ": \"layers\" must be a list of " + std::to_string(sizes.size() - 1) +
                " {weight, bias} objects (one per hidden layer and the logits)");
  int widest = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    const json& jl = f["layers"][l];
    const std::string ctx = what + ": layers[" + std::to_string(l) + "]";
    if (!jl.is_object() || !jl.contains("weight") || !jl.contains("bias"))
      throw Error(ctx + " must be an object with \"weight\" and \"bias\"");
    Layer L;
    L.in = sizes[l];
    L.out = sizes[l + 1];
    const json& w = jl["weight"];
    if (!w.is_array() || static_cast<int>(w.size()) != L.out)
      throw Error(ctx + ".weight must have " + std::to_string(L.out) + " rows of " + std::to_string(L.in));
    L.w.assign(static_cast<std::size_t>(L.out) * static_cast<std::size_t>(L.in), 0.f);
    for (int r = 0; r < L.out; ++r) {
      const std::vector<float> row = float_list(w[static_cast<std::size_t>(r)], static_cast<std::size_t>(L.in),
                                                ctx + ".weight[" + std::to_string(r) + "]");
      for (int i = 0; i < L.in; ++i)
        L.w[static_cast<std::size_t>(i) * static_cast<std::size_t>(L.out) + static_cast<std::size_t>(r)] =
            row[static_cast<std::size_t>(i)];
    }
    L.b = float_list(jl["bias"], static_cast<std::size_t>(L.out), ctx + ".bias");
    widest = std::max({widest, L.in, L.out});
    layers_.push_back(std::move(L));
  }
  a_.assign(static_cast<std::size_t>(widest), 0.f);
  b_.assign(static_cast<std::size_t>(widest), 0.f);
}

void MlpPrey::logits(const double* obs, float* out) {
  for (int i = 0; i < obs_size_; ++i) a_[static_cast<std::size_t>(i)] = static_cast<float>(obs[i]);
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const Layer& L = layers_[l];
    // out = b + sum_i a[i] * W[:, i], weights stored [in][out] so that the
    // inner loop runs over outputs (vectorised, each sum in input order).
    float* __restrict y = b_.data();
    const float* __restrict x = a_.data();
    std::copy(L.b.begin(), L.b.end(), y);
    for (int i = 0; i < L.in; ++i) {
      const float xi = x[i];
      if (xi == 0.f) continue;  // a ReLU zero adds nothing
      const float* __restrict w = L.w.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(L.out);
      for (int o = 0; o < L.out; ++o) y[o] += w[o] * xi;
    }
    if (l + 1 < layers_.size())
      for (int o = 0; o < L.out; ++o) y[o] = y[o] > 0.f ? y[o] : 0.f;
    std::swap(a_, b_);
  }
  std::copy(a_.begin(), a_.begin() + actions_, out);
}

int MlpPrey::act(int, const double* obs, int obs_size, Rng& rng) {
  if (obs_size != obs_size_)
    throw Error(what_ + ": the prey policy takes " + std::to_string(obs_size_) + " observation values, the world gives " +
                std::to_string(obs_size));
  float z[kActions];
  logits(obs, z);
  const float m = *std::max_element(z, z + kActions);
  double p[kActions], total = 0;
  for (int a = 0; a < kActions; ++a) total += p[a] = std::exp(static_cast<double>(z[a] - m));
  double u = rng.uniform() * total;
  for (int a = 0; a < kActions - 1; ++a) {
    if (u < p[a]) return a;
    u -= p[a];
  }
  return kActions - 1;
}

std::shared_ptr<const MlpPrey> trained_prey(int obs_size) {
  static std::mutex mu;
  static std::map<std::string, std::shared_ptr<const MlpPrey>> cache;  // by path
  const std::string path = models_dir() + "/" + kTrainedPreyFile;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(path);
  if (it == cache.end()) {
    std::string text;
    try {
      text = read_model_file(kTrainedPreyFile);
    } catch (const Error&) {
      throw Error("prey=trained needs \"" + path + "\", which cannot be read; regenerate it with " +
                  kTrainedPreyCommand + " (or pick prey=scripted|random|still)");
    }
    const json f = json::parse(text, nullptr, false);
    if (f.is_discarded()) throw Error("\"" + path + "\" is not valid JSON");
    it = cache.emplace(path, std::make_shared<const MlpPrey>(f, "\"" + path + "\"")).first;
  }
  if (it->second->obs_size() != obs_size)
    throw Error("\"" + path + "\": the trained prey takes " + std::to_string(it->second->obs_size()) +
                " observation values, this world's prey sees " + std::to_string(obs_size) +
                " (it was trained with the default 3 predators, 1 prey and 2 obstacles)");
  return it->second;
}

std::unique_ptr<PreyPolicy> make_prey_policy(PreyKind kind, const PreyObsLayout& layout) {
  switch (kind) {
    case PreyKind::kTrained: return std::make_unique<MlpPrey>(*trained_prey(layout.size()));
    case PreyKind::kScripted: return std::make_unique<ScriptedPrey>(layout);
    case PreyKind::kRandom: return std::make_unique<RandomPrey>();
    case PreyKind::kStill: return nullptr;
  }
  return nullptr;
}

}  // namespace seac::sim
