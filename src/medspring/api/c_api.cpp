// The C API (medspring.h) over Tissue and RealtimeLoop: every call checks its handles against
// the live ones, turns every exception into a status and this thread's message, and converts
// millimetres at the boundary.
#include "medspring/medspring.h"

#include <cmath>
#include <cstring>
#include <mutex>
#include <new>
#include <string>
#include <unordered_set>

#include "medspring/api/tissue.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/version.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/realtime/realtime_loop.hpp"

// The C API's handles, named as medspring.h declares them.
// NOLINTBEGIN(readability-identifier-naming)
struct medspring_tissue {
  explicit medspring_tissue(medspring::Tissue t) : tissue(std::move(t)) {}
  medspring::Tissue tissue;
};

struct medspring_loop {
  std::unique_ptr<medspring::RealtimeLoop> loop;
  medspring::VirtualClock clock;
  int points = 0;
};
// NOLINTEND(readability-identifier-naming)

namespace {

using medspring::InputError;
using medspring::Vec3;
constexpr double kMm = 1e-3;  // m per mm

// A caller's mistake in using the API itself: a null or destroyed handle, a null pointer, a
// buffer of the wrong size.
class ArgumentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

thread_local std::string t_error;

// The handles made and not yet destroyed, so that a destroyed one is refused, never used.
std::mutex g_handles_mutex;
std::unordered_set<const void*> g_tissues, g_loops;

void remember(std::unordered_set<const void*>& set, const void* h) {
  std::lock_guard<std::mutex> lock(g_handles_mutex);
  set.insert(h);
}

bool forget(std::unordered_set<const void*>& set, const void* h) {
  std::lock_guard<std::mutex> lock(g_handles_mutex);
  return set.erase(h) > 0;
}

template <class T>
T* live(std::unordered_set<const void*>& set, T* h, const char* what) {
  std::lock_guard<std::mutex> lock(g_handles_mutex);
  if (!h)
    throw ArgumentError(std::string(what) + ": is NULL; expected a handle from its create call");
  if (!set.count(h))
    throw ArgumentError(std::string(what) + ": is not a live handle (destroyed, or never made)");
  return h;
}

medspring_tissue* tissue_of(const medspring_tissue* t) {
  return live(g_tissues, const_cast<medspring_tissue*>(t), "tissue");
}
medspring_loop* loop_of(medspring_loop* l) {
  return live(g_loops, l, "loop");
}

template <class P>
P* need(P* p, const char* what) {
  if (!p) throw ArgumentError(std::string(what) + ": is NULL; expected a pointer");
  return p;
}

Vec3 vec(const double* v, const char* what) {
  need(v, what);
  const Vec3 out(v[0], v[1], v[2]);
  if (!out.allFinite()) throw InputError(what, "expected three finite numbers");
  return out;
}

void put(const Vec3& v, double* out) {
  for (int k = 0; k < 3; ++k) out[k] = v[k];
}

medspring_status fail(medspring_status status, const std::string& message) {
  t_error = message;
  return status;
}

// Runs `f`, turning whatever it throws into a status and this thread's message.
template <class F>
medspring_status guarded(F&& f) {
  t_error.clear();
  try {
    f();
    return MEDSPRING_OK;
  } catch (const ArgumentError& e) {
    return fail(MEDSPRING_ERROR_ARGUMENT, e.what());
  } catch (const InputError& e) {
    return fail(MEDSPRING_ERROR_INPUT, e.what());
  } catch (const medspring::SimulationError& e) {
    return fail(MEDSPRING_ERROR_SIMULATION, e.what());
  } catch (const std::bad_alloc&) {
    return fail(MEDSPRING_ERROR_INTERNAL, "out of memory");
  } catch (const std::exception& e) {
    return fail(MEDSPRING_ERROR_INTERNAL, std::string("internal error: ") + e.what());
  } catch (...) {
    return fail(MEDSPRING_ERROR_INTERNAL, "internal error");
  }
}

const char* preset_or_default(const char* preset) {
  return preset ? preset : "realtime";
}

medspring_status make_tissue(medspring::Tissue t, medspring_tissue** out) {
  auto* h = new medspring_tissue(std::move(t));
  remember(g_tissues, h);
  *out = h;
  return MEDSPRING_OK;
}

void require_count(size_t count, size_t expected, const char* what) {
  if (count != expected)
    throw ArgumentError(std::string(what) + ": holds " + std::to_string(count) +
                        " numbers; expected " + std::to_string(expected) + " (3 per point)");
}

template <class T>
void copy_positions(const medspring_tissue* tissue, T* xyz, size_t count) {
  const medspring::Tissue& t = tissue_of(tissue)->tissue;
  need(xyz, "xyz");
  require_count(count, 3 * static_cast<size_t>(t.points()), "xyz");
  t.positions_mm(xyz, count);
}

}  // namespace

extern "C" {

const char* medspring_last_error(void) {
  return t_error.c_str();
}

const char* medspring_version(void) {
  return MEDSPRING_VERSION;
}

medspring_status medspring_write_phantom(const char* folder, double seed_lps_mm[3]) {
  return guarded([&] {
    need(folder, "folder");
    need(seed_lps_mm, "seed_lps_mm");
    medspring::PhantomJob job;
    job.out = folder;
    const nlohmann::json j = medspring::run_phantom(job);
    for (int k = 0; k < 3; ++k) seed_lps_mm[k] = j["kidney_center_lps_mm"][k].get<double>();
  });
}

medspring_status medspring_tissue_load(const char* model_path, const char* preset,
                                       medspring_tissue** out) {
  return guarded([&] {
    need(model_path, "model_path");
    need(out, "out");
    *out = nullptr;
    make_tissue(medspring::Tissue::load(model_path, preset_or_default(preset)), out);
  });
}

medspring_status medspring_tissue_build(const char* surface_path, const char* medial_path,
                                        const char* preset, medspring_tissue** out) {
  return guarded([&] {
    need(surface_path, "surface_path");
    need(out, "out");
    *out = nullptr;
    medspring::SpringModel m =
        medspring::model_from_files(surface_path, medial_path ? medial_path : "");
    make_tissue(
        medspring::Tissue(std::move(m), medspring::simulation_preset(preset_or_default(preset))),
        out);
  });
}

medspring_status medspring_tissue_from_image(const char* image_path, const double seed_lps_mm[3],
                                             int vertices, const char* preset,
                                             medspring_tissue** out) {
  return guarded([&] {
    need(image_path, "image_path");
    need(out, "out");
    *out = nullptr;
    const Vec3 seed = vec(seed_lps_mm, "seed_lps_mm");
    medspring::ImageModelOptions o;
    if (vertices < 0)
      throw InputError("vertices " + std::to_string(vertices), "expected 0 (458) or more");
    if (vertices > 0) o.vertices = vertices;
    medspring::SpringModel m =
        medspring::model_from_image(medspring::read_volume(image_path), seed, o);
    make_tissue(
        medspring::Tissue(std::move(m), medspring::simulation_preset(preset_or_default(preset))),
        out);
  });
}

void medspring_tissue_destroy(medspring_tissue* tissue) {
  if (tissue && forget(g_tissues, tissue)) delete tissue;
}

medspring_status medspring_tissue_counts(const medspring_tissue* tissue, int* points,
                                         int* surface_points, int* triangles) {
  return guarded([&] {
    const medspring::Tissue& t = tissue_of(tissue)->tissue;
    if (points) *points = t.points();
    if (surface_points) *surface_points = t.surface_points();
    if (triangles) *triangles = static_cast<int>(t.triangles().size());
  });
}

medspring_status medspring_tissue_positions(const medspring_tissue* tissue, double* xyz,
                                            size_t count) {
  return guarded([&] { copy_positions(tissue, xyz, count); });
}

medspring_status medspring_tissue_positions_f(const medspring_tissue* tissue, float* xyz,
                                              size_t count) {
  return guarded([&] { copy_positions(tissue, xyz, count); });
}

medspring_status medspring_tissue_triangles(const medspring_tissue* tissue, int* abc,
                                            size_t count) {
  return guarded([&] {
    const medspring::Tissue& t = tissue_of(tissue)->tissue;
    need(abc, "abc");
    if (count != 3 * t.triangles().size())
      throw ArgumentError("abc: holds " + std::to_string(count) + " ints; expected " +
                          std::to_string(3 * t.triangles().size()) + " (3 per triangle)");
    for (size_t f = 0; f < t.triangles().size(); ++f)
      for (int k = 0; k < 3; ++k) abc[3 * f + k] = t.triangles()[f][k];
  });
}

medspring_status medspring_tissue_grasp(medspring_tissue* tissue, const double at_mm[3],
                                        double radius_mm, int* tool) {
  return guarded([&] {
    medspring::Tissue& t = tissue_of(tissue)->tissue;
    *need(tool, "tool") = t.grasp(vec(at_mm, "at_mm"), radius_mm);
  });
}

medspring_status medspring_tissue_push(medspring_tissue* tissue, const double at_mm[3],
                                       double radius_mm, const double force_n[3], int* tool) {
  return guarded([&] {
    medspring::Tissue& t = tissue_of(tissue)->tissue;
    *need(tool, "tool") = t.push(vec(at_mm, "at_mm"), radius_mm, vec(force_n, "force_n"));
  });
}

medspring_status medspring_tissue_probe(medspring_tissue* tissue, const double center_mm[3],
                                        double radius_mm, int* tool) {
  return guarded([&] {
    medspring::Tissue& t = tissue_of(tissue)->tissue;
    *need(tool, "tool") = t.probe(vec(center_mm, "center_mm"), radius_mm);
  });
}

medspring_status medspring_tissue_move_tool(medspring_tissue* tissue, int tool,
                                            const double position_mm[3]) {
  return guarded(
      [&] { tissue_of(tissue)->tissue.move_tool(tool, vec(position_mm, "position_mm")); });
}

medspring_status medspring_tissue_set_force(medspring_tissue* tissue, int tool,
                                            const double force_n[3]) {
  return guarded([&] { tissue_of(tissue)->tissue.set_force(tool, vec(force_n, "force_n")); });
}

medspring_status medspring_tissue_remove_tool(medspring_tissue* tissue, int tool) {
  return guarded([&] { tissue_of(tissue)->tissue.remove_tool(tool); });
}

medspring_status medspring_tissue_tool_force(const medspring_tissue* tissue, int tool,
                                             double force_n[3]) {
  return guarded([&] {
    const Vec3 f = tissue_of(tissue)->tissue.tool_force_n(tool);
    put(f, need(force_n, "force_n"));
  });
}

medspring_status medspring_tissue_step(medspring_tissue* tissue, int steps) {
  return guarded([&] { tissue_of(tissue)->tissue.step(steps); });
}

medspring_status medspring_tissue_time(const medspring_tissue* tissue, double* seconds) {
  return guarded([&] { *need(seconds, "seconds") = tissue_of(tissue)->tissue.time_s(); });
}

medspring_status medspring_tissue_reset(medspring_tissue* tissue) {
  return guarded([&] { tissue_of(tissue)->tissue.reset(); });
}

medspring_status medspring_loop_create(const medspring_tissue* tissue, double rate_hz,
                                       medspring_loop** out) {
  return guarded([&] {
    const medspring::Tissue& t = tissue_of(tissue)->tissue;
    need(out, "out");
    *out = nullptr;
    medspring::RealtimeOptions o;
    o.rate_hz = rate_hz;
    o.simulation = t.options();
    auto h = std::make_unique<medspring_loop>();
    h->loop = std::make_unique<medspring::RealtimeLoop>(
        std::vector<medspring::SpringModel>{t.model()}, o);
    h->points = t.points();
    remember(g_loops, h.get());
    *out = h.release();
  });
}

void medspring_loop_destroy(medspring_loop* loop) {
  if (loop && forget(g_loops, loop)) delete loop;  // the loop's destructor stops its thread
}

medspring_status medspring_loop_set_device(medspring_loop* loop, medspring_device_poll poll,
                                           medspring_device_render render, void* user) {
  return guarded([&] {
    medspring::RealtimeLoop& l = *loop_of(loop)->loop;
    std::shared_ptr<medspring::Device> device;
    if (poll) {
      device = std::make_shared<medspring::CallbackDevice>(
          [poll, user](double t) {
            double p[3] = {0, 0, 0};
            double jaw = 0;
            const int status = poll(user, t, p, &jaw);
            if (status != 0)
              throw InputError("device", "its poll callback returned " + std::to_string(status) +
                                             " (0 is success)");
            medspring::DevicePose pose;
            pose.position = kMm * Vec3(p[0], p[1], p[2]);
            pose.jaw = jaw;
            return pose;
          },
          [render, user](const Vec3& f) {
            if (!render) return;
            const double force[3] = {f.x(), f.y(), f.z()};
            render(user, force);
          });
    }
    if (!l.set_device(device))
      throw InputError("loop", "its command queue is full; try again after a tick");
  });
}

medspring_status medspring_loop_set_coupling(medspring_loop* loop, double stiffness, double damping,
                                             double max_force_n) {
  return guarded([&] {
    medspring::VirtualCoupling c;
    c.stiffness = stiffness;
    c.damping = damping;
    c.max_force = max_force_n;
    if (!loop_of(loop)->loop->set_coupling(c))
      throw InputError("loop", "its command queue is full; try again after a tick");
  });
}

medspring_status medspring_loop_start(medspring_loop* loop) {
  return guarded([&] { loop_of(loop)->loop->start(); });
}

medspring_status medspring_loop_stop(medspring_loop* loop) {
  return guarded([&] { loop_of(loop)->loop->stop(); });
}

medspring_status medspring_loop_run_ticks(medspring_loop* loop, long ticks) {
  return guarded([&] {
    medspring_loop* h = loop_of(loop);
    if (ticks < 0) throw InputError("ticks " + std::to_string(ticks), "expected 0 or more");
    h->loop->run_ticks(ticks, h->clock);
  });
}

medspring_status medspring_loop_positions(medspring_loop* loop, double* xyz, size_t count) {
  return guarded([&] {
    medspring_loop* h = loop_of(loop);
    need(xyz, "xyz");
    require_count(count, 3 * static_cast<size_t>(h->points), "xyz");
    const Eigen::VectorXd x = h->loop->positions(0);
    for (size_t k = 0; k < count; ++k) xyz[k] = x[static_cast<Eigen::Index>(k)] / kMm;
  });
}

medspring_status medspring_loop_stats_get(medspring_loop* loop, medspring_loop_stats* out) {
  return guarded([&] {
    const medspring::RealtimeStats s = loop_of(loop)->loop->stats();
    need(out, "out");
    *out = medspring_loop_stats{};
    out->rate_hz = s.rate_hz;
    out->step_us = s.step_us;
    out->sim_time_s = s.sim_time;
    out->steps = s.steps;
    out->missed = s.missed;
    put(s.device_force, out->device_force_n);
    out->holding = s.holding ? 1 : 0;
    out->stopped = s.error.empty() ? 0 : 1;
    const std::string& m = s.error.empty() ? s.warning : s.error;
    std::strncpy(out->message, m.c_str(), sizeof out->message - 1);
  });
}

}  // extern "C"
