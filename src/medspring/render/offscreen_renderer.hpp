#pragma once
/// @file offscreen_renderer.hpp
/// @brief Draws a Scene into an image without a display: an EGL context on Mesa's surfaceless
/// platform (software llvmpipe when there is no GPU), OpenGL 3.3 core, rendering into a
/// multisampled framebuffer that is read back as RGB.

#include <memory>
#include <string>

#include "medspring/core/png.hpp"
#include "medspring/render/scene.hpp"

namespace medspring {

class SceneDrawer;

class OffscreenRenderer {
 public:
  /// @throws InputError("OpenGL (EGL)", ...) when no EGL device or OpenGL 3.3 context is available
  OffscreenRenderer(int width, int height);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  RgbImage render(const Scene& scene, const Camera& camera);
  int width() const { return m_width; }
  int height() const { return m_height; }
  /// @brief The OpenGL renderer's name (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
  std::string device() const;

 private:
  struct Gl;
  std::unique_ptr<Gl> m_gl;
  std::unique_ptr<SceneDrawer> m_drawer;
  int m_width, m_height;
};

}  // namespace medspring
