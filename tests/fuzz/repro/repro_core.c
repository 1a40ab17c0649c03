/*
 * Reproducers of the core bugs found by the fuzzing campaign (tests/fuzz/README.md).
 * Not part of `make test`: each case FAILS until the core is fixed.  Every case runs in a child
 * process with a time limit, so a hang is reported instead of blocking.
 *
 *   cc -std=c99 -O1 -g -Iinclude tests/fuzz/repro/repro_core.c build/libptdyn.a \
 *      -lklu -lamd -lcolamd -lbtf -lsuitesparseconfig -lm -o build/repro_core
 *   build/repro_core tests/fuzz/repro          # from the repository root
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "ptdyn.h"

static const char *dir = "tests/fuzz/repro";

static ptd_model *load(const char *file)
{
    char path[512], msg[512];
    ptd_model *m = NULL;
    snprintf(path, sizeof path, "%s/%s", dir, file);
    if (ptd_model_load_file(path, NULL, &m, msg, (int)sizeof msg) != PTD_OK) {
        printf("    cannot load: %s\n", msg);
        exit(3);
    }
    return m;
}

/* The state after a PTD_OK finalize must be finite (else finalize must fail). */
static int state_finite_after_finalize(const char *file)
{
    ptd_model *m = load(file);
    double w[16], a[16];
    int n, i, bad = 0;
    ptd_status st = ptd_model_finalize(m);
    if (st != PTD_OK) {
        printf("    finalize: %s: %s\n", ptd_status_string(st), ptd_model_last_error(m));
        ptd_model_destroy(m);
        return 0; /* a clean error is the fixed behaviour */
    }
    n = ptd_model_body_count(m);
    ptd_model_get_speeds(m, w, n);
    ptd_model_get_accelerations(m, a, n);
    for (i = 0; i < n; i++) {
        if (!isfinite(w[i]) || !isfinite(a[i])) {
            printf("    finalize returned PTD_OK but body %d has speed %g, acceleration %g\n", i + 1, w[i], a[i]);
            bad = 1;
        }
    }
    ptd_model_destroy(m);
    return bad;
}

static int case_speed(void) { return state_finite_after_finalize("core_nonfinite_finalize_speed.ptd"); }
static int case_nan(void) { return state_finite_after_finalize("core_nonfinite_finalize_nan.ptd"); }
static int case_accel(void) { return state_finite_after_finalize("core_nonfinite_finalize_accel.ptd"); }

/* A step that returns PTD_OK must leave a finite state (accelerations and element torques too). */
static int case_after_step(void)
{
    ptd_model *m = load("core_nonfinite_after_step.ptd");
    ptd_body_state bs;
    ptd_element_state es;
    ptd_status st = ptd_model_finalize(m);
    int bad = 0;
    if (st == PTD_OK) st = ptd_model_step(m, 1e-6);
    if (st != PTD_OK) {
        printf("    %s: %s\n", ptd_status_string(st), ptd_model_last_error(m));
        ptd_model_destroy(m);
        return 0;
    }
    ptd_body_get_state(m, 1, &bs);
    ptd_element_get_state(m, 1, &es);
    if (!isfinite(bs.angle) || !isfinite(bs.speed) || !isfinite(bs.acceleration) || !isfinite(es.torque)) {
        printf("    step returned PTD_OK with angle %g, speed %g, acceleration %g, vehicle torque %g\n", bs.angle, bs.speed,
               bs.acceleration, es.torque);
        bad = 1;
    }
    ptd_model_destroy(m);
    return bad;
}

/* After a failed reset, stepping must be refused (PTD_ERR_PHASE) until a reset succeeds. */
static int step_after_failed_reset(int cache_capacity, int gear)
{
    ptd_model_def d = ptd_default_model_def();
    ptd_model *m = NULL;
    ptd_body_def b = ptd_default_body_def();
    ptd_id a, b2, e;
    ptd_status st;
    d.cache_capacity = cache_capacity;
    ptd_model_create(&d, &m);
    if (gear) {
        ptd_gear_def g = ptd_default_gear_def();
        b.name = "a"; b.inertia = 1; b.speed = 3; ptd_add_body(m, &b, &a);
        b.name = "b"; b.inertia = 2; b.speed = 1; ptd_add_body(m, &b, &b2);
        g.input = a; g.output = b2; g.ratio = 3; ptd_add_gear(m, &g, &e);
    } else {
        ptd_clutch_def c = ptd_default_brake_def();
        b.name = "a"; b.inertia = 1e20; b.speed = 1; ptd_add_body(m, &b, &a);
        c.a = a; c.faces = 1; c.r_eff = 0.1; c.mu_static = 0.1; c.mu_kinetic = 0.1;
        c.force = ptd_signal_constant(1000);
        ptd_add_brake(m, &c, &e);
    }
    st = ptd_model_finalize(m);
    if (st != PTD_OK) { printf("    finalize: %s\n", ptd_model_last_error(m)); ptd_model_destroy(m); return 2; }
    ptd_body_set_initial(m, a, 0.0, gear ? 100.0 : 0.0);
    st = ptd_model_reset(m);
    printf("    reset: %s: %s\n", ptd_status_string(st), ptd_model_last_error(m));
    if (st == PTD_OK) { ptd_model_destroy(m); return 0; }
    fflush(stdout);
    st = ptd_model_step(m, 1e-3);
    printf("    step after the failed reset: %s\n", ptd_status_string(st));
    ptd_model_destroy(m);
    return st == PTD_OK;
}
static int case_reset_gear(void) { return step_after_failed_reset(32, 1); }
static int case_reset_cache1(void) { return step_after_failed_reset(1, 0); }

/* 100 host steps of 1 ms from a large start time must integrate 0.1 s (w = 100 + 10/2 * 0.1). */
static int time_eps_case(double start_time)
{
    ptd_model_def d = ptd_default_model_def();
    ptd_model *m = NULL;
    ptd_body_def b = ptd_default_body_def();
    ptd_torque_source_def src = ptd_default_torque_source_def();
    ptd_body_state bs;
    ptd_model_info info;
    ptd_id a, e;
    ptd_status st = PTD_OK;
    double t0, t1;
    int j, bad;
    d.start_time = start_time;
    ptd_model_create(&d, &m);
    b.inertia = 2.0; b.speed = 100.0; ptd_add_body(m, &b, &a);
    src.body = a; src.torque = ptd_signal_constant(10.0); ptd_add_torque_source(m, &src, &e);
    ptd_model_finalize(m);
    ptd_model_get_time(m, &t0);
    for (j = 0; j < 100 && st == PTD_OK; j++) st = ptd_model_step(m, 1e-3);
    ptd_model_get_time(m, &t1);
    ptd_body_get_state(m, a, &bs);
    ptd_model_get_info(m, &info);
    /* the clock at |t| = 1.7e9 cannot represent 1 ms steps exactly (ulp 2.4e-7 s): the state
     * must match the time the clock really advanced, 100 + 5 (t1 - t0) */
    printf("    start %g: status %s, time +%.9g s, %ld RK4 steps, w = %.9g (exact for that time %.9g)\n", start_time,
           ptd_status_string(st), t1 - t0, info.n_steps, bs.speed, 100.0 + 5.0 * (t1 - t0));
    bad = st == PTD_OK && fabs(bs.speed - (100.0 + 5.0 * (t1 - t0))) > 1e-9;
    ptd_model_destroy(m);
    return bad;
}
static int case_time_eps(void) { return time_eps_case(1.7e9) | time_eps_case(1e8); }

/* advance must return (PTD_OK or an error) instead of spinning when t + max_step == t. */
static int case_time_resolution(void)
{
    ptd_model *m = load("core_time_resolution_hang.ptd");
    ptd_status st = ptd_model_finalize(m);
    if (st == PTD_OK) st = ptd_model_advance(m, 1e15 + 2000.0);
    printf("    advance returned %s: %s\n", ptd_status_string(st), ptd_model_last_error(m));
    ptd_model_destroy(m);
    return 0;
}

/* The same with a small max_step at a moderate time (1e8 s): the API form of the hang. */
static int case_time_resolution_api(void)
{
    ptd_model_def d = ptd_default_model_def();
    ptd_model *m = NULL;
    ptd_body_def b = ptd_default_body_def();
    ptd_id id;
    ptd_status st;
    d.start_time = 1e8;
    d.max_step = 1e-9;
    ptd_model_create(&d, &m);
    ptd_add_body(m, &b, &id);
    st = ptd_model_finalize(m);
    if (st == PTD_OK) st = ptd_model_step(m, 0.01);
    printf("    step returned %s: %s\n", ptd_status_string(st), ptd_model_last_error(m));
    ptd_model_destroy(m);
    return 0;
}

/* Building n bodies costs O(n^2): the name-uniqueness check scans all bodies (and elements). */
static int case_quadratic_names(void)
{
    ptd_model *m = NULL;
    ptd_body_def b = ptd_default_body_def();
    char name[32];
    ptd_id id;
    int i, n = 100000;
    struct timespec t0, t1;
    double s;
    ptd_model_create(NULL, &m);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (i = 0; i < n; i++) {
        sprintf(name, "b%d", i);
        b.name = name;
        if (ptd_add_body(m, &b, &id) != PTD_OK) break;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    s = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    printf("    %d ptd_add_body calls took %.2f s\n", n, s);
    ptd_model_destroy(m);
    return s > 1.0;
}

typedef struct kase {
    const char *name;
    int (*run)(void);
    int seconds;
} kase;

int main(int argc, char **argv)
{
    static const kase cases[] = {
        { "finalize leaves speed = inf (inertia=1e308 speed=7)", case_speed, 10 },
        { "finalize leaves -inf / NaN speeds (dense operator, inf * 0)", case_nan, 10 },
        { "finalize leaves acceleration = inf (inertia=1e-300)", case_accel, 10 },
        { "step returns PTD_OK with acceleration -inf (vehicle, huge drag)", case_after_step, 10 },
        { "step after a failed reset (gear speeds violated) returns PTD_OK", case_reset_gear, 10 },
        { "step after a failed reset, cache_capacity 1: reads entries[-1]", case_reset_cache1, 10 },
        { "large start time: step(1e-3) moves the time without integrating", case_time_eps, 10 },
        { "advance hangs when t + max_step == t (start_time 1e15)", case_time_resolution, 5 },
        { "step hangs when t + max_step == t (start_time 1e8, max_step 1e-9)", case_time_resolution_api, 5 },
        { "ptd_add_body is O(n) per call: 100000 bodies", case_quadratic_names, 60 },
    };
    int i, failed = 0;
    if (argc > 1) dir = argv[1];
    for (i = 0; i < (int)(sizeof cases / sizeof cases[0]); i++) {
        pid_t pid;
        int status = 0, r;
        printf("[%s]\n", cases[i].name);
        fflush(stdout);
        pid = fork();
        if (pid == 0) {
            alarm((unsigned)cases[i].seconds);
            exit(cases[i].run());
        }
        waitpid(pid, &status, 0);
        if (WIFSIGNALED(status)) {
            r = 1;
            if (WTERMSIG(status) == SIGALRM)
                printf("    HANG: killed after the %d s limit\n", cases[i].seconds);
            else
                printf("    CRASH: signal %d (%s)\n", WTERMSIG(status), strsignal(WTERMSIG(status)));
        } else {
            r = WEXITSTATUS(status);
        }
        printf("    -> %s\n", r ? "FAIL (bug present)" : "ok");
        failed += r != 0;
    }
    printf("%d of %d cases fail\n", failed, (int)(sizeof cases / sizeof cases[0]));
    return failed ? 1 : 0;
}
