// libFuzzer target: scenario JSON through json::parse and scenario_from_json (what
// load_scenario does after reading the file), then its regions resolved against a small model
// (as add_actions does) and the scenario written and read back.
#include "fuzz_support.hpp"
#include "medspring/core/json_read.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/scenario/scenario.hpp"

namespace {

const medspring::SpringModel* g_model = nullptr;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  medspring::set_log_level("off");
  // A 30 mm ball of 42 surface points, in metres like every model.
  static const medspring::SpringModel model =
      medspring::build_surface_model(medspring::make_icosphere(1, 0.03));
  g_model = &model;
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace medspring;
  Scenario s;
  try {
    s = scenario_from_json(json::parse(fuzz::as_string(data, size), "scenario.json"),
                           "scenario.json");
  } catch (const InputError&) {
    return 0;
  }
  for (const Action& a : s.actions) {
    if (a.type != Action::Type::Force && a.type != Action::Type::Grasp) continue;
    try {
      std::vector<double> weights;
      const std::vector<int> points = select_region(*g_model, a.region, "region", &weights);
      fuzz::check(!points.empty() && weights.size() == points.size(),
                  "select_region returned no points or no weights");
    } catch (const InputError&) {
    }
  }
  try {
    const Scenario again =
        scenario_from_json(json::parse(scenario_to_json(s).dump(), "again.json"), "again.json");
    fuzz::check(again.actions.size() == s.actions.size(),
                "the scenario read back has other actions");
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::check(false, "a scenario read from this input, once written, is refused on reading back");
  }
  return 0;
}
