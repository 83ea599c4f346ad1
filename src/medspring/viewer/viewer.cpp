#include "medspring/viewer/viewer.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/png.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/interact/interaction.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/realtime/realtime_loop.hpp"
#include "medspring/render/figures.hpp"
#include "medspring/render/scene_drawer.hpp"
#include "medspring/render/slices.hpp"
#include "medspring/scenario/scenario.hpp"

namespace medspring {

namespace {

using SteadyClock = std::chrono::steady_clock;

// One command of a --script file.
//   wait S | grasp POLE|x,y,z | push POLE|x,y,z FX,FY,FZ | drag DX,DY,DZ | probe x,y,z R_MM |
//   release | pause | resume | screenshot FILE | quit      (positions in mm, forces in N)
struct ScriptLine {
  std::string verb, where, arg;
  double seconds = 0;
  int line = 0;
};

Vec3 parse_triplet(const std::string& text, const std::string& where) {
  Vec3 v;
  char c1 = 0, c2 = 0;
  std::istringstream in(text);
  if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',')
    throw InputError(where, "expected x,y,z, got \"" + text + "\"");
  return v;
}

std::vector<ScriptLine> read_script(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("--script " + path, "cannot be read");
  std::vector<ScriptLine> out;
  std::string text;
  for (int n = 1; std::getline(in, text); ++n) {
    if (const auto hash = text.find('#'); hash != std::string::npos) text.resize(hash);
    std::istringstream words(text);
    ScriptLine s;
    s.line = n;
    if (!(words >> s.verb)) continue;
    if (s.verb == "nip") s.verb = "grasp";  // the paper's word, the command's older name
    const std::string where = path + ":" + std::to_string(n);
    if (s.verb == "wait") {
      if (!(words >> s.seconds) || s.seconds < 0)
        throw InputError(where, "expected `wait SECONDS`");
    } else if (s.verb == "grasp" || s.verb == "push" || s.verb == "probe") {
      if (!(words >> s.where)) throw InputError(where, "expected `" + s.verb + " POLE|x,y,z`");
      if (s.verb != "grasp" && !(words >> s.arg))
        throw InputError(where, "expected `" + s.verb + " POLE|x,y,z` and its force or radius");
      if (s.verb == "push") parse_triplet(s.arg, where);
      if (s.verb == "probe") {
        parse_triplet(s.where, where);
        char* end = nullptr;
        s.seconds = std::strtod(s.arg.c_str(), &end);  // the radius (mm)
        if (end == s.arg.c_str() || *end != '\0' || !(s.seconds > 0))
          throw InputError(where, "expected a probe radius in mm, got \"" + s.arg + "\"");
      }
    } else if (s.verb == "drag") {
      if (!(words >> s.arg)) throw InputError(where, "expected `drag DX,DY,DZ` (mm)");
      parse_triplet(s.arg, where);
    } else if (s.verb == "screenshot") {
      if (!(words >> s.arg)) throw InputError(where, "expected `screenshot FILE.png`");
    } else if (s.verb != "release" && s.verb != "pause" && s.verb != "resume" && s.verb != "quit") {
      throw InputError(where,
                       "unknown command \"" + s.verb +
                           "\"; expected wait, grasp, push, drag, probe, release, pause, resume, "
                           "screenshot or quit");
    }
    out.push_back(s);
  }
  return out;
}

// An orbiting orthographic camera shared by every view.
struct Orbit {
  Vec3 center = Vec3::Zero();
  double yaw = 0, pitch = 0;  // radians from the anterior view
  double half_height_mm = 100, depth_mm = 1000;
  Vec3 pan = Vec3::Zero();
  Camera camera() const {
    const Eigen::AngleAxisd turn(yaw, Vec3::UnitZ()), tilt(pitch, Vec3::UnitX());
    Camera c;
    c.view_dir = turn * (tilt * Vec3(0, 1, 0));
    c.up = turn * (tilt * Vec3(0, 0, 1));
    c.center = center + pan;
    c.half_height_mm = half_height_mm;
    c.depth_mm = depth_mm;
    return c;
  }
};

// The surface point under a pixel of a view (nearest hit along the view ray), or -1.
int pick(const SpringModel& m, const Eigen::VectorXd& x, const Camera& cam, double px, double py,
         int w, int h) {
  const Eigen::Matrix3d b = eye_basis(cam);
  const double hh = cam.half_height_mm, hw = hh * w / h;
  const Vec3 origin = cam.center + b.row(0).transpose() * ((2 * px / w - 1) * hw) +
                      b.row(1).transpose() * ((1 - 2 * py / h) * hh) -
                      cam.view_dir.normalized() * cam.depth_mm;
  const Vec3 dir = cam.view_dir.normalized();
  double best = 1e300;
  int hit = -1;
  for (const Face& f : m.surface_faces) {
    const Vec3 a = 1e3 * x.segment<3>(3 * f[0]), e1 = 1e3 * x.segment<3>(3 * f[1]) - a,
               e2 = 1e3 * x.segment<3>(3 * f[2]) - a;
    const Vec3 p = dir.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-12) continue;
    const Vec3 s = origin - a;
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Vec3 q = s.cross(e1);
    const double v = dir.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const double t = e2.dot(q) / det;
    if (t > 0 && t < best) {
      best = t;
      // The corner with the largest barycentric weight: (1 - u - v, u, v).
      const double w0 = 1 - u - v;
      hit = w0 >= u && w0 >= v ? f[0] : (u >= v ? f[1] : f[2]);
    }
  }
  return hit;
}

int point_for(const SpringModel& m, const std::string& where, const std::string& context) {
  if (where.find(',') != std::string::npos)
    return nearest_surface_point(m, 1e-3 * parse_triplet(where, context));
  return extreme_surface_point(m, pole_direction(where, context));
}

// The window and its OpenGL and ImGui contexts, made together and torn down together.
class Window {
 public:
  Window(int width, int height) {
    glfwSetErrorCallback(
        [](int code, const char* text) { logger().debug("glfw error {}: {}", code, text); });
    if (!glfwInit())
      throw InputError("view",
                       "no display to open a window on (is DISPLAY set and the X server "
                       "reachable?); `medspring render` draws the same figures without one");
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_SAMPLES, 4);
    m_window = glfwCreateWindow(width, height, "medspring", nullptr, nullptr);
    if (!m_window) {
      glfwTerminate();
      throw InputError(
          "view", "the display gave no OpenGL 3.3 window; `medspring render` draws without one");
    }
    glfwMakeContextCurrent(m_window);
    glfwSwapInterval(0);  // the frame rate is measured, not capped by the display
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;
    ImGui_ImplGlfw_InitForOpenGL(m_window, true);
    ImGui_ImplOpenGL3_Init("#version 330");
  }
  ~Window() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(m_window);
    glfwTerminate();
  }
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;
  GLFWwindow* get() const { return m_window; }

 private:
  GLFWwindow* m_window = nullptr;
};

// What the panel and the mouse set.
struct Controls {
  int tool = 0;  // 0 grasp, 1 push, 2 probe
  float grasp_radius_mm = 4, push_radius_mm = 10, push_force_n = 1.0f, probe_radius_mm = 5;
  std::array<float, kSpringFamilies> stiffness_factor{}, damping_factor{};
  int iterations = 2, solver = 0;
  float dt_ms = 1;
  bool wireframe = false, interior = true, paused = false, slices = false;
  char scenario_text[256] = "global-force";
};

// The tool the hand holds now, and what is drawn of it.
struct HandState {
  bool acting = false;
  Vec3 drag_mm = Vec3::Zero();
  double probe_depth_mm = 0;
  int acted_point = -1;
  bool probe_shown = false;
  Vec3 probe_center_mm = Vec3::Zero();
  double probe_radius_shown_mm = 5;
};

// The display's frame rate and the simulation's, sampled every half second.
struct FrameTimes {
  int frames_in_window = 0;
  SteadyClock::time_point window_start = SteadyClock::now();
  SteadyClock::time_point started = SteadyClock::now();
  double fps = 0, fps_sum = 0, rate_sum = 0, step_sum = 0;
  int samples = 0;
};

// One viewer session: the loop, the camera, the controls, and a frame at a time.
class ViewerSession {
 public:
  ViewerSession(const ViewerOptions& o, GLFWwindow* window);
  ViewerReport run();

 private:
  void run_script(std::string& pending_screenshot);
  bool run_command(const ScriptLine& s, std::string& pending_screenshot);
  void handle_mouse(const Camera& cam, int vw, int vh, double sx, double sy);
  void start_tool(int view, int point, const Camera& cam);
  void drag_tool(const Camera& cam, const Vec3& move, double dy_mm);
  void handle_keys(std::string& pending_screenshot);
  Scene view_scene(int v, const RealtimeStats& st);
  void add_tool(Scene& scene, const Eigen::VectorXd& x, const Vec3& force) const;
  void draw_panel(const RealtimeStats& st, int vw, double sx, double sy,
                  std::string& pending_screenshot);
  void draw_tool_settings();
  void draw_parameters();
  void draw_buttons(std::string& pending_screenshot);
  void save_screenshot(const std::string& path);
  void count_frame(const RealtimeStats& st);
  ViewerReport finish();

  const ViewerOptions& m_o;
  GLFWwindow* m_window;
  std::vector<ScriptLine> m_script;
  size_t m_script_at = 0;
  SteadyClock::time_point m_script_wait_until = SteadyClock::now();
  RealtimeLoop m_live;
  SceneDrawer m_drawer;
  Orbit m_orbit, m_home;
  Controls m_c;
  HandState m_hand;
  FrameTimes m_times;
  ViewerReport m_report;
  const TriMesh m_probe_mesh = make_icosphere(2, 1.0);
  std::array<int, 3> m_slice_at = {0, 0, 0}, m_cut_at = {-1, -1, -1};
  std::array<SceneImage, 3> m_slice_images;
  double m_last_x = 0, m_last_y = 0;
  bool m_orbiting = false, m_panning = false, m_quit = false;
  std::string m_message;
  std::map<int, bool> m_key_down;
  int m_fw = 0, m_fh = 0;
};

RealtimeOptions loop_options(const ViewerOptions& o) {
  RealtimeOptions ro;
  ro.simulation.solver.kind = o.solver;
  ro.simulation.solver.iterations = o.iterations;
  ro.simulation.dt = o.dt;
  ro.rate_hz = o.rate_hz;
  return ro;
}

ViewerSession::ViewerSession(const ViewerOptions& o, GLFWwindow* window)
    : m_o(o),
      m_window(window),
      m_script(o.script.empty() ? std::vector<ScriptLine>{} : read_script(o.script)),
      m_live(o.models, loop_options(o)) {
  m_live.start();
  Vec3 lo, hi;
  rest_bounds(m_live.model(0), lo, hi, true);
  lo *= 1e3;
  hi *= 1e3;
  glfwGetFramebufferSize(m_window, &m_fw, &m_fh);
  const Camera fitted =
      fit_camera(lo, hi, Vec3(0, 1, 0), Vec3(0, 0, 1),
                 static_cast<double>(m_fw) / m_live.models() / std::max(m_fh, 1), 0.3);
  m_orbit.center = fitted.center;
  m_orbit.half_height_mm = fitted.half_height_mm;
  m_orbit.depth_mm = fitted.depth_mm;
  m_home = m_orbit;
  m_c.stiffness_factor.fill(1.0f);
  m_c.damping_factor.fill(1.0f);
  m_c.iterations = o.iterations;
  m_c.solver = static_cast<int>(o.solver);
  m_c.dt_ms = static_cast<float>(1e3 * o.dt);
  // CT slices: one per axis through the organ's centre, re-cut when a slider moves.
  m_c.slices = static_cast<bool>(o.image);
  if (o.image) {
    const Vec3 ijk = o.image->geometry.lps_to_index(0.5 * (lo + hi));
    for (int a = 0; a < 3; ++a)
      m_slice_at[a] =
          std::clamp(static_cast<int>(std::lround(ijk[a])), 0, o.image->geometry.size[a] - 1);
  }
}

void ViewerSession::save_screenshot(const std::string& path) {
  int w = 0, h = 0;
  glfwGetFramebufferSize(m_window, &w, &h);
  glReadBuffer(GL_BACK);
  write_file_atomic(path, encode_png(read_framebuffer(w, h)));
  logger().info("view: screenshot {}", path);
}

// The script, one command at a time, each after the previous one's wait.
void ViewerSession::run_script(std::string& pending_screenshot) {
  while (m_script_at < m_script.size() && SteadyClock::now() >= m_script_wait_until)
    if (!run_command(m_script[m_script_at++], pending_screenshot)) break;
}

// Runs one script command; false when the frame must be drawn before the next (a screenshot).
bool ViewerSession::run_command(const ScriptLine& s, std::string& pending_screenshot) {
  const std::string where = m_o.script + ":" + std::to_string(s.line);
  const SpringModel& first = m_live.model(0);
  if (s.verb == "wait") {
    m_script_wait_until = SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(
                                                   std::chrono::duration<double>(s.seconds));
  } else if (s.verb == "grasp") {
    m_hand.acted_point = point_for(first, s.where, where);
    m_live.grasp(m_hand.acted_point, 1e-3 * m_c.grasp_radius_mm);
    m_hand.drag_mm.setZero();
  } else if (s.verb == "drag") {
    m_hand.drag_mm = parse_triplet(s.arg, where);
    m_live.steer(1e-3 * m_hand.drag_mm);
  } else if (s.verb == "push") {
    m_hand.acted_point = point_for(first, s.where, where);
    m_live.push(m_hand.acted_point, 1e-3 * m_c.push_radius_mm, parse_triplet(s.arg, where));
  } else if (s.verb == "probe") {
    m_hand.probe_center_mm = parse_triplet(s.where, where);
    m_hand.probe_radius_shown_mm = s.seconds;
    m_hand.probe_shown = true;
    m_live.probe(1e-3 * m_hand.probe_center_mm, 1e-3 * m_hand.probe_radius_shown_mm);
  } else if (s.verb == "release") {
    m_hand.probe_shown = false;
    m_live.release();
  } else if (s.verb == "pause" || s.verb == "resume") {
    m_c.paused = s.verb == "pause";
    m_live.set_paused(m_c.paused);
  } else if (s.verb == "screenshot") {
    pending_screenshot = s.arg;
    return false;  // drawn first, then saved
  } else if (s.verb == "quit") {
    m_quit = true;
  }
  return true;
}

// Ctrl + left button on a surface point: the chosen tool acts there.
void ViewerSession::start_tool(int view, int p, const Camera& cam) {
  m_hand.acting = true;
  m_hand.acted_point = p;
  m_hand.drag_mm.setZero();
  m_hand.probe_depth_mm = 0;
  if (m_c.tool == 0) m_live.grasp(p, 1e-3 * m_c.grasp_radius_mm);
  if (m_c.tool == 1)  // into the surface: along the view
    m_live.push(p, 1e-3 * m_c.push_radius_mm, m_c.push_force_n * cam.view_dir.normalized());
  if (m_c.tool == 2) {
    m_hand.probe_center_mm = 1e3 * m_live.positions(view).segment<3>(3 * p) -
                             m_c.probe_radius_mm * cam.view_dir.normalized();
    m_hand.probe_radius_shown_mm = m_c.probe_radius_mm;
    m_hand.probe_shown = true;
    m_live.probe(1e-3 * m_hand.probe_center_mm, 1e-3 * m_c.probe_radius_mm);
  }
}

// Dragging with the tool held: the forceps follow the mouse in the view's plane; the probe
// goes deeper as the mouse goes up.
void ViewerSession::drag_tool(const Camera& cam, const Vec3& move, double dy_mm) {
  if (m_c.tool == 0) {
    m_hand.drag_mm += move;
    m_live.steer(1e-3 * m_hand.drag_mm);
  } else if (m_c.tool == 2) {
    m_hand.probe_depth_mm = std::max(0.0, m_hand.probe_depth_mm - dy_mm);
    const Vec3 start = m_live.model(0).rest_positions.segment<3>(3 * m_hand.acted_point) * 1e3 -
                       m_c.probe_radius_mm * cam.view_dir.normalized();
    m_hand.probe_center_mm = start + m_hand.probe_depth_mm * cam.view_dir.normalized();
    m_live.steer(1e-3 * m_hand.probe_center_mm);
  }
}

// Mouse: left-drag orbits, right-drag pans, the wheel zooms; Ctrl + left button uses the tool.
void ViewerSession::handle_mouse(const Camera& cam, int vw, int vh, double sx, double sy) {
  double mx = 0, my = 0;
  glfwGetCursorPos(m_window, &mx, &my);
  const double fx = mx * sx, fy = my * sy;
  const bool left = glfwGetMouseButton(m_window, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
  const bool right = glfwGetMouseButton(m_window, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
  const bool ctrl = glfwGetKey(m_window, GLFW_KEY_LEFT_CONTROL) == GLFW_PRESS ||
                    glfwGetKey(m_window, GLFW_KEY_RIGHT_CONTROL) == GLFW_PRESS;
  const double mm_per_px = 2 * m_orbit.half_height_mm / vh;
  const Eigen::Matrix3d b = eye_basis(cam);
  const Vec3 move = b.row(0).transpose() * ((fx - m_last_x) * mm_per_px) -
                    b.row(1).transpose() * ((fy - m_last_y) * mm_per_px);
  ImGuiIO& io = ImGui::GetIO();
  if (!io.WantCaptureMouse) {
    if (left && ctrl && !m_hand.acting) {
      const int view = std::min(m_live.models() - 1, static_cast<int>(fx / vw));
      const int p =
          pick(m_live.model(view), m_live.positions(view), cam, fx - view * vw, fy, vw, vh);
      if (p >= 0) start_tool(view, p, cam);
    } else if (m_hand.acting && left) {
      drag_tool(cam, move, (fy - m_last_y) * mm_per_px);
    } else if (m_hand.acting && !left) {
      m_hand.acting = false;
      m_hand.probe_shown = false;
      m_live.release();
    } else if (left && !m_orbiting) {
      m_orbiting = true;
    } else if (m_orbiting && left) {
      m_orbit.yaw -= 0.01 * (fx - m_last_x);
      m_orbit.pitch = std::clamp(m_orbit.pitch - 0.01 * (fy - m_last_y), -1.5, 1.5);
    }
    if (!left) m_orbiting = false;
    if (right && m_panning) m_orbit.pan -= move;
    m_panning = right;
    if (io.MouseWheel != 0) m_orbit.half_height_mm *= std::pow(0.9, io.MouseWheel);
  }
  m_last_x = fx;
  m_last_y = fy;
}

// Keys act once per press (GLFW reports state; the edges are ours).
void ViewerSession::handle_keys(std::string& pending_screenshot) {
  auto pressed = [&](int key) {
    const bool down = glfwGetKey(m_window, key) == GLFW_PRESS;
    const bool was = m_key_down[key];
    m_key_down[key] = down;
    return down && !was && !ImGui::GetIO().WantCaptureKeyboard;
  };
  if (pressed(GLFW_KEY_SPACE)) m_live.set_paused(m_c.paused = !m_c.paused);
  if (pressed(GLFW_KEY_N)) m_live.step_once();
  if (pressed(GLFW_KEY_R)) m_live.reset();
  if (pressed(GLFW_KEY_W)) m_c.wireframe = !m_c.wireframe;
  if (pressed(GLFW_KEY_I)) m_c.interior = !m_c.interior;
  if (pressed(GLFW_KEY_S)) pending_screenshot = "medspring-screenshot.png";
  if (pressed(GLFW_KEY_ESCAPE)) m_quit = true;
}

// The tool and the reaction force on it: 5 mm per newton, at most 25 mm.
void ViewerSession::add_tool(Scene& scene, const Eigen::VectorXd& x, const Vec3& force) const {
  ScenePoints tip;
  tip.points = {1e3 * x.segment<3>(3 * m_hand.acted_point)};
  tip.color = Vec3(0.9, 0.1, 0.1);
  tip.size_px = 10;
  tip.on_top = true;
  scene.points.push_back(tip);
  SceneLines arrow;
  arrow.color = Vec3(0.85, 0.1, 0.1);
  arrow.on_top = true;
  arrow.points = {tip.points[0],
                  tip.points[0] + std::min(5.0, 25.0 / std::max(force.norm(), 1e-9)) * force};
  scene.lines.push_back(arrow);
}

// Model v coloured by displacement (blue at 20 mm), with the CT's slices, the interior, the
// probe and the tool's force as the controls say.
Scene ViewerSession::view_scene(int v, const RealtimeStats& st) {
  const SpringModel& m = m_live.model(v);
  const Eigen::VectorXd x = m_live.positions(v);
  const bool slices = m_c.slices && m_o.image,
             inside = m_c.interior && m.num_points() > m.surface_points;
  Scene scene;
  for (int a = 0; slices && a < 3; ++a) {
    if (m_cut_at[a] != m_slice_at[a]) {
      m_slice_images[a] = volume_slice(*m_o.image, a, m_slice_at[a]);
      m_cut_at[a] = m_slice_at[a];
    }
    scene.images.push_back(m_slice_images[a]);
  }
  SceneSurface s = displaced_surface(m, x, 0.020);  // blue at 20 mm
  if (inside) s.alpha = 0.55f;
  scene.surfaces.push_back(s);
  if (m_c.wireframe) {
    SceneSurface e = s;
    e.wireframe = true;
    e.colors.clear();
    e.color = Vec3(0.3, 0.2, 0.15);
    e.alpha = 0.5f;
    scene.surfaces.push_back(e);
  }
  if (inside) add_interior(scene, m, x);
  if (m_hand.probe_shown) {  // the probe: a sphere where the hand holds it
    SceneSurface ball;
    for (const Vec3& p : m_probe_mesh.vertices)
      ball.vertices.push_back(m_hand.probe_center_mm + m_hand.probe_radius_shown_mm * p);
    ball.faces = m_probe_mesh.faces;
    ball.color = Vec3(0.6, 0.6, 0.65);
    scene.surfaces.push_back(ball);
  }
  for (int a = 0; slices && a < 3; ++a) {  // the surface's outline where it meets each slice
    Vec3 point, normal;
    slice_plane(*m_o.image, a, m_slice_at[a], point, normal);
    SceneLines outline = plane_cut(s.vertices, s.faces, point, normal);
    outline.color = Vec3(1.0, 0.85, 0.1);
    outline.on_top = true;
    scene.lines.push_back(outline);
  }
  const Vec3 force = v < static_cast<int>(st.tool_force.size()) ? st.tool_force[v] : Vec3::Zero();
  if (m_hand.acted_point >= 0 && (m_hand.acting || !force.isZero())) add_tool(scene, x, force);
  return scene;
}

void ViewerSession::draw_tool_settings() {
  ImGui::Text("Ctrl + left button:");
  ImGui::RadioButton("grasp", &m_c.tool, 0);
  ImGui::SameLine();
  ImGui::RadioButton("push", &m_c.tool, 1);
  ImGui::SameLine();
  ImGui::RadioButton("probe", &m_c.tool, 2);
  if (m_c.tool == 0) ImGui::SliderFloat("jaw radius (mm)", &m_c.grasp_radius_mm, 1, 15);
  if (m_c.tool == 1) {
    ImGui::SliderFloat("push radius (mm)", &m_c.push_radius_mm, 2, 40);
    ImGui::SliderFloat("push force (N)", &m_c.push_force_n, 0.05f, 20, "%.2f",
                       ImGuiSliderFlags_Logarithmic);
  }
  if (m_c.tool == 2) ImGui::SliderFloat("probe radius (mm)", &m_c.probe_radius_mm, 1, 15);
}

// Each family's stiffness and damping factors, and the solver.
void ViewerSession::draw_parameters() {
  const SpringModel& first = m_live.model(0);
  bool rebuild = false;
  if (ImGui::CollapsingHeader("stiffness and damping (x the model's)")) {
    for (int f = 0; f < kSpringFamilies; ++f) {
      if (first.families[f].stiffness <= 0 && first.families[f].damping <= 0) continue;
      const std::string k = std::string("k ") + family_name(static_cast<SpringFamily>(f)),
                        c = std::string("c ") + family_name(static_cast<SpringFamily>(f));
      rebuild |= ImGui::SliderFloat(k.c_str(), &m_c.stiffness_factor[f], 0.05f, 20, "%.2f",
                                    ImGuiSliderFlags_Logarithmic);
      rebuild |= ImGui::SliderFloat(c.c_str(), &m_c.damping_factor[f], 0.05f, 20, "%.2f",
                                    ImGuiSliderFlags_Logarithmic);
    }
  }
  if (rebuild) {
    std::array<double, kSpringFamilies> k, c;
    for (int f = 0; f < kSpringFamilies; ++f) {
      k[f] = m_c.stiffness_factor[f];
      c[f] = m_c.damping_factor[f];
    }
    m_live.set_family_factors(k, c);
  }
  const char* solvers[] = {"symplectic", "implicit", "projective"};
  bool resolve = ImGui::Combo("solver", &m_c.solver, solvers, 3);
  resolve |= ImGui::SliderInt("iterations", &m_c.iterations, 1, 30);
  resolve |= ImGui::SliderFloat("step (ms)", &m_c.dt_ms, 0.1f, 33.3f, "%.2f",
                                ImGuiSliderFlags_Logarithmic);
  if (resolve)
    m_live.set_solver(static_cast<SolverKind>(m_c.solver), m_c.iterations, 1e-3 * m_c.dt_ms);
}

void ViewerSession::draw_buttons(std::string& pending_screenshot) {
  if (ImGui::Button(m_c.paused ? "run" : "pause")) m_live.set_paused(m_c.paused = !m_c.paused);
  ImGui::SameLine();
  if (ImGui::Button("step")) m_live.step_once();
  ImGui::SameLine();
  if (ImGui::Button("reset")) m_live.reset();
  ImGui::SameLine();
  if (ImGui::Button("view")) m_orbit = m_home;
  ImGui::Checkbox("wireframe", &m_c.wireframe);
  ImGui::SameLine();
  ImGui::Checkbox("interior", &m_c.interior);
  if (m_o.image) {
    ImGui::SameLine();
    ImGui::Checkbox("CT slices", &m_c.slices);
    const char* names[] = {"sagittal (i)", "coronal (j)", "axial (k)"};
    for (int a = 0; m_c.slices && a < 3; ++a)
      ImGui::SliderInt(names[a], &m_slice_at[a], 0, m_o.image->geometry.size[a] - 1);
  }
  ImGui::InputText("scenario", m_c.scenario_text, sizeof m_c.scenario_text);
  if (ImGui::Button("play scenario")) {
    try {
      m_live.play(load_scenario(m_c.scenario_text, m_live.model(0)));
      m_message.clear();
    } catch (const std::exception& e) {
      m_message = e.what();
    }
  }
  ImGui::SameLine();
  if (ImGui::Button("screenshot")) pending_screenshot = "medspring-screenshot.png";
}

// The models' names under their views, and the panel: rates, forces, tools, parameters.
void ViewerSession::draw_panel(const RealtimeStats& st, int vw, double sx, double sy,
                               std::string& pending_screenshot) {
  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  const auto name = [&](int v) {
    return v < static_cast<int>(m_o.names.size()) ? m_o.names[v] : "model " + std::to_string(v);
  };
  for (int v = 0; v < m_live.models(); ++v)
    ImGui::GetForegroundDrawList()->AddText(
        ImVec2(static_cast<float>((v * vw + 10) / sx), static_cast<float>(m_fh / sy - 24)),
        IM_COL32(20, 20, 20, 255), name(v).c_str());
  ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
  ImGui::Begin("medspring", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
  ImGui::Text("simulation %.0f Hz, step %.0f us, t = %.2f s", st.rate_hz, st.step_us, st.sim_time);
  ImGui::Text("display %.0f frames/s", m_times.fps);
  for (int v = 0; v < m_live.models() && v < static_cast<int>(st.tool_force.size()); ++v)
    ImGui::Text("tool force on %s: %.3f N",
                v < static_cast<int>(m_o.names.size()) ? m_o.names[v].c_str() : "model",
                st.tool_force[v].norm());
  if (!st.error.empty())
    ImGui::TextColored(ImVec4(0.8f, 0.1f, 0.1f, 1), "stopped: %s", st.error.c_str());
  if (!m_message.empty()) ImGui::TextWrapped("%s", m_message.c_str());
  ImGui::Separator();
  draw_tool_settings();
  ImGui::Separator();
  draw_parameters();
  ImGui::Separator();
  draw_buttons(pending_screenshot);
  ImGui::End();
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

void ViewerSession::count_frame(const RealtimeStats& st) {
  ++m_report.frames;
  ++m_times.frames_in_window;
  const double window_s =
      std::chrono::duration<double>(SteadyClock::now() - m_times.window_start).count();
  if (window_s < 0.5) return;
  m_times.fps = m_times.frames_in_window / window_s;
  m_times.frames_in_window = 0;
  m_times.window_start = SteadyClock::now();
  if (!m_c.paused && st.rate_hz > 0) {
    m_times.fps_sum += m_times.fps;
    m_times.rate_sum += st.rate_hz;
    m_times.step_sum += st.step_us;
    ++m_times.samples;
  }
}

ViewerReport ViewerSession::run() {
  while (!glfwWindowShouldClose(m_window) && !m_quit) {
    glfwPollEvents();
    glfwGetFramebufferSize(m_window, &m_fw, &m_fh);
    const int views = m_live.models();
    const int vw = std::max(1, m_fw / views), vh = std::max(1, m_fh);
    int ww = 0, wh = 0;
    glfwGetWindowSize(m_window, &ww, &wh);
    const double sx = ww > 0 ? static_cast<double>(m_fw) / ww : 1,
                 sy = wh > 0 ? static_cast<double>(m_fh) / wh : 1;
    std::string pending_screenshot;
    run_script(pending_screenshot);
    handle_mouse(m_orbit.camera(), vw, vh, sx, sy);
    handle_keys(pending_screenshot);
    const Camera cam = m_orbit.camera();
    glViewport(0, 0, m_fw, m_fh);
    glClearColor(0.93f, 0.93f, 0.93f, 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const RealtimeStats st = m_live.stats();
    for (int v = 0; v < views; ++v)
      m_drawer.draw(view_scene(v, st), cam, v * vw, 0, vw, vh, Vec3(0.93, 0.93, 0.93));
    draw_panel(st, vw, sx, sy, pending_screenshot);
    if (!pending_screenshot.empty()) save_screenshot(pending_screenshot);
    if (!m_o.screenshot.empty() && m_report.frames == 30) {
      save_screenshot(m_o.screenshot);
      m_quit = true;
    }
    glfwSwapBuffers(m_window);
    count_frame(st);
  }
  return finish();
}

ViewerReport ViewerSession::finish() {
  const RealtimeStats st = m_live.stats();
  m_report.steps = st.steps;
  if (m_times.samples > 0) {
    m_report.frames_per_second = m_times.fps_sum / m_times.samples;
    m_report.sim_rate_hz = m_times.rate_sum / m_times.samples;
    m_report.step_us = m_times.step_sum / m_times.samples;
  } else {
    const double s = std::chrono::duration<double>(SteadyClock::now() - m_times.started).count();
    m_report.frames_per_second = m_report.frames / std::max(s, 1e-9);
    m_report.sim_rate_hz = st.steps / std::max(s, 1e-9);
    m_report.step_us = st.step_us;
  }
  return m_report;
}

}  // namespace

ViewerReport run_viewer(const ViewerOptions& o) {
  if (o.models.empty()) throw InputError("view", "no model to show");
  if (!o.script.empty()) read_script(o.script);  // a bad script stops here, before any window
  Window window(o.width, o.height);
  ViewerSession session(o, window.get());  // the loop and the GL objects go before the window
  return session.run();
}

}  // namespace medspring
