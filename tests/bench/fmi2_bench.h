/* What the C-ABI benchmarks (c_abi.c, whipple_me.c) share: the FMI 2.0 types they call with,
 * a logger that reports errors, symbol lookup that stops on a missing export, and thread CPU
 * time (on a shared machine the time a thread waits for a core is not the FMU's). */
#ifndef RIDERLESS_FMI2_BENCH_H
#define RIDERLESS_FMI2_BENCH_H

#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef void *Component;
typedef int Status;
typedef struct {
    void (*logger)(void *, const char *, Status, const char *, const char *, ...);
    void *(*allocate_memory)(size_t, size_t);
    void (*free_memory)(void *);
    void (*step_finished)(void *, Status);
    void *environment;
} Callbacks;

/* Errors and worse go to stderr: a benchmark whose calls fail measures nothing. */
static void logger(void *env, const char *name, Status s, const char *category, const char *message,
                   ...) {
    (void)env;
    if (s > 1) {
        va_list args;
        va_start(args, message);
        fprintf(stderr, "[%s %d %s] ", name, s, category);
        vfprintf(stderr, message, args);
        fputc('\n', stderr);
        va_end(args);
    }
}

static void *symbol(void *library, const char *name) {
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "%s not found: %s\n", name, dlerror());
        exit(3);
    }
    return f;
}

static double thread_seconds(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

#endif
