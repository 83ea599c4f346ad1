#pragma once
/// @file scene_drawer.hpp
/// @brief Draws a Scene with OpenGL 3.3 core into whatever framebuffer is bound, in the
/// current context: the offscreen renderer's and the viewer's window alike.

#include "medspring/core/png.hpp"
#include "medspring/render/scene.hpp"

namespace medspring {

/// @brief Eye-space axes (rows: right, up, toward the viewer) of a camera.
Eigen::Matrix3d eye_basis(const Camera& camera);

/// @brief The bound read framebuffer's pixels (0, 0, w, h) as an image, rows top to bottom.
RgbImage read_framebuffer(int width, int height);

class SceneDrawer {
 public:
  /// @brief Compiles its shaders in the current context. @throws InputError("OpenGL", ...)
  SceneDrawer();
  ~SceneDrawer();
  SceneDrawer(const SceneDrawer&) = delete;
  SceneDrawer& operator=(const SceneDrawer&) = delete;

  /// @brief Clears the viewport (x, y, w, h; pixels from the bottom left) to `background`
  /// and draws the scene there.
  void draw(const Scene& scene, const Camera& camera, int x, int y, int w, int h,
            const Vec3& background);

 private:
  unsigned m_surface_program = 0, m_flat_program = 0, m_image_program = 0, m_texture = 0, m_vao = 0,
           m_vbo[3] = {0, 0, 0}, m_ebo = 0;
};

}  // namespace medspring
