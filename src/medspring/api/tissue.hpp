#pragma once
/// @file tissue.hpp
/// @brief The common job in one class, for programs that embed medspring: a soft-tissue model
/// stepped at a fixed rate with tools on it (forceps, a push, a probe), read back as surface
/// positions and reaction forces.
///
/// Units are those of a host program: positions and lengths in millimetres in the patient's
/// LPS space (the image's), forces in newtons, times in seconds. (The library's own types are
/// SI inside; Tissue converts at its boundary.) Bad input throws InputError naming the
/// argument; a step that cannot be saved throws SimulationError, after which step() refuses
/// until reset().

#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "medspring/hybrid/hybrid_model.hpp"
#include "medspring/image/volume.hpp"
#include "medspring/interact/simulation.hpp"
#include "medspring/medial/medial_rep.hpp"

namespace medspring {

/// @brief The solver settings by name: "realtime" (the projective solver at a haptic rate:
/// 1 ms steps, up to 10 iterations, stopping at 5e-6 of a step's motion, the scenario presets'
/// setting), "accurate" (the projective solver's direct global step, 20 iterations, no early
/// stop) or "implicit" (implicit Euler, Newton with conjugate gradients).
/// @throws InputError for another name
SimulationOptions simulation_preset(const std::string& name);

/// @brief Settings of model_from_image().
struct ImageModelOptions {
  int vertices = 458;         ///< surface points (the paper's kidney: 458)
  bool surface_only = false;  ///< the surface model alone, without atoms and ties
  MedialOptions medial;       ///< atoms, spokes
  HybridOptions hybrid;       ///< stiffness, ties, mass
};

/// @brief A model of the organ at `seed_lps_mm` in `image` (CT intensities): the balloon's
/// surface, its medial atoms and the hybrid model (or the surface alone). Untuned.
/// @throws InputError for a seed outside the image or in air, or an organ the balloon cannot fit
SpringModel model_from_image(const ImageF& image, const Vec3& seed_lps_mm,
                             const ImageModelOptions& options = {});

/// @brief The hybrid model of a closed surface mesh (any format medspring reads, LPS mm) and
/// a medial.json; with `medial_path` empty, the surface model alone.
/// @throws InputError naming the file that is missing, malformed or not a closed surface
SpringModel model_from_files(const std::string& surface_path, const std::string& medial_path,
                             const HybridOptions& options = {});

/// @brief A model stepped with tools on it. Tools are named by the ids their makers return.
class Tissue {
 public:
  /// @param model a SpringModel (read_model(), model_from_image(), build_hybrid_model())
  /// @throws InputError for an invalid model or settings
  explicit Tissue(SpringModel model,
                  const SimulationOptions& options = simulation_preset("realtime"));
  /// @brief A model file (`medspring build` or `pipeline` wrote it) with the named solver preset.
  static Tissue load(const std::string& model_path, const std::string& preset = "realtime");

  /// @brief Points (the surface's first, then the atoms), and the surface's share of them.
  int points() const { return m_model->num_points(); }
  int surface_points() const { return m_model->surface_points; }
  /// @brief The surface's triangles (point ids, outward).
  const std::vector<Face>& triangles() const { return m_model->surface_faces; }
  /// @brief Every point's position now (LPS mm), points() rows.
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> positions_mm() const;
  /// @brief The same into `out`, 3 x points() numbers (x, y, z per point).
  /// @throws InputError when `count` is not 3 x points()
  void positions_mm(double* out, size_t count) const;
  void positions_mm(float* out, size_t count) const;

  /// @brief Forceps closing on the surface where it is nearest `at_mm`: its points within
  /// `radius_mm` of that point are held, and follow the jaws as move_tool() carries them.
  /// @return the tool's id
  int grasp(const Vec3& at_mm, double radius_mm);
  /// @brief A force `force_n` (N) spread over the surface points within `radius_mm` of the
  /// point nearest `at_mm`, by mass.
  int push(const Vec3& at_mm, double radius_mm, const Vec3& force_n);
  /// @brief A rigid sphere of `radius_mm` centred at `center_mm`; the surface never ends a
  /// step inside it.
  int probe(const Vec3& center_mm, double radius_mm);
  /// @brief Carries a grasp's jaws (the grasped points' centroid when they closed) or a
  /// probe's centre to `position_mm`.
  void move_tool(int tool, const Vec3& position_mm);
  /// @brief A push's new force (N).
  void set_force(int tool, const Vec3& force_n);
  /// @brief Removes a tool (the forceps let go, the probe lifts).
  void remove_tool(int tool);
  /// @brief The force of the tissue on the tool in the last step (N): what a device renders.
  Vec3 tool_force_n(int tool) const;
  /// @brief The ids of the tools on the tissue.
  std::vector<int> tools() const;

  /// @brief Advances `steps` fixed steps of options().dt seconds.
  /// @throws SimulationError when a step cannot be saved, and on every later call until reset()
  void step(int steps = 1);
  /// @brief Simulated time (s).
  double time_s() const { return m_sim->state().time; }
  /// @brief Back to rest at time 0, every tool removed (also after a failed step).
  void reset();

  const SpringModel& model() const { return *m_model; }
  const SimulationOptions& options() const { return m_sim->options(); }
  /// @brief The simulation itself, for what this class does not offer (SI units).
  Simulation& simulation() { return *m_sim; }

 private:
  struct Tool {
    std::shared_ptr<Interaction> interaction;
    Vec3 grasped_centroid = Vec3::Zero();  // m, a grasp's points when its jaws closed
  };
  Tool& tool(int id, const char* what);
  const Tool& tool(int id, const char* what) const;
  int add(Tool tool);
  std::vector<int> surface_patch(const Vec3& at_mm, double radius_mm, const char* what) const;

  std::unique_ptr<SpringModel> m_model;
  std::unique_ptr<Simulation> m_sim;
  std::map<int, Tool> m_tools;
  int m_next_id = 1;
  std::string m_failure;  // why the last step failed (step() refuses until reset())
};

}  // namespace medspring
