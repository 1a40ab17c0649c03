/* Builders of the constraint elements: joint, gear, planetary set, and of springs and dampers. */
#include <string.h>
#include <math.h>
#include "internal.h"

ptd_joint_def ptd_default_joint_def(void)
{
    ptd_joint_def d;
    memset(&d, 0, sizeof d);
    return d;
}

ptd_spring_def ptd_default_spring_def(void)
{
    ptd_spring_def d;
    memset(&d, 0, sizeof d);
    return d;
}

ptd_damper_def ptd_default_damper_def(void)
{
    ptd_damper_def d;
    memset(&d, 0, sizeof d);
    return d;
}

ptd_gear_def ptd_default_gear_def(void)
{
    ptd_gear_def d;
    memset(&d, 0, sizeof d);
    return d;
}

ptd_planetary_def ptd_default_planetary_def(void)
{
    ptd_planetary_def d;
    memset(&d, 0, sizeof d);
    return d;
}

/* Resolve the two bodies of a two-body element and reject self-connections. */
ptd_status ptd__two_bodies(ptd_model *m, ptd__element *el, ptd_id a, ptd_id b, int allow_ground_b)
{
    const char *kind = ptd_element_kind_string(el->kind);
    ptd_status st = ptd__body_ref(m, kind, el->name, "body a", a, 0, &el->a);
    if (st) return st;
    st = ptd__body_ref(m, kind, el->name, "body b", b, allow_ground_b, &el->b);
    if (st) return st;
    if (el->a == el->b)
        return ptd__fail(m, PTD_ERR_TOPOLOGY, "%s '%s' joins body '%s' to itself", kind, el->name, ptd__body_label(m, el->a));
    return PTD_OK;
}

ptd_status ptd_add_joint(ptd_model *m, const ptd_joint_def *def, ptd_id *out_id)
{
    ptd__element *el;
    ptd_status st;
    if (!m) return PTD_ERR_ARGUMENT;
    if (!def || !out_id) return ptd__fail(m, PTD_ERR_ARGUMENT, "ptd_add_joint: def and out_id must not be NULL");
    *out_id = 0;
    st = ptd__new_element(m, PTD_JOINT, def->name, &el);
    if (st) return st;
    st = ptd__two_bodies(m, el, def->a, def->b, 1);
    return ptd__finish_element(m, st, out_id);
}

ptd_status ptd_add_spring(ptd_model *m, const ptd_spring_def *def, ptd_id *out_id)
{
    ptd__element *el;
    ptd_status st;
    if (!m) return PTD_ERR_ARGUMENT;
    if (!def || !out_id) return ptd__fail(m, PTD_ERR_ARGUMENT, "ptd_add_spring: def and out_id must not be NULL");
    *out_id = 0;
    st = ptd__new_element(m, PTD_SPRING, def->name, &el);
    if (st) return st;
    st = ptd__two_bodies(m, el, def->a, def->b, 1);
    if (!st && (!ptd__finite(def->stiffness) || def->stiffness < 0.0))
        st = ptd__fail(m, PTD_ERR_VALUE, "spring '%s': stiffness = %g N*m/rad must be finite and >= 0", el->name, def->stiffness);
    if (!st && !ptd__finite(def->free_angle))
        st = ptd__fail(m, PTD_ERR_VALUE, "spring '%s': free_angle = %g rad must be finite", el->name, def->free_angle);
    el->p0 = def->stiffness;
    el->p1 = def->free_angle;
    return ptd__finish_element(m, st, out_id);
}

ptd_status ptd_add_damper(ptd_model *m, const ptd_damper_def *def, ptd_id *out_id)
{
    ptd__element *el;
    ptd_status st;
    if (!m) return PTD_ERR_ARGUMENT;
    if (!def || !out_id) return ptd__fail(m, PTD_ERR_ARGUMENT, "ptd_add_damper: def and out_id must not be NULL");
    *out_id = 0;
    st = ptd__new_element(m, PTD_DAMPER, def->name, &el);
    if (st) return st;
    st = ptd__two_bodies(m, el, def->a, def->b, 1);
    if (!st && (!ptd__finite(def->damping) || def->damping < 0.0))
        st = ptd__fail(m, PTD_ERR_VALUE, "damper '%s': damping = %g N*m*s/rad must be finite and >= 0", el->name, def->damping);
    el->p0 = def->damping;
    return ptd__finish_element(m, st, out_id);
}

ptd_status ptd_add_gear(ptd_model *m, const ptd_gear_def *def, ptd_id *out_id)
{
    ptd__element *el;
    ptd_status st;
    double ratio;
    if (!m) return PTD_ERR_ARGUMENT;
    if (!def || !out_id) return ptd__fail(m, PTD_ERR_ARGUMENT, "ptd_add_gear: def and out_id must not be NULL");
    *out_id = 0;
    st = ptd__new_element(m, PTD_GEAR, def->name, &el);
    if (st) return st;
    st = ptd__two_bodies(m, el, def->input, def->output, 0);
    ratio = def->ratio;
    if (!st && ratio == 0.0) {
        if (def->teeth_input < 1 || def->teeth_output < 1)
            st = ptd__fail(m, PTD_ERR_VALUE, "gear '%s': give a nonzero ratio or tooth counts >= 1 (teeth_input %d, teeth_output %d)",
                           el->name, def->teeth_input, def->teeth_output);
        else
            ratio = (def->internal ? 1.0 : -1.0) * (double)def->teeth_output / (double)def->teeth_input;
    }
    if (!st && !ptd__finite(ratio))
        st = ptd__fail(m, PTD_ERR_VALUE, "gear '%s': ratio = %g must be finite and nonzero", el->name, ratio);
    el->p0 = ratio;
    el->n_rows = 1;
    return ptd__finish_element(m, st, out_id);
}

ptd_status ptd_add_planetary(ptd_model *m, const ptd_planetary_def *def, ptd_id *out_id)
{
    ptd__element *el;
    ptd_status st;
    if (!m) return PTD_ERR_ARGUMENT;
    if (!def || !out_id) return ptd__fail(m, PTD_ERR_ARGUMENT, "ptd_add_planetary: def and out_id must not be NULL");
    *out_id = 0;
    st = ptd__new_element(m, PTD_PLANETARY, def->name, &el);
    if (st) return st;
    st = ptd__body_ref(m, "planetary", el->name, "sun", def->sun, 0, &el->a);
    if (!st) st = ptd__body_ref(m, "planetary", el->name, "ring", def->ring, 0, &el->b);
    if (!st) st = ptd__body_ref(m, "planetary", el->name, "carrier", def->carrier, 0, &el->c);
    if (!st && def->planet != 0) st = ptd__body_ref(m, "planetary", el->name, "planet", def->planet, 0, &el->d);
    if (!st && (el->a == el->b || el->a == el->c || el->b == el->c ||
                (el->d >= 0 && (el->d == el->a || el->d == el->b || el->d == el->c))))
        st = ptd__fail(m, PTD_ERR_TOPOLOGY, "planetary '%s': sun, ring, carrier (and planet) must be different bodies", el->name);
    if (!st && (def->teeth_sun < 1 || def->teeth_ring <= def->teeth_sun))
        st = ptd__fail(m, PTD_ERR_VALUE, "planetary '%s': teeth_ring = %d must exceed teeth_sun = %d >= 1",
                       el->name, def->teeth_ring, def->teeth_sun);
    if (!st && el->d >= 0 && (def->teeth_ring - def->teeth_sun) % 2 != 0)
        st = ptd__fail(m, PTD_ERR_VALUE, "planetary '%s': with a planet body, teeth_ring - teeth_sun = %d must be even (2 * planet teeth)",
                       el->name, def->teeth_ring - def->teeth_sun);
    el->p0 = (double)def->teeth_ring;
    el->p1 = (double)def->teeth_sun;
    el->n_rows = el->d >= 0 ? 2 : 1;
    return ptd__finish_element(m, st, out_id);
}
