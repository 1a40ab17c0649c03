/* An ECU-rig style host loop: load the reference model, step it at a fixed 1 ms host rate
 * (RK4 substeps of 0.1 ms inside), read the outputs a controller would see, and report the
 * worst and median cost of one host step.  Build: make examples; run: build/examples/ecu_loop */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "ptdyn.h"

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "models/at4_shift12.ptd";
    const double host_dt = 1e-3;
    const int n_host = 2500;
    char msg[512];
    ptd_model_def def = ptd_default_model_def();
    ptd_model *m = NULL;
    ptd_id engine, output, b2;
    double *cost = malloc(sizeof(double) * n_host);
    int k;
    def.max_step = 1e-4;
    if (ptd_model_load_file(path, &def, &m, msg, sizeof msg) != PTD_OK) {
        fprintf(stderr, "ecu_loop: %s\n", msg);
        return 1;
    }
    if (ptd_model_finalize(m) != PTD_OK ||
        ptd_model_find_body(m, "engine", &engine) != PTD_OK ||
        ptd_model_find_body(m, "c1r2", &output) != PTD_OK ||
        ptd_model_find_element(m, "b2", &b2) != PTD_OK) {
        fprintf(stderr, "ecu_loop: %s\n", ptd_model_last_error(m));
        ptd_model_destroy(m);
        return 1;
    }
    printf("    t [s]   engine [rpm]  output [rad/s]  b2 torque [N m]  b2 mode  dof\n");
    for (k = 0; k < n_host; ++k) {
        ptd_body_state e, o;
        ptd_element_state s;
        int dof;
        double t0 = now_ns();
        ptd_status st = ptd_model_step(m, host_dt);
        cost[k] = now_ns() - t0;
        if (st != PTD_OK) {
            fprintf(stderr, "ecu_loop: step %d: %s\n", k, ptd_model_last_error(m));
            break;
        }
        ptd_body_get_state(m, engine, &e);
        ptd_body_get_state(m, output, &o);
        ptd_element_get_state(m, b2, &s);
        ptd_model_get_dof(m, &dof);
        if ((k + 1) % 100 == 0)
            printf("%9.3f %14.1f %15.3f %16.2f %8s %4d\n", (k + 1) * host_dt, e.speed * 30.0 / 3.141592653589793,
                   o.speed, s.torque, ptd_mode_string(s.mode), dof);
    }
    qsort(cost, (size_t)k, sizeof(double), cmp);
    printf("host step of %.0f us (10 RK4 substeps): median %.2f us, worst %.2f us over %d steps\n",
           host_dt * 1e6, cost[k / 2] / 1e3, cost[k - 1] / 1e3, k);
    free(cost);
    ptd_model_destroy(m);
    return 0;
}
