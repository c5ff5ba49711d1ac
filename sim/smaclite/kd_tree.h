// scikit-learn 1.2.1's sklearn.neighbors.KDTree(points) (leaf_size 40,
// the default 'minkowski' metric with p = 2, which sklearn runs as its
// EuclideanDistance) on 2-D float64 points, and its
// query_radius(X, r, return_distance=True, sort_results=False), bit for bit:
// the same neighbours in the same order with the same float64 distances.
// SMAClite's neighbour lists (and so its targeting and RVO2 avoidance) follow
// that order.
//
// Build (sklearn's _binary_tree.pxi, _kd_tree.pyx, _partition_nodes.pyx):
// - n_levels = 1 + floor(log2(max(1, (n - 1) / 40))), n_nodes = 2^n_levels - 1;
//   node i's children are 2i + 1 and 2i + 2, all in one array; idx_array
//   starts as 0..n-1 and every node owns a slice [idx_start, idx_end) of it.
// - A node's bounds are the min and max of its points per coordinate. A node
//   is a leaf when 2i + 1 >= n_nodes (or, never with this formula, when it
//   has fewer than 2 points); otherwise it splits on the coordinate of larger
//   spread (x on a tie), putting its n/2 points of smallest value first by
//   std::nth_element with sklearn's comparator (value, then index on a tie),
//   and recurses left then right. std::nth_element is libstdc++'s, as in
//   the sklearn build (Debian 12: both GCC 12).
//
// query_radius, depth first from the root, for each node:
// 1. min_dist(node) > r: nothing;
// 2. max_dist(node) <= r: all its points in idx_array order, each with
//    sqrt(dx*dx + dy*dy) (d = query - point);
// 3. a leaf: its points in idx_array order whose dx*dx + dy*dy <= r*r,
//    each with the square root of that;
// 4. otherwise the left child, then the right.
// min_dist and max_dist are sklearn's min_max_dist with libm's pow:
//   min_dist = pow(sum_j pow(0.5 * ((lo_j + |lo_j|) + (hi_j + |hi_j|)), 2), 0.5)
//   max_dist = pow(sum_j pow(max(|lo_j|, |hi_j|), 2), 0.5)
// with lo_j = lower_j - q_j and hi_j = q_j - upper_j. glibc's pow(v, 2) is not
// always v * v, nor pow(s, 0.5) sqrt(s) (each differs in the last bit for
// about 0.1% of arguments), and sklearn takes its branch from pow's values;
// this port gets pow's answer without calling pow wherever it can prove it
// (kd_tree.cpp) and calls glibc's pow otherwise.
//
// Like sklearn, build() refuses no points and non-finite coordinates, and
// query_radius() non-finite query points (seac::sim::Error), as it does a
// query before any build; a NaN radius finds nothing.
#pragma once

#include <utility>
#include <vector>

namespace seac::sim::smaclite {

class KdTree {
 public:
  static constexpr int kLeafSize = 40;

  struct Node {
    int idx_start = 0, idx_end = 0;  // its slice of idx_array()
    bool is_leaf = false;
    double lower[2] = {0, 0};  // sklearn's node_bounds[0, i]
    double upper[2] = {0, 0};  // node_bounds[1, i]
  };

  // KDTree(points): `xy` holds n >= 1 points as x0, y0, x1, y1, ... (copied).
  // Reuses its buffers: no allocation once it has built a tree of n points.
  void build(const double* xy, int n);

  // Appends (index, distance) for every point within r of (x, y), in sklearn's
  // order (query_radius(..., return_distance=True)[i] zipped). Allocates only
  // when `out` must grow.
  void query_radius(double x, double y, double r, std::vector<std::pair<int, double>>& out) const;

  int size() const { return n_; }
  int n_levels() const { return n_levels_; }
  int n_nodes() const { return static_cast<int>(nodes_.size()); }
  // sklearn's get_arrays(): idx_array, and node_data with node_bounds.
  const std::vector<int>& idx_array() const { return idx_; }
  const std::vector<Node>& nodes() const { return nodes_; }

 private:
  void build_node(int i_node, int idx_start, int idx_end);
  void query_node(int i_node, double x, double y, double r, std::vector<std::pair<int, double>>& out) const;

  int n_ = 0;
  int n_levels_ = 0;
  std::vector<double> data_;      // the points as given, x0, y0, x1, y1, ...
  std::vector<int> idx_;          // idx_array
  std::vector<double> xs_, ys_;   // the points in idx_array order: xs_[k] = x of point idx_[k]
  std::vector<Node> nodes_;
};

}  // namespace seac::sim::smaclite
