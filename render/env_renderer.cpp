#include "render/env_renderer.h"

#include <array>
#include <stdexcept>
#include <utility>
#include <vector>

#include "sim/grid/lbf.h"
#include "sim/grid/rware.h"
#include "sim/mpe/simple_tag.h"
#include "sim/physics/predator_prey.h"
#include "sim/physics/warehouse.h"
#include "sim/smaclite/smaclite_env.h"

namespace seac::render {

namespace {

template <typename World>
bool view_as(const sim::Env& env, MujocoView& out) {
  const auto* w = dynamic_cast<const World*>(&env);
  if (!w) return false;
  out = {w->model(), w->data()};
  return true;
}

}  // namespace

MujocoView mujoco_view(const sim::Env& env) {
  MujocoView v;
  if (view_as<sim::MjPredatorPreyEnv>(env, v)) return v;
  if (view_as<sim::MjRwareEnv>(env, v)) return v;
  return v;
}

bool native_frame_size(const sim::Env& env, int& width, int& height) {
  if (const auto* lbf = dynamic_cast<const sim::LbfEnv*>(&env)) {
    LbfScene scene;
    scene_of(*lbf, scene);
    native_size(scene, width, height);
    return true;
  }
  if (const auto* rw = dynamic_cast<const sim::RwareEnv*>(&env)) {
    RwareScene scene;
    scene_of(*rw, scene);
    native_size(scene, width, height);
    return true;
  }
  if (const auto* mpe = dynamic_cast<const sim::MpeSimpleTagEnv*>(&env)) {
    MpeScene scene;
    scene_of(*mpe, scene);
    native_size(scene, width, height);
    return true;
  }
  if (const auto* sm = dynamic_cast<const sim::SmacliteEnv*>(&env)) {
    SmacliteScene scene;
    scene_of(*sm, scene);
    native_size(scene, width, height);
    return true;
  }
  return false;
}

EnvRenderer::EnvRenderer(const sim::Env& env, const RenderOptions& options)
    : options_(options), family_(env.family()) {
  check_frame_size(options.width, options.height);
  if (dynamic_cast<const sim::LbfEnv*>(&env) || dynamic_cast<const sim::RwareEnv*>(&env)) {
    if (!options.camera.empty() && options.camera != "top")
      throw std::runtime_error("camera '" + options.camera + "' is not available for " + family_ +
                               " (grid worlds have one camera: top)");
    // Fails now, not at the first frame, when the frame is too small.
    if (const auto* lbf = dynamic_cast<const sim::LbfEnv*>(&env)) {
      fit_grid(lbf->config().rows, lbf->config().cols, options.width, options.height);
    } else {
      const auto* rw = dynamic_cast<const sim::RwareEnv*>(&env);
      fit_grid(rw->grid_rows(), rw->grid_cols(), options.width, options.height);
    }
    return;
  }
  if (dynamic_cast<const sim::MpeSimpleTagEnv*>(&env)) {
    if (!options.camera.empty() && options.camera != "top")
      throw std::runtime_error("camera '" + options.camera + "' is not available for " + family_ +
                               " (the particle world has one camera: top)");
    return;
  }
  if (dynamic_cast<const sim::SmacliteEnv*>(&env)) {
    if (!options.camera.empty() && options.camera != "top" && options.camera != "map")
      throw std::runtime_error("camera '" + options.camera + "' is not available for " + family_ +
                               " (cameras: top, the playable area; map, the whole map)");
    smaclite_camera_ = options.camera == "map" ? SmacliteCamera::kMap : SmacliteCamera::kTop;
    return;
  }
  const MujocoView view = mujoco_view(env);
  if (!view.model)
    throw std::runtime_error("render: environment family '" + family_ + "' has no renderer");
  MujocoRenderOptions mo;
  mo.width = options.width;
  mo.height = options.height;
  mo.camera = options.camera;
  mo.shadows = options.shadows;
  mo.reflections = options.reflections;
  mo.samples = options.samples;
  mujoco_ = std::make_unique<MujocoRenderer>(view.model, mo);
  if (const auto* mw = dynamic_cast<const sim::MjRwareEnv*>(&env)) {
    // The rack of shelf j is "shelf<j>_box", a geom or a site (models/shelf/).
    for (int j = 0; j < mw->num_shelves(); ++j) {
      const std::string name = "shelf" + std::to_string(j) + "_box";
      std::pair<mjtObj, int> part{mjOBJ_UNKNOWN, -1};
      for (mjtObj type : {mjOBJ_GEOM, mjOBJ_SITE}) {
        const int id = mj_name2id(view.model, type, name.c_str());
        if (id >= 0) {
          part = {type, id};
          break;
        }
      }
      shelf_parts_.push_back(part);
    }
  }
}

void EnvRenderer::highlight_requests(const sim::Env& env) {
  const auto* mw = dynamic_cast<const sim::MjRwareEnv*>(&env);
  if (!mw || shelf_parts_.empty()) return;
  // As the grid warehouse: requested shelves teal (rware/rendering.py).
  constexpr std::array<float, 4> kTeal{0.0f, 128 / 255.0f, 128 / 255.0f, 1.0f};
  std::vector<MujocoRenderer::ColourOverride> o;
  for (int j : mw->grid().request_queue()) {
    if (j < 0 || j >= static_cast<int>(shelf_parts_.size())) continue;
    const auto& [type, id] = shelf_parts_[static_cast<std::size_t>(j)];
    if (id >= 0) o.push_back({type, id, kTeal});
  }
  mujoco_->set_colour_overrides(std::move(o));
}

EnvRenderer::~EnvRenderer() = default;

void EnvRenderer::render(const sim::Env& env, Image& out) {
  if (mujoco_) {
    const MujocoView view = mujoco_view(env);
    if (!view.model) throw std::runtime_error("render: environment is not a MuJoCo world");
    highlight_requests(env);
    mujoco_->render(view.model, view.data, out);
    return;
  }
  out.resize(options_.width, options_.height);
  if (const auto* lbf = dynamic_cast<const sim::LbfEnv*>(&env)) {
    scene_of(*lbf, lbf_);
    draw(lbf_, out);
  } else if (const auto* rw = dynamic_cast<const sim::RwareEnv*>(&env)) {
    scene_of(*rw, rware_);
    draw(rware_, out);
  } else if (const auto* mpe = dynamic_cast<const sim::MpeSimpleTagEnv*>(&env)) {
    scene_of(*mpe, mpe_);
    draw(mpe_, out, mpe_scratch_);
  } else if (const auto* sm = dynamic_cast<const sim::SmacliteEnv*>(&env)) {
    scene_of(*sm, smaclite_);
    draw(smaclite_, out, smaclite_camera_);
  } else {
    throw std::runtime_error("render: expected a " + family_ + " environment, got " + env.family());
  }
}

}  // namespace seac::render
