#pragma once
/// @file viewer.hpp
/// @brief The interactive viewer: models side by side (the hybrid beside the surface alone),
/// the same tool acting on all of them, live parameters, and a script for unattended runs.
///
/// GLFW window, OpenGL 3.3 core, Dear ImGui. Mouse: left-drag orbits, right-drag pans, the
/// wheel zooms; with a tool chosen, Ctrl + left button picks a surface point and acts there
/// (grasp: hold and drag to pull, let go to release; push: a force into the surface while held;
/// probe: a sphere pressed in, deeper as you drag). Keys: space pauses, N steps once, R
/// resets, W toggles wireframe, I the interior, S saves a screenshot, Esc quits. With the CT,
/// its three orthogonal slices (movable) show with the surface's outline in each.

#include <memory>
#include <string>
#include <vector>

#include "medspring/image/volume.hpp"
#include "medspring/model/spring_model.hpp"
#include "medspring/solve/solver.hpp"

namespace medspring {

struct ViewerOptions {
  std::vector<SpringModel> models;
  std::vector<std::string> names;  ///< one per model, shown above its view
  SolverKind solver = SolverKind::Projective;
  int iterations = 2;  ///< the haptic-rate default; more in the panel
  double dt = 1e-3;
  double rate_hz = 1000;  ///< the simulation thread's fixed rate
  int width = 1280, height = 720;
  std::string script;                   ///< a file of commands run in order (see viewer.cpp)
  std::string screenshot;               ///< saved after the first frames, then the viewer quits
  std::shared_ptr<const ImageF> image;  ///< the CT, for its three orthogonal slices (optional)
};

/// @brief What a session measured (printed at exit).
struct ViewerReport {
  double sim_rate_hz = 0;  ///< mean simulation rate while running
  double frames_per_second = 0;
  double step_us = 0;
  long frames = 0, steps = 0;
};

/// @brief Opens the window and runs until closed (or the script says quit).
/// @throws InputError when no display can be opened (with a hint to use `medspring render`),
/// or for a bad script
ViewerReport run_viewer(const ViewerOptions& options);

}  // namespace medspring
