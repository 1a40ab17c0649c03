/* Long run with repeated stick-slip switches: the constraint residual stays at round-off, KLU
 * analyses each distinct active set once, and the warm step loop allocates nothing. */
#include "support.h"
#include <string.h>
#include "ptdyn_bench.h"

#define MAX_SETS 64

static void million_steps(void **state)
{
    const long n_steps = 1000000;
    const double h = 1e-4;
    ptd_model *m = new_model(h);
    ptd_id in = body(m, "input", 0.05, 0.0), s = body(m, "sun", 0.01, 0.0), r = body(m, "ring", 0.03, 0.0);
    ptd_id c = body(m, "carrier", 0.04, 0.0), out = body(m, "out", 0.2, 0.0), id;
    ptd_planetary_def pd = ptd_default_planetary_def();
    ptd_joint_def jd = ptd_default_joint_def();
    ptd_clutch_def cd = ptd_default_clutch_def();
    ptd_one_way_clutch_def od = ptd_default_one_way_clutch_def();
    ptd_torque_source_def sd = ptd_default_torque_source_def();
    ptd_damper_def dd = ptd_default_damper_def();
    ptd_model_info info, warm;
    unsigned long sets[MAX_SETS];
    int n_sets = 0, k;
    long i, ss_alloc_warm = 0, warm_at = n_steps / 5;
    double worst = 0.0, wmax = 0.0;
    (void)state;
    count_suitesparse_allocations();
    pd.sun = s; pd.ring = r; pd.carrier = c; pd.teeth_sun = 30; pd.teeth_ring = 70;
    OK(m, ptd_add_planetary(m, &pd, &id));
    jd.a = c; jd.b = out;
    OK(m, ptd_add_joint(m, &jd, &id));
    /* input drives the sun through a clutch that slips under the torque peaks */
    cd.a = in; cd.b = s; cd.faces = 2; cd.r_eff = 0.08; cd.mu_static = 0.14; cd.mu_kinetic = 0.11;
    cd.force = ptd_signal_constant(1500.0);
    OK(m, ptd_add_clutch(m, &cd, &id));
    /* a brake on the ring with a pulsing force: holds, slips, opens */
    cd = ptd_default_brake_def();
    cd.a = r; cd.faces = 4; cd.r_eff = 0.1; cd.mu_static = 0.13; cd.mu_kinetic = 0.1;
    cd.force = ptd_signal_sine(600.0, 900.0, 0.7, 0.0);
    OK(m, ptd_add_brake(m, &cd, &id));
    /* a one-way clutch keeps the ring from turning backwards */
    od.a = r; od.b = PTD_GROUND; od.free_direction = 1;
    OK(m, ptd_add_one_way_clutch(m, &od, &id));
    sd.body = in; sd.torque = ptd_signal_sine(20.0, 80.0, 1.3, 0.0);
    OK(m, ptd_add_torque_source(m, &sd, &id));
    dd.a = out; dd.b = PTD_GROUND; dd.damping = 0.8;
    OK(m, ptd_add_damper(m, &dd, &id));
    OK(m, ptd_model_finalize(m));
    for (i = 0; i < n_steps; ++i) {
        double res, w[5];
        OK(m, ptd_model_step(m, h));
        if (i == warm_at) {
            OK(m, ptd_model_get_info(m, &warm));
            ss_alloc_warm = suitesparse_allocations();
        }
        OK(m, ptd_model_constraint_residual(m, &res));
        OK(m, ptd_model_get_speeds(m, w, 5));
        for (k = 0; k < 5; ++k) if (fabs(w[k]) > wmax) wmax = fabs(w[k]);
        if (res > worst) worst = res;
        OK(m, ptd_model_get_info(m, &info));
        for (k = 0; k < n_sets; ++k) if (sets[k] == info.active_mask) break;
        if (k == n_sets && n_sets < MAX_SETS) sets[n_sets++] = info.active_mask;
    }
    OK(m, ptd_model_get_info(m, &info));
    print_message("events %ld, active sets %d, analyses %ld, residual %.3g (max |w| %.3g)\n",
                  info.n_events, n_sets, info.n_analyze, worst, wmax);
    assert_true(info.n_events > 100);           /* the run really switches */
    assert_true(n_sets >= 4);
    assert_true(worst <= 1e-12 * wmax);
    /* one analysis per distinct set (including sets only tried inside the mode iteration), never
     * twice: with no eviction, every analysis left its own cache entry */
    assert_int_equal(info.n_analyze, ptd_bench_cached_sets(m));
    assert_int_equal(info.n_factor, info.n_analyze);
    assert_true(n_sets <= info.n_analyze);
    assert_true(info.n_cache_hits > info.n_events / 2);
    assert_true(warm.n_analyze == info.n_analyze); /* all sets seen during warm-up */
    assert_int_equal(info.n_alloc, warm.n_alloc);  /* ptdyn allocated nothing after warm-up */
    assert_int_equal(suitesparse_allocations(), ss_alloc_warm); /* nor did KLU */
    ptd_model_destroy(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(million_steps),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
