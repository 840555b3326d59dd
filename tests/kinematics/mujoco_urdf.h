#pragma once

// Loading a URDF into MuJoCo for the kinematics cross-check test and the kinematics benchmark (header-only, no
// GoogleTest, so the benchmark can use it too).
//
// MuJoCo's URDF importer reads mesh files it cannot find here (so101_new_calib's meshes are not in the
// repository), so the URDF is loaded from a temporary copy without its <visual> and <collision> elements: they
// carry no kinematics. With `keep_static_bodies`, the copy also asks MuJoCo not to merge bodies attached by fixed
// joints (<compiler fusestatic="false"/>), so every link -- base_link and gripper_frame_link included -- exists as
// a body; by default MuJoCo merges them into their parent.

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>

#include <mujoco/mujoco.h>

namespace tb::testing {

struct MjModelDeleter {
  void operator()(mjModel* model) const { mj_deleteModel(model); }
};
struct MjDataDeleter {
  void operator()(mjData* data) const { mj_deleteData(data); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

/// MuJoCo warnings seen since InstallMujocoHandlers (tests fail on any).
inline std::atomic<int>& MujocoWarningCount() {
  static std::atomic<int> count{0};
  return count;
}

/// Replaces MuJoCo's default handlers: its error handler waits on stdin ("Press Enter to exit"), which hangs CI.
/// Errors abort with the message (never unwind through MuJoCo's C frames); warnings go to stderr and are counted.
inline void InstallMujocoHandlers() {
  mju_user_error = [](const char* message) {
    std::fprintf(stderr, "MuJoCo error: %s\n", message);
    std::abort();
  };
  mju_user_warning = [](const char* message) {
    std::fprintf(stderr, "MuJoCo warning: %s\n", message);
    MujocoWarningCount().fetch_add(1);
  };
}

/// `urdf` without <visual> and <collision> elements; with `keep_static_bodies`, also with fusestatic off.
inline std::string UrdfForMujoco(const std::string& urdf, bool keep_static_bodies) {
  std::string out = std::regex_replace(urdf, std::regex(R"(<visual[\s>][\s\S]*?</visual>)"), "");
  out = std::regex_replace(out, std::regex(R"(<collision[\s>][\s\S]*?</collision>)"), "");
  if (keep_static_bodies) {
    out = std::regex_replace(out, std::regex(R"((<robot[^>]*>))"),
                             "$1\n  <mujoco><compiler fusestatic=\"false\"/></mujoco>",
                             std::regex_constants::format_first_only);
  }
  return out;
}

/// Loads the URDF at `path` into MuJoCo through a temporary copy (see the top of this file) written to
/// `temp_path`. @throws std::runtime_error with MuJoCo's message if it does not load.
inline MjModelPtr LoadUrdfIntoMujoco(const std::string& path, bool keep_static_bodies, const std::string& temp_path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  {
    std::ofstream out(temp_path);
    out << UrdfForMujoco(text.str(), keep_static_bodies);
    if (!out) throw std::runtime_error("cannot write " + temp_path);
  }
  char error[1024] = "";
  MjModelPtr model(mj_loadXML(temp_path.c_str(), nullptr, error, sizeof(error)));
  if (!model) throw std::runtime_error("mj_loadXML(" + temp_path + ", from " + path + "): " + error);
  return model;
}

}  // namespace tb::testing
