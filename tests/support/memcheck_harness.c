/*
 * A plain C importer for valgrind memcheck: loads each unzipped FMU given on the
 * command line with dlopen and runs its whole life cycle many times:
 * instantiate, an illegal call, initialize, get/set every Real, step, save,
 * serialize, deserialize and restore the FMU state, terminate or reset, free.
 *
 *   memcheck_harness [--iterations N] [--leak-on-purpose] UNZIPPED_FMU_DIR...
 *
 * Exits 0 when every call answered as FMI 2.0 requires, 1 otherwise (with the
 * reason on stderr). --leak-on-purpose loses 64 bytes of the harness's own, so a
 * test can check that the valgrind run really fails on a definite leak.
 * No FMI headers are needed: the few types used are declared below.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Boolean;
typedef int fmi2Status; /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal */
enum { OK = 0, ERROR = 3, CO_SIMULATION = 1, LAST_SUCCESSFUL_TIME = 2 };

typedef void (*Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocate_memory)(size_t, size_t);
    void (*free_memory)(void *);
    void (*step_finished)(void *, fmi2Status);
    void *environment;
} Callbacks;

/* The functions the harness calls, resolved by name from the shared library. */
typedef struct {
    fmi2Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, fmi2Boolean,
                                 fmi2Boolean);
    void (*free_instance)(fmi2Component);
    fmi2Status (*setup_experiment)(fmi2Component, fmi2Boolean, double, double, fmi2Boolean, double);
    fmi2Status (*enter_initialization_mode)(fmi2Component);
    fmi2Status (*exit_initialization_mode)(fmi2Component);
    fmi2Status (*terminate)(fmi2Component);
    fmi2Status (*reset)(fmi2Component);
    fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference *, size_t, double *);
    fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
    fmi2Status (*do_step)(fmi2Component, double, double, fmi2Boolean);
    fmi2Status (*get_fmu_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*set_fmu_state)(fmi2Component, fmi2FMUstate);
    fmi2Status (*free_fmu_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*serialized_size)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*serialize)(fmi2Component, fmi2FMUstate, char *, size_t);
    fmi2Status (*deserialize)(fmi2Component, const char *, size_t, fmi2FMUstate *);
    fmi2Status (*get_real_status)(fmi2Component, int, double *);
    fmi2Status (*set_debug_logging)(fmi2Component, fmi2Boolean, size_t, const char *const *);
} Fmu;

static long log_messages;
static long bad_formats;

/* The FMU must pass "%s" as the format with the message as its one argument. */
static void logger(void *env, const char *instance, fmi2Status status, const char *category, const char *format,
                   ...) {
    char message[4096];
    va_list args;
    (void)env;
    (void)instance;
    (void)status;
    (void)category;
    if (format == NULL || strcmp(format, "%s") != 0) {
        bad_formats++;
        return;
    }
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    log_messages++;
}

static int failures;
/* Where --leak-on-purpose drops its pointer (global, so the compiler keeps the malloc). */
void *volatile memcheck_lost;

#define EXPECT(cond, ...)                                                                                            \
    do {                                                                                                             \
        if (!(cond)) {                                                                                               \
            fprintf(stderr, "memcheck_harness: %s:%d: ", fmu_name, __LINE__);                                        \
            fprintf(stderr, __VA_ARGS__);                                                                            \
            fputc('\n', stderr);                                                                                     \
            failures++;                                                                                              \
        }                                                                                                            \
    } while (0)

static const char *fmu_name = "";

/* The value of attribute `name` (searched as ` name="`) in `xml`, malloc'ed; NULL if absent. */
static char *attribute(const char *xml, const char *name) {
    char key[64];
    const char *start, *end;
    char *value;
    snprintf(key, sizeof key, " %s=\"", name);
    start = strstr(xml, key);
    if (start == NULL)
        return NULL;
    start += strlen(key);
    end = strchr(start, '"');
    if (end == NULL)
        return NULL;
    value = malloc((size_t)(end - start) + 1);
    memcpy(value, start, (size_t)(end - start));
    value[end - start] = '\0';
    return value;
}

static char *read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    long n;
    char *text;
    if (f == NULL)
        return NULL;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    text = malloc((size_t)n + 1);
    if (fread(text, 1, (size_t)n, f) != (size_t)n) {
        free(text);
        fclose(f);
        return NULL;
    }
    text[n] = '\0';
    fclose(f);
    return text;
}

static void *symbol(void *library, const char *name) {
    void *p = dlsym(library, name);
    EXPECT(p != NULL, "symbol %s is missing", name);
    return p;
}

static int load(void *library, Fmu *fmu) {
    int before = failures;
    *(void **)&fmu->instantiate = symbol(library, "fmi2Instantiate");
    *(void **)&fmu->free_instance = symbol(library, "fmi2FreeInstance");
    *(void **)&fmu->setup_experiment = symbol(library, "fmi2SetupExperiment");
    *(void **)&fmu->enter_initialization_mode = symbol(library, "fmi2EnterInitializationMode");
    *(void **)&fmu->exit_initialization_mode = symbol(library, "fmi2ExitInitializationMode");
    *(void **)&fmu->terminate = symbol(library, "fmi2Terminate");
    *(void **)&fmu->reset = symbol(library, "fmi2Reset");
    *(void **)&fmu->get_real = symbol(library, "fmi2GetReal");
    *(void **)&fmu->set_real = symbol(library, "fmi2SetReal");
    *(void **)&fmu->do_step = symbol(library, "fmi2DoStep");
    *(void **)&fmu->get_fmu_state = symbol(library, "fmi2GetFMUstate");
    *(void **)&fmu->set_fmu_state = symbol(library, "fmi2SetFMUstate");
    *(void **)&fmu->free_fmu_state = symbol(library, "fmi2FreeFMUstate");
    *(void **)&fmu->serialized_size = symbol(library, "fmi2SerializedFMUstateSize");
    *(void **)&fmu->serialize = symbol(library, "fmi2SerializeFMUstate");
    *(void **)&fmu->deserialize = symbol(library, "fmi2DeSerializeFMUstate");
    *(void **)&fmu->get_real_status = symbol(library, "fmi2GetRealStatus");
    *(void **)&fmu->set_debug_logging = symbol(library, "fmi2SetDebugLogging");
    return failures == before;
}

/* The number of Real variables: value references are dense from 0 in this layer,
 * so the first refused one ends the count (and exercises the refusal path). */
static size_t count_reals(const Fmu *fmu, fmi2Component c) {
    fmi2ValueReference vr;
    double x;
    for (vr = 0; vr < 100000; vr++)
        if (fmu->get_real(c, &vr, 1, &x) != OK)
            break;
    return vr;
}

static void life_cycle(const Fmu *fmu, const char *guid, const char *resources, const Callbacks *callbacks, int i) {
    char name[64];
    fmi2Component c;
    fmi2FMUstate saved = NULL, restored = NULL;
    size_t size = 0, n, k;
    char *bytes;
    fmi2ValueReference *vrs;
    double *values, t = 0.0, h = 0.01, last = -1.0;
    const char *calls[] = {"logCalls", "logEvents"};
    int s;

    snprintf(name, sizeof name, "memcheck-%d", i);
    if (i % 10 == 0)
        EXPECT(fmu->instantiate(name, CO_SIMULATION, "{not-the-guid}", resources, callbacks, 0, 0) == NULL,
               "a wrong GUID was accepted");
    c = fmu->instantiate(name, CO_SIMULATION, guid, resources, callbacks, 0, i % 2);
    EXPECT(c != NULL, "fmi2Instantiate returned NULL");
    if (c == NULL)
        return;
    EXPECT(fmu->do_step(c, 0.0, h, 1) == ERROR, "fmi2DoStep before initialization was not refused");
    if (i % 3 == 0)
        EXPECT(fmu->set_debug_logging(c, 1, 2, calls) == OK, "fmi2SetDebugLogging refused");
    EXPECT(fmu->setup_experiment(c, 0, 0.0, 0.0, 1, 10.0) == OK, "fmi2SetupExperiment refused");
    EXPECT(fmu->enter_initialization_mode(c) == OK, "fmi2EnterInitializationMode refused");
    EXPECT(fmu->exit_initialization_mode(c) == OK, "fmi2ExitInitializationMode refused");

    n = count_reals(fmu, c);
    EXPECT(n > 0, "no Real variable can be read");
    vrs = malloc(n * sizeof *vrs);
    values = malloc(n * sizeof *values);
    for (k = 0; k < n; k++)
        vrs[k] = (fmi2ValueReference)k;
    EXPECT(fmu->get_real(c, vrs, n, values) == OK, "fmi2GetReal of all %zu Reals refused", n);
    /* Writing each value back: inputs are accepted, outputs refused with a log line. */
    for (k = 0; k < n; k++)
        fmu->set_real(c, &vrs[k], 1, &values[k]);

    for (k = 0; k < 20; k++, t += h)
        EXPECT(fmu->do_step(c, t, h, 1) == OK, "fmi2DoStep(%g, %g) refused", t, h);
    EXPECT(fmu->get_real_status(c, LAST_SUCCESSFUL_TIME, &last) == OK && last > 0.19,
           "fmi2GetRealStatus(fmi2LastSuccessfulTime) gave %g", last);

    EXPECT(fmu->get_fmu_state(c, &saved) == OK && saved != NULL, "fmi2GetFMUstate refused");
    EXPECT(fmu->get_fmu_state(c, &saved) == OK, "fmi2GetFMUstate into an existing state refused");
    EXPECT(fmu->serialized_size(c, saved, &size) == OK && size > 0, "fmi2SerializedFMUstateSize refused");
    bytes = malloc(size);
    EXPECT(fmu->serialize(c, saved, bytes, size) == OK, "fmi2SerializeFMUstate refused");
    EXPECT(fmu->deserialize(c, bytes, size - 1, &restored) == ERROR && restored == NULL,
           "a truncated FMU state was not refused");
    EXPECT(fmu->deserialize(c, bytes, size, &restored) == OK && restored != NULL,
           "fmi2DeSerializeFMUstate refused its own bytes");
    EXPECT(fmu->do_step(c, t, h, 1) == OK, "fmi2DoStep after saving refused");
    EXPECT(fmu->set_fmu_state(c, restored) == OK, "fmi2SetFMUstate refused");
    EXPECT(fmu->do_step(c, t, h, 1) == OK, "fmi2DoStep after restoring refused");
    EXPECT(fmu->free_fmu_state(c, &saved) == OK && saved == NULL, "fmi2FreeFMUstate refused");
    EXPECT(fmu->free_fmu_state(c, &restored) == OK && restored == NULL, "fmi2FreeFMUstate refused");
    free(bytes);
    free(values);
    free(vrs);

    if (i % 2 == 0) {
        EXPECT(fmu->terminate(c) == OK, "fmi2Terminate refused");
    } else {
        /* Free with a state still held, and after a reset: both must release everything. */
        EXPECT(fmu->get_fmu_state(c, &saved) == OK, "fmi2GetFMUstate refused");
        s = fmu->reset(c);
        EXPECT(s == OK, "fmi2Reset returned %d", s);
        EXPECT(fmu->free_fmu_state(c, &saved) == OK, "fmi2FreeFMUstate after reset refused");
    }
    fmu->free_instance(c);
}

int main(int argc, char **argv) {
    long iterations = 1000;
    int first = 1, a, i, leak = 0;

    while (first < argc && strncmp(argv[first], "--", 2) == 0) {
        if (strcmp(argv[first], "--iterations") == 0 && first + 1 < argc) {
            iterations = strtol(argv[first + 1], NULL, 10);
            first += 2;
        } else if (strcmp(argv[first], "--leak-on-purpose") == 0) {
            leak = 1;
            first += 1;
        } else {
            fprintf(stderr, "memcheck_harness: unknown option %s\n", argv[first]);
            return 2;
        }
    }
    if (first == argc) {
        fprintf(stderr, "usage: memcheck_harness [--iterations N] [--leak-on-purpose] UNZIPPED_FMU_DIR...\n");
        return 2;
    }
    if (leak) {
        memcheck_lost = malloc(64);
        memcheck_lost = NULL;
    }

    for (a = first; a < argc; a++) {
        char path[4096], resources[4200];
        char *xml, *guid, *identifier;
        void *library;
        Fmu fmu;
        Callbacks callbacks = {logger, NULL, NULL, NULL, NULL};

        fmu_name = argv[a];
        snprintf(path, sizeof path, "%s/modelDescription.xml", argv[a]);
        xml = read_file(path);
        EXPECT(xml != NULL, "cannot read %s", path);
        if (xml == NULL)
            continue;
        guid = attribute(xml, "guid");
        identifier = attribute(strstr(xml, "<CoSimulation") ? strstr(xml, "<CoSimulation") : xml, "modelIdentifier");
        free(xml);
        EXPECT(guid != NULL && identifier != NULL, "no guid or modelIdentifier in %s", path);
        if (guid == NULL || identifier == NULL) {
            free(guid);
            free(identifier);
            continue;
        }
        snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[a], identifier);
        snprintf(resources, sizeof resources, "file://%s/resources", argv[a]);
        library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        EXPECT(library != NULL, "dlopen %s: %s", path, dlerror());
        if (library != NULL && load(library, &fmu)) {
            long before = log_messages;
            for (i = 0; i < iterations; i++)
                life_cycle(&fmu, guid, resources, &callbacks, i);
            printf("memcheck_harness: %s: %ld life cycles, %ld log messages\n", identifier, iterations,
                   log_messages - before);
        }
        /* The library stays loaded for all the life cycles: reload_harness.c is the
         * importer that loads and unloads it around each instance. */
        free(guid);
        free(identifier);
    }
    EXPECT(bad_formats == 0, "%ld log calls had a format other than \"%%s\"", bad_formats);
    if (failures) {
        fprintf(stderr, "memcheck_harness: %d failed expectations\n", failures);
        return 1;
    }
    return 0;
}
