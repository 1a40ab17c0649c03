/* Rig benchmark of the whole transmission (issue 13): models/at4.ptd with the reference controller
 * (models/at4_tcu.cfg) and its driver on the WOT drive-away, as a rig runs it -- the plant stepped
 * in 1 ms host steps (RK4 substeps of 0.1 ms), the controller and driver every controller tick
 * (10 ms) inside the host step that reaches it, through the public APIs only.
 *
 * Three passes over the same 30 s: the first meets every active set for the first time (its
 * analyses and factorizations happen inside host steps, as on a rig without prefactoring: at4 with
 * its lossy meshes has 16 mask bits, above the 12 of `prefactor all`); the model, controller and
 * driver are then reset and the run repeated twice with the cache warm (capacity 256, --cache N:
 * room for every set the drive meets, so the warm passes factor nothing -- a rig that runs its
 * scenario once at start-up is then bounded like a prefactored one).  A fourth pass runs a fresh
 * model prefactored from the list of the sets pass 1 met (ptd_model_save_cached_sets /
 * ptd_model_prefactor_sets): the rig's way when prefactor all is refused; it factors nothing.  Reports, per pass, the
 * median, p99, p99.9 and max host-step time and the analyses/factorizations of the pass; and for
 * the warm passes each host step's best of the two (the work without the host's preemptions).
 * Usage: bench_rig_drive [--t-end S] [--json FILE]   (run from the repository root) */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <time.h>
#include "ptdyn.h"
#include "bench_util.h"
#include "ptdyn_tcu.h"

typedef struct stats {
    double median, p99, p999, max;
    long analyze, factor, events;
} stats;

static void summarize(double *cost, long n, stats *s)
{
    double *c = (double *)malloc(sizeof(double) * (size_t)n);
    memcpy(c, cost, sizeof(double) * (size_t)n);
    qsort(c, (size_t)n, sizeof(double), cmp);
    s->median = c[n / 2];
    s->p99 = c[(long)(0.99 * (double)(n - 1))];
    s->p999 = c[(long)(0.999 * (double)(n - 1))];
    s->max = c[n - 1];
    free(c);
}

int main(int argc, char **argv)
{
    const char *model = "models/at4.ptd", *cfg_path = "models/at4_tcu.cfg", *cycle_path = "models/cycles/wot_driveaway.csv";
    const char *json = NULL;
    const double host_dt = 1e-3;
    double t_end = 30.0, tick, load[3] = { 0, 0, 0 };
    char msg[512];
    ptd_model_def def = ptd_default_model_def();
    ptd_model *m = NULL;
    ptd_tcu_config cfg;
    ptd_tcu *tcu = NULL;
    ptd_driver *drv = NULL;
    ptd_cycle *cyc = NULL;
    ptd_tcu_rig rig;
    ptd_tcu_commands cmd;
    ptd_driver_output d;
    long n, k, every, pass;
    double *cost[4], *best;
    stats st[4], warm;
    ptd_model *m2 = NULL;
    void *list = NULL;
    long list_size = 0;
    int i, cache = 256, sets = 0;
    double bytes = 0.0;
    FILE *f;
    for (i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "--t-end") && i + 1 < argc) t_end = atof(argv[++i]);
        else if (!strcmp(argv[i], "--json") && i + 1 < argc) json = argv[++i];
        else if (!strcmp(argv[i], "--cache") && i + 1 < argc) cache = atoi(argv[++i]);
    }
    def.max_step = 1e-4;
    def.cache_capacity = cache; /* room for every set the drive meets: the warm passes factor nothing */
    if (ptd_model_load_file(model, &def, &m, msg, sizeof msg) != PTD_OK || ptd_model_finalize(m) != PTD_OK) {
        fprintf(stderr, "bench_rig_drive: %s\n", m ? ptd_model_last_error(m) : msg);
        return 1;
    }
    if (ptd_tcu_config_load_file(cfg_path, &cfg, msg, sizeof msg) != PTD_OK || ptd_tcu_create(&cfg.tcu, &tcu, msg, sizeof msg) != PTD_OK ||
        ptd_driver_create(&cfg.driver, &drv, msg, sizeof msg) != PTD_OK || ptd_cycle_load_file(cycle_path, &cyc, msg, sizeof msg) != PTD_OK ||
        ptd_tcu_rig_bind(&rig, &cfg.rig, &cfg.tcu, m, msg, sizeof msg) != PTD_OK) {
        fprintf(stderr, "bench_rig_drive: %s\n", msg);
        return 1;
    }
    tick = cfg.tcu.tick;
    every = (long)floor(tick / host_dt + 0.5);
    n = (long)floor(t_end / host_dt + 0.5);
    for (pass = 0; pass < 4; ++pass) {
        ptd_model *pm = m;
        ptd_model_info i0, i1;
        cost[pass] = (double *)malloc(sizeof(double) * (size_t)n);
        if (pass == 3) {
            /* a fresh model prefactored from the list of the sets pass 1 met: a rig at start-up */
            if (ptd_model_load_file(model, &def, &m2, msg, sizeof msg) != PTD_OK || ptd_model_finalize(m2) != PTD_OK ||
                ptd_model_prefactor_sets(m2, list, list_size) != PTD_OK ||
                ptd_tcu_rig_bind(&rig, &cfg.rig, &cfg.tcu, m2, msg, sizeof msg) != PTD_OK) {
                fprintf(stderr, "bench_rig_drive: %s\n", m2 ? ptd_model_last_error(m2) : msg);
                return 1;
            }
            pm = m2;
        }
        if (pass > 0) {
            if (ptd_model_reset(pm) != PTD_OK) return 1;
            ptd_driver_reset(drv);
            if (ptd_tcu_reset(tcu, 0) != PTD_OK) return 1;
        }
        memset(&cmd, 0, sizeof cmd);
        memset(&d, 0, sizeof d);
        ptd_model_get_info(pm, &i0);
        for (k = 0; k < n; ++k) {
            double t0 = now_ns();
            if (k % every == 0) {
                /* the controller tick: measure, driver, controller, apply */
                ptd_tcu_measurements me;
                double v;
                if (ptd_tcu_rig_measure(&rig, pm, 0.0, PTD_TCU_LEVER_D, &me, &v) != PTD_OK) return 1;
                if (ptd_driver_update(drv, cyc, me.time, v, &d) != PTD_OK) return 1;
                me.throttle = d.throttle;
                if (ptd_tcu_update(tcu, &me, &cmd) != PTD_OK) {
                    fprintf(stderr, "bench_rig_drive: controller: %s\n", ptd_tcu_last_error(tcu));
                    return 1;
                }
                if (ptd_tcu_rig_apply(&rig, pm, &cmd, d.throttle, d.brake_pressure) != PTD_OK) return 1;
            }
            if (ptd_model_step(pm, host_dt) < 0) {
                fprintf(stderr, "bench_rig_drive: %s\n", ptd_model_last_error(pm));
                return 1;
            }
            cost[pass][k] = now_ns() - t0;
        }
        ptd_model_get_info(pm, &i1);
        summarize(cost[pass], n, &st[pass]);
        st[pass].analyze = i1.n_analyze - i0.n_analyze;
        st[pass].factor = i1.n_factor - i0.n_factor;
        st[pass].events = i1.n_events - i0.n_events;
        if (pass == 0) {
            /* the list of the sets the drive met, for pass 4 */
            if (ptd_model_cached_sets_size(m, &list_size) != PTD_OK || !(list = malloc((size_t)list_size)) ||
                ptd_model_save_cached_sets(m, list, list_size) != PTD_OK)
                return 1;
        }
        if (pass < 3) {
            sets = i1.n_cached_sets;
            bytes = i1.cache_bytes;
        }
    }
    best = (double *)malloc(sizeof(double) * (size_t)n);
    for (k = 0; k < n; ++k) best[k] = cost[1][k] < cost[2][k] ? cost[1][k] : cost[2][k];
    summarize(best, n, &warm);
    f = fopen("/proc/loadavg", "r");
    if (f) {
        if (fscanf(f, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3) load[0] = load[1] = load[2] = 0;
        fclose(f);
    }
    printf("rig loop, whole transmission: %s + %s on %s, %.0f s, 1 ms host steps (10 RK4 substeps), controller every %.0f ms, load average %.2f %.2f %.2f\n",
           model, cfg_path, cycle_path, t_end, 1e3 * tick, load[0], load[1], load[2]);
    for (i = 0; i < 4; ++i)
        printf("  %-14s median %7.2f us  p99 %7.2f us  p99.9 %7.2f us  max %8.2f us  (max/median %.1f)  events %ld, analyses/factorizations %ld/%ld\n",
               i == 0 ? "pass 1 (cold)" : i == 1 ? "pass 2 (warm)" : i == 2 ? "pass 3 (warm)" : "from the list", st[i].median / 1e3, st[i].p99 / 1e3,
               st[i].p999 / 1e3, st[i].max / 1e3, st[i].max / st[i].median, st[i].events, st[i].analyze, st[i].factor);
    printf("  %-14s median %7.2f us  p99 %7.2f us  p99.9 %7.2f us  max %8.2f us  (max/median %.1f)  (each host step's best of the warm passes)\n",
           "warm, best", warm.median / 1e3, warm.p99 / 1e3, warm.p999 / 1e3, warm.max / 1e3, warm.max / warm.median);
    printf("  cache: %d sets met by the drive (capacity %d), %.0f kB\n", sets, cache, bytes / 1e3);
    if (json) {
        f = fopen(json, "w");
        if (!f) return 1;
        fprintf(f, "{\"model\": \"%s\", \"cycle\": \"%s\", \"t_end\": %g, \"host_steps\": %ld, \"sets\": %d, \"cache_bytes\": %.0f, \"loadavg\": [%.2f, %.2f, %.2f], \"passes\": [", model,
                cycle_path, t_end, n, sets, bytes, load[0], load[1], load[2]);
        for (i = 0; i < 4; ++i)
            fprintf(f, "%s{\"median_us\": %.4f, \"p99_us\": %.4f, \"p999_us\": %.4f, \"max_us\": %.4f, \"events\": %ld, \"analyze\": %ld, \"factor\": %ld}",
                    i ? ", " : "", st[i].median / 1e3, st[i].p99 / 1e3, st[i].p999 / 1e3, st[i].max / 1e3, st[i].events, st[i].analyze,
                    st[i].factor);
        fprintf(f, "], \"warm_best\": {\"median_us\": %.4f, \"p99_us\": %.4f, \"p999_us\": %.4f, \"max_us\": %.4f}}\n", warm.median / 1e3,
                warm.p99 / 1e3, warm.p999 / 1e3, warm.max / 1e3);
        fclose(f);
    }
    for (i = 0; i < 4; ++i) free(cost[i]);
    free(best);
    free(list);
    ptd_model_destroy(m2);
    ptd_cycle_destroy(cyc);
    ptd_driver_destroy(drv);
    ptd_tcu_destroy(tcu);
    ptd_model_destroy(m);
    return 0;
}
