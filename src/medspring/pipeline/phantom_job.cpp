#include <algorithm>
#include <cmath>
#include <filesystem>

#include "medspring/core/error.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/image/mask_ops.hpp"
#include "medspring/image/phantom.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/pipeline/jobs.hpp"

namespace medspring {

namespace {

// A phantom's CT and its phantom.json, as written.
struct Written {
  ImageF ct;
  nlohmann::json doc;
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

// Writes the kidney phantom's files; returns its CT and phantom.json.
Written write_kidney(const PhantomJob& args, StagedOutput& out) {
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
  return {p.ct, j};
}

// Writes the heart phantom's files; returns its CT and phantom.json.
Written write_heart(const PhantomJob& args, StagedOutput& out) {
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
  return {p.ct, j};
}

void check(const PhantomJob& job) {
  if (job.organ != "kidney" && job.organ != "heart")
    throw InputError("--organ " + job.organ, "expected kidney or heart");
  if (!(job.noise_hu >= 0))
    throw InputError("--noise-hu", "expected a non-negative standard deviation");
  if (!(job.voxel_mm >= 0) || (job.voxel_mm > 0 && job.voxel_mm < 0.5) || job.voxel_mm > 5)
    throw InputError("--voxel-mm " + std::to_string(job.voxel_mm),
                     "expected a voxel size from 0.5 to 5 mm");
  if (job.contrast && job.organ != "heart")
    throw InputError("--contrast", "is for --organ heart (the cavity's blood)");
}

}  // namespace

nlohmann::json run_phantom(const PhantomJob& job) {
  check(job);
  StagedOutput out(job.out);
  const Written w = job.organ == "heart" ? write_heart(job, out) : write_kidney(job, out);
  out.commit();
  if (job.dicom)
    write_dicom_series(std::filesystem::path(job.out) / "ct_dicom", w.ct,
                       "medspring " + job.organ + " phantom");
  return w.doc;
}

}  // namespace medspring
