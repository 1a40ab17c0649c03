/* Shared helpers of the C tests (C99). */
#ifndef PTD_TEST_SUPPORT_H
#define PTD_TEST_SUPPORT_H
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include "ptdyn.h"

/* Fail the test with the model's message when a call does not return PTD_OK. */
#define OK(m, call) do { ptd_status st_ = (call); if (st_ != PTD_OK) { \
    print_error("%s failed: %s | %s\n", #call, ptd_status_string(st_), ptd_model_last_error(m)); fail(); } } while (0)

ptd_model *new_model(double max_step);
ptd_id body(ptd_model *m, const char *name, double inertia, double speed);
ptd_id last_event_of(ptd_model *m, ptd_id element, ptd_event *out, int nth);
double rel_err(double got, double want);
/* Install counting allocators into SuiteSparse (test-only global hook). */
void count_suitesparse_allocations(void);
long suitesparse_allocations(void);
#endif
