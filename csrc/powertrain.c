/* Powertrain force elements: torque source, engine map, torque converter, vehicle road load. */
#include <string.h>
#include <math.h>
#include <float.h>
#include "internal.h"

#define PTD_RPM_TO_RAD_S 0.10471975511965977462 /* 2 pi / 60 */

ptd_status ptd__two_bodies(ptd_model *m, ptd__element *el, ptd_id a, ptd_id b, int allow_ground_b);

ptd_torque_source_def ptd_default_torque_source_def(void)
{
    ptd_torque_source_def d;
    memset(&d, 0, sizeof d);
    d.torque = ptd_signal_constant(0.0);
    return d;
}

ptd_engine_def ptd_default_engine_def(void)
{
    ptd_engine_def d;
    memset(&d, 0, sizeof d);
    d.throttle = ptd_signal_constant(0.0);
    return d;
}

ptd_torque_converter_def ptd_default_torque_converter_def(void)
{
    ptd_torque_converter_def d;
    memset(&d, 0, sizeof d);
    return d;
}

ptd_vehicle_def ptd_default_vehicle_def(void)
{
    ptd_vehicle_def d;
    memset(&d, 0, sizeof d);
    d.air_density = 1.2;
    d.gravity = 9.81;
    d.grade = ptd_signal_constant(0.0);
    return d;
}

static void owner_name(char *owner, const char *kind, const char *name)
{
    strcpy(owner, kind);
    strcat(owner, " '");
    strncat(owner, name, 120);
    strcat(owner, "'");
}

ptd_status ptd_add_torque_source(ptd_model *m, const ptd_torque_source_def *def, ptd_id *out_id)
{
    ptd__element *el;
    ptd_status st;
    char owner[160];
    if (!m) return PTD_ERR_ARGUMENT;
    if (!def || !out_id) return ptd__fail(m, PTD_ERR_ARGUMENT, "ptd_add_torque_source: def and out_id must not be NULL");
    *out_id = 0;
    st = ptd__new_element(m, PTD_TORQUE_SOURCE, def->name, &el);
    if (st) return st;
    owner_name(owner, "torque_source", el->name);
    st = ptd__body_ref(m, "torque_source", el->name, "body", def->body, 0, &el->a);
    if (!st) st = ptd__signal_copy(m, owner, "torque", &def->torque, &el->u.source);
    return ptd__finish_element(m, st, out_id);
}

ptd_status ptd_add_engine(ptd_model *m, const ptd_engine_def *def, ptd_id *out_id)
{
    ptd__element *el;
    ptd__engine *e;
    ptd_status st;
    char owner[160];
    int i, n;
    if (!m) return PTD_ERR_ARGUMENT;
    if (!def || !out_id) return ptd__fail(m, PTD_ERR_ARGUMENT, "ptd_add_engine: def and out_id must not be NULL");
    *out_id = 0;
    st = ptd__new_element(m, PTD_ENGINE, def->name, &el);
    if (st) return st;
    owner_name(owner, "engine", el->name);
    e = &el->u.engine;
    st = ptd__body_ref(m, "engine", el->name, "body", def->body, 0, &el->a);
    if (!st && (def->n_speeds < 1 || def->n_throttles < 1 || !def->speeds_rpm || !def->throttles || !def->torque))
        st = ptd__fail(m, PTD_ERR_VALUE, "%s: the torque map needs n_speeds >= 1 (%d), n_throttles >= 1 (%d) and its arrays",
                       owner, def->n_speeds, def->n_throttles);
    if (st) return ptd__finish_element(m, st, out_id);
    n = def->n_speeds * def->n_throttles;
    for (i = 0; !st && i < def->n_speeds; ++i)
        if (!ptd__finite(def->speeds_rpm[i]) || (i > 0 && !(def->speeds_rpm[i] > def->speeds_rpm[i - 1])))
            st = ptd__fail(m, PTD_ERR_VALUE, "%s: speed breakpoint %d = %g rpm must be finite and increasing", owner, i + 1, def->speeds_rpm[i]);
    for (i = 0; !st && i < def->n_throttles; ++i)
        if (!ptd__finite(def->throttles[i]) || (i > 0 && !(def->throttles[i] > def->throttles[i - 1])))
            st = ptd__fail(m, PTD_ERR_VALUE, "%s: throttle breakpoint %d = %g must be finite and increasing", owner, i + 1, def->throttles[i]);
    for (i = 0; !st && i < n; ++i)
        if (!ptd__finite(def->torque[i]))
            st = ptd__fail(m, PTD_ERR_VALUE, "%s: torque map entry (throttle %d, speed %d) = %g N*m is not finite",
                           owner, i / def->n_speeds + 1, i % def->n_speeds + 1, def->torque[i]);
    if (st) return ptd__finish_element(m, st, out_id);
    e->speeds = (double *)ptd__alloc(m, (size_t)def->n_speeds * sizeof(double));
    e->throttles = (double *)ptd__alloc(m, (size_t)def->n_throttles * sizeof(double));
    e->torque = (double *)ptd__alloc(m, (size_t)n * sizeof(double));
    e->curve = (double *)ptd__alloc(m, (size_t)def->n_speeds * sizeof(double));
    e->curve_valid = 0;
    if (!e->speeds || !e->throttles || !e->torque || !e->curve)
        return ptd__finish_element(m, ptd__fail(m, PTD_ERR_NOMEM, "%s: out of memory", owner), out_id);
    for (i = 0; i < def->n_speeds; ++i) e->speeds[i] = def->speeds_rpm[i] * PTD_RPM_TO_RAD_S;
    memcpy(e->throttles, def->throttles, (size_t)def->n_throttles * sizeof(double));
    memcpy(e->torque, def->torque, (size_t)n * sizeof(double));
    e->n_speeds = def->n_speeds;
    e->n_throttles = def->n_throttles;
    st = ptd__signal_copy(m, owner, "throttle", &def->throttle, &e->throttle);
    return ptd__finish_element(m, st, out_id);
}

/* Locate v in increasing x[0..n): index i and weight f with v = x[i] + f (x[i+1]-x[i]), clamped. */
static void bracket(const double *x, int n, double v, int *last, int *out_i, double *out_f)
{
    int i;
    if (n == 1 || v <= x[0]) { *out_i = 0; *out_f = 0.0; return; }
    if (v >= x[n - 1]) { *out_i = n - 2; *out_f = 1.0; return; }
    i = ptd__interval(x, n, v, last);
    *out_i = i;
    *out_f = (v - x[i]) / (x[i + 1] - x[i]);
}

/* Bilinear map lookup, clamped at the ends of both axes. speed [rad/s].  The map is first
 * blended to a speed curve at the current throttle (kept until the throttle changes), which is
 * the same bilinear surface evaluated in the other order. */
double ptd__engine_torque(ptd__engine *e, double speed, double throttle)
{
    int i, j, ns = e->n_speeds;
    double fs, ft, lo, hi;
    if (e->curve) {
        if (!e->curve_valid || throttle != e->curve_throttle) {
            bracket(e->throttles, e->n_throttles, throttle, &e->last_throttle, &i, &ft);
            for (j = 0; j < ns; ++j) {
                lo = e->torque[i * ns + j];
                hi = e->n_throttles > 1 ? e->torque[(i + 1) * ns + j] : lo;
                e->curve[j] = lo + ft * (hi - lo);
            }
            e->curve_throttle = throttle;
            e->curve_valid = 1;
        }
        if (ns == 1) return e->curve[0];
        bracket(e->speeds, ns, speed, &e->last_speed, &j, &fs);
        return e->curve[j] + fs * (e->curve[j + 1] - e->curve[j]);
    }
    bracket(e->speeds, ns, speed, &e->last_speed, &j, &fs);
    bracket(e->throttles, e->n_throttles, throttle, &e->last_throttle, &i, &ft);
    if (ns == 1) {
        lo = e->torque[i * ns];
        hi = e->n_throttles > 1 ? e->torque[(i + 1) * ns] : lo;
    } else {
        lo = e->torque[i * ns + j] + fs * (e->torque[i * ns + j + 1] - e->torque[i * ns + j]);
        if (e->n_throttles > 1)
            hi = e->torque[(i + 1) * ns + j] + fs * (e->torque[(i + 1) * ns + j + 1] - e->torque[(i + 1) * ns + j]);
        else
            hi = lo;
    }
    return lo + ft * (hi - lo);
}

ptd_status ptd_add_torque_converter(ptd_model *m, const ptd_torque_converter_def *def, ptd_id *out_id)
{
    ptd__element *el;
    ptd_status st;
    char owner[160];
    double inv[256];
    double *invp = inv;
    int i, n;
    const double scale = 1.0 / (PTD_RPM_TO_RAD_S * PTD_RPM_TO_RAD_S); /* K is given with n in rpm */
    if (!m) return PTD_ERR_ARGUMENT;
    if (!def || !out_id) return ptd__fail(m, PTD_ERR_ARGUMENT, "ptd_add_torque_converter: def and out_id must not be NULL");
    *out_id = 0;
    st = ptd__new_element(m, PTD_TORQUE_CONVERTER, def->name, &el);
    if (st) return st;
    owner_name(owner, "torque_converter", el->name);
    st = ptd__body_ref(m, "torque_converter", el->name, "pump", def->pump, 0, &el->a);
    if (!st) st = ptd__body_ref(m, "torque_converter", el->name, "turbine", def->turbine, 0, &el->b);
    if (!st && el->a == el->b)
        st = ptd__fail(m, PTD_ERR_TOPOLOGY, "torque_converter '%s' joins body '%s' to itself", el->name, ptd__body_label(m, el->a));
    n = def->n_points;
    if (!st && (n < 2 || !def->speed_ratio || !def->capacity || !def->torque_ratio))
        st = ptd__fail(m, PTD_ERR_VALUE, "%s: needs n_points >= 2 (got %d) and the SR, K and TR tables", owner, n);
    if (!st && n > 256) {
        invp = (double *)ptd__alloc(m, (size_t)n * sizeof(double));
        if (!invp) st = ptd__fail(m, PTD_ERR_NOMEM, "%s: out of memory", owner);
    }
    for (i = 0; !st && i < n; ++i) {
        double k = def->capacity[i];
        if (k != k || k <= 0.0)
            st = ptd__fail(m, PTD_ERR_VALUE, "%s: capacity factor K at point %d = %g rpm/sqrt(N*m) must be > 0 (inf allowed)", owner, i + 1, k);
        else if (!ptd__finite(def->torque_ratio[i]) || def->torque_ratio[i] <= 0.0)
            st = ptd__fail(m, PTD_ERR_VALUE, "%s: torque ratio TR at point %d = %g must be finite and > 0", owner, i + 1, def->torque_ratio[i]);
        else
            invp[i] = k > DBL_MAX ? 0.0 : scale / (k * k);
    }
    if (!st) st = ptd__table_copy(m, owner, "1/K^2(SR)", n, def->speed_ratio, invp, &el->u.converter.inv_k2);
    if (!st) st = ptd__table_copy(m, owner, "TR(SR)", n, def->speed_ratio, def->torque_ratio, &el->u.converter.torque_ratio);
    if (invp != inv) ptd__free(m, invp);
    return ptd__finish_element(m, st, out_id);
}

/* Pump torque absorbed (resisting the pump) and turbine torque delivered, by the rules of the docs:
 * drive (w_t <= w_p): T_p = w_p^2 c(SR), T_t = TR(SR) T_p; coast (w_t > w_p): roles swapped, TR = 1;
 * negative speeds: mirrored, T(-w_p, -w_t) = -T(w_p, w_t). */
void ptd__converter_torques(ptd__converter *c, double w_pump, double w_turbine, double *t_pump, double *t_turbine)
{
    double sign = 1.0, sr, t;
    if (w_pump < 0.0 || (w_pump == 0.0 && w_turbine < 0.0)) {
        sign = -1.0;
        w_pump = -w_pump;
        w_turbine = -w_turbine;
    }
    if (w_pump == 0.0 && w_turbine == 0.0) {
        *t_pump = *t_turbine = 0.0;
        return;
    }
    if (w_turbine <= w_pump) {
        double ik2, tr;
        sr = w_turbine / w_pump;
        ptd__table_eval2(&c->inv_k2, &c->torque_ratio, sr, &ik2, &tr);
        t = w_pump * w_pump * ik2;
        *t_pump = sign * t;
        *t_turbine = sign * t * tr;
    } else {
        sr = w_pump / w_turbine;
        t = w_turbine * w_turbine * ptd__table_eval(&c->inv_k2, sr);
        *t_pump = -sign * t;
        *t_turbine = -sign * t;
    }
}

ptd_status ptd_add_vehicle(ptd_model *m, const ptd_vehicle_def *def, ptd_id *out_id)
{
    ptd__element *el;
    ptd__vehicle *v;
    ptd_status st;
    char owner[160];
    if (!m) return PTD_ERR_ARGUMENT;
    if (!def || !out_id) return ptd__fail(m, PTD_ERR_ARGUMENT, "ptd_add_vehicle: def and out_id must not be NULL");
    *out_id = 0;
    st = ptd__new_element(m, PTD_VEHICLE, def->name, &el);
    if (st) return st;
    owner_name(owner, "vehicle", el->name);
    v = &el->u.vehicle;
    st = ptd__body_ref(m, "vehicle", el->name, "wheel", def->wheel, 0, &el->a);
    if (!st) st = ptd__check_param(m, owner, "mass", "kg", def->mass, 1);
    if (!st) st = ptd__check_param(m, owner, "radius", "m", def->radius, 1);
    if (!st) st = ptd__check_param(m, owner, "rolling_resistance", "", def->rolling_resistance, 0);
    if (!st) st = ptd__check_param(m, owner, "air_density", "kg/m^3", def->air_density, 0);
    if (!st) st = ptd__check_param(m, owner, "drag_area", "m^2", def->drag_area, 0);
    if (!st) st = ptd__check_param(m, owner, "gravity", "m/s^2", def->gravity, 0);
    v->mass = def->mass;
    v->radius = def->radius;
    v->rolling_resistance = def->rolling_resistance;
    v->air_density = def->air_density;
    v->drag_area = def->drag_area;
    v->gravity = def->gravity;
    el->user_initial_mode = el->mode = PTD_MODE_AUTO;
    v->last_grade = 0.0;
    v->roll_force = v->mass * v->gravity * v->rolling_resistance;
    v->grade_force = 0.0;
    if (!st) st = ptd__signal_copy(m, owner, "grade", &def->grade, &v->grade);
    return ptd__finish_element(m, st, out_id);
}

static void vehicle_grade(ptd__vehicle *v, double grade)
{
    if (grade != v->last_grade) {
        v->last_grade = grade;
        v->roll_force = v->mass * v->gravity * v->rolling_resistance * cos(grade);
        v->grade_force = v->mass * v->gravity * sin(grade);
    }
}

/* The smooth part of the road torque resisting the wheel [N*m]: r (1/2 rho CdA v|v| + m g sin(grade)).
 * Rolling resistance is a Coulomb friction to the ground (ptd__vehicle_rolling_capacity): the
 * vehicle is a switchable element, stuck at rest while the demand is below it. */
double ptd__vehicle_load_torque(ptd__vehicle *v, double w_wheel, double grade)
{
    double speed = v->radius * w_wheel;
    vehicle_grade(v, grade);
    return v->radius * (0.5 * v->air_density * v->drag_area * speed * fabs(speed) + v->grade_force);
}

/* Rolling resistance torque r m g f_r cos(grade) [N*m]: kinetic while rolling, the static
 * capacity at rest (no separate static coefficient for tyres). */
double ptd__vehicle_rolling_capacity(ptd__vehicle *v, double grade)
{
    vehicle_grade(v, grade);
    return v->radius * (v->roll_force > 0.0 ? v->roll_force : 0.0);
}
