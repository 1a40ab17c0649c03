/* Small helpers the rig benchmarks share (C99, POSIX clock). */
#ifndef PTD_BENCH_UTIL_H
#define PTD_BENCH_UTIL_H
#include <time.h>

/* Monotonic clock [ns]. */
static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

/* qsort order of doubles. */
static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

#endif
