// Exact port of the Multi-Robot Warehouse, upstream `rware` v2
// (uoe-agents/robotic-warehouse, rware/warehouse.py, Warehouse).
//
// Rules, rewards and observations are upstream's, step for step, including the
// collision resolution of its networkx 3.x conflict graph (reimplemented
// directly: every agent has out-degree at most one; ties between equally long
// paths are broken exactly as networkx's dag_longest_path breaks them, see
// rware.cpp) and its quirks: a delivery on a goal without an agent rewards the
// last agent (Python's index -1); the refill is uniform over the shelves not in
// the queue, so a shelf delivered earlier in the same step may be re-requested.
// Random draws (reset, refills) use the env's own generator, not numpy's.
//
// Observations: `flattened` is upstream's fast_obs vector; `dict` is the dict
// observation flattened as gymnasium.spaces.flatten does (equal to `flattened`
// except that its int32 location truncates normalised coordinates); `image`
// is [layer][row][col]; `image_dict` is the 6 features, then the image.
//
// Fixed upstream behaviours (upstream crashes or writes the wrong cell):
//   * the image layers `agent_direction` and `agent_load` are written at
//     [y, x] like every other layer (upstream indexes them [x, y]);
//   * a delivery when every shelf is requested keeps the request (upstream's
//     np_random.choice of an empty list raises).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "sim/env.h"

namespace seac::sim {

enum class RwareReward { kGlobal, kIndividual, kTwoStage };
enum class RwareObs { kDict, kFlattened, kImage, kImageDict };
enum class RwareLayer { kShelves, kRequests, kAgents, kAgentDirection, kAgentLoad, kGoals, kAccessible };

// Warehouse's constructor parameters; names as upstream and as the "params"
// object of the state JSON.
struct RwareConfig {
  int shelf_columns = 3;                      // odd; ignored with a layout
  int column_height = 8;                      // ignored with a layout
  int shelf_rows = 1;                         // ignored with a layout
  int n_agents = 1;
  int msg_bits = 0;                           // communication bits per agent
  int sensor_range = 1;                       // observation radius (cells)
  int request_queue_size = 1;
  std::optional<int> max_inactivity_steps;    // null (or 0) = never
  std::optional<int> max_steps = 500;         // null = never
  RwareReward reward_type = RwareReward::kIndividual;
  std::optional<std::string> layout;          // 'x' shelf, '.' corridor, 'g' goal
  RwareObs observation_type = RwareObs::kFlattened;
  std::vector<RwareLayer> image_observation_layers = {
      RwareLayer::kShelves, RwareLayer::kRequests, RwareLayer::kAgents, RwareLayer::kGoals,
      RwareLayer::kAccessible};
  bool image_observation_directional = true;
  bool normalised_coordinates = false;

  // Parses the "params" object; unknown keys and invalid values throw Error
  // naming the field.
  static RwareConfig from_json(const nlohmann::json& params);
  nlohmann::json to_json() const;
  void validate() const;
};

class RwareEnv final : public Env {
 public:
  enum Action : int { kNoop = 0, kForward = 1, kLeft = 2, kRight = 3, kToggleLoad = 4 };
  enum Dir : int { kUp = 0, kDown = 1, kLeftDir = 2, kRightDir = 3 };

  explicit RwareEnv(RwareConfig config);

  std::string family() const override { return "rware"; }
  void seed(std::uint64_t seed) override;
  using Env::reset;
  void reset() override;
  nlohmann::json state() const override;
  void set_state(const nlohmann::json& state) override;
  void write_observations() override;

  const RwareConfig& config() const { return config_; }
  int grid_rows() const { return rows_; }
  int grid_cols() const { return cols_; }

  struct Agent {
    int x = 0, y = 0;
    int dir = kUp;
    int carrying_shelf = -1;  // shelf index, -1 none
    bool has_delivered = false;
    std::vector<int> message;  // msg_bits values
  };
  struct Shelf {
    int x = 0, y = 0;
  };
  const std::vector<Agent>& agents() const { return agents_; }
  const std::vector<Shelf>& shelves() const { return shelves_; }
  const std::vector<int>& request_queue() const { return request_queue_; }  // shelf indices
  const std::vector<std::pair<int, int>>& goals() const { return goals_; }   // (x, y)
  bool is_highway(int x, int y) const { return highways_[static_cast<std::size_t>(y) * cols_ + x] != 0; }

  // Loads a discrete state like set_state, without validation and without
  // allocating (the physics warehouse mirrors its robots here every step).
  // The caller guarantees what set_state checks: `agents` and `shelves` of
  // this environment's sizes, cells on the grid, one agent and one shelf per
  // cell, a carried shelf in its carrier's cell, `queue` of distinct shelf
  // indices of request_queue_size entries, messages of msg_bits entries.
  void load_discrete(const std::vector<Agent>& agents, const std::vector<Shelf>& shelves,
                     const std::vector<int>& queue, int cur_steps, int cur_inactive_steps) {
    for (std::size_t i = 0; i < agents_.size(); ++i) {
      Agent& dst = agents_[i];
      const Agent& src = agents[i];
      dst.x = src.x;
      dst.y = src.y;
      dst.dir = src.dir;
      dst.carrying_shelf = src.carrying_shelf;
      dst.has_delivered = src.has_delivered;
      for (std::size_t b = 0; b < dst.message.size(); ++b) dst.message[b] = src.message[b];
    }
    for (std::size_t k = 0; k < shelves_.size(); ++k) shelves_[k] = shelves[k];
    for (std::size_t k = 0; k < request_queue_.size(); ++k) request_queue_[k] = queue[k];
    cur_steps_ = cur_steps;
    cur_inactive_steps_ = cur_inactive_steps;
    recalc_grid();
    for (int i = 0; i < num_agents(); ++i) rewards_mut()[i] = 0.0f;
    set_done(false);
    set_truncated(false);
    write_observations();
  }

 protected:
  void step_discrete(const int* actions) override;

 private:
  RwareConfig config_;
  int rows_ = 0, cols_ = 0;
  std::vector<unsigned char> highways_;       // rows * cols
  std::vector<std::pair<int, int>> goals_;     // (x, y) in upstream order
  std::vector<Agent> agents_;
  std::vector<Shelf> shelves_;
  std::vector<int> request_queue_;
  int cur_steps_ = 0;
  int cur_inactive_steps_ = 0;

  // ---- derived from the config
  int n_shelves_ = 0;                          // non-highway cells
  int window_ = 3;                             // 2 * sensor_range + 1
  std::vector<int> shelf_home_;                // cell of shelf id-1 at reset (row-major)

  // ---- grids of the current state (upstream `grid`): ids, 0 = none
  std::vector<int> agent_grid_;                // rows * cols, agent index + 1
  std::vector<int> shelf_grid_;                // rows * cols, shelf index + 1
  std::vector<unsigned char> requested_;       // per shelf: in the request queue
  std::vector<int> carrier_;                   // per shelf: carrying agent index, -1 none

  // ---- step scratch (sized once; `step` never allocates)
  std::vector<int> req_action_, start_, target_, next_, walk_state_, comp_, path_pos_;
  std::vector<int> depth_, height_, path_, order_, bucket_;
  std::vector<unsigned char> committed_;
  std::vector<int> comp_kind_, comp_cell_, comp_size_;   // per component
  std::vector<int> best_pred_, best_height_;             // per graph node (agents, then sinks)
  std::vector<unsigned char> best_tie_;
  std::vector<int> sink_stamp_, sink_comp_;              // per cell
  int stamp_ = 0;
  // networkx tie-break emulation (rare path)
  std::vector<int> ins_order_, ins_stamp_;               // per cell: G insertion index
  std::vector<int> bfs_, node_order_, tbl_key_, tbl_key2_, tbl_tmp_;
  std::vector<std::uint64_t> tbl_hash_, tbl_hash2_, tbl_tmp_hash_;
  std::vector<int> node_rank_;
  // image observations: padded global layers [layer][rows + 2s][cols + 2s]
  std::vector<float> img_layers_;
  std::vector<int> shelf_perm_, cell_perm_;              // reset draws

  void build_layout();
  void recalc_grid();
  void resolve_moves();
  int tie_break(int comp, int node, int best_h);
  int node_cell(int node) const;
  void write_flat_obs(int i, float* o) const;
  void build_image_layers();
  void write_image_obs(int i, float* o) const;
};

}  // namespace seac::sim
