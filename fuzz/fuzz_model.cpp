// libFuzzer target: model.json through json::parse and model_from_json (what read_model does
// after reading the file), then the model it accepted written and read back.
#include "fuzz_support.hpp"
#include "medspring/core/json_read.hpp"
#include "medspring/model/model_io.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  medspring::set_log_level("off");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace medspring;
  SpringModel model;
  try {
    model = model_from_json(json::parse(fuzz::as_string(data, size), "model.json"), "model.json");
  } catch (const InputError&) {
    return 0;
  }
  try {
    const SpringModel again =
        model_from_json(json::parse(model_to_json(model).dump(), "again.json"), "again.json");
    fuzz::check(
        again.num_points() == model.num_points() && again.springs.size() == model.springs.size(),
        "the model read back differs in size");
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::check(false, "a model read from this input, once written, is refused on reading back");
  }
  return 0;
}
