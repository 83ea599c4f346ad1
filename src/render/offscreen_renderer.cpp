#include "render/offscreen_renderer.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace medspring {

namespace {

constexpr const char* kWhere = "OpenGL (EGL)";
constexpr int kSamples = 4;

const char* kSurfaceVs = R"(#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec3 color;
uniform mat4 mvp;
uniform mat3 rot;
out vec3 n_eye;
out vec3 c;
void main() {
  gl_Position = mvp * vec4(pos, 1.0);
  n_eye = rot * normal;
  c = color;
})";

// A headlight with a little ambient light, lit on both sides (a cut-open surface still reads).
const char* kSurfaceFs = R"(#version 330 core
in vec3 n_eye;
in vec3 c;
uniform float alpha;
out vec4 frag;
void main() {
  vec3 n = normalize(n_eye);
  float diffuse = abs(n.z);
  float spec = pow(diffuse, 40.0);
  frag = vec4(c * (0.28 + 0.72 * diffuse) + vec3(0.18 * spec), alpha);
})";

const char* kFlatVs = R"(#version 330 core
layout(location = 0) in vec3 pos;
uniform mat4 mvp;
uniform float point_size;
void main() {
  gl_Position = mvp * vec4(pos, 1.0);
  gl_PointSize = point_size;
})";

const char* kFlatFs = R"(#version 330 core
uniform vec3 color;
uniform int round_points;
out vec4 frag;
void main() {
  if (round_points == 1 && length(gl_PointCoord - vec2(0.5)) > 0.5) discard;
  frag = vec4(color, 1.0);
})";

GLuint compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw InputError(kWhere, std::string("a shader did not compile: ") + log);
  }
  return s;
}

GLuint program(const char* vs, const char* fs) {
  const GLuint p = glCreateProgram();
  const GLuint v = compile(GL_VERTEX_SHADER, vs), f = compile(GL_FRAGMENT_SHADER, fs);
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) throw InputError(kWhere, "a shader program did not link");
  return p;
}

// Eye basis rows (x right, y up, z toward the viewer) for a camera.
Eigen::Matrix3d eye_basis(const Camera& c) {
  const Vec3 z = -c.view_dir.normalized();
  Vec3 x = c.up.cross(z);
  if (x.norm() < 1e-9) x = Vec3::UnitX().cross(z);
  x.normalize();
  const Vec3 y = z.cross(x);
  Eigen::Matrix3d b;
  b.row(0) = x;
  b.row(1) = y;
  b.row(2) = z;
  return b;
}

Eigen::Matrix4f mvp_of(const Camera& c, int w, int h) {
  const Eigen::Matrix3d b = eye_basis(c);
  const double hh = c.half_height_mm, hw = hh * w / h;
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = b.row(0) / hw;
  m.block<1, 3>(1, 0) = b.row(1) / hh;
  m.block<1, 3>(2, 0) = -b.row(2) / c.depth_mm;  // nearer the viewer: smaller depth
  m.block<3, 1>(0, 3) = -m.block<3, 3>(0, 0) * c.center;
  return m.cast<float>();
}

std::string egl_error(const char* what) {
  char b[96];
  std::snprintf(b, sizeof b, "%s failed (EGL error 0x%04x)", what, eglGetError());
  return b;
}

}  // namespace

Camera fit_camera(const Vec3& lo, const Vec3& hi, const Vec3& view_dir, const Vec3& up, double aspect, double margin) {
  Camera c;
  c.center = 0.5 * (lo + hi);
  c.view_dir = view_dir.normalized();
  c.up = up;
  const Eigen::Matrix3d b = eye_basis(c);
  // The box's extent across the image, from its corners.
  double ex = 0, ey = 0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
    const Vec3 e = b * (corner - c.center);
    ex = std::max(ex, std::abs(e.x()));
    ey = std::max(ey, std::abs(e.y()));
  }
  c.half_height_mm = std::max({ey, ex / aspect, 1e-6}) * (1 + margin);
  c.depth_mm = std::max(1.0, 2.0 * (hi - lo).norm());
  return c;
}

Eigen::Vector2d project(const Camera& c, const Vec3& p, int w, int h) {
  const Eigen::Matrix4f m = mvp_of(c, w, h);
  const Eigen::Vector4f q = m * Eigen::Vector4f(p.x(), p.y(), p.z(), 1.0f);
  return {(q.x() + 1) * 0.5 * w, (1 - q.y()) * 0.5 * h};
}

struct OffscreenRenderer::Gl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0, fbo = 0, color = 0;
  GLuint surface_program = 0, flat_program = 0, vao = 0, vbo[3] = {0, 0, 0}, ebo = 0;
};

OffscreenRenderer::OffscreenRenderer(int width, int height) : m_gl(std::make_unique<Gl>()), m_width(width), m_height(height) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw InputError("render size " + std::to_string(width) + "x" + std::to_string(height), "expected 16 to 8192 pixels a side");
  // Mesa's surfaceless platform needs no display server, only a render node or llvmpipe.
  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_display) m_gl->display = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (m_gl->display == EGL_NO_DISPLAY)
    throw InputError(kWhere, "no EGL display without a window system; expected Mesa's EGL (Debian: libegl-mesa0, libgl1-mesa-dri)");
  EGLint major = 0, minor = 0;
  if (!eglInitialize(m_gl->display, &major, &minor)) throw InputError(kWhere, egl_error("eglInitialize"));
  if (!eglBindAPI(EGL_OPENGL_API)) throw InputError(kWhere, egl_error("eglBindAPI(OpenGL)"));
  const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                       EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  m_gl->context = eglCreateContext(m_gl->display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, context_attributes);
  if (m_gl->context == EGL_NO_CONTEXT) throw InputError(kWhere, egl_error("an OpenGL 3.3 core context"));
  if (!eglMakeCurrent(m_gl->display, EGL_NO_SURFACE, EGL_NO_SURFACE, m_gl->context))
    throw InputError(kWhere, egl_error("eglMakeCurrent without a surface"));

  // A multisampled framebuffer to draw into, resolved into a plain one to read back.
  glGenFramebuffers(1, &m_gl->msaa_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, m_gl->msaa_fbo);
  glGenRenderbuffers(1, &m_gl->msaa_color);
  glBindRenderbuffer(GL_RENDERBUFFER, m_gl->msaa_color);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m_gl->msaa_color);
  glGenRenderbuffers(1, &m_gl->msaa_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, m_gl->msaa_depth);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m_gl->msaa_depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) throw InputError(kWhere, "the multisampled framebuffer is incomplete");
  glGenFramebuffers(1, &m_gl->fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, m_gl->fbo);
  glGenRenderbuffers(1, &m_gl->color);
  glBindRenderbuffer(GL_RENDERBUFFER, m_gl->color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m_gl->color);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) throw InputError(kWhere, "the framebuffer is incomplete");

  m_gl->surface_program = program(kSurfaceVs, kSurfaceFs);
  m_gl->flat_program = program(kFlatVs, kFlatFs);
  glGenVertexArrays(1, &m_gl->vao);
  glGenBuffers(3, m_gl->vbo);
  glGenBuffers(1, &m_gl->ebo);
}

OffscreenRenderer::~OffscreenRenderer() {
  if (m_gl->context != EGL_NO_CONTEXT) {
    glDeleteBuffers(3, m_gl->vbo);
    glDeleteBuffers(1, &m_gl->ebo);
    glDeleteVertexArrays(1, &m_gl->vao);
    glDeleteProgram(m_gl->surface_program);
    glDeleteProgram(m_gl->flat_program);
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
  glViewport(0, 0, m_width, m_height);
  const float bg = kRenderBackground / 255.0f;
  glClearColor(bg, bg, bg, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_PROGRAM_POINT_SIZE);
  glEnable(GL_MULTISAMPLE);
  const Eigen::Matrix4f mvp = mvp_of(camera, m_width, m_height);
  const Eigen::Matrix3f rot = eye_basis(camera).cast<float>();
  glBindVertexArray(g.vao);

  auto upload = [&](int slot, const std::vector<float>& data) {
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo[slot]);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), GL_STREAM_DRAW);
    glEnableVertexAttribArray(slot);
    glVertexAttribPointer(slot, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  };
  auto flat3 = [](const std::vector<Vec3>& v) {
    std::vector<float> out;
    out.reserve(3 * v.size());
    for (const Vec3& p : v) out.insert(out.end(), {float(p.x()), float(p.y()), float(p.z())});
    return out;
  };

  auto draw_surface = [&](const SceneSurface& s) {
    if (s.faces.empty()) return;
    // Smooth normals: the area-weighted mean of each vertex's faces.
    std::vector<Vec3> normals(s.vertices.size(), Vec3::Zero());
    for (const Face& f : s.faces) {
      const Vec3 n = (s.vertices[f[1]] - s.vertices[f[0]]).cross(s.vertices[f[2]] - s.vertices[f[0]]);
      for (int v : f) normals[v] += n;
    }
    for (Vec3& n : normals) n = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::UnitZ();
    std::vector<Vec3> colors = s.colors;
    if (colors.size() != s.vertices.size()) colors.assign(s.vertices.size(), s.color);
    upload(0, flat3(s.vertices));
    upload(1, flat3(normals));
    upload(2, flat3(colors));
    glUseProgram(g.surface_program);
    glUniformMatrix4fv(glGetUniformLocation(g.surface_program, "mvp"), 1, GL_FALSE, mvp.data());
    glUniformMatrix3fv(glGetUniformLocation(g.surface_program, "rot"), 1, GL_FALSE, rot.data());
    glUniform1f(glGetUniformLocation(g.surface_program, "alpha"), s.alpha);
    std::vector<unsigned> idx;
    if (s.wireframe) {
      for (const Face& f : s.faces)
        for (int k = 0; k < 3; ++k) idx.insert(idx.end(), {unsigned(f[k]), unsigned(f[(k + 1) % 3])});
    } else {
      for (const Face& f : s.faces) idx.insert(idx.end(), {unsigned(f[0]), unsigned(f[1]), unsigned(f[2])});
    }
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(unsigned)), idx.data(), GL_STREAM_DRAW);
    const bool blend = s.alpha < 1.0f;
    if (blend) {
      glEnable(GL_BLEND);
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      glDepthMask(GL_FALSE);
    }
    glDrawElements(s.wireframe ? GL_LINES : GL_TRIANGLES, static_cast<GLsizei>(idx.size()), GL_UNSIGNED_INT, nullptr);
    if (blend) {
      glDisable(GL_BLEND);
      glDepthMask(GL_TRUE);
    }
    glDisableVertexAttribArray(1);
    glDisableVertexAttribArray(2);
  };
  auto draw_flat = [&](const std::vector<Vec3>& pts, const Vec3& color, GLenum mode, float size) {
    if (pts.empty()) return;
    upload(0, flat3(pts));
    glUseProgram(g.flat_program);
    glUniformMatrix4fv(glGetUniformLocation(g.flat_program, "mvp"), 1, GL_FALSE, mvp.data());
    glUniform3f(glGetUniformLocation(g.flat_program, "color"), float(color.x()), float(color.y()), float(color.z()));
    glUniform1f(glGetUniformLocation(g.flat_program, "point_size"), size);
    glUniform1i(glGetUniformLocation(g.flat_program, "round_points"), mode == GL_POINTS ? 1 : 0);
    glDrawArrays(mode, 0, static_cast<GLsizei>(pts.size()));
  };

  for (const SceneSurface& s : scene.surfaces)
    if (s.alpha >= 1.0f) draw_surface(s);
  for (const SceneLines& l : scene.lines)
    if (!l.on_top) draw_flat(l.points, l.color, GL_LINES, 1.0f);
  for (const ScenePoints& p : scene.points)
    if (!p.on_top) draw_flat(p.points, p.color, GL_POINTS, p.size_px);
  for (const SceneSurface& s : scene.surfaces)
    if (s.alpha < 1.0f) draw_surface(s);
  glDisable(GL_DEPTH_TEST);
  for (const SceneLines& l : scene.lines)
    if (l.on_top) draw_flat(l.points, l.color, GL_LINES, 1.0f);
  for (const ScenePoints& p : scene.points)
    if (p.on_top) draw_flat(p.points, p.color, GL_POINTS, p.size_px);

  glBindFramebuffer(GL_READ_FRAMEBUFFER, g.msaa_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, g.fbo);
  glBlitFramebuffer(0, 0, m_width, m_height, 0, 0, m_width, m_height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, g.fbo);
  std::vector<std::uint8_t> rgba(static_cast<size_t>(m_width) * m_height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, m_width, m_height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  if (glGetError() != GL_NO_ERROR) throw InputError(kWhere, "drawing failed (an OpenGL error)");
  RgbImage out(m_width, m_height);
  for (int y = 0; y < m_height; ++y)  // OpenGL's rows run bottom to top
    for (int x = 0; x < m_width; ++x) {
      const std::uint8_t* p = &rgba[(static_cast<size_t>(m_height - 1 - y) * m_width + x) * 4];
      out.set(x, y, p[0], p[1], p[2]);
    }
  return out;
}

}  // namespace medspring
