/* Spring-inertia oscillator: RK4 is linear here, so the discrete solution is known exactly:
 * y_N = P^N y_0 with P = I + hA + (hA)^2/2 + (hA)^3/6 + (hA)^4/24.  The test checks ptdyn
 * against P^N to round-off, the energy against |R(i w h)|^(2N), and the period against 2 pi/w
 * within the RK4 phase-error bound. */
#include "support.h"
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static void mat_mul(const double a[4], const double b[4], double out[4])
{
    double r[4];
    r[0] = a[0] * b[0] + a[1] * b[2];
    r[1] = a[0] * b[1] + a[1] * b[3];
    r[2] = a[2] * b[0] + a[3] * b[2];
    r[3] = a[2] * b[1] + a[3] * b[3];
    out[0] = r[0]; out[1] = r[1]; out[2] = r[2]; out[3] = r[3];
}

static void spring_oscillator(void **state)
{
    const double J = 0.5, k = 200.0, w = sqrt(k / J), h = 1e-3, q0 = 0.1;
    const int N = 10000;
    double A[4] = {0.0, 1.0, -k / J, 0.0}, P[4], T[4], hA[4], acc[4], fact = 1.0;
    double q_ref, w_ref, e0, e_ref, z = w * h, R2, E, period_est;
    ptd_model *m = new_model(h);
    ptd_id b = body(m, "mass", J, 0.0), sp;
    ptd_spring_def sd = ptd_default_spring_def();
    ptd_body_state bs;
    int i, j, crossings = 0;
    double t_first = 0.0, t_last = 0.0, prev_q = q0, prev_t = 0.0;
    (void)state;
    OK(m, ptd_body_set_initial(m, b, q0, 0.0));
    sd.a = b; sd.b = PTD_GROUND; sd.stiffness = k;
    OK(m, ptd_add_spring(m, &sd, &sp));
    OK(m, ptd_model_finalize(m));
    /* P = sum_{j<=4} (hA)^j / j! */
    for (i = 0; i < 4; ++i) hA[i] = h * A[i];
    P[0] = 1; P[1] = 0; P[2] = 0; P[3] = 1;
    acc[0] = 1; acc[1] = 0; acc[2] = 0; acc[3] = 1;
    for (j = 1; j <= 4; ++j) {
        mat_mul(acc, hA, acc);
        fact *= j;
        for (i = 0; i < 4; ++i) P[i] += acc[i] / fact;
    }
    T[0] = 1; T[1] = 0; T[2] = 0; T[3] = 1;
    for (i = 0; i < N; ++i) {
        double t_now;
        mat_mul(P, T, T);
        OK(m, ptd_model_step(m, h));
        OK(m, ptd_body_get_state(m, b, &bs));
        OK(m, ptd_model_get_time(m, &t_now));
        if (prev_q > 0.0 && bs.angle <= 0.0) {
            /* downward zero crossing, linear interpolation (error far below the RK4 phase error) */
            double tc = prev_t + (t_now - prev_t) * prev_q / (prev_q - bs.angle);
            if (crossings == 0) t_first = tc;
            t_last = tc;
            crossings++;
        }
        prev_q = bs.angle;
        prev_t = t_now;
    }
    q_ref = T[0] * q0;
    w_ref = T[2] * q0;
    /* round-off accumulated over N steps: about N * eps = 2e-12 relative */
    assert_true(fabs(bs.angle - q_ref) <= 1e-11 * q0);
    assert_true(fabs(bs.speed - w_ref) <= 1e-11 * q0 * w);
    /* energy: |R(iz)|^2 = 1 - z^6/72 + z^8/576 per step */
    e0 = 0.5 * k * q0 * q0;
    R2 = 1.0 - pow(z, 6) / 72.0 + pow(z, 8) / 576.0;
    e_ref = e0 * pow(R2, N);
    E = 0.5 * k * bs.angle * bs.angle + 0.5 * J * bs.speed * bs.speed;
    assert_true(fabs(E - e_ref) <= 1e-11 * e0);
    assert_true(e0 - E > 0.0); /* RK4 dissipates slightly: the test would see a sign error */
    /* period: RK4 phase error per step is z^5/120, so the relative period error ~ z^4/120 */
    period_est = (t_last - t_first) / (crossings - 1);
    assert_true(crossings > 20);
    assert_true(fabs(period_est - 2.0 * M_PI / w) / (2.0 * M_PI / w) <= pow(z, 4) / 120.0 + 1e-7);
    ptd_model_destroy(m);
}

/* Damper: energy dissipated equals the loss of kinetic energy (an invariant over any step). */
static void damper_energy_balance(void **state)
{
    const double J1 = 0.2, J2 = 0.7, c = 0.9;
    ptd_model *m = new_model(1e-3);
    ptd_id a = body(m, "a", J1, 40.0), b = body(m, "b", J2, -5.0), d;
    ptd_damper_def dd = ptd_default_damper_def();
    ptd_body_state sa, sb;
    ptd_element_state es;
    double e_start = 0.5 * J1 * 1600.0 + 0.5 * J2 * 25.0, e_now;
    (void)state;
    dd.a = a; dd.b = b; dd.damping = c;
    OK(m, ptd_add_damper(m, &dd, &d));
    OK(m, ptd_model_finalize(m));
    OK(m, ptd_model_advance(m, 1.0));
    OK(m, ptd_body_get_state(m, a, &sa));
    OK(m, ptd_body_get_state(m, b, &sb));
    OK(m, ptd_element_get_state(m, d, &es));
    e_now = 0.5 * J1 * sa.speed * sa.speed + 0.5 * J2 * sb.speed * sb.speed;
    assert_true(fabs(e_start - e_now - es.energy) <= 1e-9 * e_start);
    /* momentum is conserved by an internal damper */
    assert_true(fabs(J1 * sa.speed + J2 * sb.speed - (J1 * 40.0 - J2 * 5.0)) <= 1e-12 * 10.0);
    ptd_model_destroy(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(spring_oscillator),
        cmocka_unit_test(damper_energy_balance),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
