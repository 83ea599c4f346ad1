#pragma once
// The phantom kidney segmented coarsely, its medial representation and both models, built once
// per test program through the CLI; and small file helpers for the CLI tests.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "medspring/image/phantom.hpp"
#include "medspring/image/volume_io.hpp"
#include "test_support.hpp"

namespace medspring::test {

namespace fs = std::filesystem;

inline void dump(const fs::path& p, const nlohmann::json& j) {
  std::ofstream(p) << j.dump();
}

// A phantom kidney segmented at a coarse resolution, its medial representation and both models.
struct Models {
  TempDir dir{"medspring-simulate"};
  fs::path hybrid, surface;
  bool ok = false;
  std::string log;
  Models() {
    const KidneyPhantom p = make_kidney_phantom();
    write_volume(dir / "ct.nii.gz", p.ct);
    const Vec3 ras = lps_to_ras(p.center_lps);
    std::ostringstream seed;
    seed << ras.x() << "," << ras.y() << "," << ras.z();
    const std::string d = dir.path().string();
    for (const std::string& cmd :
         {"-q segment --image " + d + "/ct.nii.gz --seed-ras=" + seed.str() +
              " --vertices 300 --out " + d + "/seg",
          "-q medial --mask " + d + "/seg/mask.nii.gz --surface " + d + "/seg/surface.ply --out " +
              d + "/med",
          "-q build --surface " + d + "/seg/surface.ply --medial " + d + "/med/medial.json --out " +
              d + "/hybrid.json",
          "-q build --surface " + d + "/seg/surface.ply --surface-only --out " + d +
              "/surface.json"}) {
      const auto r = run_cli(cmd);
      log += r.output;
      if (r.status != 0) return;
    }
    hybrid = dir / "hybrid.json";
    surface = dir / "surface.json";
    ok = true;
  }
};

inline const Models& models() {
  static const Models m;
  return m;
}

}  // namespace medspring::test
