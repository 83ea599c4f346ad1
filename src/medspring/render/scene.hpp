#pragma once
/// @file scene.hpp
/// @brief What a render shows (surfaces, lines, points in millimetres, LPS) and from where
/// (an orthographic camera), shared by the offscreen renderer and the viewer.

#include <cstdint>
#include <vector>

#include "medspring/core/types.hpp"

namespace medspring {

/// @brief A triangle surface with per-vertex colours (0-1), drawn shaded (smooth normals).
struct SceneSurface {
  std::vector<Vec3> vertices;
  std::vector<Face> faces;
  std::vector<Vec3> colors;  ///< one per vertex; empty: `color` everywhere
  Vec3 color = Vec3(0.85, 0.55, 0.45);
  float alpha = 1.0f;      ///< below 1: blended over what is drawn before, without depth writes
  bool wireframe = false;  ///< edges only
};

/// @brief Line segments (pairs of points) of one colour.
struct SceneLines {
  std::vector<Vec3> points;  ///< 2 per segment
  Vec3 color = Vec3(0.2, 0.3, 0.8);
  bool on_top = false;  ///< drawn last, over everything (a skeleton inside a surface)
};

/// @brief Round points of one colour and size (pixels).
struct ScenePoints {
  std::vector<Vec3> points;
  Vec3 color = Vec3(0.1, 0.1, 0.1);
  float size_px = 6.0f;
  bool on_top = false;  ///< drawn last, over everything
};

/// @brief What one panel shows, drawn in this order: images, opaque surfaces, lines, points, the
/// translucent surfaces, then the lines and points marked on_top.
/// @brief An image on a rectangle: `corner` is its first pixel's outer corner, `u` spans its
/// width (left to right), `v` its height (top to bottom), in mm. An image slice in space.
struct SceneImage {
  Vec3 corner = Vec3::Zero(), u = Vec3::UnitX(), v = Vec3::UnitY();
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< width * height * 3, rows top to bottom
};

struct Scene {
  std::vector<SceneImage> images;  ///< drawn first, opaque, depth-tested
  std::vector<SceneSurface> surfaces;
  std::vector<SceneLines> lines;
  std::vector<ScenePoints> points;
};

/// @brief An orthographic view: looking along `view_dir` at `center`, `up` toward the top of
/// the image, `half_height_mm` from the centre to the top edge.
struct Camera {
  Vec3 center = Vec3::Zero();
  Vec3 view_dir = Vec3(0, 1, 0);  ///< LPS +y: from the front (anterior view)
  Vec3 up = Vec3(0, 0, 1);        ///< superior up
  double half_height_mm = 100;
  double depth_mm = 1000;  ///< half the depth range kept
};

/// @brief A camera that frames the box [lo, hi] from `view_dir` with `margin` (a fraction) to spare
/// in an image of `aspect` = width / height.
Camera fit_camera(const Vec3& lo, const Vec3& hi, const Vec3& view_dir, const Vec3& up,
                  double aspect, double margin = 0.08);

/// @brief Where a point lands in the image (pixels, x right, y down) for `camera` at width x
/// height.
Eigen::Vector2d project(const Camera& camera, const Vec3& p, int width, int height);

/// @brief The background colour of renders (a light grey, so white highlights show).
constexpr std::uint8_t kRenderBackground = 236;

}  // namespace medspring
