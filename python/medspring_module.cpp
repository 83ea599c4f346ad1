// The Python module's extension (_medspring): each pipeline stage as a function on files that
// returns what the CLI writes as JSON (as plain Python values), and Tissue and RealtimeLoop as
// classes with numpy arrays (n x 3, mm, LPS). Errors are Python exceptions with the CLI's
// messages: InputError (a ValueError) for bad input, SimulationError (a RuntimeError) for a
// step that cannot be saved.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>

#include "medspring/api/tissue.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/version.hpp"
#include "medspring/image/volume_io.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/pipeline/jobs.hpp"
#include "medspring/realtime/realtime_loop.hpp"
#include "medspring/scenario/run.hpp"

namespace py = pybind11;
using namespace medspring;

namespace {

constexpr double kMm = 1e-3;  // m per mm

py::object to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& v : j) l.append(to_python(v));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = to_python(v);
      return d;
    }
    default:
      return py::none();
  }
}

// Three numbers (x, y, z) from any sequence or array, named `what` when they are not.
Vec3 vec3(const py::handle& o, const std::string& what) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(o);
  } catch (const py::error_already_set&) {
    a = {};
  }
  if (!a || a.ndim() != 1 || a.shape(0) != 3)
    throw InputError(what, "expected three numbers (x, y, z)");
  const Vec3 v(a.at(0), a.at(1), a.at(2));
  if (!v.allFinite()) throw InputError(what, "expected three finite numbers");
  return v;
}

py::array_t<double> array3(const Vec3& v) {
  py::array_t<double> a(3);
  for (int k = 0; k < 3; ++k) a.mutable_at(k) = v[k];
  return a;
}

std::string describe(const py::array& a) {
  std::string shape = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
  return std::string(py::str(a.dtype())) + " array of shape " + shape +
         (a.ndim() == 1 ? ",)" : ")");
}

// Copies `points` x 3 numbers from `fill` into `out` (a caller's float64 or float32 array of
// that shape), or into a new float64 array when `out` is None.
template <class FillDouble, class FillFloat>
py::array positions_into(py::object out, int points, const FillDouble& fill,
                         const FillFloat& fill_float) {
  const size_t count = 3 * static_cast<size_t>(points);
  if (out.is_none()) {
    py::array_t<double> a({static_cast<py::ssize_t>(points), static_cast<py::ssize_t>(3)});
    fill(a.mutable_data(), count);
    return a;
  }
  const std::string expected =
      "expected a writable C-contiguous float64 or float32 array of shape (" +
      std::to_string(points) + ", 3)";
  if (!py::isinstance<py::array>(out))
    throw InputError("out", expected + "; got " + std::string(py::str(out.get_type())));
  py::array a = out.cast<py::array>();
  const bool shape_ok = a.ndim() == 2 && a.shape(0) == points && a.shape(1) == 3;
  const bool layout_ok = (a.flags() & py::array::c_style) && a.writeable();
  const bool f64 = a.dtype().is(py::dtype::of<double>()),
             f32 = a.dtype().is(py::dtype::of<float>());
  if (!shape_ok || !layout_ok || !(f64 || f32))
    throw InputError("out", expected + "; got a " + describe(a));
  if (f64)
    fill(static_cast<double*>(a.mutable_data()), count);
  else
    fill_float(static_cast<float*>(a.mutable_data()), count);
  return a;
}

// --- The stages, as the CLI runs them ---------------------------------------------------

// Runs a job without the GIL (other Python threads go on meanwhile), then makes its result
// Python's (which needs the GIL).
template <class F>
py::object without_gil(const F& job) {
  nlohmann::json result;
  {
    py::gil_scoped_release released;
    result = job();
  }
  return to_python(result);
}

py::object phantom(const std::string& out, unsigned seed, double noise_hu, const std::string& organ,
                   double voxel_mm) {
  PhantomJob job;
  job.out = out;
  job.seed = seed;
  job.noise_hu = noise_hu;
  job.organ = organ;
  job.voxel_mm = voxel_mm;
  return without_gil([&] { return run_phantom(job); });
}

py::object segment(const std::string& out, const std::string& image, const std::string& seed_ras,
                   const std::string& seed_lps, const std::string& seed_voxel,
                   const std::string& label_map, int label, int vertices, double edge_mm,
                   const std::string& reference, const std::string& snapshots,
                   const std::string& format, bool progress) {
  SegmentJob job;
  job.out = out;
  job.image = image;
  job.seed.ras = seed_ras;
  job.seed.lps = seed_lps;
  job.seed.voxel = seed_voxel;
  job.label_map = label_map;
  job.label = label;
  job.vertices = vertices;
  job.edge_mm = edge_mm;
  job.reference = reference;
  job.snapshots = snapshots;
  job.format = format;
  job.progress = progress;
  return without_gil([&] { return run_segment(job); });
}

py::object medial(const std::string& out, const std::string& mask, const std::string& surface,
                  int label, int atoms, int spokes) {
  MedialJob job;
  job.out = out;
  job.mask = mask;
  job.surface = surface;
  job.label = label;
  job.medial.atoms = atoms;
  job.medial.spokes = spokes;
  return without_gil([&] { return run_medial(job); });
}

py::object build(const std::string& surface, const std::string& out, const std::string& medial_file,
                 bool surface_only, const py::object& ties_per_point, bool paper) {
  BuildJob job;
  job.surface = surface;
  job.medial = medial_file;
  job.out = out;
  job.surface_only = surface_only;
  if (paper) job.hybrid = HybridOptions::paper();
  if (!ties_per_point.is_none()) job.hybrid.ties_per_point = ties_per_point.cast<int>();
  return without_gil([&] { return run_build(job).report; });
}

py::object tune(const std::string& model, const std::string& out, const py::object& force_n,
                double min_mm, double max_mm, const std::string& method) {
  TuneJob job;
  job.model = model;
  job.out = out;
  const Vec3 f = vec3(force_n, "force_n");
  job.force = std::to_string(f.x()) + "," + std::to_string(f.y()) + "," + std::to_string(f.z());
  job.target.min_mm = min_mm;
  job.target.max_mm = max_mm;
  job.method = method;
  return without_gil([&] { return run_tune(job); });
}

py::object simulate(const std::string& model_path, const std::string& scenario,
                    const std::string& out, int frame_every, bool progress) {
  return without_gil([&] {
    const SpringModel model = read_model(model_path);
    const Scenario s = load_scenario(scenario, model);
    RunOptions o;
    o.frame_every = frame_every;
    o.progress = progress;
    o.model_file = model_path;
    return run_scenario(model, s, out, o);
  });
}

py::object validate(const std::string& model, const std::string& out,
                    const std::string& surface_only, const std::vector<std::string>& scenarios,
                    const std::string& material, const std::string& fractions, int refine,
                    int refine_local, int threads) {
  ValidateJob job;
  job.model = model;
  job.out = out;
  job.surface_only = surface_only;
  job.scenarios = scenarios;
  job.material = material;
  job.fractions = fractions;
  job.options.refine = refine;
  job.options.refine_local = refine_local;
  job.options.threads = threads;
  return without_gil([&] { return run_validate(job); });
}

void render(const std::string& out, const std::string& model, const std::string& scenario,
            const std::string& times, const std::string& balloon, const std::string& view) {
  RenderJob job;
  job.out = out;
  job.model = model;
  job.scenario = scenario;
  job.times = times;
  job.balloon = balloon;
  job.view = view;
  run_render(job);
}

py::object pipeline(const std::string& out, const std::string& image, const std::string& seed_ras,
                    const std::string& seed_lps, const std::string& seed_voxel,
                    const std::string& reference, int vertices,
                    const std::vector<std::string>& scenarios, bool tune_model, int frame_every,
                    bool progress, bool paper) {
  PipelineJob job;
  job.paper = paper;
  job.out = out;
  job.segment.image = image;
  job.segment.seed.ras = seed_ras;
  job.segment.seed.lps = seed_lps;
  job.segment.seed.voxel = seed_voxel;
  job.segment.reference = reference;
  job.vertices = vertices;
  job.scenarios = scenarios;
  job.tune = tune_model;
  job.frame_every = frame_every;
  job.progress = progress;
  return without_gil([&] { return run_pipeline(job); });
}

// --- The simulation -----------------------------------------------------------------------

void bind_tissue(py::module_& m) {
  py::class_<Tissue>(m, "Tissue",
                     "A model stepped with tools on it: positions in mm (LPS), forces in N.")
      .def(py::init([](const std::string& path, const std::string& preset) {
             return Tissue::load(path, preset);
           }),
           py::arg("model"), py::arg("preset") = "realtime",
           "A model file (model.json from build or pipeline); preset: realtime, accurate or "
           "implicit.")
      .def_static(
          "from_image",
          [](const std::string& image, const py::object& seed_lps_mm, int vertices,
             bool surface_only, const std::string& preset) {
            ImageModelOptions o;
            o.vertices = vertices;
            o.surface_only = surface_only;
            const Vec3 seed = vec3(seed_lps_mm, "seed_lps_mm");
            return Tissue(model_from_image(read_volume(image), seed, o), simulation_preset(preset));
          },
          py::arg("image"), py::arg("seed_lps_mm"), py::arg("vertices") = 458,
          py::arg("surface_only") = false, py::arg("preset") = "realtime",
          "The organ at seed_lps_mm in a CT volume: its balloon surface, medial atoms and hybrid "
          "model.")
      .def_static(
          "from_files",
          [](const std::string& surface, const std::string& medial_file, const std::string& preset,
             bool paper) {
            const HybridOptions options = paper ? HybridOptions::paper() : HybridOptions{};
            return Tissue(model_from_files(surface, medial_file, options),
                          simulation_preset(preset));
          },
          py::arg("surface"), py::arg("medial") = "", py::arg("preset") = "realtime",
          py::arg("paper") = false,
          "A closed surface mesh (LPS mm) and a medial.json (empty: the surface alone); "
          "paper=True builds the paper's own model (as `build --paper`).")
      .def_property_readonly("points", &Tissue::points,
                             "Points: the surface's first, then the atoms.")
      .def_property_readonly("surface_points", &Tissue::surface_points)
      .def_property_readonly(
          "triangles",
          [](const Tissue& t) {
            py::array_t<int> a(
                {static_cast<py::ssize_t>(t.triangles().size()), static_cast<py::ssize_t>(3)});
            for (size_t f = 0; f < t.triangles().size(); ++f)
              for (int k = 0; k < 3; ++k) a.mutable_at(f, k) = t.triangles()[f][k];
            return a;
          },
          "The surface's triangles (m x 3 point ids, outward).")
      .def(
          "positions",
          [](const Tissue& t, py::object out) {
            return positions_into(
                std::move(out), t.points(), [&](double* p, size_t n) { t.positions_mm(p, n); },
                [&](float* p, size_t n) { t.positions_mm(p, n); });
          },
          py::arg("out") = py::none(), "Every point's position (n x 3, mm), into `out` when given.")
      .def(
          "grasp",
          [](Tissue& t, const py::object& at, double r) { return t.grasp(vec3(at, "at_mm"), r); },
          py::arg("at_mm"), py::arg("radius_mm") = 4.0,
          "Forceps on the surface nearest at_mm; returns the tool's id.")
      .def(
          "push",
          [](Tissue& t, const py::object& at, double r, const py::object& f) {
            return t.push(vec3(at, "at_mm"), r, vec3(f, "force_n"));
          },
          py::arg("at_mm"), py::arg("radius_mm"), py::arg("force_n"))
      .def(
          "probe",
          [](Tissue& t, const py::object& c, double r) { return t.probe(vec3(c, "center_mm"), r); },
          py::arg("center_mm"), py::arg("radius_mm"))
      .def(
          "move_tool",
          [](Tissue& t, int id, const py::object& p) { t.move_tool(id, vec3(p, "position_mm")); },
          py::arg("tool"), py::arg("position_mm"),
          "Carries a grasp's jaws or a probe's centre there (mm).")
      .def(
          "set_force",
          [](Tissue& t, int id, const py::object& f) { t.set_force(id, vec3(f, "force_n")); },
          py::arg("tool"), py::arg("force_n"))
      .def("remove_tool", &Tissue::remove_tool, py::arg("tool"))
      .def(
          "tool_force", [](const Tissue& t, int id) { return array3(t.tool_force_n(id)); },
          py::arg("tool"), "The force of the tissue on the tool in the last step (N).")
      .def_property_readonly("tools", &Tissue::tools)
      .def("step", &Tissue::step, py::arg("steps") = 1, py::call_guard<py::gil_scoped_release>(),
           "Advances this many fixed steps (the GIL is released meanwhile).")
      .def_property_readonly("time", &Tissue::time_s, "Simulated time (s).")
      .def_property_readonly(
          "dt", [](const Tissue& t) { return t.options().dt; }, "The fixed step (s).")
      .def("reset", &Tissue::reset, "Back to rest at time 0, every tool removed.");
}

// A real-time loop over a tissue's model, driven by a pose that Python threads set.
struct PyLoop {
  PyLoop(const Tissue& t, double rate_hz) {
    RealtimeOptions o;
    o.rate_hz = rate_hz;
    o.simulation = t.options();
    loop = std::make_unique<RealtimeLoop>(std::vector<SpringModel>{t.model()}, o);
    device = std::make_shared<LatestPoseDevice>();
    points = t.points();
  }
  std::unique_ptr<RealtimeLoop> loop;
  std::shared_ptr<LatestPoseDevice> device;
  VirtualClock clock;
  int points = 0;
  bool device_set = false;
};

void bind_loop(py::module_& m) {
  py::class_<PyLoop>(
      m, "RealtimeLoop",
      "The tissue's model stepped at a fixed rate on its own thread; set_pose() drives its forceps "
      "from any Python thread through the virtual coupling.")
      .def(py::init<const Tissue&, double>(), py::arg("tissue"), py::arg("rate_hz") = 1000.0)
      .def("start", [](PyLoop& l) { l.loop->start(); })
      .def(
          "stop", [](PyLoop& l) { l.loop->stop(); }, py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("running", [](const PyLoop& l) { return l.loop->running(); })
      .def(
          "run_ticks", [](PyLoop& l, long ticks) { l.loop->run_ticks(ticks, l.clock); },
          py::arg("ticks"), py::call_guard<py::gil_scoped_release>(),
          "Runs ticks on this thread on a virtual clock (not while started).")
      .def(
          "set_pose",
          [](PyLoop& l, const py::object& position_mm, double jaw) {
            if (!std::isfinite(jaw))
              throw InputError("jaw", "expected a number from 0 (open) to 1 (closed)");
            DevicePose p;
            p.position = kMm * vec3(position_mm, "position_mm");
            p.jaw = jaw;
            l.device->set_pose(p);
            if (!l.device_set) {
              if (!l.loop->set_device(l.device))
                throw InputError("loop", "its command queue is full");
              l.device_set = true;
            }
          },
          py::arg("position_mm"), py::arg("jaw") = 0.0,
          "The device's tip (mm) and jaw (0 open to 1 closed) for the loop's next tick; one thread "
          "sets poses.")
      .def(
          "device_force", [](PyLoop& l) { return array3(l.device->force()); },
          "The force the loop last rendered on the device (N).")
      .def(
          "positions",
          [](PyLoop& l, py::object out) {
            Eigen::VectorXd x;
            l.loop->positions(0, x);
            return positions_into(
                std::move(out), l.points,
                [&](double* p, size_t n) {
                  for (size_t k = 0; k < n; ++k) p[k] = x[static_cast<Eigen::Index>(k)] / kMm;
                },
                [&](float* p, size_t n) {
                  for (size_t k = 0; k < n; ++k)
                    p[k] = static_cast<float>(x[static_cast<Eigen::Index>(k)] / kMm);
                });
          },
          py::arg("out") = py::none(), "The latest positions (n x 3, mm); never blocks the loop.")
      .def("stats", [](PyLoop& l) {
        const RealtimeStats s = l.loop->stats();
        py::dict d;
        d["rate_hz"] = s.rate_hz;
        d["step_us"] = s.step_us;
        d["time"] = s.sim_time;
        d["steps"] = s.steps;
        d["missed"] = s.missed;
        d["holding"] = s.holding;
        d["device_force_n"] = array3(s.device_force);
        d["error"] = s.error;
        d["warning"] = s.warning;
        return d;
      });
}

}  // namespace

PYBIND11_MODULE(_medspring, m) {
  m.doc() =
      "medspring: real-time soft-tissue models from CT (the compiled part of the medspring "
      "package)";
  m.attr("__version__") = MEDSPRING_VERSION;
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<SimulationError> simulation_error(m, "SimulationError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const SimulationError& e) {
      PyErr_SetString(simulation_error.ptr(), e.what());
    }
  });
  m.def("phantom", &phantom, py::arg("out"), py::arg("seed") = 1u, py::arg("noise_hu") = 12.0,
        py::arg("organ") = "kidney", py::arg("voxel_mm") = 0.0,
        "Writes a phantom (organ: kidney or heart; ct.nii.gz, mask.nii.gz, phantom.json) into "
        "`out`, as `medspring phantom`; returns phantom.json.");
  m.def("segment", &segment, py::arg("out"), py::arg("image") = "", py::arg("seed_ras") = "",
        py::arg("seed_lps") = "", py::arg("seed_voxel") = "", py::arg("label_map") = "",
        py::arg("label") = -1, py::arg("vertices") = 0, py::arg("edge_mm") = 0.0,
        py::arg("reference") = "", py::arg("snapshots") = "", py::arg("format") = "ply",
        py::arg("progress") = false,
        "The balloon segmentation (as `medspring segment`); returns segment.json. Seeds are text, "
        "e.g. \"-78,125,357\".");
  m.def("medial", &medial, py::arg("out"), py::arg("mask") = "", py::arg("surface") = "",
        py::arg("label") = -1, py::arg("atoms") = 24, py::arg("spokes") = 18,
        "Medial atoms and spokes (as `medspring medial`); returns its metrics.");
  m.def("build", &build, py::arg("surface"), py::arg("out"), py::arg("medial") = "",
        py::arg("surface_only") = false, py::arg("ties_per_point") = py::none(),
        py::arg("paper") = false,
        "The hybrid model (or the surface alone) into model file `out` (as `medspring build`; "
        "paper=True: the paper's own model, as `build --paper`; ties_per_point: None for the "
        "model's default); returns its report.");
  m.def("tune", &tune, py::arg("model"), py::arg("out"),
        py::arg("force_n") = std::vector<double>{0, 1, 0}, py::arg("min_mm") = TuneTarget{}.min_mm,
        py::arg("max_mm") = TuneTarget{}.max_mm, py::arg("method") = "both",
        "Fits the stiffness to a force-displacement target (as `medspring tune`); returns "
        "tune.json.");
  m.def("simulate", &simulate, py::arg("model"), py::arg("scenario"), py::arg("out"),
        py::arg("frame_every") = 0, py::arg("progress") = false,
        "Runs a scenario (preset or file) on a model file (as `medspring simulate`); returns "
        "summary.json.");
  m.def("validate", &validate, py::arg("model"), py::arg("out"), py::arg("surface_only") = "",
        py::arg("scenarios") = std::vector<std::string>{}, py::arg("material") = "neo-hookean",
        py::arg("fractions") = ValidateJob{}.fractions,
        py::arg("refine") = ValidateOptions{}.refine,
        py::arg("refine_local") = ValidateOptions{}.refine_local, py::arg("threads") = 1,
        "The hybrid (and surface-only) model against the finite-element reference, as `medspring "
        "validate` (scenarios: presets or files; empty: global-force, grasp, probe); writes "
        "validation.json, .csv, plots and meshes into `out`; returns validation.json.");
  m.def("render", &render, py::arg("out"), py::arg("model") = "", py::arg("scenario") = "",
        py::arg("times") = "", py::arg("balloon") = "", py::arg("view") = "anterior",
        py::call_guard<py::gil_scoped_release>(),
        "A figure as PNG without a display (as `medspring render`).");
  m.def("pipeline", &pipeline, py::arg("out"), py::arg("image"), py::arg("seed_ras") = "",
        py::arg("seed_lps") = "", py::arg("seed_voxel") = "", py::arg("reference") = "",
        py::arg("vertices") = PipelineJob{}.vertices,
        py::arg("scenarios") = PipelineJob{}.scenarios, py::arg("tune") = true,
        py::arg("frame_every") = 0, py::arg("progress") = false, py::arg("paper") = false,
        "Segment, medial, build, tune and simulate in one go (as `medspring pipeline`; "
        "paper=True: the paper's own models, as `pipeline --paper`); returns pipeline.json.");
  bind_tissue(m);
  bind_loop(m);
}
