#include <cstdio>
#include <filesystem>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/image/phantom.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/viewer/viewer.hpp"

namespace fs = std::filesystem;

namespace medspring::cli {

namespace {

struct ViewArgs {
  std::string model, compare, script, screenshot, image, out;
  SeedText seed;
  bool demo = false;
  int iterations = 2, width = 1280, height = 720;
  double rate_hz = 1000;
};

// Segments `image` at the seed, builds the medial representation and both models into `dir`.
void build_from_image(const std::string& image, const SeedText& seed, const fs::path& dir,
                      ViewArgs& a) {
  SegmentJob seg;
  seg.image = image;
  seg.seed = seed;
  seg.vertices = 458;
  seg.out = (dir / "segment").string();
  seg.progress = show_progress();
  run_segment(seg);
  MedialJob med;
  med.mask = (dir / "segment" / "mask.nii.gz").string();
  med.surface = (dir / "segment" / "surface.ply").string();
  med.out = (dir / "medial").string();
  run_medial(med);
  BuildJob build;
  build.surface = med.surface;
  build.medial = (dir / "medial" / "medial.json").string();
  build.out = (dir / "hybrid.json").string();
  run_build(build);
  build.surface_only = true;
  build.out = (dir / "surface_only.json").string();
  run_build(build);
  a.model = (dir / "hybrid.json").string();
  a.compare = (dir / "surface_only.json").string();
}

// --demo or --image without a model: the models built first, into --out or a folder under /tmp.
void build_models_first(ViewArgs& args) {
  const fs::path dir =
      args.out.empty() ? fs::temp_directory_path() / "medspring-view" : fs::path(args.out);
  fs::create_directories(dir);
  if (args.demo) {
    PhantomJob job;
    job.out = (dir / "phantom").string();
    const nlohmann::json p = run_phantom(job);
    args.seed.lps = std::to_string(p["kidney_center_lps_mm"][0].get<double>()) + "," +
                    std::to_string(p["kidney_center_lps_mm"][1].get<double>()) + "," +
                    std::to_string(p["kidney_center_lps_mm"][2].get<double>());
    args.image = (dir / "phantom" / "ct.nii.gz").string();
  }
  logger().info("view: building the models in {}", dir.string());
  build_from_image(args.image, args.seed, dir, args);
}

// The model, and beside it the one to compare (--compare, or a surface_only.json beside it).
void load_models(const ViewArgs& args, ViewerOptions& o, nlohmann::json& provenance) {
  o.models.push_back(read_model(args.model, &provenance));
  o.names.push_back(fs::path(args.model).stem().string());
  std::string compare = args.compare;
  const fs::path beside = fs::path(args.model).parent_path() / "surface_only.json";
  std::error_code ec;
  if (compare.empty() && fs::path(args.model).filename() != "surface_only.json" &&
      fs::exists(beside, ec))
    compare = beside.string();
  if (compare.empty()) return;
  o.models.push_back(read_model(compare));
  o.names.push_back(fs::path(compare).stem().string());
  if (o.models[1].surface_points != o.models[0].surface_points)
    throw InputError("--compare " + compare,
                     "has another surface (" + std::to_string(o.models[1].surface_points) +
                         " points, not " + std::to_string(o.models[0].surface_points) +
                         "); expected the same surface, so one tool acts on both");
}

// The CT for the slices: the one given, else the one the model was segmented from (when it is
// here).
std::string slices_image(const ViewArgs& args, const nlohmann::json& provenance) {
  if (!args.image.empty()) return args.image;
  const nlohmann::json image =
      provenance.value("/segment/input/image"_json_pointer, nlohmann::json());
  if (!image.is_string()) return "";
  std::error_code ec;
  if (fs::exists(image.get<std::string>(), ec)) return image.get<std::string>();
  logger().info("view: the CT {} the model came from is not here; no slices",
                image.get<std::string>());
  return "";
}

void run_view(ViewArgs args) {
  if (args.demo || (!args.image.empty() && args.model.empty())) build_models_first(args);
  if (args.model.empty())
    throw InputError("view", "expected a model.json, --demo, or --image with a seed");
  if (!(args.rate_hz >= 10 && args.rate_hz <= 100000))
    throw InputError("--rate-hz", "expected 10 to 100000");
  if (args.iterations < 1) throw InputError("--iterations", "expected at least 1");
  ViewerOptions o;
  nlohmann::json provenance;
  load_models(args, o, provenance);
  if (const std::string ct = slices_image(args, provenance); !ct.empty())
    o.image = std::make_shared<const ImageF>(read_volume(ct));
  o.iterations = args.iterations;
  o.rate_hz = args.rate_hz;
  o.width = args.width;
  o.height = args.height;
  o.script = args.script;
  o.screenshot = args.screenshot;
  const ViewerReport r = run_viewer(o);
  std::printf(
      "{\"sim_rate_hz\": %.1f, \"frames_per_second\": %.1f, \"step_us\": %.1f, \"frames\": %ld, "
      "\"steps\": %ld}\n",
      r.sim_rate_hz, r.frames_per_second, r.step_us, r.frames, r.steps);
}

}  // namespace

Command register_view(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* sub = app.add_subcommand(
      "view",
      "Interactive viewer: grasp, push and probe the model, the hybrid beside the surface alone");
  sub->add_option("model", a->model,
                  "model.json (a surface_only.json beside it is shown next to it)");
  sub->add_option("--compare", a->compare, "Another model to show beside it, under the same tools");
  sub->add_flag("--demo", a->demo, "Build the models from the generated kidney phantom first");
  sub->add_option(
      "--image", a->image,
      "The CT to show slices of (default: the one the model came from); without a model, "
      "build the models from it first (with a seed)");
  add_seed_options(sub, a->seed);
  sub->add_option("--out", a->out,
                  "Where --demo or --image keep what they build (default: a folder under /tmp)");
  sub->add_option("--script", a->script,
                  "Commands to run: wait S, grasp POLE|x,y,z, drag DX,DY,DZ, push, probe, release, "
                  "screenshot FILE, quit (one per line)");
  sub->add_option("--screenshot", a->screenshot,
                  "Save a screenshot after the first frames, then quit");
  sub->add_option("--iterations", a->iterations, "Projective solver iterations per step")
      ->capture_default_str();
  sub->add_option("--rate-hz", a->rate_hz, "The simulation thread's fixed rate")
      ->capture_default_str();
  sub->add_option("--width", a->width, "Window width")->capture_default_str();
  sub->add_option("--height", a->height, "Window height")->capture_default_str();
  return {sub, [a] { run_view(*a); }};
}

}  // namespace medspring::cli
