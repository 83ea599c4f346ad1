#include "medspring/image/phantom.hpp"

#include <cmath>
#include <random>

#include "medspring/image/filters.hpp"

namespace medspring {

namespace {

enum class Tissue { Air, Fat, Parenchyma, Muscle, Bone };

// Kidney frame: x lateral (+x away from the midline), y anterior-posterior, z cranio-caudal,
// origin at the kidney centre. The phantom's LPS origin is the kidney centre too; the left
// kidney's midline side is -x in LPS.
Vec3 to_kidney_frame(const KidneyPhantomOptions& o, const Vec3& lps) {
  const double t = o.tilt_deg * M_PI / 180.0;
  // Tilt about the AP axis so the upper pole leans toward the midline.
  return Vec3(std::cos(t) * lps.x() + std::sin(t) * lps.z(), lps.y(),
              -std::sin(t) * lps.x() + std::cos(t) * lps.z());
}

bool in_notch(const KidneyPhantomOptions& o, const Vec3& k) {
  // The hilum: an ellipsoid centred on the medial surface, holding sinus fat.
  const Vec3 c(-o.semi_axes_mm.x() * 0.95, 0, 0);
  const Vec3 r(0.55 * o.semi_axes_mm.x(), 0.45 * o.semi_axes_mm.y(), 0.35 * o.semi_axes_mm.z());
  return ((k - c).cwiseQuotient(r)).squaredNorm() < 1.0;
}

bool in_bean(const KidneyPhantomOptions& o, const Vec3& k) {
  // Bend: the lateral border bulges and the poles curve toward the midline.
  const double zn = k.z() / o.semi_axes_mm.z();
  const Vec3 b(k.x() + 0.18 * o.semi_axes_mm.x() * zn * zn * 2.0, k.y(), k.z());
  return (b.cwiseQuotient(o.semi_axes_mm)).squaredNorm() < 1.0;
}

Vec3 muscle_axis_point(const KidneyPhantomOptions& o) {
  // A vertical muscle medial and posterior to the kidney.
  const double r = 16.0;
  return Vec3(-(o.semi_axes_mm.x() + o.muscle_gap_mm + r) * 0.85,
              0.55 * o.semi_axes_mm.y() + 0.4 * r, 0);
}

Tissue tissue_at(const KidneyPhantomOptions& o, const Vec3& lps) {
  // Body outline: an ellipse in the axial plane centred toward the midline; air outside.
  const Vec3 body_c(-70, -5, 0);
  const double bx = (lps.x() - body_c.x()) / 140.0, by = (lps.y() - body_c.y()) / 78.0;
  if (bx * bx + by * by > 1.0) return Tissue::Air;
  const Vec3 spine(-72, 40, 0);
  if (std::hypot(lps.x() - spine.x(), lps.y() - spine.y()) < 18.0) return Tissue::Bone;
  const Vec3 m = muscle_axis_point(o);
  if (std::hypot(lps.x() - m.x(), lps.y() - m.y()) < 16.0) return Tissue::Muscle;
  if (phantom_kidney_contains(o, lps)) return Tissue::Parenchyma;
  return Tissue::Fat;
}

double tissue_hu(const KidneyPhantomOptions& o, Tissue t) {
  switch (t) {
    case Tissue::Air:
      return o.air_hu;
    case Tissue::Fat:
      return o.fat_hu;
    case Tissue::Parenchyma:
      return o.parenchyma_hu;
    case Tissue::Muscle:
      return o.muscle_hu;
    case Tissue::Bone:
      return o.bone_hu;
  }
  return 0;
}

}  // namespace

bool phantom_kidney_contains(const KidneyPhantomOptions& o, const Vec3& lps) {
  const Vec3 k = to_kidney_frame(o, lps);
  return in_bean(o, k) && !in_notch(o, k);
}

KidneyPhantom make_kidney_phantom(const KidneyPhantomOptions& o) {
  ImageGeometry g;
  g.size = o.size;
  g.spacing_mm = o.spacing_mm;
  g.direction = Vec3(-1, -1, 1).asDiagonal();
  // Centre the grid on the kidney, shifted a little toward the midline so the muscle fits.
  const Vec3 centre_index(0.5 * (o.size[0] - 1), 0.5 * (o.size[1] - 1), 0.5 * (o.size[2] - 1));
  const Vec3 centre_lps(-12, 0, 0);
  g.origin_mm = centre_lps - g.index_to_lps_matrix() * centre_index;

  KidneyPhantom p;
  p.ct = ImageF(g, 0.f);
  p.truth = Mask(g, 0);
  const int s = std::max(1, o.supersample);
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i) {
        const Vec3 c = g.index_to_lps(Vec3(i, j, k));
        p.truth.at(i, j, k) = phantom_kidney_contains(o, c);
        double sum = 0;
        for (int a = 0; a < s; ++a)
          for (int b = 0; b < s; ++b)
            for (int d = 0; d < s; ++d) {
              const Vec3 off((a + 0.5) / s - 0.5, (b + 0.5) / s - 0.5, (d + 0.5) / s - 0.5);
              sum += tissue_hu(o, tissue_at(o, g.index_to_lps(Vec3(i, j, k) + off)));
            }
        p.ct.at(i, j, k) = static_cast<float>(sum / (s * s * s));
      }
  if (o.blur_mm > 0) p.ct = gaussian_smooth(p.ct, o.blur_mm);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, o.noise_hu);
  for (float& v : p.ct.data) v = static_cast<float>(std::round(v + noise(rng)));

  p.center_lps = Vec3::Zero();
  const double t = o.tilt_deg * M_PI / 180.0;
  // The hilum centre in the kidney frame, mapped back to LPS (inverse of the tilt).
  const Vec3 hk(-o.semi_axes_mm.x() * 0.55, 0, 0);  // deep in the notch, parenchyma on three sides
  p.hilum_lps = Vec3(std::cos(t) * hk.x() - std::sin(t) * hk.z(), hk.y(),
                     std::sin(t) * hk.x() + std::cos(t) * hk.z());
  p.air_lps = g.index_to_lps(Vec3(1, 1, g.size[2] / 2.0));
  return p;
}

namespace {

// The heart's long axis from apex to base, in LPS: the apex points to the patient's left (+x),
// forward (-y) and down (-z).
Vec3 heart_base_direction() {
  return Vec3(-0.62, 0.45, 0.64).normalized();
}

// Heart frame: a along the long axis (toward the base), b and c across it.
Vec3 to_heart_frame(const Vec3& lps) {
  const Vec3 ea = heart_base_direction();
  const Vec3 eb = ea.cross(Vec3::UnitZ()).normalized();
  const Vec3 ec = ea.cross(eb);
  return Vec3(lps.dot(ea), lps.dot(eb), lps.dot(ec));
}

// Inside an egg: semi-axis `half_length` along a, `radius` across, wider toward +a by `taper`.
bool in_egg(const Vec3& k, double half_length, double radius, double taper) {
  const double an = k.x() / half_length;
  const double r = radius * (1 + taper * an);
  return an * an + (k.y() * k.y() + k.z() * k.z()) / (r * r) < 1;
}

bool in_cavity(const HeartPhantomOptions& o, const Vec3& k) {
  const Vec3& s = o.cavity_semi_axes_mm;
  const double a = k.x() - o.cavity_shift_mm;
  const double phi = std::atan2(k.z(), k.y());
  // Trabeculae: a meshwork of muscle reaching into the cavity, with narrow crypts of blood
  // between its ridges (where the product of the sines vanishes, the wall is sharply deepest),
  // turning slowly toward the apex; the papillary muscles reach in from the apical two thirds.
  const double twist = 0.02 * a;
  const double mesh =
      std::sin(0.5 * o.ridges * phi + twist) * std::sin(M_PI * o.ridges * a / (4.0 * s.x()));
  double in = o.ridge_depth * std::pow(std::abs(mesh), 0.3);
  if (a < 0.3 * s.x()) in += o.papillary_depth * std::pow(0.5 + 0.5 * std::cos(2 * phi + 0.6), 12);
  in += o.roughness * std::sin(0.45 * a) * std::cos(5 * phi + 0.3 * a);
  const double r = s.y() * std::max(0.05, 1 - in);
  const double an = a / s.x();
  return an * an + (k.y() * k.y() + k.z() * k.z()) / (r * r) < 1;
}

enum class ChestTissue { Air, Lung, Fat, Myocardium, Blood, Bone };

ChestTissue chest_tissue_at(const HeartPhantomOptions& o, const Vec3& lps) {
  // The chest: an ellipse in the axial plane, the heart forward of its centre; the spine behind.
  const double bx = lps.x() / 160.0, by = (lps.y() - 30.0) / 115.0;
  if (bx * bx + by * by > 1.0) return ChestTissue::Air;
  if (std::hypot(lps.x() + 5.0, lps.y() - 95.0) < 17.0) return ChestTissue::Bone;
  if (const int part = heart_phantom_part(o, lps); part > 0)
    return part == 2 ? ChestTissue::Blood : ChestTissue::Myocardium;
  const Vec3 k = to_heart_frame(lps);
  const double grow = o.fat_mm;
  if (in_egg(k, 0.5 * o.length_mm + grow, 0.5 * o.width_mm + grow, o.taper))
    return ChestTissue::Fat;
  return ChestTissue::Lung;
}

double chest_hu(const HeartPhantomOptions& o, ChestTissue t) {
  switch (t) {
    case ChestTissue::Air:
      return o.air_hu;
    case ChestTissue::Lung:
      return o.lung_hu;
    case ChestTissue::Fat:
      return o.fat_hu;
    case ChestTissue::Myocardium:
      return o.myocardium_hu;
    case ChestTissue::Blood:
      return o.blood_hu;
    case ChestTissue::Bone:
      return o.bone_hu;
  }
  return 0;
}

}  // namespace

int heart_phantom_part(const HeartPhantomOptions& o, const Vec3& lps) {
  const Vec3 k = to_heart_frame(lps);
  if (!in_egg(k, 0.5 * o.length_mm, 0.5 * o.width_mm, o.taper)) return 0;
  return in_cavity(o, k) ? 2 : 1;
}

HeartPhantom make_heart_phantom(const HeartPhantomOptions& o) {
  ImageGeometry g;
  g.size = o.size;
  g.spacing_mm = o.spacing_mm;
  g.direction = Vec3(-1, -1, 1).asDiagonal();
  const Vec3 centre_index(0.5 * (o.size[0] - 1), 0.5 * (o.size[1] - 1), 0.5 * (o.size[2] - 1));
  g.origin_mm = -(g.index_to_lps_matrix() * centre_index);
  HeartPhantom p;
  p.ct = ImageF(g, 0.f);
  p.labels = ImageF(g, 0.f);
  p.truth = Mask(g, 0);
  p.cavity = Mask(g, 0);
  const int s = std::max(1, o.supersample);
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i) {
        const int part = heart_phantom_part(o, g.index_to_lps(Vec3(i, j, k)));
        p.labels.at(i, j, k) = static_cast<float>(part);
        p.truth.at(i, j, k) = part > 0;
        p.cavity.at(i, j, k) = part == 2;
        double sum = 0;
        for (int a = 0; a < s; ++a)
          for (int b = 0; b < s; ++b)
            for (int d = 0; d < s; ++d) {
              const Vec3 off((a + 0.5) / s - 0.5, (b + 0.5) / s - 0.5, (d + 0.5) / s - 0.5);
              sum += chest_hu(o, chest_tissue_at(o, g.index_to_lps(Vec3(i, j, k) + off)));
            }
        p.ct.at(i, j, k) = static_cast<float>(sum / (s * s * s));
      }
  if (o.blur_mm > 0) p.ct = gaussian_smooth(p.ct, o.blur_mm);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, o.noise_hu);
  for (float& v : p.ct.data) v = static_cast<float>(std::round(v + noise(rng)));
  p.center_lps = o.cavity_shift_mm * heart_base_direction();
  return p;
}

}  // namespace medspring
