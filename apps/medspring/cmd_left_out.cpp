// The subcommands of the parts a build left out (MEDSPRING_BUILD_RENDER, MEDSPRING_BUILD_VIEWER):
// each says what is missing and how to get it, instead of disappearing from --help.
#include "cli_common.hpp"
#include "medspring/core/error.hpp"

namespace medspring::cli {

namespace {

Command left_out(CLI::App& app, const char* name, const char* what, const char* option) {
  CLI::App* sub =
      app.add_subcommand(name, std::string("(not in this build: ") + option + "=OFF) " + what);
  sub->allow_extras();
  const std::string message = std::string("this medspring was built without ") + what +
                              "; configure with -D" + option + "=ON";
  return {sub, [message, name] { throw InputError(name, message); }};
}

}  // namespace

#if !MEDSPRING_HAS_RENDER
Command register_render(CLI::App& app) {
  return left_out(app, "render", "the offscreen renderer", "MEDSPRING_BUILD_RENDER");
}

nlohmann::json write_pipeline_figures(const std::filesystem::path&, const SpringModel&,
                                      const SpringModel&, const std::map<std::string, Scenario>&) {
  throw InputError(
      "figures",
      "this medspring was built without the offscreen renderer (MEDSPRING_BUILD_RENDER=OFF)");
}
#endif

#if !MEDSPRING_HAS_VIEWER
Command register_view(CLI::App& app) {
  return left_out(app, "view", "the interactive viewer", "MEDSPRING_BUILD_VIEWER");
}
#endif

}  // namespace medspring::cli
