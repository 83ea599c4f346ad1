#include <cstdio>
#include <filesystem>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/phantom.hpp"
#include "medspring/image/volume_io.hpp"

namespace medspring::cli {

namespace {

struct PhantomArgs {
  std::string out;
  std::string organ = "kidney";
  std::uint32_t seed = 1;
  double noise_hu = 12;
  double voxel_mm = 0;
  bool contrast = false;
  bool dicom = false;
};

// Blood in a contrast-enhanced CT's cavity.
constexpr double kContrastBloodHu = 350;

// The grid at `voxel_mm` (isotropic) over the same field of view.
void resample_grid(std::array<int, 3>& size, Vec3& spacing, double voxel_mm) {
  for (int a = 0; a < 3; ++a) {
    size[a] = std::max(8, static_cast<int>(std::lround(size[a] * spacing[a] / voxel_mm)));
    spacing[a] = voxel_mm;
  }
}

nlohmann::json grid_json(const ImageF& ct) {
  return {{"size", ct.geometry.size}, {"spacing_mm", to_json(ct.geometry.spacing_mm)}};
}

// Writes the kidney phantom's files; returns its CT.
ImageF write_kidney(const PhantomArgs& args, StagedOutput& out) {
  KidneyPhantomOptions o;
  o.seed = args.seed;
  o.noise_hu = args.noise_hu;
  if (args.voxel_mm > 0) resample_grid(o.size, o.spacing_mm, args.voxel_mm);
  const KidneyPhantom p = make_kidney_phantom(o);
  write_volume(out.stage("ct.nii.gz"), p.ct);
  write_mask(out.stage("mask.nii.gz"), p.truth);
  const nlohmann::json j = {
      {"description",
       "kidney-shaped phantom: parenchyma in perirenal fat beside a muscle, CT intensities (HU)"},
      {"organ", "kidney"},
      {"grid", grid_json(p.ct)},
      {"kidney_center_lps_mm", to_json(p.center_lps)},
      {"kidney_center_ras_mm", to_json(lps_to_ras(p.center_lps))},
      {"seed_ras_mm", to_json(lps_to_ras(p.center_lps))},
      {"hilum_ras_mm", to_json(lps_to_ras(p.hilum_lps))},
      {"air_ras_mm", to_json(lps_to_ras(p.air_lps))},
      {"mask_volume_ml", count_set(p.truth) * p.ct.geometry.voxel_volume_ml()},
      {"noise_hu", o.noise_hu},
      {"seed", o.seed}};
  out.write("phantom.json", j.dump(2) + "\n");
  const Vec3 ras = lps_to_ras(p.center_lps);
  std::printf("phantom: kidney centre RAS %.1f,%.1f,%.1f\n", ras.x(), ras.y(), ras.z());
  return p.ct;
}

// Writes the heart phantom's files; returns its CT.
ImageF write_heart(const PhantomArgs& args, StagedOutput& out) {
  HeartPhantomOptions o;
  o.seed = args.seed;
  o.noise_hu = args.noise_hu;
  if (args.contrast) o.blood_hu = kContrastBloodHu;
  if (args.voxel_mm > 0) resample_grid(o.size, o.spacing_mm, args.voxel_mm);
  const HeartPhantom p = make_heart_phantom(o);
  write_volume(out.stage("ct.nii.gz"), p.ct);
  write_mask(out.stage("mask.nii.gz"), p.truth);
  write_mask(out.stage("cavity_mask.nii.gz"), p.cavity);
  write_volume(out.stage("labels.nii.gz"), p.labels);
  const nlohmann::json j = {
      {"description",
       "heart-sized phantom: a thick muscular wall around a blood-filled cavity with a ridged "
       "inner wall, in epicardial fat between the lungs, CT intensities (HU)"},
      {"organ", "heart"},
      {"size_mm", {o.length_mm, o.width_mm, o.width_mm}},
      {"blood_hu", o.blood_hu},
      {"labels", {{"1", "wall"}, {"2", "cavity"}}},
      {"grid", grid_json(p.ct)},
      {"seed_ras_mm", to_json(lps_to_ras(p.center_lps))},
      {"mask_volume_ml", count_set(p.truth) * p.ct.geometry.voxel_volume_ml()},
      {"cavity_volume_ml", count_set(p.cavity) * p.ct.geometry.voxel_volume_ml()},
      {"noise_hu", o.noise_hu},
      {"seed", o.seed}};
  out.write("phantom.json", j.dump(2) + "\n");
  const Vec3 ras = lps_to_ras(p.center_lps);
  std::printf("phantom: heart cavity centre RAS %.1f,%.1f,%.1f\n", ras.x(), ras.y(), ras.z());
  return p.ct;
}

}  // namespace

Command register_phantom(CLI::App& app) {
  auto args = std::make_shared<PhantomArgs>();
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
            if (args->noise_hu < 0)
              throw InputError("--noise-hu", "expected a non-negative standard deviation");
            if (args->voxel_mm < 0 || (args->voxel_mm > 0 && args->voxel_mm < 0.5) ||
                args->voxel_mm > 5)
              throw InputError("--voxel-mm " + std::to_string(args->voxel_mm),
                               "expected a voxel size from 0.5 to 5 mm");
            if (args->contrast && args->organ != "heart")
              throw InputError("--contrast", "is for --organ heart (the cavity's blood)");
            StagedOutput out(args->out);
            const ImageF ct =
                args->organ == "heart" ? write_heart(*args, out) : write_kidney(*args, out);
            out.commit();
            if (args->dicom)
              write_dicom_series(std::filesystem::path(args->out) / "ct_dicom", ct,
                                 "medspring " + args->organ + " phantom");
            std::printf("phantom: wrote %s/{ct.nii.gz, mask.nii.gz, phantom.json}\n",
                        args->out.c_str());
          }};
}

}  // namespace medspring::cli
