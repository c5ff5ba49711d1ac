#include "sim/smaclite/families.h"

#include <nlohmann/json.hpp>

#include "sim/smaclite/data.h"
#include "sim/smaclite/smaclite_env.h"

namespace seac::sim {

namespace {

std::vector<std::string> ids() {
  std::vector<std::string> v;
  for (const auto& m : smaclite::shipped_maps()) v.push_back("smaclite-" + m + "-v0");
  return v;
}

}  // namespace

std::vector<EnvFamily> smaclite_env_families() {
  std::vector<EnvFamily> f;
  f.push_back(EnvFamily{
      "smaclite",
      "smaclite-<map>-v0",
      "SMAClite (SMAC without StarCraft II), exact port; sparse +1/-1 reward by default, SMAC's time limits, action masks",
      {"smaclite-3m-v0", "smaclite-2s3z-v0", "smaclite-27m_vs_30m-v0"},
      [](const std::string& id) -> std::optional<nlohmann::json> {
        const std::string prefix = "smaclite-", suffix = "-v0";
        if (id.size() <= prefix.size() + suffix.size() || id.compare(0, prefix.size(), prefix) != 0 ||
            id.compare(id.size() - suffix.size(), suffix.size(), suffix) != 0)
          return std::nullopt;
        SmacliteConfig c;
        c.map = smaclite::shipped_map_name(id.substr(prefix.size(), id.size() - prefix.size() - suffix.size()));
        if (c.map.empty()) return std::nullopt;
        return c.to_json();
      },
      [] { return SmacliteConfig{}.to_json(); },
      [](const nlohmann::json& p) -> std::unique_ptr<Env> {
        return std::make_unique<SmacliteEnv>(SmacliteConfig::from_json(p));
      },
      [] { return ids(); }});
  return f;
}

}  // namespace seac::sim
