#include "medspring/image/mask_metrics.hpp"

#include <algorithm>
#include <cmath>

#include "medspring/core/error.hpp"
#include "medspring/image/distance_transform.hpp"
#include "medspring/image/mask_ops.hpp"

namespace medspring {

MaskComparison compare_masks(const Mask& a, const Mask& b) {
  if (!a.geometry.same_grid(b.geometry))
    throw InputError("reference", "is on a different grid (" + b.geometry.describe() +
                                      ") from the segmentation (" + a.geometry.describe() +
                                      "); expected the same image grid");
  MaskComparison c;
  std::size_t na = 0, nb = 0, both = 0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    const bool x = a.data[i] != 0, y = b.data[i] != 0;
    na += x;
    nb += y;
    both += x && y;
  }
  c.volume_a_ml = na * a.geometry.voxel_volume_ml();
  c.volume_b_ml = nb * a.geometry.voxel_volume_ml();
  c.dice = na + nb ? 2.0 * both / static_cast<double>(na + nb) : 1.0;
  c.jaccard =
      na + nb - both ? static_cast<double>(both) / static_cast<double>(na + nb - both) : 1.0;
  if (na == 0 || nb == 0) {
    c.mean_surface_distance_mm = c.hausdorff95_mm = c.hausdorff_mm =
        std::numeric_limits<double>::infinity();
    return c;
  }
  const Mask sa = boundary_voxels(a), sb = boundary_voxels(b);
  const ImageF da = distance_to_value(sa, 1), db = distance_to_value(sb, 1);
  std::vector<double> d;
  for (size_t i = 0; i < sa.data.size(); ++i) {
    if (sa.data[i]) d.push_back(db.data[i]);
    if (sb.data[i]) d.push_back(da.data[i]);
  }
  double sum = 0;
  for (double x : d) sum += x;
  c.mean_surface_distance_mm = sum / d.size();
  std::sort(d.begin(), d.end());
  c.hausdorff_mm = d.back();
  c.hausdorff95_mm = d[static_cast<size_t>(std::ceil(0.95 * d.size())) - 1];
  return c;
}

}  // namespace medspring
