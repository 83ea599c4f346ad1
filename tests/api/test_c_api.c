/* The C API from C (C99): a tissue from the phantom's image, a grasp stepped at 1 kHz, the
 * real-time loop with a C device on a virtual clock, and every misuse refused with its status
 * and a message naming the argument. Exits non-zero on the first failed check. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "medspring/medspring.h"

static int g_failures = 0;

#define CHECK(cond)                                                                            \
  do {                                                                                         \
    if (!(cond)) {                                                                             \
      fprintf(stderr, "%s:%d: check failed: %s (last error: %s)\n", __FILE__, __LINE__, #cond, \
              medspring_last_error());                                                         \
      ++g_failures;                                                                            \
    }                                                                                          \
  } while (0)

/* The error names `needle`. */
static int says(const char* needle) {
  return strstr(medspring_last_error(), needle) != NULL;
}

struct device {
  double tip[3];
  int polls, fail_at;
  double last_force[3];
};

static int poll_device(void* user, double time_s, double position_mm[3], double* jaw) {
  struct device* d = (struct device*)user;
  ++d->polls;
  position_mm[0] = d->tip[0];
  position_mm[1] = d->tip[1] - 20.0 * (time_s < 0.25 ? time_s : 0.25); /* 5 mm anterior */
  position_mm[2] = d->tip[2];
  *jaw = 1.0;
  if (d->polls == d->fail_at) position_mm[0] = NAN;
  return 0;
}

static void render_device(void* user, const double force_n[3]) {
  struct device* d = (struct device*)user;
  memcpy(d->last_force, force_n, sizeof d->last_force);
}

int main(int argc, char** argv) {
  const char* folder = argc > 1 ? argv[1] : "c_api_phantom";
  double seed[3];
  CHECK(medspring_write_phantom(folder, seed) == MEDSPRING_OK);
  char ct[1024];
  snprintf(ct, sizeof ct, "%s/ct.nii.gz", folder);

  medspring_tissue* t = NULL;
  CHECK(medspring_tissue_from_image(ct, seed, 162, NULL, &t) == MEDSPRING_OK);
  if (!t) return 1;
  int points = 0, surface = 0, triangles = 0;
  CHECK(medspring_tissue_counts(t, &points, &surface, &triangles) == MEDSPRING_OK);
  CHECK(points > surface && surface > 100 && triangles == 2 * surface - 4);
  double* xyz = malloc(sizeof(double) * 3 * (size_t)points);
  CHECK(medspring_tissue_positions(t, xyz, 3 * (size_t)points) == MEDSPRING_OK);

  /* The most anterior surface point (LPS: anterior is -y), grasped and pulled 5 mm out. */
  int front = 0;
  for (int i = 1; i < surface; ++i)
    if (xyz[3 * i + 1] < xyz[3 * front + 1]) front = i;
  double at[3] = {xyz[3 * front], xyz[3 * front + 1], xyz[3 * front + 2]};
  int grasp = 0;
  CHECK(medspring_tissue_grasp(t, at, 4.0, &grasp) == MEDSPRING_OK);
  double to[3] = {at[0], at[1] - 5.0, at[2]};
  CHECK(medspring_tissue_move_tool(t, grasp, to) == MEDSPRING_OK);
  CHECK(medspring_tissue_step(t, 300) == MEDSPRING_OK);
  double force[3];
  CHECK(medspring_tissue_tool_force(t, grasp, force) == MEDSPRING_OK);
  CHECK(force[1] > 1e-3); /* the kidney pulls the forceps back (+y) */
  CHECK(medspring_tissue_positions(t, xyz, 3 * (size_t)points) == MEDSPRING_OK);
  CHECK(fabs(xyz[3 * front + 1] - (at[1] - 5.0)) < 1e-6);
  double seconds = 0;
  CHECK(medspring_tissue_time(t, &seconds) == MEDSPRING_OK && fabs(seconds - 0.3) < 1e-9);

  /* Misuse: each refused with its status and a message naming the argument. */
  CHECK(medspring_tissue_positions(t, xyz, 5) == MEDSPRING_ERROR_ARGUMENT && says("xyz"));
  CHECK(medspring_tissue_positions(NULL, xyz, 3) == MEDSPRING_ERROR_ARGUMENT && says("tissue"));
  CHECK(medspring_tissue_tool_force(t, 99, force) == MEDSPRING_ERROR_INPUT && says("tool 99"));
  CHECK(medspring_tissue_grasp(t, NULL, 4.0, &grasp) == MEDSPRING_ERROR_ARGUMENT && says("at_mm"));
  double nan3[3] = {NAN, 0, 0};
  CHECK(medspring_tissue_move_tool(t, grasp, nan3) == MEDSPRING_ERROR_INPUT && says("position_mm"));
  CHECK(medspring_tissue_step(t, -2) == MEDSPRING_ERROR_INPUT && says("steps"));
  medspring_tissue* other = NULL;
  CHECK(medspring_tissue_load("/nonexistent/model.json", NULL, &other) == MEDSPRING_ERROR_INPUT &&
        says("/nonexistent/model.json") && other == NULL);
  CHECK(medspring_tissue_from_image(ct, seed, 162, "fastest", &other) == MEDSPRING_ERROR_INPUT &&
        says("fastest"));
  CHECK(medspring_last_error()[0] != '\0');
  CHECK(medspring_version() && medspring_version()[0] >= '0');

  /* Back to rest, and a loop over the tissue's model driven by a C device on a virtual clock. */
  CHECK(medspring_tissue_reset(t) == MEDSPRING_OK);
  medspring_loop* loop = NULL;
  CHECK(medspring_loop_create(t, 1000.0, &loop) == MEDSPRING_OK);
  struct device dev = {{at[0], at[1], at[2]}, 0, 600, {0, 0, 0}};
  CHECK(medspring_loop_set_device(loop, poll_device, render_device, &dev) == MEDSPRING_OK);
  CHECK(medspring_loop_run_ticks(loop, 500) == MEDSPRING_OK);
  medspring_loop_stats s;
  CHECK(medspring_loop_stats_get(loop, &s) == MEDSPRING_OK);
  CHECK(s.steps == 500 && s.holding == 1 && s.stopped == 0);
  CHECK(s.device_force_n[1] > 1e-3 && fabs(dev.last_force[1] - s.device_force_n[1]) < 1e-12);
  CHECK(medspring_loop_positions(loop, xyz, 3 * (size_t)points) == MEDSPRING_OK);
  CHECK(xyz[3 * front + 1] < at[1] - 1.0); /* the coupling pulled the front out */
  /* At poll 600 the device gives NaN: it is dropped, the forceps let go, the loop goes on. */
  CHECK(medspring_loop_run_ticks(loop, 500) == MEDSPRING_OK);
  CHECK(medspring_loop_stats_get(loop, &s) == MEDSPRING_OK);
  CHECK(s.steps == 1000 && s.holding == 0 && s.stopped == 0 && strstr(s.message, "finite") != NULL);
  CHECK(dev.polls == 600);
  CHECK(medspring_loop_set_coupling(loop, -1, 0, 5) == MEDSPRING_ERROR_INPUT && says("coupling"));
  CHECK(medspring_loop_positions(loop, xyz, 2) == MEDSPRING_ERROR_ARGUMENT);

  /* Destroyed handles are refused, not used. */
  medspring_loop_destroy(loop);
  CHECK(medspring_loop_run_ticks(loop, 1) == MEDSPRING_ERROR_ARGUMENT && says("not a live handle"));
  medspring_tissue_destroy(t);
  CHECK(medspring_tissue_step(t, 1) == MEDSPRING_ERROR_ARGUMENT && says("not a live handle"));
  medspring_tissue_destroy(t); /* twice: ignored */
  free(xyz);
  if (g_failures == 0) printf("test_c_api: all checks passed\n");
  return g_failures == 0 ? 0 : 1;
}
