// libFuzzer target: medial.json through json::parse and medial_from_json, then the
// representation it accepted written and read back.
#include "fuzz_support.hpp"
#include "medspring/core/json_read.hpp"
#include "medspring/medial/medial_io.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  medspring::set_log_level("off");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace medspring;
  MedialRep rep;
  try {
    rep = medial_from_json(json::parse(fuzz::as_string(data, size), "medial.json"), "medial.json");
  } catch (const InputError&) {
    return 0;
  }
  try {
    const MedialRep again = medial_from_json(
        json::parse(medial_to_json(rep, MedialOptions{}).dump(), "again.json"), "again.json");
    fuzz::check(again.atoms.size() == rep.atoms.size(),
                "the medial representation read back has other atoms");
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::check(
        false,
        "a medial representation read from this input, once written, is refused on reading back");
  }
  return 0;
}
