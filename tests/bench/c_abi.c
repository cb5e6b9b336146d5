/* What an importer pays per call through the FMI 2.0 C ABI: one co-simulation unit loaded with
 * dlopen, instantiated, initialized, then one scenario called in a loop. Run by c_abi.py, which
 * passes the binaries and GUIDs, alternates the units and scenarios over rounds and prints the
 * medians and the ratios to the Reference-FMUs' Dahlquist (../shared/yardsticks) of the same run.
 *
 *   c_abi LIB GUID SCENARIO CALLS [VR=VALUE ...]
 *
 * SCENARIO:
 *   do_step     fmi2DoStep(t, H) with the inputs held (cached discretization);
 *   new_input   fmi2SetReal of INPUT ("input VR") with a value that changes every call, 1000
 *               values over SPAN ("span S", default 1) around its start value, then fmi2DoStep
 *               (BicycleLPV's v: a new exact discretization every step, as test C asks);
 *   same_input  the same with an unchanged value (the cost of a set that changes nothing);
 *   set_one     fmi2SetReal of INPUT alone;
 *   get_one     fmi2GetReal of the first output ("output VR");
 *   get_all     fmi2GetReal of every variable ("all N": value references 0..N-1).
 * VR=VALUE pairs before initialization set start values; "input VR", "output VR", "all N" and
 * "step H" (default 0.01 s), "span S" configure the scenario. Prints one line: "NS_PER_CALL CHECKSUM", thread CPU time.
 */
#include "fmi2_bench.h"

#include <string.h>

static void check(Status s, const char *what) {
    if (s > 1) {
        fprintf(stderr, "%s returned %d\n", what, s);
        exit(4);
    }
}

int main(int argc, char **argv) {
    if (argc < 5) {
        fprintf(stderr, "usage: %s LIB GUID SCENARIO CALLS [VR=VALUE | input VR | output VR | all N | step H ...]\n",
                argv[0]);
        return 1;
    }
    const char *scenario = argv[3];
    long calls = strtol(argv[4], NULL, 10);
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib || calls <= 0) {
        fprintf(stderr, "cannot load %s (%s), or CALLS %s is not positive\n", argv[1], dlerror(), argv[4]);
        return 2;
    }
    Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int) =
        (Component(*)(const char *, int, const char *, const char *, const Callbacks *, int, int))symbol(
            lib, "fmi2Instantiate");
    Status (*setup)(Component, int, double, double, int, double) =
        (Status(*)(Component, int, double, double, int, double))symbol(lib, "fmi2SetupExperiment");
    Status (*enter_init)(Component) = (Status(*)(Component))symbol(lib, "fmi2EnterInitializationMode");
    Status (*exit_init)(Component) = (Status(*)(Component))symbol(lib, "fmi2ExitInitializationMode");
    Status (*set_real)(Component, const unsigned *, size_t, const double *) =
        (Status(*)(Component, const unsigned *, size_t, const double *))symbol(lib, "fmi2SetReal");
    Status (*get_real)(Component, const unsigned *, size_t, double *) =
        (Status(*)(Component, const unsigned *, size_t, double *))symbol(lib, "fmi2GetReal");
    Status (*do_step)(Component, double, double, int) =
        (Status(*)(Component, double, double, int))symbol(lib, "fmi2DoStep");
    Status (*terminate)(Component) = (Status(*)(Component))symbol(lib, "fmi2Terminate");
    void (*free_instance)(Component) = (void (*)(Component))symbol(lib, "fmi2FreeInstance");

    static const Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    Component c = instantiate("bench", 1 /* fmi2CoSimulation */, argv[2], "file:///", &callbacks, 0, 0);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate returned NULL\n");
        return 2;
    }
    check(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    unsigned input = 0, output = 0, all = 0;
    double h = 0.01, span = 1.0;
    for (int i = 5; i < argc; i++) {
        if (strcmp(argv[i], "input") == 0 && i + 1 < argc) {
            input = (unsigned)strtoul(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "output") == 0 && i + 1 < argc) {
            output = (unsigned)strtoul(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "all") == 0 && i + 1 < argc) {
            all = (unsigned)strtoul(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "step") == 0 && i + 1 < argc) {
            h = strtod(argv[++i], NULL);
        } else if (strcmp(argv[i], "span") == 0 && i + 1 < argc) {
            span = strtod(argv[++i], NULL);
        } else {
            unsigned vr;
            double value;
            if (sscanf(argv[i], "%u=%lf", &vr, &value) != 2) {
                fprintf(stderr, "bad argument '%s'\n", argv[i]);
                return 1;
            }
            check(set_real(c, &vr, 1, &value), "fmi2SetReal (start value)");
        }
    }
    check(enter_init(c), "fmi2EnterInitializationMode");
    check(exit_init(c), "fmi2ExitInitializationMode");

    double value = 0.0, checksum = 0.0, t = 0.0;
    unsigned *vrs = NULL;
    double *values = NULL;
    if (all > 0) {
        vrs = calloc(all, sizeof *vrs);
        values = calloc(all, sizeof *values);
        if (!vrs || !values) return 2;
        for (unsigned i = 0; i < all; i++) vrs[i] = i;
    }
    if (strcmp(scenario, "new_input") == 0 || strcmp(scenario, "same_input") == 0 ||
        strcmp(scenario, "set_one") == 0) {
        check(get_real(c, &input, 1, &value), "fmi2GetReal (the input)");
    }
    const double base = value;
    const double start = thread_seconds();
    if (strcmp(scenario, "do_step") == 0) {
        for (long k = 0; k < calls; k++, t += h) check(do_step(c, t, h, 1), "fmi2DoStep");
    } else if (strcmp(scenario, "new_input") == 0) {
        for (long k = 0; k < calls; k++, t += h) {
            /* 1000 values around the start value, each new to the unit's last. */
            value = base + span * ((double)(k % 1000) / 1000.0 - 0.5);
            check(set_real(c, &input, 1, &value), "fmi2SetReal");
            check(do_step(c, t, h, 1), "fmi2DoStep");
        }
    } else if (strcmp(scenario, "same_input") == 0) {
        for (long k = 0; k < calls; k++, t += h) {
            check(set_real(c, &input, 1, &value), "fmi2SetReal");
            check(do_step(c, t, h, 1), "fmi2DoStep");
        }
    } else if (strcmp(scenario, "set_one") == 0) {
        for (long k = 0; k < calls; k++) {
            value = base + 1e-9 * (double)(k & 1);
            check(set_real(c, &input, 1, &value), "fmi2SetReal");
        }
    } else if (strcmp(scenario, "get_one") == 0) {
        for (long k = 0; k < calls; k++) {
            check(get_real(c, &output, 1, &value), "fmi2GetReal");
            checksum += value;
        }
    } else if (strcmp(scenario, "get_all") == 0 && all > 0) {
        for (long k = 0; k < calls; k++) {
            check(get_real(c, vrs, all, values), "fmi2GetReal");
            checksum += values[all - 1];
        }
    } else {
        fprintf(stderr, "unknown scenario '%s' (or get_all without 'all N')\n", scenario);
        return 1;
    }
    const double spent = thread_seconds() - start;
    check(get_real(c, &output, 1, &value), "fmi2GetReal");
    checksum += value;
    printf("%.3f %.17g\n", 1e9 * spent / (double)calls, checksum);
    check(terminate(c), "fmi2Terminate");
    free_instance(c);
    free(vrs);
    free(values);
    dlclose(lib);
    return 0;
}
