// The figure jobs of a build without the offscreen renderer (MEDSPRING_BUILD_RENDER=OFF): each
// says what is missing; the pipeline then writes its numbers without pictures.
#include "medspring/core/error.hpp"
#include "medspring/pipeline/jobs.hpp"

namespace medspring {

namespace {
const char* const kNoRenderer =
    "this medspring was built without the offscreen renderer (MEDSPRING_BUILD_RENDER=OFF)";
}

void run_render(const RenderJob&) {
  throw InputError("render", kNoRenderer);
}

nlohmann::json write_pipeline_figures(const std::filesystem::path&, const SpringModel&,
                                      const SpringModel&, const std::map<std::string, Scenario>&) {
  throw InputError("figures", kNoRenderer);
}

}  // namespace medspring
