/*
 * A C master for memory checks of the FMU's shared library.
 *
 *   cycles <path/to/libhpis.so> cycles [N]   N full lifecycles (default 20), for valgrind:
 *       instantiate, setup, parameters, initialize, step, read every kind of value, take an
 *       FMU state, serialize it, deserialize it (intact and corrupted), restore it, step again,
 *       reset, re-initialize, provoke errors (illegal calls, bad values, bad pointers), free
 *       the states, free the instance, call the freed handle; plus refused instantiations
 *       (wrong GUID, allocateMemory returning NULL).
 *   cycles <path/to/libhpis.so> rss [N]      N instantiate/free cycles (default 100000), the
 *       resident set size from /proc/self/statm before and after; fails if it grew by more
 *       than 1 MiB.
 *   cycles <path/to/libhpis.so> rss-full [N] the same with initialize, a step and an FMU state
 *       in every cycle (default 20000).
 *
 * The FMI 2.0 types come from fmi2_types.h (the standard's headers with -DHPIS_FMI_HEADERS).
 *
 * Exit status: 0 all well, 1 an FMU call did not answer as expected, 2 usage or loading,
 * 3 RSS grew.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fmi2_types.h"

/* The value references used here (modelDescription/variables.toml). */
enum {
    VR_C1 = 3, VR_LAYOUT = 10, VR_M3 = 20, VR_K_STOP = 54, VR_ROAD_SOURCE = 60, VR_SEED = 64,
    VR_ZR_FRONT = 80, VR_ZR_REAR = 81, VR_BODY_ACC = 100, VR_RMS_BODY_ACC = 110,
    VR_STOP_ENGAGEMENTS = 140, VR_X1_STATIC = 150, VR_TYRE_ONE_SIDED = 31, VR_MODEL_VERSION = 190
};

static struct {
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2ResetTYPE *Reset;
    fmi2SetDebugLoggingTYPE *SetDebugLogging;
    fmi2GetRealTYPE *GetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2GetBooleanTYPE *GetBoolean;
    fmi2GetStringTYPE *GetString;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
    fmi2SetRealInputDerivativesTYPE *SetRealInputDerivatives;
    fmi2DoStepTYPE *DoStep;
    fmi2GetRealStatusTYPE *GetRealStatus;
    fmi2GetBooleanStatusTYPE *GetBooleanStatus;
} F;

static char guid[128];
static long log_lines, log_errors, failures;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char buf[2048];
    va_list ap;
    (void)env;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message, ap);
    va_end(ap);
    log_lines++;
    if (status >= fmi2Error) log_errors++;
    if (getenv("HPIS_HARNESS_VERBOSE"))
        fprintf(stderr, "[%s %d %s] %s\n", name ? name : "?", (int)status, category, buf);
}

static long allocs, frees;
static void *counting_calloc(size_t n, size_t s) { allocs++; return calloc(n, s); }
static void counting_free(void *p) { if (p) frees++; free(p); }
static void *no_memory(size_t n, size_t s) { (void)n; (void)s; return NULL; }

static const fmi2CallbackFunctions callbacks = {logger, counting_calloc, counting_free, NULL, NULL};
static const fmi2CallbackFunctions oom = {logger, no_memory, counting_free, NULL, NULL};

#define EXPECT(call, want)                                                                    \
    do {                                                                                      \
        fmi2Status s_ = (call);                                                               \
        if (s_ != (want)) {                                                                   \
            fprintf(stderr, "%s:%d: %s returned %d, expected %d\n", __FILE__, __LINE__, #call, \
                    (int)s_, (int)(want));                                                    \
            failures++;                                                                       \
        }                                                                                     \
    } while (0)

static void load(const char *path) {
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        exit(2);
    }
#define SYM(name)                                                            \
    do {                                                                     \
        *(void **)(&F.name) = dlsym(h, "fmi2" #name);                        \
        if (!F.name) {                                                       \
            fprintf(stderr, "missing symbol fmi2%s\n", #name);               \
            exit(2);                                                         \
        }                                                                    \
    } while (0)
    SYM(Instantiate); SYM(FreeInstance); SYM(SetupExperiment); SYM(EnterInitializationMode);
    SYM(ExitInitializationMode); SYM(Terminate); SYM(Reset); SYM(SetDebugLogging);
    SYM(GetReal); SYM(GetInteger); SYM(GetBoolean); SYM(GetString); SYM(SetReal);
    SYM(SetInteger); SYM(GetFMUstate); SYM(SetFMUstate); SYM(FreeFMUstate);
    SYM(SerializedFMUstateSize); SYM(SerializeFMUstate); SYM(DeSerializeFMUstate);
    SYM(SetRealInputDerivatives); SYM(DoStep); SYM(GetRealStatus); SYM(GetBooleanStatus);
    /* The GUID: from HPIS_GUID, or read from modelDescription.xml next to the library's
       build (HPIS_MODEL_DESCRIPTION). */
    const char *g = getenv("HPIS_GUID");
    if (g) {
        snprintf(guid, sizeof guid, "%s", g);
        return;
    }
    const char *md = getenv("HPIS_MODEL_DESCRIPTION");
    FILE *f = md ? fopen(md, "r") : NULL;
    if (!f) {
        fprintf(stderr, "set HPIS_GUID or HPIS_MODEL_DESCRIPTION\n");
        exit(2);
    }
    static char xml[1 << 16];
    size_t n = fread(xml, 1, sizeof xml - 1, f);
    fclose(f);
    xml[n] = 0;
    char *p = strstr(xml, "guid=\"");
    if (!p) {
        fprintf(stderr, "no guid in %s\n", md);
        exit(2);
    }
    p += 6;
    char *e = strchr(p, '"');
    snprintf(guid, sizeof guid, "%.*s", (int)(e - p), p);
}

static fmi2Component instantiate(const char *name, int logging) {
    fmi2Component c = F.Instantiate(name, fmi2CoSimulation, guid, NULL, &callbacks, fmi2False,
                                    logging ? fmi2True : fmi2False);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        exit(1);
    }
    return c;
}

static void init(fmi2Component c, double t0) {
    EXPECT(F.SetupExperiment(c, fmi2False, 0, t0, fmi2False, 0), fmi2OK);
    EXPECT(F.EnterInitializationMode(c), fmi2OK);
    EXPECT(F.ExitInitializationMode(c), fmi2OK);
}

static double run(fmi2Component c, double t, double until, double h) {
    while (t < until - 1e-9) {
        EXPECT(F.DoStep(c, t, h, fmi2True), fmi2OK);
        t += h;
    }
    return t;
}

/* One full lifecycle with every kind of call, the error paths included. */
static void cycle(int k) {
    fmi2Component c = instantiate("cycle", k % 2);
    const fmi2String cats[] = {"logCalls", "logEvents", "logStatusError"};
    EXPECT(F.SetDebugLogging(c, fmi2True, 3, cats), fmi2OK);
    fmi2ValueReference ivr[] = {VR_LAYOUT, VR_SEED};
    fmi2Integer ival[] = {1 + k % 3, 1 + k};
    EXPECT(F.SetInteger(c, ivr, 2, ival), fmi2OK);
    init(c, 0.25 * k);
    double t = run(c, 0.25 * k, 0.25 * k + 0.5, 0.01);

    fmi2ValueReference rvr[] = {VR_BODY_ACC, VR_RMS_BODY_ACC, VR_X1_STATIC};
    fmi2Real r[3];
    EXPECT(F.GetReal(c, rvr, 3, r), fmi2OK);
    fmi2ValueReference nvr[] = {VR_STOP_ENGAGEMENTS};
    fmi2Integer n[1];
    EXPECT(F.GetInteger(c, nvr, 1, n), fmi2OK);
    fmi2ValueReference bvr[] = {VR_TYRE_ONE_SIDED};
    fmi2Boolean b[1];
    EXPECT(F.GetBoolean(c, bvr, 1, b), fmi2OK);
    fmi2ValueReference svr[] = {VR_MODEL_VERSION};
    fmi2String s[1];
    EXPECT(F.GetString(c, svr, 1, s), fmi2OK);
    fmi2Real last;
    EXPECT(F.GetRealStatus(c, fmi2LastSuccessfulTime, &last), fmi2OK);

    /* FMU state: get, serialize, deserialize (intact, truncated, flipped), restore. */
    fmi2FMUstate st = NULL, st2 = NULL, st3 = NULL;
    EXPECT(F.GetFMUstate(c, &st), fmi2OK);
    EXPECT(F.GetFMUstate(c, &st), fmi2OK); /* overwrite in place */
    size_t size = 0;
    EXPECT(F.SerializedFMUstateSize(c, st, &size), fmi2OK);
    fmi2Byte *bytes = malloc(size);
    EXPECT(F.SerializeFMUstate(c, st, bytes, size), fmi2OK);
    EXPECT(F.SerializeFMUstate(c, st, bytes, size - 1), fmi2Error);
    EXPECT(F.Reset(c), fmi2OK);
    init(c, 0.0);
    EXPECT(F.DeSerializeFMUstate(c, bytes, size, &st2), fmi2OK);
    EXPECT(F.DeSerializeFMUstate(c, bytes, size - 3, &st3), fmi2Error);
    bytes[size / 2] ^= 0x40;
    EXPECT(F.DeSerializeFMUstate(c, bytes, size, &st3), fmi2Error);
    EXPECT(F.SetFMUstate(c, st2), fmi2OK);
    t = run(c, t, t + 0.3, 0.05);

    /* External road with input derivatives. */
    EXPECT(F.Reset(c), fmi2OK);
    fmi2ValueReference rs[] = {VR_ROAD_SOURCE};
    fmi2Integer two[] = {2};
    EXPECT(F.SetInteger(c, rs, 1, two), fmi2OK);
    init(c, 0.0);
    fmi2ValueReference zr[] = {VR_ZR_FRONT, VR_ZR_REAR};
    fmi2Real z[] = {0.01, -0.01}, dz[] = {0.02, 0.0};
    fmi2Integer ord[] = {1, 1};
    EXPECT(F.SetReal(c, zr, 2, z), fmi2OK);
    EXPECT(F.SetRealInputDerivatives(c, zr, 2, ord, dz), fmi2OK);
    run(c, 0.0, 0.2, 0.02);

    /* Errors: illegal calls, bad values, bad pointers; then recovery by state and reset. */
    fmi2FMUstate bogus = (fmi2FMUstate)(uintptr_t)0xdeadbeef;
    EXPECT(F.SetFMUstate(c, bogus), fmi2Error);
    EXPECT(F.SetFMUstate(c, st), fmi2OK);
    EXPECT(F.DoStep(c, 123.0, 0.1, fmi2True), fmi2Error);
    EXPECT(F.EnterInitializationMode(c), fmi2Error);
    EXPECT(F.GetReal(c, rvr, 3, r), fmi2OK);
    EXPECT(F.SetFMUstate(c, st), fmi2OK);
    EXPECT(F.Terminate(c), fmi2OK);
    EXPECT(F.Reset(c), fmi2OK);
    fmi2ValueReference m3[] = {VR_M3};
    fmi2Real neg[] = {-1.0};
    EXPECT(F.SetReal(c, m3, 1, neg), fmi2Error);
    EXPECT(F.GetReal(c, NULL, 3, r), fmi2Error);
    EXPECT(F.Reset(c), fmi2OK);
    fmi2Real huge[] = {30000.0};
    EXPECT(F.SetReal(c, m3, 1, huge), fmi2OK);
    EXPECT(F.SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0), fmi2OK);
    EXPECT(F.EnterInitializationMode(c), fmi2OK);
    EXPECT(F.ExitInitializationMode(c), fmi2Error); /* beyond the jounce stop */

    /* Free: one state explicitly, the others with the instance. */
    EXPECT(F.FreeFMUstate(c, &st2), fmi2OK);
    free(bytes);
    F.FreeInstance(c);
    EXPECT(F.DoStep(c, 0.0, 0.1, fmi2True), fmi2Error); /* freed handle */
    F.FreeInstance(c);                                 /* twice: ignored */

    /* Refused instantiations leave nothing behind. */
    if (F.Instantiate("bad", fmi2CoSimulation, "{not-the-guid}", NULL, &callbacks, 0, 0)) {
        fprintf(stderr, "a wrong GUID was accepted\n");
        failures++;
    }
    if (F.Instantiate("oom", fmi2CoSimulation, guid, NULL, &oom, 0, 0)) {
        fprintf(stderr, "an allocateMemory returning NULL was accepted\n");
        failures++;
    }
}

static long rss_kib(void) {
    long size = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (!f || fscanf(f, "%ld %ld", &size, &resident) != 2) {
        fprintf(stderr, "cannot read /proc/self/statm\n");
        exit(2);
    }
    fclose(f);
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

static int rss(long n, int full) {
    /* Warm up: let the allocator and the registry reach their working size. Then the RSS is
       read after the warm-up, half-way and at the end: the second half must not grow it. */
    long warm = n / 10 < 1000 ? 1000 : n / 10;
    long before = 0, mid = 0, after;
    struct timespec t0, t1;
    for (long i = 0; i < warm + n; i++) {
        if (i == warm) {
            before = rss_kib();
            clock_gettime(CLOCK_MONOTONIC, &t0);
        }
        if (i == warm + n / 2) mid = rss_kib();
        fmi2Component c = instantiate("rss", 0);
        if (full) {
            init(c, 0.0);
            EXPECT(F.DoStep(c, 0.0, 0.01, fmi2True), fmi2OK);
            fmi2FMUstate st = NULL;
            EXPECT(F.GetFMUstate(c, &st), fmi2OK);
            if (i % 2) EXPECT(F.FreeFMUstate(c, &st), fmi2OK); /* else freed with the instance */
        }
        F.FreeInstance(c);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    after = rss_kib();
    double s = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
    printf("rss%s: %ld instantiate/%sfree cycles (after %ld warm-up cycles) in %.2f s: RSS %ld KiB "
           "before, %ld KiB half-way, %ld KiB after (growth %+ld KiB, %+ld KiB over the second "
           "half); allocateMemory %ld, freeMemory %ld\n",
           full ? "-full" : "", n, full ? "initialize/step/state/" : "", warm, s, before, mid,
           after, after - before, after - mid, allocs, frees);
    if (after - mid > 256 || after - before > 1024) return 3;
    return allocs == frees ? 0 : 3;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: %s <libhpis.so> cycles|rss|rss-full [N]\n", argv[0]);
        return 2;
    }
    load(argv[1]);
    const char *mode = argv[2];
    long n = argc > 3 ? atol(argv[3]) : 0;
    int rc;
    if (!strcmp(mode, "cycles")) {
        if (!n) n = 20;
        for (long k = 0; k < n; k++) cycle((int)k);
        printf("cycles: %ld lifecycles, %ld log lines (%ld errors, all expected), "
               "allocateMemory %ld, freeMemory %ld, %ld unexpected statuses\n",
               n, log_lines, log_errors, allocs, frees, failures);
        rc = allocs == frees ? 0 : 3;
    } else if (!strcmp(mode, "rss")) {
        rc = rss(n ? n : 100000, 0);
    } else if (!strcmp(mode, "rss-full")) {
        rc = rss(n ? n : 20000, 1);
    } else {
        fprintf(stderr, "unknown mode %s\n", mode);
        return 2;
    }
    if (failures) return 1;
    return rc;
}
