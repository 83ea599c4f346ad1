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

}  // namespace

ViewerReport run_viewer(const ViewerOptions& o) {
  if (o.models.empty()) throw InputError("view", "no model to show");
  const std::vector<ScriptLine> script =
      o.script.empty() ? std::vector<ScriptLine>{} : read_script(o.script);
  glfwSetErrorCallback(
      [](int code, const char* text) { logger().debug("glfw error {}: {}", code, text); });
  if (!glfwInit())
    throw InputError("view",
                     "no display to open a window on (is DISPLAY set and the X server reachable?); "
                     "`medspring render` draws the same figures without one");
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_SAMPLES, 4);
  GLFWwindow* window = glfwCreateWindow(o.width, o.height, "medspring", nullptr, nullptr);
  if (!window) {
    glfwTerminate();
    throw InputError("view",
                     "the display gave no OpenGL 3.3 window; `medspring render` draws without one");
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(0);  // the frame rate is measured, not capped by the display
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330");

  ViewerReport report;
  {
    SceneDrawer drawer;
    RealtimeOptions ro;
    ro.simulation.solver.kind = o.solver;
    ro.simulation.solver.iterations = o.iterations;
    ro.simulation.dt = o.dt;
    ro.rate_hz = o.rate_hz;
    RealtimeLoop live(o.models, ro);
    live.start();
    const SpringModel& first = live.model(0);
    Vec3 lo, hi;
    rest_bounds(first, lo, hi, true);
    lo *= 1e3;
    hi *= 1e3;
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window, &fw, &fh);
    const int views = live.models();
    const Camera fitted = fit_camera(lo, hi, Vec3(0, 1, 0), Vec3(0, 0, 1),
                                     static_cast<double>(fw) / views / std::max(fh, 1), 0.3);
    Orbit orbit;
    orbit.center = fitted.center;
    orbit.half_height_mm = fitted.half_height_mm;
    orbit.depth_mm = fitted.depth_mm;
    const Orbit home = orbit;

    // UI state.
    int tool = 0;  // 0 grasp, 1 push, 2 probe
    float grasp_radius_mm = 4, push_radius_mm = 10, push_force_n = 1.0f, probe_radius_mm = 5;
    std::array<float, kSpringFamilies> stiffness_factor, damping_factor;
    stiffness_factor.fill(1.0f);
    damping_factor.fill(1.0f);
    int iterations = o.iterations, solver = static_cast<int>(o.solver);
    float dt_ms = static_cast<float>(1e3 * o.dt);
    bool wireframe = false, interior = true, paused = false, acting = false;
    Vec3 drag_mm = Vec3::Zero();
    double probe_depth_mm = 0;
    int acted_point = -1;
    char scenario_text[256] = "global-force";
    double last_x = 0, last_y = 0;
    bool orbiting = false, panning = false;
    std::string message;
    std::map<int, bool> key_down;
    const TriMesh probe_mesh = make_icosphere(2, 1.0);
    bool probe_shown = false;
    Vec3 probe_center_mm = Vec3::Zero();
    double probe_radius_shown_mm = 5;
    // CT slices: one per axis through the organ's centre, re-cut when a slider moves.
    bool slices = static_cast<bool>(o.image);
    std::array<int, 3> slice_at = {0, 0, 0}, cut_at = {-1, -1, -1};
    std::array<SceneImage, 3> slice_images;
    if (o.image) {
      const Vec3 ijk = o.image->geometry.lps_to_index(0.5 * (lo + hi));
      for (int a = 0; a < 3; ++a)
        slice_at[a] =
            std::clamp(static_cast<int>(std::lround(ijk[a])), 0, o.image->geometry.size[a] - 1);
    }

    size_t script_at = 0;
    auto script_wait_until = SteadyClock::now();
    int frames_in_window = 0;
    auto window_start = SteadyClock::now();
    double fps = 0, fps_sum = 0, rate_sum = 0, step_sum = 0;
    int samples = 0;
    bool quit = false;
    const auto started = SteadyClock::now();

    auto save_screenshot = [&](const std::string& path) {
      int w = 0, h = 0;
      glfwGetFramebufferSize(window, &w, &h);
      glReadBuffer(GL_BACK);
      write_file_atomic(path, encode_png(read_framebuffer(w, h)));
      logger().info("view: screenshot {}", path);
    };

    while (!glfwWindowShouldClose(window) && !quit) {
      glfwPollEvents();
      glfwGetFramebufferSize(window, &fw, &fh);
      const int vw = std::max(1, fw / views), vh = std::max(1, fh);
      Camera cam = orbit.camera();
      ImGuiIO& io = ImGui::GetIO();

      // The script, one command at a time, each after the previous one's wait.
      std::string pending_screenshot;
      while (script_at < script.size() && SteadyClock::now() >= script_wait_until) {
        const ScriptLine& s = script[script_at++];
        const std::string where = o.script + ":" + std::to_string(s.line);
        if (s.verb == "wait") {
          script_wait_until =
              SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(
                                       std::chrono::duration<double>(s.seconds));
        } else if (s.verb == "grasp") {
          acted_point = point_for(first, s.where, where);
          live.grasp(acted_point, 1e-3 * grasp_radius_mm);
          drag_mm.setZero();
        } else if (s.verb == "drag") {
          drag_mm = parse_triplet(s.arg, where);
          live.steer(1e-3 * drag_mm);
        } else if (s.verb == "push") {
          acted_point = point_for(first, s.where, where);
          live.push(acted_point, 1e-3 * push_radius_mm, parse_triplet(s.arg, where));
        } else if (s.verb == "probe") {
          probe_center_mm = parse_triplet(s.where, where);
          probe_radius_shown_mm = s.seconds;
          probe_shown = true;
          live.probe(1e-3 * probe_center_mm, 1e-3 * probe_radius_shown_mm);
        } else if (s.verb == "release") {
          probe_shown = false;
          live.release();
        } else if (s.verb == "pause" || s.verb == "resume") {
          paused = s.verb == "pause";
          live.set_paused(paused);
        } else if (s.verb == "screenshot") {
          pending_screenshot = s.arg;
          break;  // drawn first, then saved
        } else if (s.verb == "quit") {
          quit = true;
        }
      }

      // Mouse: orbit, pan, zoom; Ctrl + left button uses the tool.
      double mx = 0, my = 0;
      glfwGetCursorPos(window, &mx, &my);
      int ww = 0, wh = 0;
      glfwGetWindowSize(window, &ww, &wh);
      const double sx = ww > 0 ? static_cast<double>(fw) / ww : 1,
                   sy = wh > 0 ? static_cast<double>(fh) / wh : 1;
      const double fx = mx * sx, fy = my * sy;
      const bool left = glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
      const bool right = glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
      const bool ctrl = glfwGetKey(window, GLFW_KEY_LEFT_CONTROL) == GLFW_PRESS ||
                        glfwGetKey(window, GLFW_KEY_RIGHT_CONTROL) == GLFW_PRESS;
      const double mm_per_px = 2 * orbit.half_height_mm / vh;
      if (!io.WantCaptureMouse) {
        if (left && ctrl && !acting) {
          const int view = std::min(views - 1, static_cast<int>(fx / vw));
          const int p =
              pick(live.model(view), live.positions(view), cam, fx - view * vw, fy, vw, vh);
          if (p >= 0) {
            acting = true;
            acted_point = p;
            drag_mm.setZero();
            probe_depth_mm = 0;
            if (tool == 0) live.grasp(p, 1e-3 * grasp_radius_mm);
            if (tool == 1) {
              // Into the surface: along the view.
              live.push(p, 1e-3 * push_radius_mm, push_force_n * cam.view_dir.normalized());
            }
            if (tool == 2) {
              probe_center_mm = 1e3 * live.positions(view).segment<3>(3 * p) -
                                probe_radius_mm * cam.view_dir.normalized();
              probe_radius_shown_mm = probe_radius_mm;
              probe_shown = true;
              live.probe(1e-3 * probe_center_mm, 1e-3 * probe_radius_mm);
            }
          }
        } else if (acting && left) {
          const Eigen::Matrix3d b = eye_basis(cam);
          const Vec3 move = b.row(0).transpose() * ((fx - last_x) * mm_per_px) -
                            b.row(1).transpose() * ((fy - last_y) * mm_per_px);
          if (tool == 0) {
            drag_mm += move;
            live.steer(1e-3 * drag_mm);
          } else if (tool == 2) {
            probe_depth_mm = std::max(0.0, probe_depth_mm - (fy - last_y) * mm_per_px);
            const Vec3 start = live.model(0).rest_positions.segment<3>(3 * acted_point) * 1e3 -
                               probe_radius_mm * cam.view_dir.normalized();
            probe_center_mm = start + probe_depth_mm * cam.view_dir.normalized();
            live.steer(1e-3 * probe_center_mm);
          }
        } else if (acting && !left) {
          acting = false;
          probe_shown = false;
          live.release();
        } else if (left && !orbiting) {
          orbiting = true;
        } else if (orbiting && left) {
          orbit.yaw -= 0.01 * (fx - last_x);
          orbit.pitch = std::clamp(orbit.pitch - 0.01 * (fy - last_y), -1.5, 1.5);
        }
        if (!left) orbiting = false;
        if (right && panning) {
          const Eigen::Matrix3d b = eye_basis(cam);
          orbit.pan -= b.row(0).transpose() * ((fx - last_x) * mm_per_px) -
                       b.row(1).transpose() * ((fy - last_y) * mm_per_px);
        }
        panning = right;
        if (io.MouseWheel != 0) orbit.half_height_mm *= std::pow(0.9, io.MouseWheel);
      }
      last_x = fx;
      last_y = fy;
      // Keys act once per press (GLFW reports state; the edges are ours).
      auto pressed = [&](int key) {
        const bool down = glfwGetKey(window, key) == GLFW_PRESS;
        const bool was = key_down[key];
        key_down[key] = down;
        return down && !was && !io.WantCaptureKeyboard;
      };
      if (pressed(GLFW_KEY_SPACE)) live.set_paused(paused = !paused);
      if (pressed(GLFW_KEY_N)) live.step_once();
      if (pressed(GLFW_KEY_R)) live.reset();
      if (pressed(GLFW_KEY_W)) wireframe = !wireframe;
      if (pressed(GLFW_KEY_I)) interior = !interior;
      if (pressed(GLFW_KEY_S)) pending_screenshot = "medspring-screenshot.png";
      if (pressed(GLFW_KEY_ESCAPE)) quit = true;
      cam = orbit.camera();

      // Draw each model in its view, coloured by displacement (blue at 20 mm).
      glViewport(0, 0, fw, fh);
      glClearColor(0.93f, 0.93f, 0.93f, 1);
      glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
      const RealtimeStats st = live.stats();
      for (int v = 0; v < views; ++v) {
        const SpringModel& m = live.model(v);
        const Eigen::VectorXd x = live.positions(v);
        Scene scene;
        if (slices && o.image) {
          for (int a = 0; a < 3; ++a) {
            if (cut_at[a] != slice_at[a]) {
              slice_images[a] = volume_slice(*o.image, a, slice_at[a]);
              cut_at[a] = slice_at[a];
            }
            scene.images.push_back(slice_images[a]);
          }
        }
        SceneSurface s = displaced_surface(m, x, 0.020);  // blue at 20 mm
        if (interior && m.num_points() > m.surface_points) s.alpha = 0.55f;
        scene.surfaces.push_back(s);
        if (wireframe) {
          SceneSurface e = s;
          e.wireframe = true;
          e.colors.clear();
          e.color = Vec3(0.3, 0.2, 0.15);
          e.alpha = 0.5f;
          scene.surfaces.push_back(e);
        }
        if (interior && m.num_points() > m.surface_points) add_interior(scene, m, x);
        if (probe_shown) {
          // The probe: a sphere where the hand holds it.
          SceneSurface ball;
          for (const Vec3& p : probe_mesh.vertices)
            ball.vertices.push_back(probe_center_mm + probe_radius_shown_mm * p);
          ball.faces = probe_mesh.faces;
          ball.color = Vec3(0.6, 0.6, 0.65);
          scene.surfaces.push_back(ball);
        }
        const Vec3 force =
            v < static_cast<int>(st.tool_force.size()) ? st.tool_force[v] : Vec3::Zero();
        if (slices && o.image) {
          // The surface's outline in each slice, where the segmentation meets the CT.
          for (int a = 0; a < 3; ++a) {
            Vec3 point, normal;
            slice_plane(*o.image, a, slice_at[a], point, normal);
            SceneLines outline = plane_cut(s.vertices, s.faces, point, normal);
            outline.color = Vec3(1.0, 0.85, 0.1);
            outline.on_top = true;
            scene.lines.push_back(outline);
          }
        }
        if (acted_point >= 0 && (acting || !force.isZero())) {
          // The tool and the reaction force on it: 5 mm per newton, at most 25 mm.
          ScenePoints tip;
          tip.points = {1e3 * x.segment<3>(3 * acted_point)};
          tip.color = Vec3(0.9, 0.1, 0.1);
          tip.size_px = 10;
          tip.on_top = true;
          scene.points.push_back(tip);
          SceneLines arrow;
          arrow.color = Vec3(0.85, 0.1, 0.1);
          arrow.on_top = true;
          arrow.points = {
              tip.points[0],
              tip.points[0] + std::min(5.0, 25.0 / std::max(force.norm(), 1e-9)) * force};
          scene.lines.push_back(arrow);
        }
        drawer.draw(scene, cam, v * vw, 0, vw, vh, Vec3(0.93, 0.93, 0.93));
      }

      // The panel.
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      for (int v = 0; v < views; ++v) {
        const std::string label =
            v < static_cast<int>(o.names.size()) ? o.names[v] : "model " + std::to_string(v);
        ImGui::GetForegroundDrawList()->AddText(
            ImVec2(static_cast<float>((v * vw + 10) / sx), static_cast<float>(fh / sy - 24)),
            IM_COL32(20, 20, 20, 255), label.c_str());
      }
      ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
      ImGui::Begin("medspring", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
      ImGui::Text("simulation %.0f Hz, step %.0f us, t = %.2f s", st.rate_hz, st.step_us,
                  st.sim_time);
      ImGui::Text("display %.0f frames/s", fps);
      for (int v = 0; v < views && v < static_cast<int>(st.tool_force.size()); ++v)
        ImGui::Text("tool force on %s: %.3f N",
                    v < static_cast<int>(o.names.size()) ? o.names[v].c_str() : "model",
                    st.tool_force[v].norm());
      if (!st.error.empty())
        ImGui::TextColored(ImVec4(0.8f, 0.1f, 0.1f, 1), "stopped: %s", st.error.c_str());
      if (!message.empty()) ImGui::TextWrapped("%s", message.c_str());
      ImGui::Separator();
      ImGui::Text("Ctrl + left button:");
      ImGui::RadioButton("grasp", &tool, 0);
      ImGui::SameLine();
      ImGui::RadioButton("push", &tool, 1);
      ImGui::SameLine();
      ImGui::RadioButton("probe", &tool, 2);
      if (tool == 0) ImGui::SliderFloat("jaw radius (mm)", &grasp_radius_mm, 1, 15);
      if (tool == 1) {
        ImGui::SliderFloat("push radius (mm)", &push_radius_mm, 2, 40);
        ImGui::SliderFloat("push force (N)", &push_force_n, 0.05f, 20, "%.2f",
                           ImGuiSliderFlags_Logarithmic);
      }
      if (tool == 2) ImGui::SliderFloat("probe radius (mm)", &probe_radius_mm, 1, 15);
      ImGui::Separator();
      bool rebuild = false;
      if (ImGui::CollapsingHeader("stiffness and damping (x the model's)")) {
        for (int f = 0; f < kSpringFamilies; ++f) {
          if (first.families[f].stiffness <= 0 && first.families[f].damping <= 0) continue;
          const std::string k = std::string("k ") + family_name(static_cast<SpringFamily>(f)),
                            c = std::string("c ") + family_name(static_cast<SpringFamily>(f));
          rebuild |= ImGui::SliderFloat(k.c_str(), &stiffness_factor[f], 0.05f, 20, "%.2f",
                                        ImGuiSliderFlags_Logarithmic);
          rebuild |= ImGui::SliderFloat(c.c_str(), &damping_factor[f], 0.05f, 20, "%.2f",
                                        ImGuiSliderFlags_Logarithmic);
        }
      }
      if (rebuild) {
        std::array<double, kSpringFamilies> k, c;
        for (int f = 0; f < kSpringFamilies; ++f) {
          k[f] = stiffness_factor[f];
          c[f] = damping_factor[f];
        }
        live.set_family_factors(k, c);
      }
      const char* solvers[] = {"symplectic", "implicit", "projective"};
      bool resolve = ImGui::Combo("solver", &solver, solvers, 3);
      resolve |= ImGui::SliderInt("iterations", &iterations, 1, 30);
      resolve |= ImGui::SliderFloat("step (ms)", &dt_ms, 0.1f, 33.3f, "%.2f",
                                    ImGuiSliderFlags_Logarithmic);
      if (resolve) live.set_solver(static_cast<SolverKind>(solver), iterations, 1e-3 * dt_ms);
      ImGui::Separator();
      if (ImGui::Button(paused ? "run" : "pause")) live.set_paused(paused = !paused);
      ImGui::SameLine();
      if (ImGui::Button("step")) live.step_once();
      ImGui::SameLine();
      if (ImGui::Button("reset")) live.reset();
      ImGui::SameLine();
      if (ImGui::Button("view")) orbit = home;
      ImGui::Checkbox("wireframe", &wireframe);
      ImGui::SameLine();
      ImGui::Checkbox("interior", &interior);
      if (o.image) {
        ImGui::SameLine();
        ImGui::Checkbox("CT slices", &slices);
        if (slices) {
          const char* names[] = {"sagittal (i)", "coronal (j)", "axial (k)"};
          for (int a = 0; a < 3; ++a)
            ImGui::SliderInt(names[a], &slice_at[a], 0, o.image->geometry.size[a] - 1);
        }
      }
      ImGui::InputText("scenario", scenario_text, sizeof scenario_text);
      if (ImGui::Button("play scenario")) {
        try {
          live.play(load_scenario(scenario_text, live.model(0)));
          message.clear();
        } catch (const std::exception& e) {
          message = e.what();
        }
      }
      ImGui::SameLine();
      if (ImGui::Button("screenshot")) pending_screenshot = "medspring-screenshot.png";
      ImGui::End();
      ImGui::Render();
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      if (!pending_screenshot.empty()) save_screenshot(pending_screenshot);
      if (!o.screenshot.empty() && report.frames == 30) {
        save_screenshot(o.screenshot);
        quit = true;
      }
      glfwSwapBuffers(window);

      ++report.frames;
      ++frames_in_window;
      const double window_s =
          std::chrono::duration<double>(SteadyClock::now() - window_start).count();
      if (window_s >= 0.5) {
        fps = frames_in_window / window_s;
        frames_in_window = 0;
        window_start = SteadyClock::now();
        if (!paused && st.rate_hz > 0) {
          fps_sum += fps;
          rate_sum += st.rate_hz;
          step_sum += st.step_us;
          ++samples;
        }
      }
    }
    const RealtimeStats st = live.stats();
    report.steps = st.steps;
    if (samples > 0) {
      report.frames_per_second = fps_sum / samples;
      report.sim_rate_hz = rate_sum / samples;
      report.step_us = step_sum / samples;
    } else {
      const double s = std::chrono::duration<double>(SteadyClock::now() - started).count();
      report.frames_per_second = report.frames / std::max(s, 1e-9);
      report.sim_rate_hz = st.steps / std::max(s, 1e-9);
      report.step_us = st.step_us;
    }
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return report;
}

}  // namespace medspring
