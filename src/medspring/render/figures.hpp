#pragma once
/// @file figures.hpp
/// @brief The paper's figures, rendered offscreen: the balloon's snapshots side by side
/// (figure 2), the surface model, the skeleton with its spokes and the hybrid (figure 6), and
/// frames of a scenario coloured by displacement (figure 7).

#include <vector>

#include "medspring/mesh/tri_mesh.hpp"
#include "medspring/model/spring_model.hpp"
#include "medspring/render/offscreen_renderer.hpp"
#include "medspring/scenario/scenario.hpp"

namespace medspring {

/// @brief How panels are viewed (default: from the front,
/// superior up, the way a surgeon faces the patient).
struct FigureOptions {
  Vec3 view_dir = Vec3(0, 1, 0);
  Vec3 up = Vec3(0, 0, 1);
};

/// @brief Positions (m, 3n) of a model at the given times of a scenario.
struct ScenarioFrames {
  std::vector<double> times;
  std::vector<Eigen::VectorXd> positions;
};

/// @brief Runs `scenario` on `model` and keeps the positions at each of `times` (s, ascending;
/// 0 is the rest shape). @throws InputError for times outside [0, duration]
ScenarioFrames scenario_frames(const SpringModel& model, const Scenario& scenario,
                               const std::vector<double>& times);

/// @brief Figure 6: the surface model, the skeleton and spokes (atoms as dots, inside a faint
/// surface), and the hybrid (both), in three panels of the renderer's size.
RgbImage model_figure(OffscreenRenderer& renderer, const SpringModel& model,
                      const FigureOptions& options = {});

/// @brief One panel of a frames figure: a model at positions x (m, 3n).
struct FramePanel {
  const SpringModel* model = nullptr;
  Eigen::VectorXd x;
};

/// @brief Figure 7: one panel per frame, the surface coloured from tissue (at rest) to blue
/// (the largest displacement from rest over all frames), all panels at one scale.
RgbImage frames_figure(OffscreenRenderer& renderer, const std::vector<FramePanel>& frames,
                       const FigureOptions& options = {});

/// @brief Figure 2: surfaces (mm) side by side at one scale (the balloon at its snapshots).
RgbImage surfaces_figure(OffscreenRenderer& renderer, const std::vector<TriMesh>& surfaces,
                         const FigureOptions& options = {});

/// @brief A model's surface at x (m), coloured from tissue (at rest) to blue at `full_scale`
/// (m) of displacement from rest.
SceneSurface displaced_surface(const SpringModel& model, const Eigen::VectorXd& x,
                               double full_scale);

/// @brief A hybrid's skeleton edges, spokes and atoms at x (m) into `scene` (nothing for a
/// surface-only model).
void add_interior(Scene& scene, const SpringModel& model, const Eigen::VectorXd& x);

/// @brief The camera all of a figure's panels share: framing every point of `sets` (mm).
Camera figure_camera(const std::vector<std::vector<Vec3>>& sets, const FigureOptions& options,
                     int width, int height);

}  // namespace medspring
