#include "medspring/render/offscreen_renderer.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "medspring/core/error.hpp"
#include "medspring/render/scene_drawer.hpp"

namespace medspring {

namespace {

constexpr const char* kWhere = "OpenGL (EGL)";
constexpr int kSamples = 4;

std::string egl_error(const char* what) {
  char b[96];
  std::snprintf(b, sizeof b, "%s failed (EGL error 0x%04x)", what, eglGetError());
  return b;
}

}  // namespace

struct OffscreenRenderer::Gl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0, fbo = 0, color = 0;
};

OffscreenRenderer::OffscreenRenderer(int width, int height)
    : m_gl(std::make_unique<Gl>()), m_width(width), m_height(height) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw InputError("render size " + std::to_string(width) + "x" + std::to_string(height),
                     "expected 16 to 8192 pixels a side");
  // Mesa's surfaceless platform needs no display server, only a render node or llvmpipe.
  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_display)
    m_gl->display = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (m_gl->display == EGL_NO_DISPLAY)
    throw InputError(kWhere,
                     "no EGL display without a window system; expected Mesa's EGL (Debian: "
                     "libegl-mesa0, libgl1-mesa-dri)");
  EGLint major = 0, minor = 0;
  if (!eglInitialize(m_gl->display, &major, &minor))
    throw InputError(kWhere, egl_error("eglInitialize"));
  if (!eglBindAPI(EGL_OPENGL_API)) throw InputError(kWhere, egl_error("eglBindAPI(OpenGL)"));
  const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                       3,
                                       EGL_CONTEXT_MINOR_VERSION,
                                       3,
                                       EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                       EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                       EGL_NONE};
  m_gl->context =
      eglCreateContext(m_gl->display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, context_attributes);
  if (m_gl->context == EGL_NO_CONTEXT)
    throw InputError(kWhere, egl_error("an OpenGL 3.3 core context"));
  if (!eglMakeCurrent(m_gl->display, EGL_NO_SURFACE, EGL_NO_SURFACE, m_gl->context))
    throw InputError(kWhere, egl_error("eglMakeCurrent without a surface"));

  // A multisampled framebuffer to draw into, resolved into a plain one to read back.
  glGenFramebuffers(1, &m_gl->msaa_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, m_gl->msaa_fbo);
  glGenRenderbuffers(1, &m_gl->msaa_color);
  glBindRenderbuffer(GL_RENDERBUFFER, m_gl->msaa_color);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                            m_gl->msaa_color);
  glGenRenderbuffers(1, &m_gl->msaa_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, m_gl->msaa_depth);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m_gl->msaa_depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw InputError(kWhere, "the multisampled framebuffer is incomplete");
  glGenFramebuffers(1, &m_gl->fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, m_gl->fbo);
  glGenRenderbuffers(1, &m_gl->color);
  glBindRenderbuffer(GL_RENDERBUFFER, m_gl->color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m_gl->color);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw InputError(kWhere, "the framebuffer is incomplete");

  m_drawer = std::make_unique<SceneDrawer>();
}

OffscreenRenderer::~OffscreenRenderer() {
  if (m_gl->context != EGL_NO_CONTEXT) {
    m_drawer.reset();
    glDeleteRenderbuffers(1, &m_gl->msaa_color);
    glDeleteRenderbuffers(1, &m_gl->msaa_depth);
    glDeleteRenderbuffers(1, &m_gl->color);
    glDeleteFramebuffers(1, &m_gl->msaa_fbo);
    glDeleteFramebuffers(1, &m_gl->fbo);
    eglMakeCurrent(m_gl->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(m_gl->display, m_gl->context);
  }
  if (m_gl->display != EGL_NO_DISPLAY) eglTerminate(m_gl->display);
}

std::string OffscreenRenderer::device() const {
  const GLubyte* r = glGetString(GL_RENDERER);
  return r ? reinterpret_cast<const char*>(r) : "unknown";
}

RgbImage OffscreenRenderer::render(const Scene& scene, const Camera& camera) {
  Gl& g = *m_gl;
  glBindFramebuffer(GL_FRAMEBUFFER, g.msaa_fbo);
  m_drawer->draw(scene, camera, 0, 0, m_width, m_height, Vec3::Constant(kRenderBackground / 255.0));
  glBindFramebuffer(GL_READ_FRAMEBUFFER, g.msaa_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, g.fbo);
  glBlitFramebuffer(0, 0, m_width, m_height, 0, 0, m_width, m_height, GL_COLOR_BUFFER_BIT,
                    GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, g.fbo);
  RgbImage out = read_framebuffer(m_width, m_height);
  if (glGetError() != GL_NO_ERROR) throw InputError(kWhere, "drawing failed (an OpenGL error)");
  return out;
}

}  // namespace medspring
