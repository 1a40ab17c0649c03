/* Shared helpers of the C tests (C99). */
#include "support.h"
#include <stdlib.h>
#include <SuiteSparse_config.h>

ptd_model *new_model(double max_step)
{
    ptd_model_def d = ptd_default_model_def();
    ptd_model *m = NULL;
    d.max_step = max_step;
    assert_int_equal(ptd_model_create(&d, &m), PTD_OK);
    return m;
}

ptd_id body(ptd_model *m, const char *name, double inertia, double speed)
{
    ptd_body_def d = ptd_default_body_def();
    ptd_id id = 0;
    d.name = name;
    d.inertia = inertia;
    d.speed = speed;
    OK(m, ptd_add_body(m, &d, &id));
    return id;
}

/* The nth (0-based) event of an element; returns 0 if there is none. */
ptd_id last_event_of(ptd_model *m, ptd_id element, ptd_event *out, int nth)
{
    long n = 0, i;
    int seen = 0;
    ptd_model_event_count(m, &n);
    for (i = 0; i < n; ++i) {
        ptd_event ev;
        if (ptd_model_get_event(m, i, &ev) != PTD_OK) continue;
        if (ev.element == element) {
            if (seen == nth) { *out = ev; return element; }
            seen++;
        }
    }
    return 0;
}

double rel_err(double got, double want)
{
    double s = fabs(want) > 1.0 ? fabs(want) : 1.0;
    return fabs(got - want) / s;
}

static long n_ss_alloc;
static void *c_malloc(size_t n) { n_ss_alloc++; return malloc(n); }
static void *c_calloc(size_t n, size_t k) { n_ss_alloc++; return calloc(n, k); }
static void *c_realloc(void *p, size_t n) { n_ss_alloc++; return realloc(p, n); }

void count_suitesparse_allocations(void)
{
    SuiteSparse_config.malloc_func = c_malloc;
    SuiteSparse_config.calloc_func = c_calloc;
    SuiteSparse_config.realloc_func = c_realloc;
}

long suitesparse_allocations(void) { return n_ss_alloc; }
