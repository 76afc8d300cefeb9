/* The 1 kHz control loop of examples/embedded_controller through flexarm's C interface
 * (flexarm/flexarm_c.h), compiled as C99: for DFS, PD and LQR, read the sensors (here the
 * simulated plant), step the controller, write the torque. Prints the controller step time
 * (min / median / max) and the settled state; --csv FILE writes every tick
 * ("controller,k,t,u,x_1..x_6"), which ctest compares with flexarm::simulate().
 *
 *   c_controller [--csv FILE]
 *
 * Start-up uses the C interface's design helpers (model, LQR gain, plant map); the loop only
 * calls *_step functions, which allocate nothing and cannot fail. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */

#include <flexarm/flexarm_c.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Firmware configuration: the paper's scenario (python/flexarm/scenarios/paper.toml). */
enum { N_MODES = 2, N_STATES = 2 * (N_MODES + 1), HUB_VELOCITY = N_MODES + 1, N_TICKS = 2000 };
static const double RATE_HZ = 1000.0;
static const double ZETA1 = 0.01;
static const double PD_KP = 1.2, PD_KD = 0.8;
static const double DFS_K = 55.0;
static const int DFS_DELAY = 5; /* tau = 5 ms */
static const double LQR_Q_POSITIONS = 10.0, LQR_R = 1.0;
static const double X0[N_STATES] = {0.0, 0.0, 1e-3, 0.0, 1e-5, 0.0};

enum controller_kind { DFS = 0, PD = 1, LQR = 2, N_KINDS = 3 };
static const char* const NAMES[N_KINDS] = {"dfs", "pd", "lqr"};

/* Static storage: the loop touches no heap. */
static double g_x[N_KINDS][N_TICKS + 1][N_STATES];
static double g_u[N_KINDS][N_TICKS + 1];
static double g_step_ns[N_TICKS + 1];

static int check(flexarm_status status, const char* what) {
  if (status == FLEXARM_OK) return 0;
  fprintf(stderr, "%s failed: %s: %s\n", what, flexarm_status_name(status),
          flexarm_last_error_message());
  return 1;
}

static double now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int compare_doubles(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

struct controllers {
  flexarm_dfs* dfs;
  flexarm_pd* pd;
  flexarm_state_feedback* lqr;
};

/* One tick's controller step from the sensors: theta, theta' and the full measured state. */
static double control_step(const struct controllers* c, enum controller_kind kind,
                           const double* x) {
  switch (kind) {
    case DFS:
      return flexarm_dfs_step(c->dfs, x[0]);
    case PD:
      return flexarm_pd_step(c->pd, x[0], x[HUB_VELOCITY]);
    case LQR:
      return flexarm_state_feedback_step(c->lqr, x);
    default:
      return 0.0;
  }
}

static void control_loop(const struct controllers* c, enum controller_kind kind,
                         flexarm_plant* plant) {
  double x[N_STATES]; /* the simulated arm's state: what the sensors read */
  int k, j;
  memcpy(x, X0, sizeof x);
  if (kind == DFS) flexarm_dfs_reset(c->dfs, x[0]); /* at rest before t = 0 */
  for (k = 0;; ++k) {
    double t0, t1, u;
    t0 = now_ns();
    u = control_step(c, kind, x);
    t1 = now_ns();
    g_step_ns[k] = t1 - t0;
    for (j = 0; j < N_STATES; ++j) g_x[kind][k][j] = x[j];
    g_u[kind][k] = u;
    if (k == N_TICKS) break;
    flexarm_plant_step(plant, x, u); /* write the torque; one period passes with it held */
  }
}

static void report(enum controller_kind kind) {
  const double* x = g_x[kind][N_TICKS];
  qsort(g_step_ns, N_TICKS + 1, sizeof g_step_ns[0], compare_doubles);
  printf("%-4s controller step ns: min %.0f  median %.0f  max %.0f\n", NAMES[kind], g_step_ns[0],
         g_step_ns[N_TICKS / 2], g_step_ns[N_TICKS]);
  printf(
      "     state at t = %.3f s: theta %.6e rad, q1 %.6e m, q2 %.6e m, theta' %.6e rad/s, "
      "q1' %.6e m/s, q2' %.6e m/s\n",
      N_TICKS / RATE_HZ, x[0], x[1], x[2], x[3], x[4], x[5]);
}

static int write_csv(const char* path) {
  int kind, k, j;
  FILE* f = fopen(path, "w");
  if (f == NULL) {
    fprintf(stderr, "cannot write %s\n", path);
    return 1;
  }
  fprintf(f, "controller,k,t,u,theta,q1,q2,theta_dot,q1_dot,q2_dot\n");
  for (kind = 0; kind < N_KINDS; ++kind) {
    for (k = 0; k <= N_TICKS; ++k) {
      fprintf(f, "%s,%d,%.17g,%.17g", NAMES[kind], k, k / RATE_HZ, g_u[kind][k]);
      for (j = 0; j < N_STATES; ++j) fprintf(f, ",%.17g", g_x[kind][k][j]);
      fprintf(f, "\n");
    }
  }
  return fclose(f) == 0 ? 0 : 1;
}

int main(int argc, char** argv) {
  double A[N_STATES * N_STATES], b[N_STATES], Q[N_STATES * N_STATES], K[N_STATES];
  const flexarm_beam beam = flexarm_beam_paper();
  struct controllers c = {NULL, NULL, NULL};
  flexarm_plant* plant = NULL;
  flexarm_dfs* refused = NULL;
  const char* csv_path = NULL;
  int i, kind, failed = 0;

  for (i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--csv") == 0 && i + 1 < argc) {
      csv_path = argv[++i];
    } else {
      fprintf(stderr, "usage: %s [--csv FILE]\n", argv[0]);
      return 2;
    }
  }

  /* Start-up: design with the C interface's helpers. */
  memset(Q, 0, sizeof Q);
  for (i = 0; i < N_STATES / 2; ++i) Q[i * N_STATES + i] = LQR_Q_POSITIONS;
  failed |= check(flexarm_amm_state_space(&beam, N_MODES, ZETA1, A, b, N_STATES),
                  "flexarm_amm_state_space");
  if (!failed) failed |= check(flexarm_lqr_gain(A, b, Q, LQR_R, N_STATES, K), "flexarm_lqr_gain");
  if (!failed) {
    failed |= check(flexarm_plant_create_rk4(A, b, N_STATES, 1.0 / RATE_HZ, 1, &plant),
                    "flexarm_plant_create_rk4");
    failed |= check(flexarm_dfs_create(DFS_K, DFS_DELAY, &c.dfs), "flexarm_dfs_create");
    failed |= check(flexarm_pd_create(PD_KP, PD_KD, &c.pd), "flexarm_pd_create");
    failed |=
        check(flexarm_state_feedback_create(K, N_STATES, &c.lqr), "flexarm_state_feedback_create");
  }
  /* Bad input is refused at creation with a code and a message, never in the loop. */
  if (flexarm_dfs_create(DFS_K, 0, &refused) == FLEXARM_ERROR_OUT_OF_RANGE && refused == NULL) {
    printf("flexarm %s C controller; a zero delay is refused: %s\n", flexarm_version(),
           flexarm_last_error_message());
  } else {
    fprintf(stderr, "a zero DFS delay was not refused\n");
    failed = 1;
  }

  if (!failed) {
    printf("     LQR gain K = [%.6g %.6g %.6g %.6g %.6g %.6g]\n", K[0], K[1], K[2], K[3], K[4],
           K[5]);
    for (kind = 0; kind < N_KINDS; ++kind) {
      control_loop(&c, (enum controller_kind)kind, plant);
      report((enum controller_kind)kind);
    }
    if (csv_path != NULL && write_csv(csv_path) != 0) failed = 1;
  }

  flexarm_dfs_destroy(c.dfs);
  flexarm_pd_destroy(c.pd);
  flexarm_state_feedback_destroy(c.lqr);
  flexarm_plant_destroy(plant);
  return failed ? 1 : 0;
}
