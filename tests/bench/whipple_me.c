/* The cost of one Model Exchange derivative evaluation of BicycleWhipple through the C ABI:
 * fmi2SetContinuousStates + fmi2GetDerivatives, called from C on the binary itself, so that
 * no importer's own overhead (fmpy's ctypes calls cost about a microsecond each) is timed.
 *
 * Not a test. Build and run (GUID from the model description the binary was built with):
 *   gcc -O2 -o whipple_me tests/bench/whipple_me.c -ldl
 *   cargo run -p whipple --bin whipple-describe -- DIR
 *   ./whipple_me path/to/libwhipple_fmu.so "$(grep -o 'guid="[^"]*"' DIR/modelDescription.xml | cut -d'"' -f2)"
 *
 * Prints the median (thread CPU time) over REPS repetitions of N evaluations, each at a state moved a little
 * from the last (as an integrator moves it, so that nothing can be answered from the previous
 * call); the same preceded by fmi2SetTime, as fmpy's CVode right-hand side calls them (the
 * layer evaluates the derivatives after each set); at one state set again and again; and a
 * bare fmi2GetContinuousStates for scale.
 */
#include "fmi2_bench.h"

typedef struct {
    int new_discrete_states_needed, terminate_simulation, nominals_changed, values_changed,
        next_event_time_defined;
    double next_event_time;
} EventInfo;

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

enum { REPS = 15, N = 200000 };

/* x0 moved along by step i: 1024 distinct states, 1e-9 rad apart in roll and steer. */
static void moved(const double *x0, int i, double *x) {
    double s = 1e-9 * (i & 1023);
    for (int k = 0; k < 10; k++) x[k] = x0[k];
    x[3] += s;
    x[4] -= s;
    x[7] += s;
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s LIBRARY GUID\n", argv[0]);
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "%s\n", dlerror());
        return 2;
    }
    Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int,
                             int) = symbol(library, "fmi2Instantiate");
    Status (*setup)(Component, int, double, double, int, double) =
        symbol(library, "fmi2SetupExperiment");
    Status (*enter_init)(Component) = symbol(library, "fmi2EnterInitializationMode");
    Status (*exit_init)(Component) = symbol(library, "fmi2ExitInitializationMode");
    Status (*new_discrete)(Component, EventInfo *) = symbol(library, "fmi2NewDiscreteStates");
    Status (*enter_ct)(Component) = symbol(library, "fmi2EnterContinuousTimeMode");
    Status (*set_time)(Component, double) = symbol(library, "fmi2SetTime");
    Status (*set_x)(Component, const double *, size_t) = symbol(library, "fmi2SetContinuousStates");
    Status (*get_x)(Component, double *, size_t) = symbol(library, "fmi2GetContinuousStates");
    Status (*get_dx)(Component, double *, size_t) = symbol(library, "fmi2GetDerivatives");
    void (*free_instance)(Component) = symbol(library, "fmi2FreeInstance");

    Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    Component c = instantiate("bench-me", 0 /* fmi2ModelExchange */, argv[2], "", &callbacks, 0, 0);
    EventInfo info;
    if (!c || setup(c, 0, 0.0, 0.0, 0, 0.0) || enter_init(c) || exit_init(c) ||
        new_discrete(c, &info) || enter_ct(c)) {
        fprintf(stderr, "cannot bring the instance to continuous-time mode\n");
        return 1;
    }
    /* 0.1 rad of roll, 0.05 rad of steer, riding at 2.1 m/s (rear wheel at -7 rad/s). */
    const double x0[10] = {0.0, 0.0, 0.0, 0.1, 0.05, 0.0, 0.0, 0.2, -0.1, -7.0};
    double x[10], dx[10], sink = 0.0;
    double moving[REPS], timed[REPS], fixed[REPS], bare[REPS];
    for (int r = 0; r < REPS; r++) {
        double start = thread_seconds();
        for (int i = 0; i < N; i++) {
            moved(x0, i, x);
            if (set_x(c, x, 10) || get_dx(c, dx, 10)) return 1;
            sink += dx[7];
        }
        moving[r] = (thread_seconds() - start) / N;
        start = thread_seconds();
        for (int i = 0; i < N; i++) {
            moved(x0, i, x);
            if (set_time(c, 1e-6 * i) || set_x(c, x, 10) || get_dx(c, dx, 10)) return 1;
            sink += dx[7];
        }
        timed[r] = (thread_seconds() - start) / N;
        start = thread_seconds();
        for (int i = 0; i < N; i++) {
            if (set_x(c, x0, 10) || get_dx(c, dx, 10)) return 1;
            sink += dx[7];
        }
        fixed[r] = (thread_seconds() - start) / N;
        start = thread_seconds();
        for (int i = 0; i < N; i++) {
            if (get_x(c, x, 10)) return 1;
            sink += x[3];
        }
        bare[r] = (thread_seconds() - start) / N;
    }
    free_instance(c);
    qsort(moving, REPS, sizeof(double), by_value);
    qsort(timed, REPS, sizeof(double), by_value);
    qsort(fixed, REPS, sizeof(double), by_value);
    qsort(bare, REPS, sizeof(double), by_value);
    printf("fmi2SetContinuousStates + fmi2GetDerivatives, a moving state: median %.0f ns, min %.0f ns\n",
           moving[REPS / 2] * 1e9, moving[0] * 1e9);
    printf("fmi2SetTime + the same, as fmpy's CVode right-hand side:   median %.0f ns, min %.0f ns\n",
           timed[REPS / 2] * 1e9, timed[0] * 1e9);
    printf("the same, one state set again and again:                  median %.0f ns, min %.0f ns\n",
           fixed[REPS / 2] * 1e9, fixed[0] * 1e9);
    printf("a bare fmi2GetContinuousStates:                           median %.0f ns, min %.0f ns\n",
           bare[REPS / 2] * 1e9, bare[0] * 1e9);
    printf("(%d repetitions of %d calls; checksum %g)\n", REPS, N, sink);
    return 0;
}
