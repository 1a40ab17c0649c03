/* One-way clutch under a sine torque: alternating lock and overrun, never a torque of the wrong
 * sign, never a speed beyond the locking direction by more than the event tolerance; the lock
 * and release times against the closed-form free motion. */
#include "support.h"

#define TWO_PI 6.283185307179586

/* Body J on a one-way clutch to ground (free for positive speed), torque T(t) = c + A sin(2 pi t).
 * Free phase from a release at tr (T crosses zero upward): w(t) = int_tr^t T/J, closed form. */
static double free_speed(double t, double tr, double c, double A, double J)
{
    return (c * (t - tr) - A / TWO_PI * (cos(TWO_PI * t) - cos(TWO_PI * tr))) / J;
}

static void sine_torque_lock_and_overrun(void **state)
{
    const double J = 0.5, c = -2.0, A = 10.0, h = 1e-4;
    const double tr0 = asin(-c / A) / TWO_PI; /* first upward zero of T */
    ptd_model *m = new_model(h);
    ptd_id b = body(m, "shaft", J, 0.0), owc, src;
    ptd_one_way_clutch_def od = ptd_default_one_way_clutch_def();
    ptd_torque_source_def sd = ptd_default_torque_source_def();
    long n_ev = 0, i;
    int locks = 0, frees = 0, step;
    double min_speed = 0.0, worst_sign = 0.0;
    (void)state;
    od.name = "owc"; od.a = b; od.b = PTD_GROUND; od.free_direction = 1;
    OK(m, ptd_add_one_way_clutch(m, &od, &owc));
    sd.body = b; sd.torque = ptd_signal_sine(c, A, 1.0, 0.0);
    OK(m, ptd_add_torque_source(m, &sd, &src));
    OK(m, ptd_model_finalize(m));
    for (step = 0; step < 5000; ++step) {
        ptd_element_state es;
        ptd_body_state bs;
        OK(m, ptd_model_step(m, 1e-3));
        OK(m, ptd_element_get_state(m, owc, &es));
        OK(m, ptd_body_get_state(m, b, &bs));
        /* holding a body against negative rotation means a torque delivered into ground <= 0 */
        if (es.torque > worst_sign) worst_sign = es.torque;
        if (bs.speed < min_speed) min_speed = bs.speed;
        if (es.mode == PTD_MODE_LOCKED) assert_true(fabs(bs.speed) < 1e-12);
    }
    assert_true(worst_sign <= 1e-9);
    assert_true(min_speed >= -1e-10 * A / J);
    assert_true(ptd_model_event_count(m, &n_ev) >= 0);
    for (i = 0; i < n_ev; ++i) {
        ptd_event ev;
        OK(m, ptd_model_get_event(m, i, &ev));
        if (ev.to == PTD_MODE_LOCKED) locks++;
        else frees++;
        if (i == 0) {
            /* it starts locked at rest with T(0) = c < 0, then releases where T crosses zero */
            assert_int_equal(ev.to, PTD_MODE_FREE);
            assert_true(fabs(ev.time - tr0) < 1e-9);
        }
        if (i == 1) {
            /* the first lock: the free speed returns to zero */
            double lo = tr0 + 0.5, hi = tr0 + 1.0, mid;
            int it;
            assert_int_equal(ev.to, PTD_MODE_LOCKED);
            for (it = 0; it < 200; ++it) {
                mid = 0.5 * (lo + hi);
                if (free_speed(mid, tr0, c, A, J) > 0.0) lo = mid; else hi = mid;
            }
            assert_true(fabs(ev.time - lo) < 1e-9);
        }
    }
    /* five periods: a release and a lock in each */
    assert_int_equal(frees, 5);
    assert_int_equal(locks, 5);
    ptd_model_destroy(m);
}

/* The event log is a ring buffer: the count stays exact, old entries report PTD_ERR_ID. */
static void event_log_wraps(void **state)
{
    ptd_model_def d = ptd_default_model_def();
    ptd_model *m = NULL;
    ptd_id b, owc, src;
    ptd_one_way_clutch_def od = ptd_default_one_way_clutch_def();
    ptd_torque_source_def sd = ptd_default_torque_source_def();
    ptd_event ev;
    long n = 0;
    (void)state;
    d.event_log_capacity = 4;
    assert_int_equal(ptd_model_create(&d, &m), PTD_OK);
    b = body(m, "shaft", 0.5, 0.0);
    od.a = b; od.b = PTD_GROUND;
    OK(m, ptd_add_one_way_clutch(m, &od, &owc));
    sd.body = b; sd.torque = ptd_signal_sine(-2.0, 10.0, 1.0, 0.0);
    OK(m, ptd_add_torque_source(m, &sd, &src));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_model_advance(m, 5.0));
    assert_int_equal(ptd_model_event_count(m, &n), PTD_WARN_EVENT_LOG_WRAPPED);
    assert_int_equal(n, 10);
    assert_int_equal(ptd_model_get_event(m, 0, &ev), PTD_ERR_ID);
    assert_int_equal(ptd_model_get_event(m, 5, &ev), PTD_ERR_ID);
    OK(m, ptd_model_get_event(m, 6, &ev));
    OK(m, ptd_model_get_event(m, 9, &ev));
    assert_int_equal(ev.to, PTD_MODE_LOCKED);
    assert_int_equal(ptd_model_get_event(m, 10, &ev), PTD_ERR_ID);
    ptd_model_destroy(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sine_torque_lock_and_overrun),
        cmocka_unit_test(event_log_wraps),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
