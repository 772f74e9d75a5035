/* How fast the shared machine is right now, in CPU seconds of fixed work:
 * a 64 MB read (four passes) and a dependent floating-point chain. The
 * hypervisor slows this project's machine in spells that /proc/stat's
 * steal does not show (README, Speed, "Session 25"); run beside a timing
 * run to tell which spell it met:
 *   cc -O2 -o /tmp/probe benches/machine_probe.c
 *   while true; do echo "$(date +%T) $(/tmp/probe)"; sleep 30; done
 * Thread CPU time, not wall time, so a core shared with the timed run does
 * not count; on 2026-12-22 the chain took 0.043-0.058 s in a slow spell
 * and 0.033-0.036 s in a fast one. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double cpu(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(void) {
    size_t n = 8u << 20;
    double *a = malloc(n * sizeof *a);
    if (!a) return 1;
    for (size_t i = 0; i < n; i++) a[i] = i * 1e-9;
    double t0 = cpu(), s = 0;
    for (int r = 0; r < 4; r++)
        for (size_t i = 0; i < n; i++) s += a[i];
    double t1 = cpu(), x = 1.0;
    for (long i = 0; i < 20000000; i++) x = x * 1.0000001 + 1e-9;
    double t2 = cpu();
    /* The sums are printed so the compiler cannot drop the work. */
    printf("mem %.3f fp %.3f %g\n", t1 - t0, t2 - t1, s + x);
    free(a);
    return 0;
}
