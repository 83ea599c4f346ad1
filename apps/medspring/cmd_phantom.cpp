#include <cstdio>
#include <filesystem>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/phantom.hpp"
#include "medspring/image/volume_io.hpp"

namespace medspring::cli {

Command register_phantom(CLI::App& app) {
  struct Args {
    std::string out;
    std::uint32_t seed = 1;
    double noise_hu = 12;
    bool dicom = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "phantom", "Write the kidney phantom: ct.nii.gz, its exact mask.nii.gz, phantom.json");
  sub->add_option("--out", args->out, "Output folder")->required();
  sub->add_option("--seed", args->seed, "Noise seed")->capture_default_str();
  sub->add_option("--noise-hu", args->noise_hu, "Noise standard deviation (HU)")
      ->capture_default_str();
  sub->add_flag("--dicom", args->dicom, "Also write the CT as a DICOM series in ct_dicom/");
  return {sub, [args] {
            if (args->noise_hu < 0)
              throw InputError("--noise-hu", "expected a non-negative standard deviation");
            KidneyPhantomOptions o;
            o.seed = args->seed;
            o.noise_hu = args->noise_hu;
            const KidneyPhantom p = make_kidney_phantom(o);
            StagedOutput out(args->out);
            write_volume(out.stage("ct.nii.gz"), p.ct);
            write_mask(out.stage("mask.nii.gz"), p.truth);
            nlohmann::json j = {
                {"description",
                 "kidney-shaped phantom: parenchyma in perirenal fat beside a muscle, CT "
                 "intensities (HU)"},
                {"grid",
                 {{"size", p.ct.geometry.size}, {"spacing_mm", to_json(p.ct.geometry.spacing_mm)}}},
                {"kidney_center_lps_mm", to_json(p.center_lps)},
                {"kidney_center_ras_mm", to_json(lps_to_ras(p.center_lps))},
                {"hilum_ras_mm", to_json(lps_to_ras(p.hilum_lps))},
                {"air_ras_mm", to_json(lps_to_ras(p.air_lps))},
                {"mask_volume_ml", count_set(p.truth) * p.ct.geometry.voxel_volume_ml()},
                {"noise_hu", o.noise_hu},
                {"seed", o.seed}};
            out.write("phantom.json", j.dump(2) + "\n");
            out.commit();
            if (args->dicom)
              write_dicom_series(std::filesystem::path(args->out) / "ct_dicom", p.ct,
                                 "medspring kidney phantom");
            const Vec3 ras = lps_to_ras(p.center_lps);
            std::printf(
                "phantom: wrote %s/{ct.nii.gz, mask.nii.gz, phantom.json}; kidney centre RAS "
                "%.1f,%.1f,%.1f\n",
                args->out.c_str(), ras.x(), ras.y(), ras.z());
          }};
}

}  // namespace medspring::cli
