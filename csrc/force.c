/* Generalized forces Q(t, q, w): every torque known from the state (DESIGN.md section 1). */
#include <math.h>
#include "internal.h"

static double at(const double *v, int b)
{
    return b < 0 ? 0.0 : v[b];
}

static void apply_pair(double *Q, int a, int b, double tau)
{
    /* tau is transmitted from a to b */
    if (a >= 0) Q[a] -= tau;
    if (b >= 0) Q[b] += tau;
}

/* Fill Q (n bodies) and the dissipated powers; store != 0 keeps each element's torque for output. */
void ptd__forces(ptd_model *m, double t, const double *q, const double *w, double *Q, double *power, int store)
{
    int i;
    /* Q is persistent: entries of bodies no force element touches stay zero */
    for (i = 0; i < m->n_force_body; ++i) Q[m->force_body[i]] = 0.0;
    for (i = 0; i < m->n_force_element; ++i) {
        ptd__element *el = &m->elements[m->force_element[i]];
        double tau = 0.0, slip;
        switch (el->kind) {
        case PTD_SPRING:
            tau = el->p0 * (at(q, el->a) - at(q, el->b) - el->p1);
            apply_pair(Q, el->a, el->b, tau);
            break;
        case PTD_DAMPER:
            slip = at(w, el->a) - at(w, el->b);
            tau = el->p0 * slip;
            apply_pair(Q, el->a, el->b, tau);
            power[el->energy] = tau * slip;
            break;
        case PTD_CLUTCH:
        case PTD_BRAKE:
            /* Direction from the mode, never sign(slip): the relative speed may then cross zero
             * inside a step and the lock-up is found as an event (DESIGN.md section 3). */
            if (el->mode == PTD_MODE_SLIP_POSITIVE || el->mode == PTD_MODE_SLIP_NEGATIVE) {
                slip = at(w, el->a) - at(w, el->b);
                tau = (double)el->mode * ptd__clutch_kinetic(m, el, t, slip);
                apply_pair(Q, el->a, el->b, tau);
                power[el->energy] = tau * slip;
            } else {
                power[el->energy] = 0.0; /* stuck: its torque is a lambda; open: none */
            }
            break;
        case PTD_TORQUE_SOURCE:
            tau = ptd__signal_eval(m, &el->u.source, t);
            Q[el->a] += tau;
            break;
        case PTD_ENGINE:
            tau = ptd__engine_torque(&el->u.engine, w[el->a], ptd__signal_eval(m, &el->u.engine.throttle, t));
            Q[el->a] += tau;
            break;
        case PTD_TORQUE_CONVERTER: {
            double tp, tt;
            ptd__converter_torques(&el->u.converter, w[el->a], w[el->b], &tp, &tt);
            Q[el->a] -= tp;
            Q[el->b] += tt;
            power[el->energy] = tp * w[el->a] - tt * w[el->b];
            tau = tp;
            if (store) el->p1 = tt;
            break;
        }
        case PTD_VEHICLE:
            /* aero and grade always; rolling resistance as kinetic friction while rolling (its
             * direction from the mode), as a lambda while the vehicle stands */
            {
                ptd__vehicle *v = &el->u.vehicle;
                double grade = ptd__signal_eval(m, &v->grade, t);
                tau = ptd__vehicle_load_torque(v, w[el->a], grade);
                if (el->mode == PTD_MODE_SLIP_POSITIVE || el->mode == PTD_MODE_SLIP_NEGATIVE)
                    tau += (double)el->mode * ptd__vehicle_rolling_capacity(v, grade);
            }
            Q[el->a] -= tau;
            break;
        default:
            break;
        }
        if (store) el->tau = tau;
    }
}
