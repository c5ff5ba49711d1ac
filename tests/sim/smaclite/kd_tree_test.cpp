// KdTree (sim/smaclite/kd_tree.*) against scikit-learn 1.2.1's own KDTree
// (tests/data/smaclite-lib/kd_tree.json, written by
// scripts/gen_smaclite_lib_data.py): the built tree (idx_array, nodes, bounds)
// and query_radius's indices, in order, and distances, to the bit. Then its
// pow shortcuts against a plain transcription of sklearn's query that calls
// pow every time, errors, allocations, and (hidden, [.bench]) timings.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/env.h"
#include "sim/smaclite/kd_tree.h"

// The counting allocator of this executable (tests/counting_allocator.h,
// included by tests/sim/env_contract_test.cpp): the same inline variables.
inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};

namespace {

using nlohmann::json;
using seac::sim::Error;
using seac::sim::smaclite::KdTree;
using Neighbours = std::vector<std::pair<int, double>>;

const json& data() {
  static const json d = [] {
    std::ifstream in(std::string(SEAC_TEST_DATA) + "/smaclite-lib/kd_tree.json");
    REQUIRE(in.good());
    return json::parse(in);
  }();
  return d;
}

std::uint64_t bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

std::vector<double> points_of(const json& c) {
  std::vector<double> xy;
  for (const json& p : c.at("points")) {
    xy.push_back(p.at(0).get<double>());
    xy.push_back(p.at(1).get<double>());
  }
  return xy;
}

std::string show(const Neighbours& v) {
  std::string s;
  for (const auto& [i, d] : v) {
    char buf[48];
    std::snprintf(buf, sizeof buf, " %d:%.17g", i, d);
    s += buf;
  }
  return s;
}

// "" when equal to the bit, else what differs.
std::string compare(const Neighbours& ours, const Neighbours& ref) {
  if (ours.size() == ref.size()) {
    bool same = true;
    for (std::size_t k = 0; k < ours.size(); ++k)
      same = same && ours[k].first == ref[k].first && bits(ours[k].second) == bits(ref[k].second);
    if (same) return "";
  }
  return "ours" + show(ours) + " | reference" + show(ref);
}

// sklearn's min_max_dist and _query_radius_single transcribed plainly, pow
// called every time with a run-time exponent, on a built tree's nodes.
volatile double g_two = 2.0, g_half = 0.5;

void reference_query(const KdTree& t, const std::vector<double>& xy, int i_node, double x, double y, double r,
                     Neighbours& out) {
  const KdTree::Node& node = t.nodes()[i_node];
  const double q[2] = {x, y};
  double min_dist = 0, max_dist = 0;
  for (int j = 0; j < 2; ++j) {
    const double d_lo = node.lower[j] - q[j];
    const double d_hi = q[j] - node.upper[j];
    const double d = (d_lo + std::fabs(d_lo)) + (d_hi + std::fabs(d_hi));
    min_dist += std::pow(0.5 * d, g_two);
    max_dist += std::pow(std::fmax(std::fabs(d_lo), std::fabs(d_hi)), g_two);
  }
  min_dist = std::pow(min_dist, g_half);
  max_dist = std::pow(max_dist, g_half);
  const auto& idx = t.idx_array();
  if (min_dist > r) return;
  if (max_dist <= r) {
    for (int k = node.idx_start; k < node.idx_end; ++k) {
      const double dx = x - xy[2 * idx[k]], dy = y - xy[2 * idx[k] + 1];
      double d = 0;
      d += dx * dx;
      d += dy * dy;
      out.emplace_back(idx[k], std::sqrt(d));
    }
  } else if (node.is_leaf) {
    const double rr = r * r;
    for (int k = node.idx_start; k < node.idx_end; ++k) {
      const double dx = x - xy[2 * idx[k]], dy = y - xy[2 * idx[k] + 1];
      double d = 0;
      d += dx * dx;
      d += dy * dy;
      if (d <= rr) out.emplace_back(idx[k], std::sqrt(d));
    }
  } else {
    reference_query(t, xy, 2 * i_node + 1, x, y, r, out);
    reference_query(t, xy, 2 * i_node + 2, x, y, r, out);
  }
}

}  // namespace

TEST_CASE("KdTree: sklearn's trees and query_radius answers, to the bit", "[smaclite][kd_tree]") {
  REQUIRE(data().at("sklearn") == "1.2.1");
  const json& cases = data().at("cases");
  REQUIRE(cases.size() > 40);
  KdTree shared;  // one tree rebuilt for every case: buffers reused across sizes
  long n_queries = 0, n_found = 0;
  for (const json& c : cases) {
    const std::string name = c.at("name").get<std::string>();
    INFO(name);
    const std::vector<double> xy = points_of(c);
    const int n = static_cast<int>(xy.size() / 2);
    KdTree fresh;
    fresh.build(xy.data(), n);
    shared.build(xy.data(), n);
    for (const KdTree* t : {&fresh, &shared}) {
      REQUIRE(t->size() == n);
      CHECK(json(t->idx_array()) == c.at("idx_array"));
      const json& nodes = c.at("nodes");
      REQUIRE(t->n_nodes() == static_cast<int>(nodes.size()));
      CHECK((1 << t->n_levels()) - 1 == t->n_nodes());
      for (int i = 0; i < t->n_nodes(); ++i) {
        INFO("node " << i);
        const KdTree::Node& node = t->nodes()[i];
        const json& ref = nodes.at(i);
        CHECK(node.idx_start == ref.at(0).get<int>());
        CHECK(node.idx_end == ref.at(1).get<int>());
        CHECK(node.is_leaf == (ref.at(2).get<int>() != 0));
        CHECK(bits(node.lower[0]) == bits(ref.at(3).get<double>()));
        CHECK(bits(node.lower[1]) == bits(ref.at(4).get<double>()));
        CHECK(bits(node.upper[0]) == bits(ref.at(5).get<double>()));
        CHECK(bits(node.upper[1]) == bits(ref.at(6).get<double>()));
      }
    }
    Neighbours ours;
    int qi = 0;
    for (const json& q : c.at("queries")) {
      const double x = q.at(0).get<double>(), y = q.at(1).get<double>();
      const double r = q.at(2).is_string() ? std::stod(q.at(2).get<std::string>()) : q.at(2).get<double>();
      Neighbours ref;
      const json& ids = q.at(3);
      const json& dists = q.at(4);
      for (std::size_t k = 0; k < ids.size(); ++k) ref.emplace_back(ids.at(k).get<int>(), dists.at(k).get<double>());
      for (const KdTree* t : {&fresh, &shared}) {
        ours.clear();
        t->query_radius(x, y, r, ours);
        INFO("query " << qi << " (" << q.at(0).dump() << ", " << q.at(1).dump() << ") r=" << q.at(2).dump());
        CHECK(compare(ours, ref).empty());
        if (!compare(ours, ref).empty()) FAIL_CHECK(compare(ours, ref));
      }
      ++qi;
      ++n_queries;
      n_found += static_cast<long>(ref.size());
    }
  }
  CHECK(n_queries > 2000);
  CHECK(n_found > 10000);
}

TEST_CASE("KdTree: pow shortcuts agree with calling pow every time", "[smaclite][kd_tree]") {
  // Random float32-valued trees of 1..200 points (grids with duplicates and
  // ties too), queried at radii on the nodes' pow- and sqrt-computed
  // distances and their neighbours: where glibc's pow and v * v / sqrt part.
  std::mt19937_64 gen(12345);
  std::uniform_real_distribution<double> coord(0, 32);
  const auto f32 = [](double v) { return static_cast<double>(static_cast<float>(v)); };
  KdTree t;
  Neighbours ours, ref;
  long n_queries = 0, n_pow_matters = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + static_cast<int>(gen() % 200);
    std::vector<double> xy;
    const int kind = trial % 3;
    for (int i = 0; i < n; ++i) {
      if (kind == 0) {
        xy.push_back(f32(coord(gen)));
        xy.push_back(f32(coord(gen)));
      } else if (kind == 1 && i > 0 && gen() % 4 == 0) {  // duplicate of an earlier point
        const int k = static_cast<int>(gen() % static_cast<std::uint64_t>(i));
        xy.push_back(xy[2 * k]);
        xy.push_back(xy[2 * k + 1]);
      } else {  // grid, 0.75 apart, float32
        xy.push_back(f32(10.0f + static_cast<float>(i % 9) * 0.75f));
        xy.push_back(f32(12.0f + static_cast<float>(i / 9) * 0.75f));
      }
    }
    t.build(xy.data(), n);
    for (int qn = 0; qn < 60; ++qn) {
      const double x = f32(coord(gen) * 1.25 - 4), y = f32(coord(gen) * 1.25 - 4);
      std::vector<double> radii = {f32(coord(gen) / 4), 0.0};
      for (const KdTree::Node& node : t.nodes()) {
        double mn_p = 0, mx_p = 0, mn_s = 0, mx_s = 0;
        const double q[2] = {x, y};
        for (int j = 0; j < 2; ++j) {
          const double d_lo = node.lower[j] - q[j], d_hi = q[j] - node.upper[j];
          const double a = 0.5 * ((d_lo + std::fabs(d_lo)) + (d_hi + std::fabs(d_hi)));
          const double b = std::fmax(std::fabs(d_lo), std::fabs(d_hi));
          mn_p += std::pow(a, g_two);
          mx_p += std::pow(b, g_two);
          mn_s += a * a;
          mx_s += b * b;
        }
        for (const double d : {std::pow(mn_p, g_half), std::pow(mx_p, g_half), std::sqrt(mn_s), std::sqrt(mx_s)}) {
          radii.push_back(d);
          radii.push_back(std::nextafter(d, INFINITY));
          radii.push_back(std::nextafter(d, -INFINITY));
        }
        if (std::pow(mn_p, g_half) != std::sqrt(mn_s) || std::pow(mx_p, g_half) != std::sqrt(mx_s)) ++n_pow_matters;
      }
      const int k = static_cast<int>(gen() % static_cast<std::uint64_t>(n));
      const double dx = x - xy[2 * k], dy = y - xy[2 * k + 1];
      radii.push_back(std::sqrt(dx * dx + dy * dy));
      for (const double r : radii) {
        ours.clear();
        ref.clear();
        t.query_radius(x, y, r, ours);
        reference_query(t, xy, 0, x, y, r, ref);
        const std::string diff = compare(ours, ref);
        if (!diff.empty()) FAIL("n=" << n << " q=(" << x << ", " << y << ") r=" << r << ": " << diff);
        ++n_queries;
      }
      // The query point itself among the points (SMAClite's case).
      const double r_own = f32(coord(gen) / 3);
      ours.clear();
      ref.clear();
      t.query_radius(xy[2 * k], xy[2 * k + 1], r_own, ours);
      reference_query(t, xy, 0, xy[2 * k], xy[2 * k + 1], r_own, ref);
      const std::string diff = compare(ours, ref);
      if (!diff.empty()) FAIL("n=" << n << " own point " << k << " r=" << r_own << ": " << diff);
      ++n_queries;
    }
  }
  CHECK(n_queries > 100000);
  CHECK(n_pow_matters > 50);  // the data does reach the cases where pow differs
}

TEST_CASE("KdTree: refuses what sklearn refuses", "[smaclite][kd_tree]") {
  KdTree t;
  Neighbours out;
  CHECK_THROWS_WITH(t.query_radius(0, 0, 1, out), Catch::Contains("before build"));
  const double none[2] = {0, 0};
  CHECK_THROWS_AS(t.build(none, 0), Error);
  const double bad[6] = {1, 2, 3, std::numeric_limits<double>::quiet_NaN(), 5, 6};
  CHECK_THROWS_WITH(t.build(bad, 3), Catch::Contains("point 1") && Catch::Contains("nan"));
  const double inf[2] = {std::numeric_limits<double>::infinity(), 0};
  CHECK_THROWS_AS(t.build(inf, 1), Error);
  const double ok[4] = {1, 2, 3, 4};
  t.build(ok, 2);
  CHECK_THROWS_WITH(t.query_radius(std::numeric_limits<double>::infinity(), 0, 1, out),
                    Catch::Contains("query point is not finite"));
  t.query_radius(1, 2, std::numeric_limits<double>::quiet_NaN(), out);
  CHECK(out.empty());
  t.query_radius(1, 2, -0.5, out);
  CHECK(out.empty());
  t.query_radius(1, 2, 0, out);
  REQUIRE(out.size() == 1);
  CHECK(out[0] == std::make_pair(0, 0.0));
  t.query_radius(3, 4, std::numeric_limits<double>::infinity(), out);  // appends
  REQUIRE(out.size() == 3);
  CHECK(out[1].first == 0);
  CHECK(out[2] == std::make_pair(1, 0.0));
}

TEST_CASE("KdTree: rebuilding and querying allocate nothing", "[smaclite][kd_tree]") {
  g_allocations = 0;
  g_counting = true;
  void* volatile probe = ::operator new(8);
  ::operator delete(probe);
  g_counting = false;
  REQUIRE(g_allocations == 1);  // the counting allocator is linked in

  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> coord(0, 32);
  std::vector<double> xy(2 * 130);
  for (double& v : xy) v = coord(gen);
  KdTree t;
  t.build(xy.data(), 130);
  Neighbours out;
  out.reserve(130);
  g_allocations = 0;
  g_counting = true;
  for (const int n : {130, 100, 57, 6, 1, 81, 130}) {
    t.build(xy.data(), n);
    for (int i = 0; i < n; ++i) {
      out.clear();
      t.query_radius(xy[2 * i], xy[2 * i + 1], 9.0, out);
    }
  }
  g_counting = false;
  CHECK(g_allocations == 0);
}

TEST_CASE("KdTree: timings", "[.bench][smaclite][kd_tree]") {
  // SMAClite per tick: a tree of the units' positions, then every unit
  // queries its own position (sight range 9 on a 32 x 32 map). Best of 7
  // rounds (the machine is shared).
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> coord(0, 32);
  for (const int n : {6, 27, 57, 100}) {
    std::vector<double> xy(2 * static_cast<std::size_t>(n));
    for (double& v : xy) v = static_cast<float>(coord(gen));
    KdTree t;
    Neighbours out;
    out.reserve(static_cast<std::size_t>(n));
    const int reps = 100000 / n;
    long found = 0;
    double build_ns = INFINITY, query_ns = INFINITY;
    using clock = std::chrono::steady_clock;
    for (int round = 0; round < 7; ++round) {
      found = 0;
      const auto t0 = clock::now();
      for (int rep = 0; rep < reps; ++rep) t.build(xy.data(), n);
      const auto t1 = clock::now();
      for (int rep = 0; rep < reps; ++rep)
        for (int i = 0; i < n; ++i) {
          out.clear();
          t.query_radius(xy[2 * i], xy[2 * i + 1], 9.0, out);
          found += static_cast<long>(out.size());
        }
      const auto t2 = clock::now();
      build_ns = std::min(build_ns, std::chrono::duration<double, std::nano>(t1 - t0).count() / reps);
      query_ns = std::min(query_ns, std::chrono::duration<double, std::nano>(t2 - t1).count() / (double(reps) * n));
    }
    std::printf("KdTree n=%3d: build %7.1f ns, query_radius(r=9) %6.1f ns (%4.1f found), "
                "build + %3d queries %8.1f ns\n",
                n, build_ns, query_ns, double(found) / (double(reps) * n), n, build_ns + n * query_ns);
  }
}
