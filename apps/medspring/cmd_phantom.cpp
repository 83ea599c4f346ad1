#include <cstdio>

#include "cli_common.hpp"
#include "medspring/pipeline/jobs.hpp"

namespace medspring::cli {

Command register_phantom(CLI::App& app) {
  auto args = std::make_shared<PhantomJob>();
  CLI::App* sub = app.add_subcommand(
      "phantom",
      "Write a CT phantom (a kidney, or a heart-sized organ): ct.nii.gz, its exact mask.nii.gz, "
      "phantom.json (with a seed)");
  sub->add_option("--out", args->out, "Output folder")->required();
  sub->add_option("--organ", args->organ,
                  "kidney, or heart: about 12 x 9 x 9 cm, a thick wall around a ridged cavity "
                  "(also writes cavity_mask.nii.gz and labels.nii.gz: 1 wall, 2 cavity)")
      ->check(CLI::IsMember({"kidney", "heart"}))
      ->capture_default_str();
  sub->add_flag(
      "--contrast", args->contrast,
      "Heart: contrast-enhanced blood (350 HU), so a seed in the cavity finds the cavity");
  sub->add_option("--voxel-mm", args->voxel_mm,
                  "Isotropic voxels of this size over the same field of view (default: the "
                  "phantom's own, 1.5 mm across)");
  sub->add_option("--seed", args->seed, "Noise seed")->capture_default_str();
  sub->add_option("--noise-hu", args->noise_hu, "Noise standard deviation (HU)")
      ->capture_default_str();
  sub->add_flag("--dicom", args->dicom, "Also write the CT as a DICOM series in ct_dicom/");
  return {sub, [args] {
            const nlohmann::json j = run_phantom(*args);
            const auto& seed = j["seed_ras_mm"];
            std::printf("phantom: %s centre RAS %.1f,%.1f,%.1f\n",
                        args->organ == "heart" ? "heart cavity" : "kidney", seed[0].get<double>(),
                        seed[1].get<double>(), seed[2].get<double>());
            std::printf("phantom: wrote %s/{ct.nii.gz, mask.nii.gz, phantom.json}\n",
                        args->out.c_str());
          }};
}

}  // namespace medspring::cli
