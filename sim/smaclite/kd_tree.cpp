#include "sim/smaclite/kd_tree.h"

#include "sim/smaclite/np_ops.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>

#include "sim/env.h"

namespace seac::sim::smaclite {

namespace {

// sklearn raises to its metric's p, a run-time value, with libm's pow. Read
// through a volatile so that the compiler cannot fold pow(s, 0.5) into sqrt.
volatile double g_pow_half = 0.5;

// glibc's pow is within 0.54 ulp of the exact result (its e_pow.c), so it
// returns an exactly representable result exactly, and otherwise one of the two
// doubles around the exact result: the correctly rounded one or its neighbour.

// pow(v, 2.0) as glibc returns it: np_ops.h's pow2.

double next_up(double r) {  // r >= 0, finite
  std::uint64_t bits;
  std::memcpy(&bits, &r, sizeof bits);
  ++bits;
  std::memcpy(&r, &bits, sizeof bits);
  return r;
}

// pow(s, 0.5) > r for s >= 0. pow(s, 0.5) is sqrt(s) (correctly rounded) or
// a neighbour of it, so sqrt decides unless it lies in [r, next_up(r)].
bool root_exceeds(double s, double r) {
  if (r >= 0 && r < std::numeric_limits<double>::infinity()) {
    const double q = std::sqrt(s);
    if (q < r) return false;          // pow <= next_up(q) <= r
    if (q > next_up(r)) return true;  // pow >= next_down(q) > r
  }
  return std::pow(s, g_pow_half) > r;
}

std::string point_text(double x, double y) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.17g, %.17g)", x, y);
  return buf;
}

}  // namespace

void KdTree::build(const double* xy, int n) {
  if (n < 1) throw Error("KdTree: no points (sklearn's KDTree refuses an empty array)");
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(xy[2 * i]) || !std::isfinite(xy[2 * i + 1]))
      throw Error("KdTree: point " + std::to_string(i) + " is not finite: " + point_text(xy[2 * i], xy[2 * i + 1]));
  n_ = n;
  data_.assign(xy, xy + 2 * static_cast<std::size_t>(n));
  // 1 + floor(log2(max(1, (n - 1) / leaf_size))); floor(log2(x)) only
  // depends on floor(x) for x >= 1.
  n_levels_ = 1;
  for (int q = (n - 1) / kLeafSize; q > 1; q >>= 1) ++n_levels_;
  nodes_.assign((std::size_t{1} << n_levels_) - 1, Node{});
  idx_.resize(static_cast<std::size_t>(n));
  std::iota(idx_.begin(), idx_.end(), 0);
  build_node(0, 0, n);
  xs_.resize(static_cast<std::size_t>(n));
  ys_.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    xs_[k] = data_[2 * static_cast<std::size_t>(idx_[k])];
    ys_[k] = data_[2 * static_cast<std::size_t>(idx_[k]) + 1];
  }
}

void KdTree::build_node(int i_node, int idx_start, int idx_end) {
  Node& node = nodes_[i_node];
  node.idx_start = idx_start;
  node.idx_end = idx_end;
  // init_node: the data range (the values of sklearn's fmin / fmax; the
  // points are finite).
  for (int j = 0; j < 2; ++j) {
    node.lower[j] = std::numeric_limits<double>::infinity();
    node.upper[j] = -std::numeric_limits<double>::infinity();
  }
  for (int k = idx_start; k < idx_end; ++k) {
    const double* p = &data_[2 * static_cast<std::size_t>(idx_[k])];
    for (int j = 0; j < 2; ++j) {
      if (p[j] < node.lower[j]) node.lower[j] = p[j];
      if (p[j] > node.upper[j]) node.upper[j] = p[j];
    }
  }
  if (2 * i_node + 1 >= static_cast<int>(nodes_.size()) || idx_end - idx_start < 2) {
    node.is_leaf = true;
    return;
  }
  node.is_leaf = false;
  // find_node_split_dim: the first coordinate of largest spread (above 0).
  int dim = 0;
  double max_spread = 0;
  for (int j = 0; j < 2; ++j) {
    const double spread = node.upper[j] - node.lower[j];
    if (spread > max_spread) {
      max_spread = spread;
      dim = j;
    }
  }
  // partition_node_indices: nth_element by value, ties by index.
  const int n_mid = (idx_end - idx_start) / 2;
  const double* data = data_.data();
  std::nth_element(idx_.begin() + idx_start, idx_.begin() + idx_start + n_mid, idx_.begin() + idx_end,
                   [data, dim](int a, int b) {
                     const double av = data[2 * static_cast<std::size_t>(a) + dim];
                     const double bv = data[2 * static_cast<std::size_t>(b) + dim];
                     return av == bv ? a < b : av < bv;
                   });
  build_node(2 * i_node + 1, idx_start, idx_start + n_mid);
  build_node(2 * i_node + 2, idx_start + n_mid, idx_end);
}

void KdTree::query_radius(double x, double y, double r, std::vector<std::pair<int, double>>& out) const {
  if (nodes_.empty()) throw Error("KdTree: query_radius before build");
  if (!std::isfinite(x) || !std::isfinite(y))
    throw Error("KdTree: query point is not finite: " + point_text(x, y));
  if (std::isnan(r)) return;  // sklearn's every comparison with r is false
  query_node(0, x, y, r, out);
}

void KdTree::query_node(int i_node, double x, double y, double r, std::vector<std::pair<int, double>>& out) const {
  const Node& node = nodes_[i_node];
  // min_max_dist
  const double lo0 = node.lower[0] - x, hi0 = x - node.upper[0];
  const double lo1 = node.lower[1] - y, hi1 = y - node.upper[1];
  const double min_sum = pow2(0.5 * ((lo0 + std::fabs(lo0)) + (hi0 + std::fabs(hi0)))) +
                         pow2(0.5 * ((lo1 + std::fabs(lo1)) + (hi1 + std::fabs(hi1))));
  // 1. every point farther than r
  if (root_exceeds(min_sum, r)) return;
  const double far0 = std::max(std::fabs(lo0), std::fabs(hi0));
  const double far1 = std::max(std::fabs(lo1), std::fabs(hi1));
  const double max_sum = pow2(far0) + pow2(far1);
  // 2. every point within r
  if (!root_exceeds(max_sum, r)) {
    for (int k = node.idx_start; k < node.idx_end; ++k) {
      const double dx = x - xs_[k], dy = y - ys_[k];
      out.emplace_back(idx_[k], std::sqrt(dx * dx + dy * dy));
    }
    return;
  }
  // 3. a leaf: each point against r * r
  if (node.is_leaf) {
    const double reduced_r = r * r;
    for (int k = node.idx_start; k < node.idx_end; ++k) {
      const double dx = x - xs_[k], dy = y - ys_[k];
      const double rdist = dx * dx + dy * dy;
      if (rdist <= reduced_r) out.emplace_back(idx_[k], std::sqrt(rdist));
    }
    return;
  }
  // 4. left child, then right
  query_node(2 * i_node + 1, x, y, r, out);
  query_node(2 * i_node + 2, x, y, r, out);
}

}  // namespace seac::sim::smaclite
