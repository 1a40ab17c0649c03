/* Planetary set: Willis speed ratios with each member held and the static torque split
 * sun : ring : carrier = 1 : k : -(1+k), with massless planets and with a planet body. */
#include "support.h"

enum { SUN, RING, CARRIER };

/* Hold member `held`, drive member `in` with a torque, load the third with a damper to ground;
 * after some time check the speed ratio and the torque split. */
static void run_case(int held, int in, int with_planet)
{
    const int zs = with_planet ? 40 : 39, zr = with_planet ? 86 : 72; /* planets need Zr - Zs even */
    const double k = (double)zr / zs;
    const double willis[3] = {1.0, k, -(1.0 + k)}; /* coefficients of w_s, w_r, w_c */
    const char *names[3] = {"sun", "ring", "carrier"};
    ptd_model *m = new_model(1e-3);
    ptd_id b[3], planet = 0, pg, hold, src, load;
    ptd_planetary_def pd = ptd_default_planetary_def();
    ptd_joint_def jd = ptd_default_joint_def();
    ptd_torque_source_def sd = ptd_default_torque_source_def();
    ptd_damper_def dd = ptd_default_damper_def();
    ptd_body_state st[3];
    double tq[3], lambda_ratio;
    int out = 3 - held - in, i;
    for (i = 0; i < 3; ++i) b[i] = body(m, names[i], 0.01 * (i + 1), 0.0);
    if (with_planet) planet = body(m, "planet", 0.0004, 0.0);
    pd.sun = b[SUN]; pd.ring = b[RING]; pd.carrier = b[CARRIER];
    pd.teeth_sun = zs; pd.teeth_ring = zr; pd.planet = planet;
    OK(m, ptd_add_planetary(m, &pd, &pg));
    jd.a = b[held]; jd.b = PTD_GROUND;
    OK(m, ptd_add_joint(m, &jd, &hold));
    sd.body = b[in]; sd.torque = ptd_signal_constant(10.0);
    OK(m, ptd_add_torque_source(m, &sd, &src));
    dd.a = b[out]; dd.b = PTD_GROUND; dd.damping = 0.05;
    OK(m, ptd_add_damper(m, &dd, &load));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_model_advance(m, 0.7));
    for (i = 0; i < 3; ++i) OK(m, ptd_body_get_state(m, b[i], &st[i]));
    /* speed ratio: willis[in] w_in + willis[out] w_out = 0 with w_held = 0 */
    assert_true(fabs(st[held].speed) < 1e-14);
    assert_true(fabs(st[in].speed) > 1.0);
    assert_true(rel_err(st[out].speed / st[in].speed, -willis[in] / willis[out]) < 1e-12);
    if (with_planet) {
        /* planet spin from the sun mesh: Zs (w_s - w_c) = -Zp (w_p - w_c) */
        ptd_body_state sp;
        double zp = 0.5 * (zr - zs);
        OK(m, ptd_body_get_state(m, planet, &sp));
        assert_true(rel_err(sp.speed, st[CARRIER].speed - zs * (st[SUN].speed - st[CARRIER].speed) / zp) < 1e-12);
    }
    /* torque split of the set itself: torque on each member is -willis * lambda */
    for (i = 0; i < 3; ++i) OK(m, ptd_element_torque_on(m, pg, b[i], &tq[i]));
    lambda_ratio = tq[SUN];
    if (!with_planet) {
        for (i = 0; i < 3; ++i)
            assert_true(fabs(tq[i] - willis[i] * lambda_ratio) <= 1e-12 * fabs(tq[CARRIER]));
        /* torque balance of the massless set: the three torques sum to zero */
        assert_true(fabs(tq[0] + tq[1] + tq[2]) <= 1e-12 * fabs(tq[CARRIER]));
    }
    ptd_model_destroy(m);
}

static void willis_ratios_massless(void **state)
{
    int held, in;
    (void)state;
    for (held = 0; held < 3; ++held)
        for (in = 0; in < 3; ++in)
            if (in != held) run_case(held, in, 0);
}

static void willis_ratios_with_planet_body(void **state)
{
    int held, in;
    (void)state;
    for (held = 0; held < 3; ++held)
        for (in = 0; in < 3; ++in)
            if (in != held) run_case(held, in, 1);
}

/* Static split with the carrier held still by a brake-free joint and known torques: with sun
 * torque T_s applied and ring held, the ring reaction is k T_s and the carrier carries -(1+k) T_s. */
static void static_torque_split(void **state)
{
    const int zs = 40, zr = 87;
    const double k = (double)zr / zs, Ts = 25.0;
    ptd_model *m = new_model(1e-3);
    ptd_id s = body(m, "s", 0.01, 0.0), r = body(m, "r", 0.02, 0.0), c = body(m, "c", 0.03, 0.0);
    ptd_id pg, jr, jc, src;
    ptd_planetary_def pd = ptd_default_planetary_def();
    ptd_joint_def jd = ptd_default_joint_def();
    ptd_torque_source_def sd = ptd_default_torque_source_def();
    ptd_element_state es;
    double ts, tr, tc;
    (void)state;
    pd.sun = s; pd.ring = r; pd.carrier = c; pd.teeth_sun = zs; pd.teeth_ring = zr;
    OK(m, ptd_add_planetary(m, &pd, &pg));
    jd.a = r; jd.b = PTD_GROUND; OK(m, ptd_add_joint(m, &jd, &jr));
    jd.a = c; jd.b = PTD_GROUND; OK(m, ptd_add_joint(m, &jd, &jc));
    sd.body = s; sd.torque = ptd_signal_constant(Ts); OK(m, ptd_add_torque_source(m, &sd, &src));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_element_torque_on(m, pg, s, &ts));
    OK(m, ptd_element_torque_on(m, pg, r, &tr));
    OK(m, ptd_element_torque_on(m, pg, c, &tc));
    /* everything held: sun at rest, so the set returns -Ts on the sun */
    assert_true(rel_err(ts, -Ts) < 1e-12);
    assert_true(rel_err(tr, -k * Ts) < 1e-12);
    assert_true(rel_err(tc, (1.0 + k) * Ts) < 1e-12);
    OK(m, ptd_element_get_state(m, pg, &es));
    assert_true(rel_err(es.torque, Ts) < 1e-12); /* torque delivered by the sun into the set */
    ptd_model_destroy(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(willis_ratios_massless),
        cmocka_unit_test(willis_ratios_with_planet_body),
        cmocka_unit_test(static_torque_split),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
