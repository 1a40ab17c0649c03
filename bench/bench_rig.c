/* Rig benchmark (issue 13): the ecu_loop host loop at 1 kHz (RK4 substeps of 0.1 ms inside) over
 * at least 1e5 host steps -- the at4 1 -> 2 shift, reset and run again -- with and without
 * prefactoring.  Reports the median, p99, p99.9 and max host-step time, the load average, and the
 * analyses / factorizations after finalize (zero with prefactoring).
 * Usage: bench_rig [MODEL.ptd] [--repeats N] [--json FILE]   (run from the repository root) */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "ptdyn.h"
#include "bench_util.h"

typedef struct result {
    double median, p99, p999, max;
    /* per host step of the shift, the best of the repeats (the same work each time): the cost of
     * the work without the host's preemptions; its median and max, and the worst step's RK4 work */
    double best_median, best_max;
    long best_max_step, best_max_work, median_work;
    long steps, analyze_after, factor_after, sets;
    double bytes;
} result;

static int run(const char *path, int prefactor, int repeats, result *r)
{
    const double host_dt = 1e-3;
    const int per_run = 2500; /* the 2.5 s shift */
    char msg[512];
    ptd_model_def def = ptd_default_model_def();
    ptd_model *m = NULL;
    ptd_model_info i0, i1;
    double *cost, *best;
    long *work;
    long n = 0;
    int k, j;
    def.max_step = 1e-4;
    def.prefactor = prefactor;
    if (ptd_model_load_file(path, &def, &m, msg, sizeof msg) != PTD_OK) {
        fprintf(stderr, "bench_rig: %s\n", msg);
        return 1;
    }
    if (ptd_model_finalize(m) != PTD_OK) {
        fprintf(stderr, "bench_rig: %s\n", ptd_model_last_error(m));
        return 1;
    }
    ptd_model_get_info(m, &i0);
    cost = (double *)malloc(sizeof(double) * (size_t)per_run * (size_t)repeats);
    best = (double *)malloc(sizeof(double) * (size_t)per_run);
    work = (long *)malloc(sizeof(long) * (size_t)per_run);
    for (j = 0; j < repeats; ++j) {
        ptd_model_info a, b;
        if (j > 0 && ptd_model_reset(m) != PTD_OK) return 1;
        for (k = 0; k < per_run; ++k) {
            double t0, dt;
            ptd_body_state bs;
            ptd_model_get_info(m, &a);
            t0 = now_ns();
            if (ptd_model_step(m, host_dt) < 0) {
                fprintf(stderr, "bench_rig: %s\n", ptd_model_last_error(m));
                return 1;
            }
            ptd_body_get_state(m, 1, &bs); /* what a controller reads */
            dt = now_ns() - t0;
            cost[n++] = dt;
            ptd_model_get_info(m, &b);
            if (j == 0 || dt < best[k]) best[k] = dt;
            work[k] = (b.n_steps - a.n_steps) + (b.n_event_trials - a.n_event_trials); /* RK4 steps + trials */
        }
    }
    ptd_model_get_info(m, &i1);
    r->best_max = 0.0;
    r->best_max_step = 0;
    for (k = 0; k < per_run; ++k)
        if (best[k] > r->best_max) r->best_max = best[k], r->best_max_step = k;
    r->best_max_work = work[r->best_max_step];
    qsort(best, (size_t)per_run, sizeof(double), cmp);
    r->best_median = best[per_run / 2];
    {
        /* the median work: sort a copy of the work counts (as doubles) */
        double *wd = (double *)malloc(sizeof(double) * (size_t)per_run);
        for (k = 0; k < per_run; ++k) wd[k] = (double)work[k];
        qsort(wd, (size_t)per_run, sizeof(double), cmp);
        r->median_work = (long)wd[per_run / 2];
        free(wd);
    }
    free(best);
    free(work);
    qsort(cost, (size_t)n, sizeof(double), cmp);
    r->median = cost[n / 2];
    r->p99 = cost[(long)(0.99 * (double)(n - 1))];
    r->p999 = cost[(long)(0.999 * (double)(n - 1))];
    r->max = cost[n - 1];
    r->steps = n;
    r->analyze_after = i1.n_analyze - i0.n_analyze;
    r->factor_after = i1.n_factor - i0.n_factor;
    r->sets = i1.n_cached_sets;
    r->bytes = i1.cache_bytes;
    free(cost);
    ptd_model_destroy(m);
    return 0;
}

int main(int argc, char **argv)
{
    const char *path = "models/at4_shift12.ptd", *json = NULL;
    int repeats = 40, i;
    result r[2];
    double load[3] = { 0, 0, 0 };
    FILE *f;
    for (i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--json") && i + 1 < argc) json = argv[++i];
        else path = argv[i];
    }
    if (repeats < 1) repeats = 1;
    for (i = 0; i < 2; ++i)
        if (run(path, i == 1 ? PTD_PREFACTOR_ALL : PTD_PREFACTOR_NONE, repeats, &r[i])) return 1;
    f = fopen("/proc/loadavg", "r");
    if (f) {
        if (fscanf(f, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3) load[0] = load[1] = load[2] = 0;
        fclose(f);
    }
    printf("rig loop: %s, 1 ms host steps (10 RK4 substeps), %ld host steps, load average %.2f %.2f %.2f\n", path, r[0].steps,
           load[0], load[1], load[2]);
    for (i = 0; i < 2; ++i)
        printf("  %-12s median %7.2f us  p99 %7.2f us  p99.9 %7.2f us  max %8.2f us  (max/median %.1f)  analyses/factorizations after finalize %ld/%ld, %ld sets, %.0f kB\n",
               i ? "prefactor" : "on demand", r[i].median / 1e3, r[i].p99 / 1e3, r[i].p999 / 1e3, r[i].max / 1e3,
               r[i].max / r[i].median, r[i].analyze_after, r[i].factor_after, r[i].sets, r[i].bytes / 1e3);
    printf("  the work alone (each host step's best of %d repeats: the same work without the host's preemptions; on demand,\n"
           "  the repeats after the first find their sets cached, so this is its warm cost):\n", repeats);
    for (i = 0; i < 2; ++i)
        printf("  %-12s median %7.2f us  max %8.2f us  (max/median %.1f) at host step %ld: %ld RK4 steps + trials (median %ld)\n",
               i ? "prefactor" : "on demand", r[i].best_median / 1e3, r[i].best_max / 1e3, r[i].best_max / r[i].best_median,
               r[i].best_max_step, r[i].best_max_work, r[i].median_work);
    if (json) {
        f = fopen(json, "w");
        if (!f) return 1;
        fprintf(f, "{\"model\": \"%s\", \"host_steps\": %ld, \"loadavg\": [%.2f, %.2f, %.2f], \"cases\": [", path, r[0].steps, load[0],
                load[1], load[2]);
        for (i = 0; i < 2; ++i)
            fprintf(f, "%s{\"prefactor\": %d, \"median_us\": %.4f, \"p99_us\": %.4f, \"p999_us\": %.4f, \"max_us\": %.4f, \"analyze_after\": %ld, \"factor_after\": %ld, \"sets\": %ld, \"cache_bytes\": %.0f, \"best_median_us\": %.4f, \"best_max_us\": %.4f, \"best_max_work\": %ld, \"median_work\": %ld}",
                    i ? ", " : "", i, r[i].median / 1e3, r[i].p99 / 1e3, r[i].p999 / 1e3, r[i].max / 1e3, r[i].analyze_after,
                    r[i].factor_after, r[i].sets, r[i].bytes, r[i].best_median / 1e3, r[i].best_max / 1e3, r[i].best_max_work,
                    r[i].median_work);
        fprintf(f, "]}\n");
        fclose(f);
    }
    return 0;
}
