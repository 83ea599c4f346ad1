#include "medspring/render/scene_drawer.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "medspring/core/error.hpp"

namespace medspring {

namespace {

constexpr const char* kWhere = "OpenGL";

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

const char* kImageVs = R"(#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 uv;
uniform mat4 mvp;
out vec2 t;
void main() {
  gl_Position = mvp * vec4(pos, 1.0);
  t = uv.xy;
})";

const char* kImageFs = R"(#version 330 core
in vec2 t;
uniform sampler2D image;
out vec4 frag;
void main() { frag = vec4(texture(image, t).rgb, 1.0); })";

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

}  // namespace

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

namespace {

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

}  // namespace

Camera fit_camera(const Vec3& lo, const Vec3& hi, const Vec3& view_dir, const Vec3& up,
                  double aspect, double margin) {
  Camera c;
  c.center = 0.5 * (lo + hi);
  c.view_dir = view_dir.normalized();
  c.up = up;
  const Eigen::Matrix3d b = eye_basis(c);
  // The box's extent across the image, from its corners.
  double ex = 0, ey = 0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                      (k & 4) ? hi.z() : lo.z());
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

RgbImage read_framebuffer(int w, int h) {
  std::vector<std::uint8_t> rgba(static_cast<size_t>(w) * h * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  RgbImage out(w, h);
  for (int y = 0; y < h; ++y)  // OpenGL's rows run bottom to top
    for (int x = 0; x < w; ++x) {
      const std::uint8_t* p = &rgba[(static_cast<size_t>(h - 1 - y) * w + x) * 4];
      out.set(x, y, p[0], p[1], p[2]);
    }
  return out;
}

SceneDrawer::SceneDrawer() {
  m_surface_program = program(kSurfaceVs, kSurfaceFs);
  m_flat_program = program(kFlatVs, kFlatFs);
  m_image_program = program(kImageVs, kImageFs);
  glGenTextures(1, &m_texture);
  glGenVertexArrays(1, &m_vao);
  glGenBuffers(3, m_vbo);
  glGenBuffers(1, &m_ebo);
}

SceneDrawer::~SceneDrawer() {
  glDeleteBuffers(3, m_vbo);
  glDeleteBuffers(1, &m_ebo);
  glDeleteVertexArrays(1, &m_vao);
  glDeleteProgram(m_surface_program);
  glDeleteProgram(m_flat_program);
  glDeleteProgram(m_image_program);
  glDeleteTextures(1, &m_texture);
}

namespace {

// What one draw call needs of the drawer: its buffers and programs, and the camera's matrices.
struct DrawContext {
  const unsigned* vbo;
  unsigned ebo, surface_program, flat_program, image_program, texture;
  Eigen::Matrix4f mvp;
  Eigen::Matrix3f rot;
};

void upload(const DrawContext& c, int slot, const std::vector<float>& data) {
  glBindBuffer(GL_ARRAY_BUFFER, c.vbo[slot]);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(),
               GL_STREAM_DRAW);
  glEnableVertexAttribArray(slot);
  glVertexAttribPointer(slot, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
}

std::vector<float> flat3(const std::vector<Vec3>& v) {
  std::vector<float> out;
  out.reserve(3 * v.size());
  for (const Vec3& p : v) out.insert(out.end(), {float(p.x()), float(p.y()), float(p.z())});
  return out;
}

// Smooth normals: the area-weighted mean of each vertex's faces.
std::vector<Vec3> vertex_normals(const SceneSurface& s) {
  std::vector<Vec3> normals(s.vertices.size(), Vec3::Zero());
  for (const Face& f : s.faces) {
    const Vec3 n = (s.vertices[f[1]] - s.vertices[f[0]]).cross(s.vertices[f[2]] - s.vertices[f[0]]);
    for (int v : f) normals[v] += n;
  }
  for (Vec3& n : normals) n = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::UnitZ();
  return normals;
}

void draw_surface(const DrawContext& c, const SceneSurface& s) {
  if (s.faces.empty()) return;
  std::vector<Vec3> colors = s.colors;
  if (colors.size() != s.vertices.size()) colors.assign(s.vertices.size(), s.color);
  upload(c, 0, flat3(s.vertices));
  upload(c, 1, flat3(vertex_normals(s)));
  upload(c, 2, flat3(colors));
  glUseProgram(c.surface_program);
  glUniformMatrix4fv(glGetUniformLocation(c.surface_program, "mvp"), 1, GL_FALSE, c.mvp.data());
  glUniformMatrix3fv(glGetUniformLocation(c.surface_program, "rot"), 1, GL_FALSE, c.rot.data());
  glUniform1f(glGetUniformLocation(c.surface_program, "alpha"), s.alpha);
  std::vector<unsigned> idx;
  for (const Face& f : s.faces)
    if (s.wireframe)
      for (int k = 0; k < 3; ++k) idx.insert(idx.end(), {unsigned(f[k]), unsigned(f[(k + 1) % 3])});
    else
      idx.insert(idx.end(), {unsigned(f[0]), unsigned(f[1]), unsigned(f[2])});
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, c.ebo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(unsigned)),
               idx.data(), GL_STREAM_DRAW);
  const bool blend = s.alpha < 1.0f;
  if (blend) {
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
  }
  glDrawElements(s.wireframe ? GL_LINES : GL_TRIANGLES, static_cast<GLsizei>(idx.size()),
                 GL_UNSIGNED_INT, nullptr);
  if (blend) {
    glDisable(GL_BLEND);
    glDepthMask(GL_TRUE);
  }
  glDisableVertexAttribArray(1);
  glDisableVertexAttribArray(2);
}

void draw_flat(const DrawContext& c, const std::vector<Vec3>& pts, const Vec3& color, GLenum mode,
               float size) {
  if (pts.empty()) return;
  upload(c, 0, flat3(pts));
  glUseProgram(c.flat_program);
  glUniformMatrix4fv(glGetUniformLocation(c.flat_program, "mvp"), 1, GL_FALSE, c.mvp.data());
  glUniform3f(glGetUniformLocation(c.flat_program, "color"), float(color.x()), float(color.y()),
              float(color.z()));
  glUniform1f(glGetUniformLocation(c.flat_program, "point_size"), size);
  glUniform1i(glGetUniformLocation(c.flat_program, "round_points"), mode == GL_POINTS ? 1 : 0);
  glDrawArrays(mode, 0, static_cast<GLsizei>(pts.size()));
}

void draw_image(const DrawContext& c, const SceneImage& im) {
  if (im.width <= 0 || im.height <= 0 ||
      im.rgb.size() != static_cast<size_t>(im.width) * im.height * 3)
    return;
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, c.texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, im.width, im.height, 0, GL_RGB, GL_UNSIGNED_BYTE,
               im.rgb.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  // Two triangles; texture rows run top to bottom like the image's.
  const Vec3 a = im.corner, b = im.corner + im.u, cc = im.corner + im.u + im.v,
             d = im.corner + im.v;
  upload(c, 0, flat3({a, b, cc, a, cc, d}));
  upload(c, 1,
         flat3({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 0, 0), Vec3(1, 1, 0),
                Vec3(0, 1, 0)}));
  glUseProgram(c.image_program);
  glUniformMatrix4fv(glGetUniformLocation(c.image_program, "mvp"), 1, GL_FALSE, c.mvp.data());
  glUniform1i(glGetUniformLocation(c.image_program, "image"), 0);
  glDrawArrays(GL_TRIANGLES, 0, 6);
  glDisableVertexAttribArray(1);
}

// Lines and points, those drawn over everything or the others.
void draw_marks(const DrawContext& c, const Scene& scene, bool on_top) {
  for (const SceneLines& l : scene.lines)
    if (l.on_top == on_top) draw_flat(c, l.points, l.color, GL_LINES, 1.0f);
  for (const ScenePoints& p : scene.points)
    if (p.on_top == on_top) draw_flat(c, p.points, p.color, GL_POINTS, p.size_px);
}

}  // namespace

void SceneDrawer::draw(const Scene& scene, const Camera& camera, int x, int y, int w, int h,
                       const Vec3& background) {
  glViewport(x, y, w, h);
  glScissor(x, y, w, h);
  glEnable(GL_SCISSOR_TEST);
  glClearColor(float(background.x()), float(background.y()), float(background.z()), 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glDisable(GL_SCISSOR_TEST);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_PROGRAM_POINT_SIZE);
  glEnable(GL_MULTISAMPLE);
  const DrawContext c{
      m_vbo,           m_ebo,     m_surface_program,    m_flat_program,
      m_image_program, m_texture, mvp_of(camera, w, h), eye_basis(camera).cast<float>()};
  glBindVertexArray(m_vao);
  for (const SceneImage& im : scene.images) draw_image(c, im);
  for (const SceneSurface& s : scene.surfaces)  // opaque first, then the see-through over them
    if (s.alpha >= 1.0f) draw_surface(c, s);
  draw_marks(c, scene, false);
  for (const SceneSurface& s : scene.surfaces)
    if (s.alpha < 1.0f) draw_surface(c, s);
  glDisable(GL_DEPTH_TEST);
  draw_marks(c, scene, true);
  glEnable(GL_DEPTH_TEST);
  glBindVertexArray(0);
}

}  // namespace medspring
