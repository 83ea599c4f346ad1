#pragma once
/// @file jobs.hpp
/// @brief Each stage as a job that reads files and writes files: what the CLI's subcommands
/// and the Python module's functions run. A job's errors name its inputs as the CLI's flags
/// do (`--seed-ras`, `--out`), so every caller reports the same messages.

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "medspring/hybrid/hybrid_model.hpp"
#include "medspring/image/phantom.hpp"
#include "medspring/medial/medial_rep.hpp"
#include "medspring/pipeline/job_support.hpp"
#include "medspring/scenario/scenario.hpp"
#include "medspring/segment/segment_volume.hpp"
#include "medspring/tune/tune.hpp"
#include "medspring/validate/validate.hpp"

namespace medspring {

/// @brief Everything `medspring phantom` is asked to do.
struct PhantomJob {
  std::string out;
  std::string organ = "kidney";  ///< kidney, or heart (a thick wall around a ridged cavity)
  std::uint32_t seed = 1;        ///< the noise's seed
  double noise_hu = 12;          ///< the noise's standard deviation (HU)
  double voxel_mm = 0;    ///< isotropic voxels over the same field of view (0: the phantom's own)
  bool contrast = false;  ///< heart: contrast-enhanced blood (350 HU)
  bool dicom = false;     ///< also the CT as a DICOM series in ct_dicom/
};

/// @brief Writes a phantom into folder `job.out`: ct.nii.gz (HU), mask.nii.gz (its exact mask)
/// and phantom.json (the grid, a seed inside the organ in RAS mm, the kidney's centre in LPS
/// and RAS mm); the heart also cavity_mask.nii.gz and labels.nii.gz. Returns phantom.json's
/// content.
/// @throws InputError for settings out of range
nlohmann::json run_phantom(const PhantomJob& job);

/// @brief Everything `medspring segment` is asked to do.
struct SegmentJob {
  std::string image;      ///< CT/MR volume (with a seed)
  std::string label_map;  ///< or a label map (with a label id)
  int label = -1;
  std::string mask;            ///< or a binary mask of the organ (any non-zero voxel)
  SeedText seed;               ///< with `image`: the seed in one of three frames
  std::string out;             ///< output folder
  std::string format = "ply";  ///< surface format: ply, obj, stl, vtp
  bool ascii = false;          ///< ascii PLY/STL
  int vertices = 0;            ///< target vertex count (0: use edge_mm)
  double edge_mm = 0;          ///< target edge length (0: the mean voxel size)
  std::string reference;       ///< reference mask or label map to score against
  int reference_label = -1;    ///< label id in the reference (-1: any non-zero voxel)
  std::string snapshots;       ///< iterations to save, "0,50,100,150"
  int max_iterations = 800;
  double smoothing_mm = 0;
  SegmentOptions tuning;  ///< advanced: forces and model settings (defaults are the library's)
  bool progress = true;   ///< progress lines on standard error
};

/// @brief Runs a segment job and writes its outputs; returns the summary written to segment.json.
/// @throws InputError for bad input; nothing is left in the output folder then
nlohmann::json run_segment(const SegmentJob& job);

/// @brief Everything `medspring medial` is asked to do.
/// A mask alone: spokes reach a balloon fitted to it. A surface alone: it is voxelised
/// (surface_voxel_mm()) for the skeleton. Both: the skeleton of what the surface encloses on
/// the mask's grid, spokes to the surface.
struct MedialJob {
  std::string mask;     ///< organ mask or label map (with `label`)
  std::string surface;  ///< closed surface mesh (LPS mm unless its header says RAS)
  std::string out;
  int label = -1;
  bool repair = false;  ///< repair an open or non-manifold surface (repair_surface()) first
  MedialOptions medial;
};

/// @brief Runs a medial job (medial.json, skeleton.vtp, spokes.vtp); returns its metrics.
/// @throws InputError for bad input; nothing is written then
nlohmann::json run_medial(const MedialJob& job);

/// @brief The medial representation and its metrics (as medial.json holds them).
struct MedialResult {
  MedialRep rep;
  nlohmann::json metrics;
};

/// @brief Atoms and spokes of the organ a closed surface encloses (LPS mm): the surface is
/// voxelised at surface_voxel_mm() for the skeleton, and the spokes are cast to it. What
/// `medial --surface` alone and `build` without `--medial` run; `name` appears in messages.
/// @throws InputError for bad settings or a surface whose skeleton holds no atoms
MedialResult medial_from_surface(const TriMesh& surface, const MedialOptions& options,
                                 const std::string& name);

/// @brief Everything `medspring build` is asked to do.
struct BuildJob {
  std::string surface, medial, out;  ///< without `medial`, it is made from the surface
  bool repair = false;               ///< repair an open or non-manifold surface first
  bool surface_only = false;
  HybridOptions hybrid;  ///< the hybrid's settings; `surface_only` builds from their surface part
  /// The surface-only model's bulk modulus (Pa; 0: none, the paper's baseline). A volume term on
  /// the surface alone is what a Bullet user gets from its soft bodies' pressure.
  double surface_volume_modulus = 0;
};

/// @brief What a build made: the model (as written) and the builder's report.
struct BuildResult {
  SpringModel model;
  nlohmann::json report;
  nlohmann::json
      provenance;  ///< as written: the surface, the segmentation that made it, the medial file
};

/// @brief Builds and writes a model file.
BuildResult run_build(const BuildJob& job);

/// @brief Everything `medspring validate` is asked to do.
struct ValidateJob {
  std::string model;         ///< the hybrid model.json
  std::string surface_only;  ///< the surface-only model.json (empty: the hybrid's surface)
  std::string out;
  std::string material = "neo-hookean";       ///< or corotational
  std::string fractions = "0.25,0.5,0.75,1";  ///< of each scenario's load, ascending
  std::vector<std::string> scenarios;         ///< empty: the options' (the three presets)
  ValidateOptions options;
};

/// @brief Compares the models with the FEM; writes validation.json, validation.csv,
/// force_displacement_<scenario>.png, fem_<scenario>.vtk and surface_<scenario>.vtp into
/// `job.out` (all or none); returns validation.json's content.
/// @throws InputError for an unusable model, scenario, material or fraction list
nlohmann::json run_validate(const ValidateJob& job);

/// @brief Everything `medspring tune` is asked to do.
struct TuneJob {
  std::string model, out;
  std::string force = "0,1,0";    ///< N, LPS x,y,z, on the loaded point's neighbourhood
  std::string pole = "anterior";  ///< load the extreme surface point this way (unless `point`)
  std::string method = "both";    ///< paper, calibrate or both
  /// What a scale multiplies: "stiffness" (k and c; the organ keeps its mass) or "paper" (c, m
  /// and k together)
  std::string scaling = "stiffness";
  /// "S" or "S,SI": apply these surface and interior scales instead of searching (empty: search)
  std::string scales;
  int point = -1, iterations = 12;
  TuneTarget target;  ///< radius and thresholds (its point and force are set from the above)
};

/// @brief Runs the paper's scheme and/or the calibrator (or takes the given scales); writes
/// tune.csv, tune.png, tune.json and tuned_model.json (the chosen scales applied) to `out`;
/// returns tune.json's content.
nlohmann::json run_tune(const TuneJob& job);

/// @brief Everything `medspring render` is asked to do.
struct RenderJob {
  std::string model, scenario, times, balloon, out;
  std::string view = "anterior";
  int width = 400, height = 480;  ///< per panel
};

/// @brief Renders the figure a job asks for and writes it atomically as PNG.
/// @throws InputError for bad input or when no OpenGL (EGL) context can be made
void run_render(const RenderJob& job);

/// @brief Rest, the first action at its fullest, and the end of a scenario (s).
std::vector<double> default_frame_times(const Scenario& s);

/// @brief The pipeline's figures into dir/figures: balloon.png (its snapshots and the final
/// surface, the paper's figure 2), model.png (figure 6), scenarios.png (figure 7: rest, global
/// force, grasp and release on the hybrid) and global-force.png (hybrid beside surface-only).
/// Returns the files made. @throws InputError when no OpenGL (EGL) context can be made
nlohmann::json write_pipeline_figures(const std::filesystem::path& dir, const SpringModel& hybrid,
                                      const SpringModel& surface,
                                      const std::map<std::string, Scenario>& scenarios);

/// @brief Everything `medspring pipeline` is asked to do (`demo` runs it on the phantom).
struct PipelineJob {
  SegmentJob segment;  ///< image and seed, label map and label, or mask; reference; its out and
                       ///< vertices are set by the pipeline
  int vertices = 458;  ///< surface resolution (the paper's kidney: 458 points)
  /// Atoms each surface point is tied to (none: the model's own, 2, or 0 with `paper`).
  std::optional<int> ties_per_point;
  /// The paper's own models (HybridOptions::paper(), and its surface's dampers for the surface
  /// alone), tuned by the paper's scaling (c, m and k together).
  bool paper = false;
  std::string out;
  std::vector<std::string> scenarios = {"global-force", "release", "grasp", "probe"};
  int frame_every = 0;   ///< steps between frames (0: about 30 per simulated second; -1: none)
  bool figures = true;   ///< draw the figures (where OpenGL is at hand)
  bool progress = true;  ///< progress lines on standard error
  // Tuning target: the hybrid settles `tune_mm` (+-5%) deep under `tune_force_n` pressed into
  // the anterior pole over a 10 mm radius (a few surface points at the paper's resolution).
  // Default: what linear elasticity gives for a flat punch of radius a = 10 mm on tissue of
  // E = 10 kPa, nu = 0.45 (within the range reported for kidney):
  // F = 2 a E d / (1 - nu^2) = 1.25 N at d = 5 mm.
  bool tune = true;
  double tune_force_n = 1.25;
  double tune_mm = 5.0;
};

/// @brief Segments, builds the medial representation, the hybrid and the surface-only models,
/// tunes the hybrid (the surface-only model takes the same surface parameters), runs each
/// scenario on both (the same resolved scenario), and writes pipeline.json and
/// report.md; returns pipeline.json's content.
nlohmann::json run_pipeline(const PipelineJob& job);

/// @brief The report's section on the models and the scenarios, from pipeline.json's content.
std::string pipeline_markdown(const nlohmann::json& summary);

}  // namespace medspring
