#include "render/viewer.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <GLFW/glfw3.h>

#include "render/osmesa_context.h"
#include "sim/adapter/particle_actions.h"
#include "sim/grid/lbf.h"
#include "sim/grid/rware.h"
#include "sim/smaclite/smaclite_env.h"

namespace seac::render {
namespace {

// The few GL entry points the window needs, fetched from the window's own
// context (the rendering itself happens in OSMesa, never here).
struct WindowGl {
  using Viewport = void (*)(GLint, GLint, GLsizei, GLsizei);
  using ClearColor = void (*)(GLfloat, GLfloat, GLfloat, GLfloat);
  using Clear = void (*)(GLbitfield);
  using PixelStorei = void (*)(GLenum, GLint);
  using PixelZoom = void (*)(GLfloat, GLfloat);
  using WindowPos2i = void (*)(GLint, GLint);
  using DrawPixels = void (*)(GLsizei, GLsizei, GLenum, GLenum, const void*);
  using ReadPixels = void (*)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*);
  using ReadBuffer = void (*)(GLenum);
  using Finish = void (*)();
  Viewport viewport = nullptr;
  ClearColor clear_color = nullptr;
  Clear clear = nullptr;
  PixelStorei pixel_store = nullptr;
  PixelZoom pixel_zoom = nullptr;
  WindowPos2i window_pos = nullptr;
  DrawPixels draw_pixels = nullptr;
  ReadPixels read_pixels = nullptr;
  ReadBuffer read_buffer = nullptr;
  Finish finish = nullptr;

  template <typename F>
  static void load(F& f, const char* name) {
    f = reinterpret_cast<F>(glfwGetProcAddress(name));
    if (!f) throw std::runtime_error(std::string("viewer: the window's OpenGL lacks ") + name);
  }
  void load_all() {
    load(viewport, "glViewport");
    load(clear_color, "glClearColor");
    load(clear, "glClear");
    load(pixel_store, "glPixelStorei");
    load(pixel_zoom, "glPixelZoom");
    load(window_pos, "glWindowPos2i");
    load(draw_pixels, "glDrawPixels");
    load(read_pixels, "glReadPixels");
    load(read_buffer, "glReadBuffer");
    load(finish, "glFinish");
  }
};

enum class Play { kPolicy, kLbf, kRware, kParticle, kNone };

struct State {
  sim::Env* env = nullptr;
  Play play = Play::kNone;
  std::unique_ptr<EnvRenderer> renderer;
  bool paused = false;
  bool step_once = false;
  bool reset = false;
  bool quit = false;
  bool info = false;
  int agent = 0;                 // selected agent (keyboard play)
  int pending = -1;              // keyboard action to apply, -1 none
  std::vector<int> loading;      // LBF agents that keep loading
  sim::ActionBuffer actions;
  std::vector<float> returns;
  int t = 0;
  bool dirty = true;             // the frame must be drawn again
  // Mouse.
  bool left = false, right = false, middle = false;
  double last_x = 0, last_y = 0;
  ViewerResult result;
};

void print_help(Play play) {
  std::cout << "keys: ESC quit, R reset, H help, D step info on/off\n";
  switch (play) {
    case Play::kPolicy: std::cout << "  SPACE pause/resume, N or . one step while paused\n"; break;
    case Play::kLbf:
      std::cout << "  arrows move the selected agent, L load, K load and keep loading, SPACE do nothing, TAB next agent\n";
      break;
    case Play::kRware:
      std::cout << "  UP forward, LEFT/RIGHT turn, P or L pick up/drop a shelf, SPACE no-op, TAB next agent\n";
      break;
    case Play::kParticle: std::cout << "  arrows push the selected predator, SPACE no-op, TAB next agent\n"; break;
    case Play::kNone: std::cout << "  (no keyboard play for this world; give a policy)\n"; break;
  }
  std::cout << "  MuJoCo worlds: left drag orbit, right drag pan, scroll zoom\n" << std::flush;
}

std::string agent_info(const State& s) {
  std::ostringstream o;
  o << "agent " << s.agent + 1;
  if (const auto* lbf = dynamic_cast<const sim::LbfEnv*>(s.env)) {
    const auto& p = lbf->players()[static_cast<std::size_t>(s.agent)];
    o << " (level " << p.level << ", at row " << p.row + 1 << ", col " << p.col + 1 << ")";
  } else if (const auto* rw = dynamic_cast<const sim::RwareEnv*>(s.env)) {
    const auto& a = rw->agents()[static_cast<std::size_t>(s.agent)];
    o << " (at row " << a.y + 1 << ", col " << a.x + 1 << (a.carrying_shelf >= 0 ? ", carrying shelf)" : ")");
  } else if (const auto* sm = dynamic_cast<const sim::SmacliteEnv*>(s.env)) {
    const auto& w = sm->world();
    const auto& u = w.units()[static_cast<std::size_t>(w.agent_ids()[static_cast<std::size_t>(s.agent)])];
    o << " (" << w.type_of(u).name << ", hp " << u.hp << "/" << w.type_of(u).hp << ", at " << u.pos.x << ", "
      << u.pos.y << (u.alive ? ")" : ", dead)");
  }
  return o.str();
}

void display_info(const State& s) {
  std::cout << "step " << s.t << ": selected " << agent_info(s) << "\n  obs:";
  const float* obs = s.env->obs(s.agent);
  for (int i = 0; i < s.env->obs_size(); ++i) std::cout << " " << obs[i];
  std::cout << "\n  reward: " << s.env->rewards()[s.agent] << "  done: " << (s.env->done() ? "yes" : "no") << "\n"
            << std::flush;
}

void handle_key(State& s, int key) {
  switch (key) {
    case GLFW_KEY_ESCAPE: s.quit = true; return;
    case GLFW_KEY_R: s.reset = true; return;
    case GLFW_KEY_H: print_help(s.play); return;
    case GLFW_KEY_D: s.info = !s.info; return;
    case GLFW_KEY_TAB:
      if (s.play != Play::kPolicy) {
        s.agent = (s.agent + 1) % s.env->num_agents();
        if (s.info) std::cout << "now selected: " << agent_info(s) << "\n" << std::flush;
      }
      return;
    default: break;
  }
  if (s.play == Play::kPolicy) {
    if (key == GLFW_KEY_SPACE) s.paused = !s.paused;
    if (key == GLFW_KEY_N || key == GLFW_KEY_PERIOD) s.step_once = true;
    return;
  }
  int a = -1;
  bool keep_loading = false;
  if (s.play == Play::kLbf) {
    using A = sim::LbfEnv::Action;
    if (key == GLFW_KEY_LEFT) a = A::kWest;
    if (key == GLFW_KEY_RIGHT) a = A::kEast;
    if (key == GLFW_KEY_DOWN) a = A::kSouth;
    if (key == GLFW_KEY_UP) a = A::kNorth;
    if (key == GLFW_KEY_L) a = A::kLoad;
    if (key == GLFW_KEY_K) a = A::kLoad, keep_loading = true;
    if (key == GLFW_KEY_SPACE) a = A::kNone;
    auto it = std::find(s.loading.begin(), s.loading.end(), s.agent);
    if (keep_loading && it == s.loading.end()) s.loading.push_back(s.agent);
    if (a >= 0 && !keep_loading && it != s.loading.end()) s.loading.erase(it);
  } else if (s.play == Play::kRware) {
    using A = sim::RwareEnv::Action;
    if (key == GLFW_KEY_LEFT) a = A::kLeft;
    if (key == GLFW_KEY_RIGHT) a = A::kRight;
    if (key == GLFW_KEY_UP) a = A::kForward;
    if (key == GLFW_KEY_P || key == GLFW_KEY_L) a = A::kToggleLoad;
    if (key == GLFW_KEY_SPACE) a = A::kNoop;
  } else if (s.play == Play::kParticle) {
    if (key == GLFW_KEY_RIGHT) a = 1;  // MPE's set: 1 +x, 2 -x, 3 +y, 4 -y
    if (key == GLFW_KEY_LEFT) a = 2;
    if (key == GLFW_KEY_UP) a = 3;
    if (key == GLFW_KEY_DOWN) a = 4;
    if (key == GLFW_KEY_SPACE) a = 0;
  }
  if (a >= 0) s.pending = a;
}

void key_callback(GLFWwindow* w, int key, int /*scancode*/, int action, int /*mods*/) {
  if (action != GLFW_PRESS && action != GLFW_REPEAT) return;
  handle_key(*static_cast<State*>(glfwGetWindowUserPointer(w)), key);
}

void mouse_button_callback(GLFWwindow* w, int button, int action, int /*mods*/) {
  auto& s = *static_cast<State*>(glfwGetWindowUserPointer(w));
  const bool down = action == GLFW_PRESS;
  if (button == GLFW_MOUSE_BUTTON_LEFT) s.left = down;
  if (button == GLFW_MOUSE_BUTTON_RIGHT) s.right = down;
  if (button == GLFW_MOUSE_BUTTON_MIDDLE) s.middle = down;
  glfwGetCursorPos(w, &s.last_x, &s.last_y);
}

void cursor_callback(GLFWwindow* w, double x, double y) {
  auto& s = *static_cast<State*>(glfwGetWindowUserPointer(w));
  const double dx = x - s.last_x, dy = y - s.last_y;
  s.last_x = x;
  s.last_y = y;
  MujocoRenderer* mj = s.renderer ? s.renderer->mujoco() : nullptr;
  if (!mj || !(s.left || s.right || s.middle)) return;
  int width = 1, height = 1;
  glfwGetWindowSize(w, &width, &height);
  const bool shift = glfwGetKey(w, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS || glfwGetKey(w, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
  int action = mjMOUSE_ZOOM;
  if (s.right) action = shift ? mjMOUSE_MOVE_H : mjMOUSE_MOVE_V;
  else if (s.left) action = shift ? mjMOUSE_ROTATE_H : mjMOUSE_ROTATE_V;
  mj->move_camera(action, dx / std::max(height, 1), dy / std::max(height, 1));
  s.dirty = true;
}

void scroll_callback(GLFWwindow* w, double /*xoff*/, double yoff) {
  auto& s = *static_cast<State*>(glfwGetWindowUserPointer(w));
  if (MujocoRenderer* mj = s.renderer ? s.renderer->mujoco() : nullptr) {
    mj->move_camera(mjMOUSE_ZOOM, 0, -0.05 * yoff);
    s.dirty = true;
  }
}

Play play_mode(const sim::Env& env, bool has_policy) {
  if (has_policy) return Play::kPolicy;
  const std::string f = env.family();
  if (f == "lbf") return Play::kLbf;
  // Keyboard play drives the discrete actions; a continuous predator-prey
  // takes MPE's discrete forces as floats, a continuous warehouse needs a policy.
  if (f == "rware" || (f == "mj-rware" && env.action_space().discrete())) return Play::kRware;
  if (f == "mj-predator-prey") return Play::kParticle;
  return Play::kNone;
}

// GLFW's last error message, folded into the exception that reports it.
std::string& glfw_error() {
  static std::string last;
  return last;
}

struct GlfwSession {
  GlfwSession() {
    glfw_error().clear();
    glfwSetErrorCallback([](int, const char* what) { glfw_error() = what ? what : ""; });
    if (!glfwInit())
      throw std::runtime_error("viewer: cannot open a window (" + glfw_error() +
                               "); run under xvfb-run, or record with `seac render`");
  }
  ~GlfwSession() { glfwTerminate(); }
  GlfwSession(const GlfwSession&) = delete;
  GlfwSession& operator=(const GlfwSession&) = delete;
};

}  // namespace

int viewer_key(const std::string& name) {
  static const std::pair<const char*, int> kNames[] = {
      {"up", GLFW_KEY_UP},       {"down", GLFW_KEY_DOWN}, {"left", GLFW_KEY_LEFT}, {"right", GLFW_KEY_RIGHT},
      {"space", GLFW_KEY_SPACE}, {"tab", GLFW_KEY_TAB},   {"esc", GLFW_KEY_ESCAPE}, {".", GLFW_KEY_PERIOD}};
  std::string n;
  for (char c : name) n += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const auto& [k, code] : kNames)
    if (n == k) return code;
  if (n.size() == 1 && n[0] >= 'a' && n[0] <= 'z') return GLFW_KEY_A + (n[0] - 'a');
  throw std::runtime_error("viewer key '" + name + "' unknown (keys: up, down, left, right, space, tab, esc, ., a-z)");
}

void ViewerOptions::validate() const {
  check_frame_size(width, height, "window");
  if (!(step_hz >= 0) || step_hz > 10000) throw std::runtime_error("viewer step_hz " + std::to_string(step_hz) + " out of range [0, 10000]");
  if (max_steps < 0) throw std::runtime_error("viewer max_steps " + std::to_string(max_steps) + " must be >= 0");
  if (frames_limit < 0) throw std::runtime_error("viewer frames_limit " + std::to_string(frames_limit) + " must be >= 0");
}

ViewerResult run_viewer(sim::Env& env, const PolicyFn& policy, const ViewerOptions& options) {
  options.validate();
  if (!options.screenshot.empty()) check_output_path(options.screenshot);
  // Fails before a window opens when the world cannot be drawn at all.
  RenderOptions ro;
  ro.width = options.width;
  ro.height = options.height;
  ro.camera = options.camera;
  auto renderer = std::make_unique<EnvRenderer>(env, ro);

  GlfwSession glfw;
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  GLFWwindow* window = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
  if (!window)
    throw std::runtime_error("viewer: cannot create a " + std::to_string(options.width) + "x" +
                             std::to_string(options.height) + " window (" + glfw_error() + ")");
  struct WindowCloser {
    GLFWwindow* w;
    ~WindowCloser() { glfwDestroyWindow(w); }
  } closer{window};
  OsMesaContext::release_current();
  glfwMakeContextCurrent(window);
  WindowGl gl;
  gl.load_all();
  glfwSwapInterval(options.frames_limit > 0 ? 0 : 1);

  State s;
  s.env = &env;
  s.play = play_mode(env, static_cast<bool>(policy));
  s.renderer = std::move(renderer);
  s.paused = options.start_paused;
  s.info = options.print_info;
  s.actions.resize(env.action_space(), static_cast<std::size_t>(env.num_agents()));
  s.returns.assign(static_cast<std::size_t>(env.num_agents()), 0.0f);
  glfwSetWindowUserPointer(window, &s);
  glfwSetKeyCallback(window, key_callback);
  glfwSetMouseButtonCallback(window, mouse_button_callback);
  glfwSetCursorPosCallback(window, cursor_callback);
  glfwSetScrollCallback(window, scroll_callback);
  if (s.play != Play::kPolicy && options.frames_limit == 0) print_help(s.play);
  // Unbinds the window's context before `s` (and its OSMesa renderer) goes,
  // also when an exception leaves the loop.
  struct ReleaseWindowContext {
    ~ReleaseWindowContext() { glfwMakeContextCurrent(nullptr); }
  } release_window_context;

  env.reset(options.seed);
  if (s.info) display_info(s);
  Image frame;
  int fb_w = 0, fb_h = 0;
  using clock = std::chrono::steady_clock;
  auto last_step = clock::now();

  auto end_episode = [&] {
    std::cout << "episode " << s.result.episodes + 1 << " finished after " << s.t << " steps, returns";
    for (float r : s.returns) std::cout << " " << r;
    std::cout << "\n" << std::flush;
    ++s.result.episodes;
    s.reset = true;
  };
  auto do_step = [&](bool from_keys) {
    if (from_keys) {
      const int dims = env.action_space().dims();
      if (s.actions.is_float()) {  // continuous predator-prey: the key's MPE force
        std::fill(s.actions.floats(), s.actions.floats() + s.actions.size(), 0.0f);
        sim::adapter::particle_controls(s.pending, s.actions.floats() + s.agent * dims);
      } else {
        std::fill(s.actions.ints(), s.actions.ints() + s.actions.size(), 0);
        for (int i : s.loading) s.actions.ints()[static_cast<std::size_t>(i * dims)] = sim::LbfEnv::kLoad;
        s.actions.ints()[static_cast<std::size_t>(s.agent * dims)] = s.pending;
      }
    } else {
      policy(env, s.actions);
    }
    env.step(s.actions);
    s.dirty = true;
    ++s.t;
    ++s.result.steps;
    for (int a = 0; a < env.num_agents(); ++a) s.returns[static_cast<std::size_t>(a)] += env.rewards()[a];
    if (s.info) display_info(s);
    if (env.done() || env.truncated() || (options.max_steps > 0 && s.t >= options.max_steps)) end_episode();
  };

  std::size_t next_key = 0;
  std::string shown_title;
  while (!glfwWindowShouldClose(window) && !s.quit) {
    glfwPollEvents();
    // Scripted keys: one per frame, exactly as if typed.
    if (next_key < options.keys.size() && s.pending < 0) handle_key(s, options.keys[next_key++]);
    if (s.reset) {
      env.reset();
      s.dirty = true;
      s.reset = false;
      s.t = 0;
      s.loading.clear();
      std::fill(s.returns.begin(), s.returns.end(), 0.0f);
      if (s.info) display_info(s);
    }
    if (s.play == Play::kPolicy) {
      const double period = options.step_hz > 0 ? 1.0 / options.step_hz : 0.0;
      const bool due = std::chrono::duration<double>(clock::now() - last_step).count() >= period;
      if ((!s.paused && due) || s.step_once) {
        do_step(false);
        last_step = clock::now();
        s.step_once = false;
      }
    } else if (s.pending >= 0) {
      do_step(true);
      s.pending = -1;
    }

    glfwGetFramebufferSize(window, &fb_w, &fb_h);
    if (fb_w < 1 || fb_h < 1) {  // minimised
      glfwWaitEventsTimeout(0.1);
      continue;
    }
    fb_w = std::min(fb_w, kMaxFrameSide);
    fb_h = std::min(fb_h, kMaxFrameSide);
    if (fb_w != s.renderer->width() || fb_h != s.renderer->height()) {
      RenderOptions r2 = ro;
      r2.width = fb_w;
      r2.height = fb_h;
      mjvCamera keep{};
      const bool had_cam = s.renderer->mujoco() != nullptr;
      if (had_cam) keep = s.renderer->mujoco()->camera();
      s.renderer.reset();  // binds and frees its OSMesa context
      s.renderer = std::make_unique<EnvRenderer>(env, r2);
      if (had_cam) s.renderer->mujoco()->camera() = keep;
      s.dirty = true;
    }
    if (s.dirty || frame.empty()) {
      s.renderer->render(env, frame);  // binds the OSMesa context for MuJoCo worlds
      s.dirty = false;
    }

    OsMesaContext::release_current();
    glfwMakeContextCurrent(window);
    gl.viewport(0, 0, fb_w, fb_h);
    gl.clear_color(1, 1, 1, 1);
    gl.clear(GL_COLOR_BUFFER_BIT);
    gl.pixel_store(GL_UNPACK_ALIGNMENT, 1);
    gl.window_pos(0, fb_h);       // top-left corner ...
    gl.pixel_zoom(1.0f, -1.0f);   // ... drawing rows downwards: the image is top-down
    gl.draw_pixels(frame.width(), frame.height(), GL_RGB, GL_UNSIGNED_BYTE, frame.data());
    ++s.result.frames;
    const bool last = options.frames_limit > 0 && s.result.frames >= options.frames_limit;
    if (last && !options.screenshot.empty()) {
      gl.finish();
      Image shot(fb_w, fb_h);
      std::vector<unsigned char> rows(static_cast<std::size_t>(fb_w) * fb_h * 3);
      gl.pixel_store(GL_PACK_ALIGNMENT, 1);
      gl.read_buffer(GL_BACK);
      gl.read_pixels(0, 0, fb_w, fb_h, GL_RGB, GL_UNSIGNED_BYTE, rows.data());
      const std::size_t row = static_cast<std::size_t>(fb_w) * 3;
      for (int y = 0; y < fb_h; ++y)
        std::copy_n(rows.data() + row * (fb_h - 1 - y), row, shot.data() + row * y);
      write_png(shot, options.screenshot);
    }
    glfwSwapBuffers(window);
    glfwMakeContextCurrent(nullptr);  // the next frame may bind OSMesa on this thread
    std::ostringstream title;
    title << options.title << "  step " << s.t;
    if (s.play == Play::kPolicy) title << (s.paused ? "  [paused]" : "");
    else title << "  selected agent " << s.agent + 1;
    if (title.str() != shown_title) {  // a new title is an X event: only when it changes
      shown_title = title.str();
      glfwSetWindowTitle(window, shown_title.c_str());
    }
    if (last) break;
    // Sleep until the next event, at most a 60th of a second, and no later
    // than the next policy step.
    double wait = 1.0 / 60;
    if (s.play == Play::kPolicy && !s.paused) {
      if (options.step_hz == 0) wait = 0;
      else
        wait = std::min(wait, 1.0 / options.step_hz -
                                  std::chrono::duration<double>(clock::now() - last_step).count());
    }
    if (wait > 0) glfwWaitEventsTimeout(wait);
  }
  if (!options.screenshot.empty() && options.frames_limit == 0)
    write_png(frame, options.screenshot);  // closed by hand: the last off-screen frame
  return s.result;
}

}  // namespace seac::render
