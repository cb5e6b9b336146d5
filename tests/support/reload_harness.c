/*
 * What an importer that loads the library per run does (fmpy's simulate_fmu):
 * dlopen, one instance, fmi2FreeInstance, dlclose, over and over, for each
 * unzipped FMU given. Prints the resident set size after a warm-up and at the
 * end, so a test can tell a per-load leak from the allocator's first growth.
 *
 *   reload_harness [--cycles N] [--warmup W] [--no-instance] UNZIPPED_FMU_DIR...
 *
 * Prints one line per FMU:
 *   reload_harness: <id>: <N> cycles, rss after warm-up <a> KiB, at the end <b> KiB
 * Exits 1 if a call failed. No FMI headers: the few types used are declared here.
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef void *fmi2Component;
typedef struct {
    void *logger;
    void *allocate_memory;
    void *free_memory;
    void *step_finished;
    void *environment;
} Callbacks;
typedef fmi2Component (*Instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
typedef void (*FreeInstance)(fmi2Component);

enum { CO_SIMULATION = 1 };

/* Resident set size in KiB, from /proc/self/statm (second field, in pages). */
static long rss_kib(void) {
    long size = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f == NULL)
        return -1;
    if (fscanf(f, "%ld %ld", &size, &resident) != 2)
        resident = -1;
    fclose(f);
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

/* The value of ` name="..."` in `xml`, copied into `out`; 0 if absent or too long. */
static int attribute(const char *xml, const char *name, char *out, size_t n) {
    char key[64];
    const char *start, *end;
    snprintf(key, sizeof key, " %s=\"", name);
    start = strstr(xml, key);
    if (start == NULL)
        return 0;
    start += strlen(key);
    end = strchr(start, '"');
    if (end == NULL || (size_t)(end - start) >= n)
        return 0;
    memcpy(out, start, (size_t)(end - start));
    out[end - start] = '\0';
    return 1;
}

/* One load: dlopen, optionally one instance instantiated and freed, dlclose. */
static int cycle(const char *library_path, const char *guid, int with_instance) {
    Callbacks callbacks = {NULL, NULL, NULL, NULL, NULL};
    void *library = dlopen(library_path, RTLD_NOW | RTLD_LOCAL);
    int ok = 1;
    if (library == NULL) {
        fprintf(stderr, "reload_harness: dlopen %s: %s\n", library_path, dlerror());
        return 0;
    }
    if (with_instance) {
        Instantiate instantiate;
        FreeInstance free_instance;
        fmi2Component c;
        *(void **)&instantiate = dlsym(library, "fmi2Instantiate");
        *(void **)&free_instance = dlsym(library, "fmi2FreeInstance");
        if (instantiate == NULL || free_instance == NULL) {
            fprintf(stderr, "reload_harness: fmi2Instantiate or fmi2FreeInstance missing\n");
            ok = 0;
        } else {
            c = instantiate("reload", CO_SIMULATION, guid, "", &callbacks, 0, 0);
            if (c == NULL) {
                fprintf(stderr, "reload_harness: fmi2Instantiate returned NULL\n");
                ok = 0;
            } else {
                free_instance(c);
            }
        }
    }
    if (dlclose(library) != 0) {
        fprintf(stderr, "reload_harness: dlclose: %s\n", dlerror());
        ok = 0;
    }
    return ok;
}

int main(int argc, char **argv) {
    long cycles = 200, warmup = 20, i;
    int first = 1, a, with_instance = 1, failed = 0;

    while (first < argc && strncmp(argv[first], "--", 2) == 0) {
        if (strcmp(argv[first], "--cycles") == 0 && first + 1 < argc) {
            cycles = strtol(argv[first + 1], NULL, 10);
            first += 2;
        } else if (strcmp(argv[first], "--warmup") == 0 && first + 1 < argc) {
            warmup = strtol(argv[first + 1], NULL, 10);
            first += 2;
        } else if (strcmp(argv[first], "--no-instance") == 0) {
            with_instance = 0;
            first += 1;
        } else {
            fprintf(stderr, "reload_harness: unknown option %s\n", argv[first]);
            return 2;
        }
    }
    for (a = first; a < argc; a++) {
        char path[4096], guid[256], identifier[256], xml[65536];
        const char *cs;
        size_t n;
        long before, after;
        FILE *f;

        snprintf(path, sizeof path, "%s/modelDescription.xml", argv[a]);
        f = fopen(path, "rb");
        if (f == NULL) {
            fprintf(stderr, "reload_harness: cannot read %s\n", path);
            return 1;
        }
        n = fread(xml, 1, sizeof xml - 1, f);
        fclose(f);
        xml[n] = '\0';
        cs = strstr(xml, "<CoSimulation");
        if (!attribute(xml, "guid", guid, sizeof guid) || cs == NULL ||
            !attribute(cs, "modelIdentifier", identifier, sizeof identifier)) {
            fprintf(stderr, "reload_harness: no guid or CoSimulation modelIdentifier in %s\n", path);
            return 1;
        }
        snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[a], identifier);
        for (i = 0; i < warmup; i++)
            failed |= !cycle(path, guid, with_instance);
        before = rss_kib();
        for (i = 0; i < cycles; i++)
            failed |= !cycle(path, guid, with_instance);
        after = rss_kib();
        printf("reload_harness: %s: %ld cycles, rss after warm-up %ld KiB, at the end %ld KiB\n", identifier,
               cycles, before, after);
    }
    return failed;
}
