#include "medspring/core/staged_output.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/pipeline/jobs.hpp"

namespace medspring {

nlohmann::json run_phantom(const std::string& out, const KidneyPhantomOptions& options) {
  const KidneyPhantom p = make_kidney_phantom(options);
  StagedOutput staged(out);
  write_volume(staged.stage("ct.nii.gz"), p.ct);
  write_mask(staged.stage("mask.nii.gz"), p.truth);
  const nlohmann::json j = {
      {"description",
       "kidney-shaped phantom: parenchyma in perirenal fat beside a muscle, CT intensities (HU)"},
      {"grid", {{"size", p.ct.geometry.size}, {"spacing_mm", to_json(p.ct.geometry.spacing_mm)}}},
      {"kidney_center_lps_mm", to_json(p.center_lps)},
      {"kidney_center_ras_mm", to_json(lps_to_ras(p.center_lps))},
      {"hilum_ras_mm", to_json(lps_to_ras(p.hilum_lps))},
      {"air_ras_mm", to_json(lps_to_ras(p.air_lps))},
      {"mask_volume_ml", count_set(p.truth) * p.ct.geometry.voxel_volume_ml()},
      {"noise_hu", options.noise_hu},
      {"seed", options.seed}};
  staged.write("phantom.json", j.dump(2) + "\n");
  staged.commit();
  return j;
}

}  // namespace medspring
