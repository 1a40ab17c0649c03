/* Clutch stick-slip against closed-form solutions: lock-up of two inertias under constant
 * kinetic torque, and breakaway of a stuck brake under a ramp torque. */
#include "support.h"

/* Two inertias joined by a clutch of constant capacity T: with constant torque the motion is
 * linear in t, RK4 is exact, and the only errors are the event location and round-off. */
static void lock_up_time_and_speed(void **state)
{
    const double J1 = 2.0, J2 = 3.0, w1 = 101.3, w2 = -4.0;
    const double faces = 2, r = 0.1, mu = 0.1, F = 1000.0, T = mu * faces * r * F;
    const double dw0 = w1 - w2;
    const double t_lock = J1 * J2 * dw0 / ((J1 + J2) * T);
    const double w_final = (J1 * w1 + J2 * w2) / (J1 + J2);
    const double e_lost = 0.5 * J1 * J2 / (J1 + J2) * dw0 * dw0;
    ptd_model *m = new_model(1e-3);
    ptd_id a = body(m, "a", J1, w1), b = body(m, "b", J2, w2), c;
    ptd_clutch_def cd = ptd_default_clutch_def();
    ptd_event ev;
    ptd_body_state sa, sb;
    ptd_element_state es;
    ptd_model_info info;
    (void)state;
    cd.name = "c";
    cd.a = a; cd.b = b; cd.faces = 2; cd.r_eff = r; cd.mu_kinetic = mu; cd.mu_static = 0.12;
    cd.force = ptd_signal_constant(F);
    OK(m, ptd_add_clutch(m, &cd, &c));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_model_get_info(m, &info));
    assert_int_equal(info.dof, 2);
    OK(m, ptd_element_get_state(m, c, &es));
    assert_int_equal(es.mode, PTD_MODE_SLIP_POSITIVE);
    assert_true(rel_err(es.torque, T) < 1e-14);
    OK(m, ptd_model_advance(m, 10.0));
    assert_int_equal(last_event_of(m, c, &ev, 0), c);
    assert_int_equal(ev.from, PTD_MODE_SLIP_POSITIVE);
    assert_int_equal(ev.to, PTD_MODE_STUCK);
    assert_true(fabs(ev.time - t_lock) <= 1e-10);
    assert_true(fabs(ev.time - t_lock) / t_lock <= 1e-9);
    OK(m, ptd_body_get_state(m, a, &sa));
    OK(m, ptd_body_get_state(m, b, &sb));
    assert_true(rel_err(sa.speed, w_final) <= 1e-9);
    assert_true(rel_err(sb.speed, w_final) <= 1e-9);
    assert_true(fabs(sa.speed - sb.speed) <= 1e-12 * fabs(w_final));
    OK(m, ptd_element_get_state(m, c, &es));
    assert_int_equal(es.mode, PTD_MODE_STUCK);
    assert_true(rel_err(es.energy, e_lost) <= 1e-9);
    assert_true(fabs(es.torque) < 1e-9); /* nothing to transmit once stuck */
    OK(m, ptd_model_get_info(m, &info));
    assert_int_equal(info.dof, 1);
    assert_int_equal(info.n_events, 1);
    ptd_model_destroy(m);
}

/* The same lock-up with the clutch driven by a 1 kHz host loop (ptd_model_step): the host grid
 * is kept and the event is still located to the tolerance. */
static void lock_up_with_host_steps(void **state)
{
    const double J1 = 0.5, J2 = 1.5, w1 = 50.0, T = 0.3 * 4 * 0.09 * 700.0;
    const double t_lock = J1 * J2 * w1 / ((J1 + J2) * T);
    ptd_model *m = new_model(2.5e-4);
    ptd_id a = body(m, "a", J1, w1), b = body(m, "b", J2, 0.0), c;
    ptd_clutch_def cd = ptd_default_clutch_def();
    ptd_event ev;
    double t;
    int i;
    (void)state;
    cd.a = a; cd.b = b; cd.faces = 4; cd.r_eff = 0.09; cd.mu_kinetic = 0.3; cd.mu_static = 0.3;
    cd.force = ptd_signal_constant(700.0);
    OK(m, ptd_add_clutch(m, &cd, &c));
    OK(m, ptd_model_finalize(m));
    for (i = 0; i < 1000; ++i) OK(m, ptd_model_step(m, 1e-3));
    OK(m, ptd_model_get_time(m, &t));
    assert_true(fabs(t - 1.0) < 1e-12);
    assert_int_equal(last_event_of(m, c, &ev, 0), c);
    assert_true(fabs(ev.time - t_lock) <= 1e-10);
    ptd_model_destroy(m);
}

/* A stuck brake under a ramp torque R t breaks away when R t reaches mu_s faces r F; then the
 * kinetic torque acts and w(t) = R (t^2 - tb^2) / (2 J) - Tk (t - tb) / J, exact for RK4. */
static void breakaway_under_ramp(void **state)
{
    const double J = 0.8, R = 47.0, F = 1000.0, faces = 2, r = 0.1, mus = 0.15, muk = 0.1;
    const double Ts = mus * faces * r * F, Tk = muk * faces * r * F, tb = Ts / R;
    ptd_model *m = new_model(1e-3);
    ptd_id a = body(m, "a", J, 0.0), br, src;
    ptd_clutch_def bd = ptd_default_brake_def();
    ptd_torque_source_def sd = ptd_default_torque_source_def();
    ptd_element_state es;
    ptd_body_state bs;
    ptd_event ev;
    double t_end = 1.3, w_exact;
    (void)state;
    bd.name = "b1";
    bd.a = a; bd.faces = 2; bd.r_eff = r; bd.mu_static = mus; bd.mu_kinetic = muk;
    bd.force = ptd_signal_constant(F);
    bd.initial_mode = PTD_MODE_STUCK;
    OK(m, ptd_add_brake(m, &bd, &br));
    sd.body = a;
    sd.torque = ptd_signal_ramp(0.0, 10.0, 0.0, 10.0 * R);
    OK(m, ptd_add_torque_source(m, &sd, &src));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_model_advance(m, 0.5));
    OK(m, ptd_element_get_state(m, br, &es));
    assert_int_equal(es.mode, PTD_MODE_STUCK);
    assert_true(rel_err(es.torque, R * 0.5) < 1e-12);  /* the brake holds the whole demand */
    assert_true(rel_err(es.capacity, Ts) < 1e-14);
    OK(m, ptd_model_advance(m, t_end));
    assert_int_equal(last_event_of(m, br, &ev, 0), br);
    assert_int_equal(ev.from, PTD_MODE_STUCK);
    assert_int_equal(ev.to, PTD_MODE_SLIP_POSITIVE);
    assert_true(fabs(ev.time - tb) <= 1e-9);
    OK(m, ptd_element_get_state(m, br, &es));
    assert_int_equal(es.mode, PTD_MODE_SLIP_POSITIVE);
    assert_true(rel_err(es.torque, Tk) < 1e-14);
    w_exact = R * (t_end * t_end - tb * tb) / (2 * J) - Tk * (t_end - tb) / J;
    OK(m, ptd_body_get_state(m, a, &bs));
    assert_true(rel_err(bs.speed, w_exact) <= 1e-9);
    assert_true(rel_err(bs.acceleration, (R * t_end - Tk) / J) <= 1e-12);
    ptd_model_destroy(m);
}

/* A clutch whose force is zero until a table knot engages exactly at the knot (time event), and
 * a slipping clutch whose force drops to zero opens. */
static void engagement_at_table_knot(void **state)
{
    const double t_on[] = {0.0, 0.25, 0.45, 0.8, 1.0};
    const double f_on[] = {0.0, 0.0, 800.0, 800.0, 0.0};
    ptd_model *m = new_model(1e-3);
    ptd_id a = body(m, "a", 1.0, 30.0), b = body(m, "b", 1.0, -30.0), c;
    ptd_clutch_def cd = ptd_default_clutch_def();
    ptd_event ev;
    ptd_element_state es;
    (void)state;
    cd.a = a; cd.b = b; cd.faces = 1; cd.r_eff = 0.1; cd.mu_kinetic = 0.1; cd.mu_static = 0.1;
    cd.force = ptd_signal_table(5, t_on, f_on);
    OK(m, ptd_add_clutch(m, &cd, &c));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_element_get_state(m, c, &es));
    assert_int_equal(es.mode, PTD_MODE_OPEN);
    OK(m, ptd_model_advance(m, 1.2));
    assert_int_equal(last_event_of(m, c, &ev, 0), c);
    assert_int_equal(ev.from, PTD_MODE_OPEN);
    assert_int_equal(ev.to, PTD_MODE_SLIP_POSITIVE);
    assert_true(ev.time == 0.25);
    assert_int_equal(last_event_of(m, c, &ev, 1), c);
    assert_int_equal(ev.to, PTD_MODE_OPEN);
    assert_true(ev.time == 1.0);
    ptd_model_destroy(m);
}

/* A torque step at t0 inside the run: the step that ends on t0 sees the value before the jump
 * in all its stages, the next one the value after, so w is exact: w(t) = T (t - t0) / J. */
static void step_signal_is_exact(void **state)
{
    ptd_model *m = new_model(1e-2);
    ptd_id b = body(m, "b", 2.0, 0.0), src, br;
    ptd_torque_source_def sd = ptd_default_torque_source_def();
    ptd_clutch_def bd = ptd_default_brake_def();
    ptd_body_state bs;
    ptd_event ev;
    (void)state;
    sd.body = b; sd.torque = ptd_signal_step(0.0537, 0.0, 3.0);
    OK(m, ptd_add_torque_source(m, &sd, &src));
    /* a brake whose force steps to zero at 0.2 s: it releases exactly there, not a tolerance early */
    bd.a = b; bd.faces = 1; bd.r_eff = 0.1; bd.mu_static = 0.5; bd.mu_kinetic = 0.5;
    bd.force = ptd_signal_step(0.2, 0.0, 0.0);
    OK(m, ptd_add_brake(m, &bd, &br));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_model_advance(m, 0.1));
    OK(m, ptd_body_get_state(m, b, &bs));
    assert_true(rel_err(bs.speed, 3.0 * (0.1 - 0.0537) / 2.0) < 1e-13);
    ptd_model_destroy(m);

    m = new_model(1e-2);
    b = body(m, "b", 2.0, 0.0);
    sd.body = b; sd.torque = ptd_signal_constant(3.0);
    OK(m, ptd_add_torque_source(m, &sd, &src));
    bd.a = b; bd.force = ptd_signal_step(0.2037, 1000.0, 0.0); bd.initial_mode = PTD_MODE_STUCK;
    OK(m, ptd_add_brake(m, &bd, &br));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_model_advance(m, 0.3));
    assert_int_equal(last_event_of(m, br, &ev, 0), br);
    assert_true(ev.time == 0.2037);
    assert_int_equal(ev.to, PTD_MODE_OPEN);
    OK(m, ptd_body_get_state(m, b, &bs));
    assert_true(rel_err(bs.speed, 3.0 * (0.3 - 0.2037) / 2.0) < 1e-13);
    ptd_model_destroy(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lock_up_time_and_speed),
        cmocka_unit_test(lock_up_with_host_steps),
        cmocka_unit_test(breakaway_under_ramp),
        cmocka_unit_test(engagement_at_table_knot),
        cmocka_unit_test(step_signal_is_exact),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
