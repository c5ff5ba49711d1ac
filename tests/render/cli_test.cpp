// The `seac render` / `seac view` / `seac bench render` commands, run as a
// user runs them (the viewer under xvfb-run, so no display is needed).
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "render/grid.h"
#include "render/image.h"
#include "render/video.h"

namespace fs = std::filesystem;

namespace {

struct Run {
  int status = -1;
  std::string out;  // stdout and stderr together
};

Run run_wrapped(const std::string& wrapper, const std::string& args) {
  REQUIRE(fs::exists(SEAC_BINARY));  // build the `seac` target first
  const std::string cmd = wrapper + std::string(SEAC_BINARY) + " " + args + " 2>&1";
  Run r;
  FILE* p = ::popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

Run run(const std::string& args) { return run_wrapped("", args); }

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("seac_cli_" + tag + "_" + std::to_string(::getpid()));
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  int files() const {
    int n = 0;
    for (const auto& e : fs::recursive_directory_iterator(path)) n += e.is_regular_file();
    return n;
  }
};

}  // namespace

TEST_CASE("seac render writes an MP4 of the requested size with a frame per step", "[render][cli]") {
  TempDir dir("render");
  const std::string mp4 = (dir.path / "tiny.mp4").string();
  const Run r = run("render --env rware-tiny-2ag-v2 --episodes 2 --max-steps 10 --seed 3 --width 320 --height 240 "
                    "--fps 15 --out " + mp4);
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("22 frames 320x240"));
  const auto info = seac::render::probe_video(mp4);
  CHECK(info.frames == 22);  // 2 episodes x (reset + 10 steps)
  CHECK(info.width == 320);
  CHECK(info.height == 240);
  CHECK(info.fps == Approx(15));
}

TEST_CASE("seac render --native-size uses upstream's window size", "[render][cli]") {
  TempDir dir("native");
  const std::string mp4 = (dir.path / "native.mp4").string();
  const Run r = run("render --env rware-tiny-2ag-v2 --native-size --max-steps 2 --out " + mp4);
  INFO(r.out);
  REQUIRE(r.status == 0);
  // 1 + 10 x 31 by 2 + 11 x 31, rounded up to even sizes.
  const auto info = seac::render::probe_video(mp4);
  CHECK(info.width == 312);
  CHECK(info.height == 344);
  const Run bad = run("render --env mj-predator-prey-v1 --env-arg prey=random --native-size --out " + mp4);
  CHECK(bad.status != 0);
  CHECK_THAT(bad.out, Catch::Contains("no upstream window size"));
}

TEST_CASE("seac render refuses bad requests with one line and leaves no file", "[render][cli]") {
  TempDir dir("bad");
  const std::string mp4 = (dir.path / "x.mp4").string();
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {"--env rware-tiny-2ag-v2 --out " + (dir.path / "missing" / "x.mp4").string(), "does not exist"},
      {"--env rware-tiny-2ag-v2 --width 0 --out " + mp4, "width 0"},
      {"--env rware-tiny-2ag-v2 --camera side --out " + mp4, "camera 'side'"},
      {"--env rware-tiny-2ag-v2 --out " + (dir.path / "x.avi").string(), "must end in .mp4"},
      {"--env no-such-env-v0 --out " + mp4, "unknown environment id"},
      {"--env rware-tiny-2ag-v2", "--out"},
  };
  // (Sizes, cameras and rates are covered in depth by the library tests.)
  for (const auto& c : cases) {
    const Run r = run("render " + c.args);
    INFO(c.args << "\n" << r.out);
    CHECK(r.status != 0);
    CHECK_THAT(r.out, Catch::Contains(c.message));
    CHECK(r.out.find('\n') == r.out.size() - 1);  // one line
  }
  CHECK(dir.files() == 0);
}

TEST_CASE("seac bench render prints its figures", "[render][cli]") {
  const Run r = run("bench render --env Foraging-8x8-2p-2f-v3 --frames 20 --width 160 --height 120 --json");
  INFO(r.out);
  REQUIRE(r.status == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j.at("frames") == 20);
  CHECK(j.at("frames_per_second").get<double>() > 0);
  CHECK(j.at("video_bytes").get<double>() > 0);
}

namespace {

// `seac view ARGS` in a virtual X server.
Run run_view(const std::string& args) {
  REQUIRE(std::system("command -v xvfb-run > /dev/null") == 0);
  // A display number of this process's own: `xvfb-run -a` alone races when
  // ctest runs several viewer tests at once.
  const std::string server = std::to_string(100 + ::getpid() % 800);
  return run_wrapped("xvfb-run -a -n " + server + " -s '-screen 0 800x600x24' ", "view " + args);
}

}  // namespace

TEST_CASE("seac view runs under xvfb-run and shows the frames of seac render", "[render][cli][viewer]") {
  TempDir dir("view");
  const std::string shot = (dir.path / "shot.png").string();
  const Run r = run_view("--env rware-tiny-2ag-v2 --random --step-hz 0 --frames-limit 6 --width 320 --height 240 "
                         "--screenshot " + shot);
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("6 frames shown, 6 steps"));
  // The screenshot is read back from the window: the warehouse is in it.
  const auto img = seac::render::read_png(shot);
  REQUIRE(img.width() == 320);
  REQUIRE(img.height() == 240);
  int shelf = 0, agent = 0, goal = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const auto c = img.at(x, y);
      shelf += c == seac::render::colour::kShelf || c == seac::render::colour::kShelfRequested;
      agent += c == seac::render::colour::kAgent || c == seac::render::colour::kAgentLoaded;
      goal += c == seac::render::colour::kGoal;
    }
  CHECK(shelf > 1000);
  CHECK(agent > 50);
  CHECK(goal > 100);
}

TEST_CASE("seac render acts with a trained checkpoint", "[render][cli]") {
  TempDir dir("ckpt");
  const std::string run_dir = (dir.path / "run").string();
  const Run t = run("train --env Foraging-8x8-2p-1f-v3 --steps 2000 --quiet --out " + run_dir);
  INFO(t.out);
  REQUIRE(t.status == 0);
  const std::string mp4 = (dir.path / "policy.mp4").string();
  const Run r = run("render --checkpoint " + run_dir + " --episodes 2 --width 160 --height 160 --out " + mp4);
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("policy " + run_dir));
  // The run's time limit (25 for Foraging) caps each episode: at most 2 x 26 frames.
  const auto pos = r.out.find(" frames 160x160");
  REQUIRE(pos != std::string::npos);
  const int frames = std::stoi(r.out.substr(r.out.rfind(' ', pos - 1) + 1));
  CHECK(frames >= 4);
  CHECK(frames <= 52);
  CHECK(seac::render::probe_video(mp4).frames == frames);
  // A checkpoint that does not fit the environment is refused.
  const Run bad = run("render --checkpoint " + run_dir + " --env rware-tiny-2ag-v2 --out " + mp4 + "2.mp4");
  CHECK(bad.status != 0);
  CHECK_THAT(bad.out, Catch::Contains("does not fit"));
}

TEST_CASE("seac view: keyboard play steps the selected agent as upstream's human_play", "[render][cli][viewer]") {
  // right, down, k (load and keep loading), left, space step the game; tab
  // selects the next agent and h prints help without stepping.
  const Run r = run_view("--env Foraging-8x8-2p-2f-v3 --seed 4 --keys right,down,k,tab,h,left,space "
                         "--frames-limit 12 --info --width 160 --height 160");
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("12 frames shown, 5 steps"));
  CHECK_THAT(r.out, Catch::Contains("now selected: agent 2"));
  CHECK_THAT(r.out, Catch::Contains("K load and keep loading"));
  const Run bad = run_view("--env Foraging-8x8-2p-2f-v3 --keys warp --frames-limit 1");
  CHECK(bad.status != 0);
  CHECK_THAT(bad.out, Catch::Contains("key 'warp' unknown"));
}

TEST_CASE("seac view shows a MuJoCo world through OSMesa in a GLFW window", "[render][cli][viewer]") {
  TempDir dir("view_mj");
  const std::string shot = (dir.path / "mj.png").string();
  const Run r = run_view("--env mj-predator-prey-v1 --env-arg prey=random --random --step-hz 0 --frames-limit 4 --camera top --width 200 "
                         "--height 160 --screenshot " + shot);
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("4 frames shown, 4 steps"));
  const auto img = seac::render::read_png(shot);
  REQUIRE(img.width() == 200);
  // The top camera looks at the floor: most of the picture is lit, not black.
  int lit = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const auto c = img.at(x, y);
      lit += c.r + c.g + c.b > 150;
    }
  CHECK(lit > img.width() * img.height() / 2);
}

TEST_CASE("seac view without a display says so in one line", "[render][cli][viewer]") {
  const Run r = run_wrapped("env -u DISPLAY -u WAYLAND_DISPLAY ", "view --env rware-tiny-2ag-v2");
  INFO(r.out);
  CHECK(r.status == 1);
  CHECK_THAT(r.out, Catch::Contains("cannot open a window") && Catch::Contains("xvfb-run"));
  CHECK(r.out.find('\n') == r.out.size() - 1);
}

TEST_CASE("seac view plays a continuous policy, and the keyboard drives continuous predator-prey",
          "[render][cli][viewer][continuous]") {
  TempDir dir("view_cont");
  const std::string run_dir = (dir.path / "run").string();
  const Run t = run("train --preset mj-pp-continuous --env-arg prey=random --steps 400 --set eval_episodes=0 --quiet "
                    "--out " + run_dir);
  INFO(t.out);
  REQUIRE(t.status == 0);
  const Run r = run_view("--checkpoint " + run_dir + " --step-hz 0 --frames-limit 5 --width 160 --height 120");
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("5 frames shown, 5 steps"));
  // Keyboard play: the arrow keys' MPE forces, as Box actions.
  const Run k = run_view("--env mj-predator-prey-v1 --env-arg prey=random --env-arg control=continuous "
                         "--keys right,up,tab,left "
                         "--frames-limit 6 --width 160 --height 120");
  INFO(k.out);
  REQUIRE(k.status == 0);
  CHECK_THAT(k.out, Catch::Contains("3 steps"));
}
