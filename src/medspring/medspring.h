/* medspring.h: medspring's C API (C99), for game engines (a Unity or Unreal plugin), C#, and
 * any language with a C foreign-function interface.
 *
 * - Handles are opaque and made and destroyed by the library. A null or destroyed handle is
 *   refused with MEDSPRING_ERROR_ARGUMENT, never dereferenced.
 * - Every call returns a status; on anything but MEDSPRING_OK, medspring_last_error() gives a
 *   message naming the argument and what was expected (per thread, until the thread's next call).
 *   No C++ exception ever crosses this boundary.
 * - Buffers belong to the caller: positions are copied into an array of 3n doubles or floats
 *   whose size the caller passes.
 * - Units: positions and lengths in millimetres in the patient's LPS space, forces in newtons,
 *   times in seconds, rates in hertz.
 * - A tissue's calls come from one thread at a time; a loop's reading calls (positions, force,
 *   stats) may come from any thread while it runs.
 */
#ifndef MEDSPRING_H
#define MEDSPRING_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* C's names, as C libraries spell them (snake_case types, capitals for constants). */
/* NOLINTBEGIN(readability-identifier-naming) */

#if defined(_WIN32)
#define MEDSPRING_C_API __declspec(dllexport)
#else
#define MEDSPRING_C_API __attribute__((visibility("default")))
#endif

typedef enum medspring_status {
  MEDSPRING_OK = 0,
  MEDSPRING_ERROR_INPUT = 1,      /* a bad file, value or setting (the CLI's exit status 2) */
  MEDSPRING_ERROR_SIMULATION = 2, /* a step could not be saved; reset the tissue to go on */
  MEDSPRING_ERROR_ARGUMENT = 3,   /* a null or destroyed handle, a null pointer, a wrong size */
  MEDSPRING_ERROR_INTERNAL = 4    /* a fault inside medspring: please report it */
} medspring_status;

typedef struct medspring_tissue medspring_tissue;
typedef struct medspring_loop medspring_loop;

/* The message of this thread's last failed call ("" when none). Valid until the thread's next call.
 */
MEDSPRING_C_API const char* medspring_last_error(void);
/* The library's version, "major.minor.patch". */
MEDSPRING_C_API const char* medspring_version(void);

/* ---- Models and tissues ---------------------------------------------------------------- */

/* Writes the project's kidney phantom (ct.nii.gz, its exact mask.nii.gz and phantom.json) into
 * `folder` and gives a seed inside the kidney (LPS mm, to the micrometre). */
MEDSPRING_C_API medspring_status medspring_write_phantom(const char* folder, double seed_lps_mm[3]);

/* A tissue from a model file (model.json from `medspring build` or `pipeline`). `preset` names
 * the solver settings: "realtime" (NULL means it), "accurate" or "implicit". */
MEDSPRING_C_API medspring_status medspring_tissue_load(const char* model_path, const char* preset,
                                                       medspring_tissue** out);
/* A tissue from a closed surface mesh (LPS mm) and a medial.json (NULL: the surface alone). */
MEDSPRING_C_API medspring_status medspring_tissue_build(const char* surface_path,
                                                        const char* medial_path, const char* preset,
                                                        medspring_tissue** out);
/* A tissue of the organ at `seed_lps_mm` in a CT volume (NIfTI, NRRD, MetaImage or a DICOM
 * folder): the balloon's surface of `vertices` points (0: 458), its atoms, the hybrid model. */
MEDSPRING_C_API medspring_status medspring_tissue_from_image(const char* image_path,
                                                             const double seed_lps_mm[3],
                                                             int vertices, const char* preset,
                                                             medspring_tissue** out);
/* Frees a tissue; the handle is invalid afterwards (NULL is ignored). */
MEDSPRING_C_API void medspring_tissue_destroy(medspring_tissue* tissue);

/* Points (the surface's first, then the atoms), surface points, surface triangles. */
MEDSPRING_C_API medspring_status medspring_tissue_counts(const medspring_tissue* tissue,
                                                         int* points, int* surface_points,
                                                         int* triangles);
/* Every point's position (mm) into `xyz`, which holds `count` = 3 x points numbers. */
MEDSPRING_C_API medspring_status medspring_tissue_positions(const medspring_tissue* tissue,
                                                            double* xyz, size_t count);
MEDSPRING_C_API medspring_status medspring_tissue_positions_f(const medspring_tissue* tissue,
                                                              float* xyz, size_t count);
/* The surface triangles' point ids into `abc`, `count` = 3 x triangles ints. */
MEDSPRING_C_API medspring_status medspring_tissue_triangles(const medspring_tissue* tissue,
                                                            int* abc, size_t count);

/* Tools. Each maker gives the tool's id in *tool. */
/* Forceps on the surface nearest `at_mm`, holding its points within `radius_mm`. */
MEDSPRING_C_API medspring_status medspring_tissue_grasp(medspring_tissue* tissue,
                                                        const double at_mm[3], double radius_mm,
                                                        int* tool);
/* A force (N) on the surface points within `radius_mm` of the one nearest `at_mm`. */
MEDSPRING_C_API medspring_status medspring_tissue_push(medspring_tissue* tissue,
                                                       const double at_mm[3], double radius_mm,
                                                       const double force_n[3], int* tool);
/* A rigid sphere the surface never ends a step inside. */
MEDSPRING_C_API medspring_status medspring_tissue_probe(medspring_tissue* tissue,
                                                        const double center_mm[3], double radius_mm,
                                                        int* tool);
/* Carries a grasp's jaws or a probe's centre to `position_mm`. */
MEDSPRING_C_API medspring_status medspring_tissue_move_tool(medspring_tissue* tissue, int tool,
                                                            const double position_mm[3]);
/* A push's new force (N). */
MEDSPRING_C_API medspring_status medspring_tissue_set_force(medspring_tissue* tissue, int tool,
                                                            const double force_n[3]);
MEDSPRING_C_API medspring_status medspring_tissue_remove_tool(medspring_tissue* tissue, int tool);
/* The force of the tissue on the tool in the last step (N). */
MEDSPRING_C_API medspring_status medspring_tissue_tool_force(const medspring_tissue* tissue,
                                                             int tool, double force_n[3]);

/* Advances `steps` fixed steps. After MEDSPRING_ERROR_SIMULATION every step is refused until
 * medspring_tissue_reset(). */
MEDSPRING_C_API medspring_status medspring_tissue_step(medspring_tissue* tissue, int steps);
MEDSPRING_C_API medspring_status medspring_tissue_time(const medspring_tissue* tissue,
                                                       double* seconds);
/* Back to rest at time 0, every tool removed. */
MEDSPRING_C_API medspring_status medspring_tissue_reset(medspring_tissue* tissue);

/* ---- The real-time loop ----------------------------------------------------------------- */

/* A device: called on the loop's thread each tick. `poll` fills the tool tip's position (mm)
 * and the jaw (0 open to 1 closed; the jaws close at 0.5) for simulated time `time_s`, and
 * returns 0 (anything else, or a non-finite number, drops the device: its forceps let go and
 * the loop goes on). `render` receives the force to render (N), clamped to the device's
 * maximum; it may be NULL. */
typedef int (*medspring_device_poll)(void* user, double time_s, double position_mm[3], double* jaw);
typedef void (*medspring_device_render)(void* user, const double force_n[3]);

typedef struct medspring_loop_stats {
  double rate_hz;    /* ticks per second over the last half second */
  double step_us;    /* mean time a tick's step took (microseconds) */
  double sim_time_s; /* simulated time */
  long steps;        /* ticks that stepped */
  long missed;       /* ticks that ended after their deadline */
  double device_force_n[3];
  int holding;       /* whether the device's jaws hold tissue */
  int stopped;       /* 1 when a step failed and the loop stopped stepping */
  char message[256]; /* why it stopped, or the last device or command failure */
} medspring_loop_stats;

/* A loop over a copy of the tissue's model (its solver settings too), at `rate_hz`, with the
 * virtual coupling's defaults (300 N/m, 0.5 N s/m, 5 N at most). Not started. */
MEDSPRING_C_API medspring_status medspring_loop_create(const medspring_tissue* tissue,
                                                       double rate_hz, medspring_loop** out);
MEDSPRING_C_API void medspring_loop_destroy(medspring_loop* loop);
/* The device that drives the forceps (poll NULL: none). Takes effect at the next tick. */
MEDSPRING_C_API medspring_status medspring_loop_set_device(medspring_loop* loop,
                                                           medspring_device_poll poll,
                                                           medspring_device_render render,
                                                           void* user);
/* The virtual coupling between the device and its forceps (N/m, N s/m, N). */
MEDSPRING_C_API medspring_status medspring_loop_set_coupling(medspring_loop* loop, double stiffness,
                                                             double damping, double max_force_n);
/* Runs the loop on its own thread on the wall clock, until stop. */
MEDSPRING_C_API medspring_status medspring_loop_start(medspring_loop* loop);
MEDSPRING_C_API medspring_status medspring_loop_stop(medspring_loop* loop);
/* Runs `ticks` ticks on the caller's thread on a virtual clock (for tests; not while started). */
MEDSPRING_C_API medspring_status medspring_loop_run_ticks(medspring_loop* loop, long ticks);
/* The latest positions (mm), 3 x points numbers; any thread, never blocking the loop. */
MEDSPRING_C_API medspring_status medspring_loop_positions(medspring_loop* loop, double* xyz,
                                                          size_t count);
MEDSPRING_C_API medspring_status medspring_loop_stats_get(medspring_loop* loop,
                                                          medspring_loop_stats* out);

/* NOLINTEND(readability-identifier-naming) */

#ifdef __cplusplus
}
#endif

#endif /* MEDSPRING_H */
