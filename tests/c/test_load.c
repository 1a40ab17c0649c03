/* The speed-dependent load (el_load.c) against closed forms: linear decay, quadratic decay in both
 * directions, the Coulomb part stopping a body at the exact time and holding it, breakaway at c0,
 * the energy balance, and the file-format keyword. */
#include <string.h>

#include "support.h"

static ptd_model *spin_down(double J, double w0, double c0, double c1, double c2, ptd_id *load)
{
    ptd_model *m = new_model(1e-4);
    ptd_id b = body(m, "rotor", J, w0);
    ptd_load_def d = ptd_default_load_def();
    d.name = "fan";
    d.body = b;
    d.c0 = c0;
    d.c1 = c1;
    d.c2 = c2;
    OK(m, ptd_add_load(m, &d, load));
    OK(m, ptd_model_finalize(m));
    return m;
}

/* J w' = -c1 w: w = w0 exp(-c1 t / J); dissipated energy = J (w0^2 - w^2) / 2 */
static void linear_decay(void **state)
{
    const double J = 0.5, w0 = 100.0, c1 = 0.2;
    ptd_id load;
    ptd_model *m = spin_down(J, w0, 0.0, c1, 0.0, &load);
    ptd_body_state bs;
    ptd_element_state es;
    (void)state;
    OK(m, ptd_model_advance(m, 2.0));
    OK(m, ptd_body_get_state(m, 1, &bs));
    OK(m, ptd_element_get_state(m, load, &es));
    assert_true(rel_err(bs.speed, w0 * exp(-c1 * 2.0 / J)) < 1e-12);
    assert_true(rel_err(es.torque, c1 * bs.speed) < 1e-12);         /* resisting torque reported */
    assert_true(fabs(es.energy - 0.5 * J * (w0 * w0 - bs.speed * bs.speed)) < 1e-9 * 0.5 * J * w0 * w0);
    assert_int_equal(es.mode, PTD_MODE_OPEN);                        /* no Coulomb part: never holds */
    ptd_model_destroy(m);
}

/* J w' = -c2 w |w|: w = w0 / (1 + c2 |w0| t / J), either direction */
static void quadratic_decay_both_directions(void **state)
{
    const double J = 0.3, c2 = 0.01;
    double w0;
    (void)state;
    for (w0 = -80.0; w0 <= 80.0; w0 += 160.0) {
        ptd_id load;
        ptd_model *m = spin_down(J, w0, 0.0, 0.0, c2, &load);
        ptd_body_state bs;
        double torque_on;
        OK(m, ptd_model_advance(m, 1.5));
        OK(m, ptd_body_get_state(m, 1, &bs));
        assert_true(rel_err(bs.speed, w0 / (1.0 + c2 * fabs(w0) * 1.5 / J)) < 1e-11);
        OK(m, ptd_element_torque_on(m, load, 1, &torque_on));
        assert_true(rel_err(torque_on, -c2 * bs.speed * fabs(bs.speed)) < 1e-12);  /* it opposes the motion */
        ptd_model_destroy(m);
    }
}

/* The Coulomb part alone: w = w0 - c0 t / J until t_stop = J w0 / c0, then the body stays at rest;
 * a demand below c0 is held (lambda = demand), one above c0 breaks away at the exact time. */
static void coulomb_stop_hold_and_breakaway(void **state)
{
    const double J = 0.2, w0 = 30.0, c0 = 4.0, t_stop = J * w0 / c0; /* 1.5 s */
    ptd_model *m = new_model(1e-3);
    ptd_id b = body(m, "rotor", J, w0), load, src;
    ptd_load_def d = ptd_default_load_def();
    ptd_torque_source_def sd = ptd_default_torque_source_def();
    /* push torque: none until the stop, 3 N m from 2 s (held), then rising 10 N m/s from 3 s:
     * breakaway when 3 + 10 (t - 3) = c0 */
    static const double times[] = { 0.0, 1.9, 2.0, 3.0, 4.0 };
    static const double values[] = { 0.0, 0.0, 3.0, 3.0, 13.0 };
    ptd_event ev;
    ptd_body_state bs;
    ptd_element_state es;
    (void)state;
    d.name = "drag";
    d.body = b;
    d.c0 = c0;
    OK(m, ptd_add_load(m, &d, &load));
    sd.name = "push";
    sd.body = b;
    sd.torque = ptd_signal_table(5, times, values);
    OK(m, ptd_add_torque_source(m, &sd, &src));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_model_advance(m, 1.0));
    OK(m, ptd_body_get_state(m, b, &bs));
    assert_true(fabs(bs.speed - (w0 - c0 * 1.0 / J)) < 1e-10);
    OK(m, ptd_model_advance(m, 2.5));
    assert_non_null(last_event_of(m, load, &ev, 0));
    assert_int_equal(ev.from, PTD_MODE_SLIP_POSITIVE);
    assert_int_equal(ev.to, PTD_MODE_STUCK);
    assert_true(fabs(ev.time - t_stop) < 1e-9);
    OK(m, ptd_body_get_state(m, b, &bs));
    assert_true(fabs(bs.speed) < 1e-12);
    OK(m, ptd_element_get_state(m, load, &es));
    assert_true(fabs(es.torque - 3.0) < 1e-9);                       /* holds the 3 N m push */
    assert_true(fabs(es.energy - 0.5 * J * w0 * w0) < 1e-9 * 0.5 * J * w0 * w0);
    OK(m, ptd_model_advance(m, 3.5));
    assert_non_null(last_event_of(m, load, &ev, 1));
    assert_int_equal(ev.to, PTD_MODE_SLIP_POSITIVE);
    assert_true(fabs(ev.time - (3.0 + (c0 - 3.0) / 10.0)) < 1e-9);  /* 3.1 s */
    ptd_model_destroy(m);
}

static void bad_values_and_the_file_keyword(void **state)
{
    ptd_model *m = new_model(1e-3), *f = NULL;
    ptd_id b = body(m, "rotor", 1.0, 10.0), id;
    ptd_load_def d = ptd_default_load_def();
    char msg[512];
    (void)state;
    d.name = "fan";
    d.body = b;
    d.c1 = -0.5;
    assert_int_equal(ptd_add_load(m, &d, &id), PTD_ERR_VALUE);
    assert_string_equal(ptd_model_last_error(m), "load 'fan': c1 = -0.5 N*m*s/rad must be >= 0");
    d.c1 = 0.5;
    d.body = 7;
    assert_int_equal(ptd_add_load(m, &d, &id), PTD_ERR_ID);
    ptd_model_destroy(m);

    /* the keyword gives the same model as the builder */
    assert_int_equal(ptd_model_load_string("body rotor inertia=0.3 speed=80\nload fan rotor c0=0.5 c1=0.02 c2=0.001\n",
                                           "t", NULL, &f, msg, (int)sizeof msg), PTD_OK);
    OK(f, ptd_model_finalize(f));
    m = spin_down(0.3, 80.0, 0.5, 0.02, 0.001, &id);
    OK(f, ptd_model_advance(f, 1.0));
    OK(m, ptd_model_advance(m, 1.0));
    {
        ptd_body_state a, c;
        OK(f, ptd_body_get_state(f, 1, &a));
        OK(m, ptd_body_get_state(m, 1, &c));
        assert_true(a.speed == c.speed);
        assert_true(a.speed < 80.0 && a.speed > 0.0);
    }
    assert_string_equal(ptd_element_kind_string(PTD_LOAD), "load");
    ptd_model_destroy(f);
    ptd_model_destroy(m);
    assert_int_equal(ptd_model_load_string("body rotor inertia=1\nload fan rotor c2=-1\n", "t", NULL, &f, msg, (int)sizeof msg),
                     PTD_ERR_VALUE);
    assert_non_null(strstr(msg, "t:2:"));
    assert_non_null(strstr(msg, "c2 = -1"));
}

/* A bearing drag over speed: D = table(0:0.5, 100:2.5) (0.5 + 0.02 |w| up to 100 rad/s, held
 * beyond) with c0 = 0.1.  From w0 = 150: torque c0 + 2.5 constant until w = 100 at
 * t1 = J 50 / 2.6; then J w' = -(a + b w), a = 0.6, b = 0.02: w = (100 + a/b) e^{-b (t - t1)/J} - a/b,
 * stopping at t1 + (J/b) ln((100 + a/b)/(a/b)) and held (the Coulomb part c0 + D(0) = 0.6).  The
 * file keyword gives the same model; bad tables are refused with the element and the value. */
static void drag_table_over_speed(void **state)
{
    const double J = 0.3, w0 = 150.0, a = 0.6, b = 0.02;
    const double t1 = J * 50.0 / 2.6, t_stop = t1 + (J / b) * log((100.0 + a / b) / (a / b));
    const double xs[2] = { 0.0, 100.0 }, ys[2] = { 0.5, 2.5 };
    ptd_model *m = new_model(1e-4), *f = NULL;
    ptd_id rotor = body(m, "rotor", J, w0), load;
    ptd_load_def d = ptd_default_load_def();
    ptd_body_state bs;
    ptd_element_state es;
    ptd_event ev;
    char msg[512];
    double t = t1 + 2.0, want;
    (void)state;
    d.name = "bearing";
    d.body = rotor;
    d.c0 = 0.1;
    d.n_drag_points = 2;
    d.drag_speeds = xs;
    d.drag_torques = ys;
    OK(m, ptd_add_load(m, &d, &load));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_model_advance(m, 0.5 * t1));
    OK(m, ptd_body_get_state(m, 1, &bs));
    assert_true(rel_err(bs.speed, w0 - 2.6 * 0.5 * t1 / J) < 1e-12);   /* held beyond the table */
    OK(m, ptd_model_advance(m, t));
    OK(m, ptd_body_get_state(m, 1, &bs));
    want = (100.0 + a / b) * exp(-b * (t - t1) / J) - a / b;
    if (rel_err(bs.speed, want) >= 1e-9) print_error("w = %.15g, want %.15g\n", bs.speed, want);
    assert_true(rel_err(bs.speed, want) < 1e-9);
    OK(m, ptd_model_advance(m, t_stop + 1.0));
    assert_non_null(last_event_of(m, load, &ev, 0));
    assert_int_equal(ev.to, PTD_MODE_STUCK);
    assert_true(fabs(ev.time - t_stop) < 1e-8);
    OK(m, ptd_body_get_state(m, 1, &bs));
    OK(m, ptd_element_get_state(m, load, &es));
    assert_true(bs.speed == 0.0);
    assert_true(rel_err(es.capacity, 0.6) < 1e-15);
    assert_true(fabs(es.energy - 0.5 * J * w0 * w0) < 1e-9 * 0.5 * J * w0 * w0);
    ptd_model_destroy(m);

    assert_int_equal(ptd_model_load_string("body rotor inertia=0.3 speed=150\nload bearing rotor c0=0.1 drag=table(0:0.5, 100:2.5)\n",
                                           "t", NULL, &f, msg, (int)sizeof msg), PTD_OK);
    OK(f, ptd_model_finalize(f));
    OK(f, ptd_model_advance(f, t));
    OK(f, ptd_body_get_state(f, 1, &bs));
    assert_true(rel_err(bs.speed, want) < 1e-9);
    ptd_model_destroy(f);

    m = new_model(1e-4);
    rotor = body(m, "rotor", J, w0);
    d.body = rotor;
    {
        const double bad_x[2] = { -1.0, 100.0 }, bad_y[2] = { 0.5, -2.0 };
        d.drag_speeds = bad_x;
        assert_int_equal(ptd_add_load(m, &d, &load), PTD_ERR_VALUE);
        assert_non_null(strstr(ptd_model_last_error(m), "load 'bearing': drag table speed 1 = -1 rad/s must be >= 0"));
        d.drag_speeds = xs;
        d.drag_torques = bad_y;
        assert_int_equal(ptd_add_load(m, &d, &load), PTD_ERR_VALUE);
        assert_non_null(strstr(ptd_model_last_error(m), "load 'bearing': drag table torque 2 = -2 N*m must be finite and >= 0"));
    }
    ptd_model_destroy(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(linear_decay),
        cmocka_unit_test(quadratic_decay_both_directions),
        cmocka_unit_test(coulomb_stop_hold_and_breakaway),
        cmocka_unit_test(bad_values_and_the_file_keyword),
        cmocka_unit_test(drag_table_over_speed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
