// Frames of any seac environment: the grid worlds, the MPE particle world
// and SMAClite battles through the software rasteriser (render/grid.h,
// render/mpe.h, render/smaclite.h), the MuJoCo worlds through MuJoCo's renderer in
// an OSMesa context (render/mujoco_renderer.h). In the physics warehouse the
// requested shelves are drawn teal, as upstream's renderer draws them.
// Rendering only reads the environment.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "render/grid.h"
#include "render/image.h"
#include "render/mpe.h"
#include "render/mujoco_renderer.h"
#include "render/smaclite.h"
#include "sim/env.h"

namespace seac::render {

struct RenderOptions {
  int width = 640;   // 1 .. kMaxFrameSide
  int height = 480;  // 1 .. kMaxFrameSide
  // MuJoCo worlds: "" (the model's "perspective", else "top", else free),
  // "free" or a model camera. Grid and MPE worlds: "" or "top". SMAClite:
  // "" or "top" (the playable area) or "map" (the whole map).
  std::string camera;
  bool shadows = false;      // MuJoCo only
  bool reflections = false;  // MuJoCo only
  int samples = 0;           // MuJoCo only: 0, 2, 4, 8
};

// The MuJoCo model and data behind a physics world, or {nullptr, nullptr}
// for environments that have none.
struct MujocoView {
  const mjModel* model = nullptr;
  const mjData* data = nullptr;
};
MujocoView mujoco_view(const sim::Env& env);

// Upstream's window size for a grid world (render/grid.h native_size: 30-
// pixel warehouse cells, 50-pixel foraging cells), even for H.264, for
// the MPE world (700 x 700) or for SMAClite (32 pixels per map unit). Returns
// false, leaving the arguments, for worlds without one (the MuJoCo worlds).
bool native_frame_size(const sim::Env& env, int& width, int& height);

class EnvRenderer {
 public:
  // Throws std::runtime_error for an environment it cannot draw, a bad frame
  // size or an unknown camera.
  EnvRenderer(const sim::Env& env, const RenderOptions& options);
  ~EnvRenderer();
  EnvRenderer(const EnvRenderer&) = delete;
  EnvRenderer& operator=(const EnvRenderer&) = delete;

  // Draws the current state of `env` (the environment given at construction,
  // or one of the same kind and size) into `out`, resized to the frame size.
  void render(const sim::Env& env, Image& out);

  int width() const { return options_.width; }
  int height() const { return options_.height; }
  // The MuJoCo renderer for physics worlds (to move its camera), else null.
  MujocoRenderer* mujoco() { return mujoco_.get(); }

 private:
  void highlight_requests(const sim::Env& env);

  RenderOptions options_;
  std::string family_;
  // mj-rware: the geom or site drawing each shelf's rack ({mjOBJ_UNKNOWN, -1}
  // when the model has none).
  std::vector<std::pair<mjtObj, int>> shelf_parts_;
  std::unique_ptr<MujocoRenderer> mujoco_;
  LbfScene lbf_;
  RwareScene rware_;
  MpeScene mpe_;
  Image mpe_scratch_;
  SmacliteScene smaclite_;
  SmacliteCamera smaclite_camera_ = SmacliteCamera::kTop;
};

}  // namespace seac::render
