// The metric accumulators' checkpoint JSON (train/metrics.cpp).
#include <catch2/catch.hpp>

#include <cstdio>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "train/metrics.h"

using namespace seac::train;

// Fuzz finding (tests/fuzz/checkpoint_fuzz.cpp): "num_agents" sized the window
// before it was compared with the run's, and integer fields holding floats
// out of range were cast (undefined behaviour).
TEST_CASE("metrics window: bad checkpoint numbers are errors, checked before sizing", "[train][metrics][fuzz]") {
  MetricsWindow w(2);
  const nlohmann::json good = w.to_json();
  CHECK_NOTHROW(MetricsWindow(2).from_json(good));
  for (const auto& [key, value] : std::vector<std::pair<std::string, nlohmann::json>>{
           {"num_agents", 2000000000}, {"num_agents", 1e40}, {"episodes", 7.8705e39}, {"updates", -1e300}}) {
    nlohmann::json j = good;
    j[key] = value;
    MetricsWindow m(2);
    INFO(key << " = " << value.dump());
    CHECK_THROWS_AS(m.from_json(j), std::runtime_error);
    CHECK_THROWS_WITH(m.from_json(j), Catch::Contains("metrics window"));
  }
}

// curve.csv (what the sweep report draws from, kept in git): the plotted
// columns of every k-th row and the last, and the wall time of all rows.
TEST_CASE("curve_csv keeps the plotted columns of at most max_rows rows and all rows' wall time",
          "[train][metrics]") {
  MetricsTable t;
  t.columns = {"timesteps", "updates", "return_mean", "agent0/return", "agent1/return", "importance_weight/mean",
               "timesteps_per_second"};
  const int n = 1001;
  double wall = 0;
  for (int i = 1; i <= n; ++i) {
    const double rate = 1000.0 + i;  // each row: 100 timesteps at this rate
    wall += 100.0 / rate;
    std::optional<double> ret;
    if (i % 7 != 0) ret = 0.5 * i;  // some rows have no finished episode
    t.rows.push_back({100.0 * i, static_cast<double>(i), ret, 0.25 * i, 0.125 * i, 1.0 + 1e-3 * i, rate});
  }
  const std::string csv = curve_csv(t, 100);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  CHECK(line == "timesteps,return_mean,agent0/return,agent1/return,importance_weight/mean,wall_seconds");
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  // k = ceil(1001 / 100) = 11: rows 11, 22, ..., 990 and the last, 1001.
  REQUIRE(rows.size() == 91);
  CHECK(rows.front().rfind("1100,5.5,2.75,1.375,1.011,", 0) == 0);
  CHECK(rows[6].rfind("7700,,19.25,", 0) == 0);  // row 77 had no episode
  CHECK(rows.back().rfind("100100,,250.25,125.125,2.001,", 0) == 0);  // 1001 = 7 * 143
  char last_wall[32];
  std::snprintf(last_wall, sizeof last_wall, ",%.3f", wall);
  CHECK(rows.back().substr(rows.back().rfind(',')) == last_wall);

  // Fewer rows than the limit: all of them; no importance weights: no such column.
  MetricsTable u;
  u.columns = {"timesteps", "return_mean", "agent0/return", "timesteps_per_second"};
  u.rows = {{100.0, 1.0, 1.0, 50.0}, {200.0, 2.0, 2.0, 100.0}};
  CHECK(curve_csv(u, 100) == "timesteps,return_mean,agent0/return,wall_seconds\n100,1,1,2.000\n200,2,2,3.000\n");
  u.columns[1] = "eval/return_mean";
  CHECK_THROWS_WITH(curve_csv(u, 100), Catch::Contains("no return_mean column"));
}
