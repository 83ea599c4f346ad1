#include <gtest/gtest.h>

#include "medspring/image/mask_ops.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/segment/mesh_to_mask.hpp"

using namespace medspring;

namespace {

ImageGeometry grid() {
  ImageGeometry g;
  g.size = {40, 36, 30};
  g.spacing_mm = Vec3(1.0, 1.25, 1.5);
  g.direction = Vec3(-1, -1, 1).asDiagonal();
  g.origin_mm = Vec3(20, 22, -20);
  return g;
}

}  // namespace

TEST(MeshToMask, SphereVolumeMatchesVoxelCount) {
  const ImageGeometry g = grid();
  const Vec3 centre = g.index_to_lps(Vec3(19.3, 17.6, 14.2));
  const TriMesh s = make_icosphere(5, 12.0, centre);
  const Mask m = mesh_to_mask(s, g);
  const double ml = count_set(m) * g.voxel_volume_ml();
  EXPECT_NEAR(ml, signed_volume(s) / 1000.0, 0.02 * signed_volume(s) / 1000.0);
  // Every set voxel centre lies inside the sphere (up to the polygon's chord error).
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i)
        if (m.at(i, j, k)) {
          ASSERT_LT((g.index_to_lps(Vec3(i, j, k)) - centre).norm(), 12.0 + 1e-9);
        }
}

TEST(MeshToMask, BoxCountsExactly) {
  // An axis-aligned box in index space from 4.5 to 14.5 along each axis holds 10^3 centres.
  ImageGeometry g;
  g.size = {20, 20, 20};
  TriMesh box;
  const double a = 4.5, b = 14.5;
  box.vertices = {{a, a, a}, {b, a, a}, {b, b, a}, {a, b, a},
                  {a, a, b}, {b, a, b}, {b, b, b}, {a, b, b}};
  box.faces = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
               {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  ASSERT_GT(signed_volume(box), 0);
  EXPECT_EQ(count_set(mesh_to_mask(box, g)), 1000u);
}

TEST(MeshToMask, InsideOutOrientationGivesTheSameMask) {
  const ImageGeometry g = grid();
  TriMesh s = make_icosphere(3, 8.0, g.index_to_lps(Vec3(20, 18, 15)));
  const Mask m1 = mesh_to_mask(s, g);
  flip_orientation(s);
  EXPECT_EQ(mesh_to_mask(s, g).data, m1.data);
}

TEST(MeshToMask, ASurfaceAloneIsVoxelisedAtItsOwnResolution) {
  // A sphere of radius 20 mm with 2.6 mm edges: a 32nd of its 40 mm is finer than its edges.
  const TriMesh s = make_icosphere(4, 20.0, Vec3(5, -7, 30));
  const double h = surface_voxel_mm(s);
  EXPECT_NEAR(h, 40.0 / 32.0, 0.05);
  const Mask m = voxelise_surface(s, h);
  EXPECT_DOUBLE_EQ(m.geometry.spacing_mm.x(), h);
  EXPECT_FALSE(touches_border(m));
  EXPECT_NEAR(count_set(m) * m.geometry.voxel_volume_ml(), signed_volume(s) / 1000.0,
              0.02 * signed_volume(s) / 1000.0);
  // A coarse mesh of a small shape is voxelised by its size; a huge one stays within memory.
  EXPECT_NEAR(surface_voxel_mm(make_icosphere(1, 10.0)), 0.625, 1e-9);
  EXPECT_DOUBLE_EQ(surface_voxel_mm(make_icosphere(1, 2.0)), 0.5);
  const TriMesh big = make_icosphere(3, 1000.0);
  const double huge = surface_voxel_mm(big);
  EXPECT_GT(huge, 3.0);
  EXPECT_LE(voxelise_surface(big, huge).geometry.num_voxels(), 16e6);
}
