#include "cli_common.hpp"

namespace medspring::cli {

namespace {
bool g_progress = true;
}

bool show_progress() {
  return g_progress;
}
void set_show_progress(bool on) {
  g_progress = on;
}

void add_seed_options(CLI::App* app, SeedText& seed) {
  app->add_option("--seed-ras", seed.ras, "Seed in RAS mm (3D Slicer's coordinates): x,y,z");
  app->add_option("--seed-lps", seed.lps, "Seed in LPS mm (ITK/DICOM coordinates): x,y,z");
  app->add_option("--seed-voxel", seed.voxel,
                  "Seed as a voxel index i,j,k (from 0, may be fractional)");
}

}  // namespace medspring::cli
