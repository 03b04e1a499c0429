/*
 * A portable C master (POSIX dlopen or Windows LoadLibrary): the same source, compiled with gcc
 * for linux64 and with mingw-w64 for win64, runs one experiment so that the two binaries of the
 * .fmu can be compared value for value (fmu-tests/test_platforms.py).
 *
 *   master [-me <nx> <nz>] <library> <guid> <resource-uri> <stop> <step> <bad-vr> <vr>...
 *
 * Co-Simulation by default: fmi2DoStep with <step>. With -me, Model Exchange: classic RK4 with
 * the fixed step <step> over fmi2GetDerivatives (nx states), cut at time events, with the event
 * iteration wherever fmi2CompletedIntegratorStep asks for it or one of the nz event indicators
 * changes sign.
 *
 * Instantiates, sets up the experiment 0..stop, initializes, steps to stop/2, takes an FMU
 * state and serializes it, steps on to stop and prints every <vr> ("final <vr> <value>"), then
 * deserializes the state, restores it, steps to stop again and requires the same values bit for
 * bit; frees the states, sets <bad-vr> (a tunable parameter) to NaN and requires fmi2Error with
 * a logged reason, and frees the instance. Values print as %.17g (they round-trip exactly).
 *
 * Exit status: 0 all well, 1 an FMU call did not answer as expected, 2 usage or loading.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Lib;
static Lib lib_open(const char *p) { return LoadLibraryExA(p, NULL, LOAD_WITH_ALTERED_SEARCH_PATH); }
static void *lib_sym(Lib l, const char *n) { return (void *)GetProcAddress(l, n); }
static void lib_close(Lib l) { FreeLibrary(l); }
static const char *lib_error(void) { static char b[32]; snprintf(b, sizeof b, "error %lu", GetLastError()); return b; }
#else
#include <dlfcn.h>
typedef void *Lib;
static Lib lib_open(const char *p) { return dlopen(p, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(Lib l, const char *n) { return dlsym(l, n); }
static void lib_close(Lib l) { dlclose(l); }
static const char *lib_error(void) { return dlerror(); }
#endif

#include "fmi2_types.h"

static struct {
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2GetRealTYPE *GetReal;
    fmi2SetRealTYPE *SetReal;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
    fmi2DoStepTYPE *DoStep;
    fmi2EnterEventModeTYPE *EnterEventMode;
    fmi2NewDiscreteStatesTYPE *NewDiscreteStates;
    fmi2EnterContinuousTimeModeTYPE *EnterContinuousTimeMode;
    fmi2CompletedIntegratorStepTYPE *CompletedIntegratorStep;
    fmi2SetTimeTYPE *SetTime;
    fmi2SetContinuousStatesTYPE *SetContinuousStates;
    fmi2GetDerivativesTYPE *GetDerivatives;
    fmi2GetEventIndicatorsTYPE *GetEventIndicators;
    fmi2GetContinuousStatesTYPE *GetContinuousStates;
} F;

/* Model Exchange: the sizes, and the master's own discrete state (the next time event). */
static struct {
    int on;
    size_t nx, nz;
    int has_event;
    double next_event;
} ME;

static long errors_logged;
static char last_message[1024];

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    va_list ap;
    va_start(ap, message);
    vsnprintf(last_message, sizeof last_message, message, ap);
    va_end(ap);
    if (status >= fmi2Error) errors_logged++;
    fprintf(stderr, "[%s] %s (%d): %s\n", name ? name : "?", category ? category : "?",
            (int)status, last_message);
}

#define EXPECT(call, want)                                                                     \
    do {                                                                                       \
        fmi2Status s_ = (call);                                                                \
        if (s_ != (want)) {                                                                    \
            fprintf(stderr, "master: %s returned %d, expected %d\n", #call, (int)s_, (int)(want)); \
            return 1;                                                                          \
        }                                                                                      \
    } while (0)

static int cs_to(fmi2Component c, double *t, double until, double h) {
    while (*t < until - 1e-9 * h) {
        double dt = until - *t < h ? until - *t : h;
        EXPECT(F.DoStep(c, *t, dt, fmi2True), fmi2OK);
        *t += dt;
    }
    return 0;
}

/* The event iteration, from event mode; leaves the instance in continuous-time mode. */
static int me_events(fmi2Component c) {
    fmi2EventInfo info;
    do {
        EXPECT(F.NewDiscreteStates(c, &info), fmi2OK);
    } while (info.newDiscreteStatesNeeded);
    ME.has_event = info.nextEventTimeDefined;
    ME.next_event = info.nextEventTime;
    EXPECT(F.EnterContinuousTimeMode(c), fmi2OK);
    return 0;
}

static int me_rhs(fmi2Component c, double t, const double *x, double *dx) {
    EXPECT(F.SetTime(c, t), fmi2OK);
    EXPECT(F.SetContinuousStates(c, x, ME.nx), fmi2OK);
    EXPECT(F.GetDerivatives(c, dx, ME.nx), fmi2OK);
    return 0;
}

/* RK4 on the grid k*h, cut at time events. */
static int me_to(fmi2Component c, double *t, double until, double h) {
    size_t nx = ME.nx, nz = ME.nz;
    double *x = calloc(nx, sizeof *x), *y = calloc(nx, sizeof *y), *k = calloc(4 * nx, sizeof *k);
    double *z = calloc(nz + 1, sizeof *z), *z1 = calloc(nz + 1, sizeof *z1);
    EXPECT(F.GetContinuousStates(c, x, nx), fmi2OK);
    EXPECT(F.GetEventIndicators(c, z, nz), fmi2OK);
    while (*t < until - 1e-9 * h) {
        double t1 = (floor(*t / h + 1e-6) + 1) * h;
        if (t1 > until) t1 = until;
        if (ME.has_event && ME.next_event < t1 - 1e-12) t1 = ME.next_event;
        double dt = t1 - *t;
        static const double at[4] = {0.0, 0.5, 0.5, 1.0};
        for (int s = 0; s < 4; s++) {
            for (size_t i = 0; i < nx; i++) y[i] = s ? x[i] + at[s] * dt * k[(s - 1) * nx + i] : x[i];
            if (me_rhs(c, *t + at[s] * dt, y, k + s * nx)) return 1;
        }
        for (size_t i = 0; i < nx; i++)
            x[i] += dt / 6 * (k[i] + 2 * k[nx + i] + 2 * k[2 * nx + i] + k[3 * nx + i]);
        *t = t1;
        fmi2Boolean enter = fmi2False, terminate = fmi2False;
        EXPECT(F.SetTime(c, *t), fmi2OK);
        EXPECT(F.SetContinuousStates(c, x, nx), fmi2OK);
        EXPECT(F.CompletedIntegratorStep(c, fmi2True, &enter, &terminate), fmi2OK);
        EXPECT(F.GetEventIndicators(c, z1, nz), fmi2OK);
        int crossed = 0;
        for (size_t i = 0; i < nz; i++) crossed |= signbit(z[i]) != signbit(z1[i]);
        if (enter || crossed || (ME.has_event && *t >= ME.next_event - 1e-12)) {
            EXPECT(F.EnterEventMode(c), fmi2OK);
            if (me_events(c)) return 1;
            EXPECT(F.GetContinuousStates(c, x, nx), fmi2OK);
            EXPECT(F.GetEventIndicators(c, z1, nz), fmi2OK);
        }
        memcpy(z, z1, nz * sizeof *z);
    }
    free(x), free(y), free(k), free(z), free(z1);
    return 0;
}

static int step_to(fmi2Component c, double *t, double until, double h) {
    return ME.on ? me_to(c, t, until, h) : cs_to(c, t, until, h);
}

static int run(const char *guid, const char *uri, double stop, double h,
               fmi2ValueReference bad, const fmi2ValueReference *vr, size_t n) {
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Type type = ME.on ? fmi2ModelExchange : fmi2CoSimulation;
    fmi2Component c = F.Instantiate("master", type, guid, uri, &cb, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "master: fmi2Instantiate returned NULL\n");
        return 1;
    }
    double *a = calloc(n, sizeof *a), *b = calloc(n, sizeof *b), t = 0.0, t_mid = stop / 2;
    EXPECT(F.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, stop), fmi2OK);
    EXPECT(F.EnterInitializationMode(c), fmi2OK);
    EXPECT(F.ExitInitializationMode(c), fmi2OK);
    if (ME.on && me_events(c)) return 1;
    if (step_to(c, &t, t_mid, h)) return 1;
    int mid_has_event = ME.has_event;
    double mid_event = ME.next_event;

    fmi2FMUstate s = NULL, r = NULL;
    size_t size = 0;
    EXPECT(F.GetFMUstate(c, &s), fmi2OK);
    EXPECT(F.SerializedFMUstateSize(c, s, &size), fmi2OK);
    fmi2Byte *bytes = malloc(size);
    EXPECT(F.SerializeFMUstate(c, s, bytes, size), fmi2OK);
    if (step_to(c, &t, stop, h)) return 1;
    EXPECT(F.GetReal(c, vr, n, a), fmi2OK);

    EXPECT(F.DeSerializeFMUstate(c, bytes, size, &r), fmi2OK);
    EXPECT(F.SetFMUstate(c, r), fmi2OK);
    t = t_mid;
    ME.has_event = mid_has_event;
    ME.next_event = mid_event;
    if (step_to(c, &t, stop, h)) return 1;
    EXPECT(F.GetReal(c, vr, n, b), fmi2OK);
    for (size_t i = 0; i < n; i++) {
        if (memcmp(&a[i], &b[i], sizeof a[i]) != 0) {
            fprintf(stderr, "master: vr %u after restoring the state: %.17g, before %.17g\n",
                    vr[i], b[i], a[i]);
            return 1;
        }
        printf("final %u %.17g\n", vr[i], a[i]);
    }
    printf("state_bytes %zu\n", size);

    EXPECT(F.FreeFMUstate(c, &s), fmi2OK);
    EXPECT(F.FreeFMUstate(c, &r), fmi2OK);

    fmi2Real nan_value = NAN;
    long before = errors_logged;
    /* A tunable can be set in event mode, not in continuous-time mode. */
    if (ME.on) EXPECT(F.EnterEventMode(c), fmi2OK);
    EXPECT(F.SetReal(c, &bad, 1, &nan_value), fmi2Error);
    if (errors_logged == before) {
        fprintf(stderr, "master: a NaN parameter was refused without a logged reason\n");
        return 1;
    }
    printf("refused %s\n", last_message);
    F.FreeInstance(c);
    free(bytes);
    free(a);
    free(b);
    return 0;
}

int main(int argc, char **argv) {
    if (argc > 3 && strcmp(argv[1], "-me") == 0) {
        ME.on = 1;
        ME.nx = (size_t)strtoul(argv[2], NULL, 10);
        ME.nz = (size_t)strtoul(argv[3], NULL, 10);
        argv += 3;
        argc -= 3;
    }
    if (argc < 8) {
        fprintf(stderr, "usage: master [-me <nx> <nz>] <library> <guid> <resource-uri> <stop> <step> <bad-vr> <vr>...\n");
        return 2;
    }
    Lib lib = lib_open(argv[1]);
    if (!lib) {
        fprintf(stderr, "master: cannot load %s: %s\n", argv[1], lib_error());
        return 2;
    }
#define LOAD(name)                                                                            \
    if (!(*(void **)&F.name = lib_sym(lib, "fmi2" #name))) {                                  \
        fprintf(stderr, "master: %s lacks fmi2" #name "\n", argv[1]);                          \
        return 2;                                                                             \
    }
    LOAD(Instantiate) LOAD(FreeInstance) LOAD(SetupExperiment) LOAD(EnterInitializationMode)
    LOAD(ExitInitializationMode) LOAD(GetReal) LOAD(SetReal) LOAD(GetFMUstate)
    LOAD(SetFMUstate) LOAD(FreeFMUstate) LOAD(SerializedFMUstateSize) LOAD(SerializeFMUstate)
    LOAD(DeSerializeFMUstate) LOAD(DoStep)
    if (ME.on) {
        LOAD(EnterEventMode) LOAD(NewDiscreteStates) LOAD(EnterContinuousTimeMode)
        LOAD(CompletedIntegratorStep) LOAD(SetTime) LOAD(SetContinuousStates)
        LOAD(GetDerivatives) LOAD(GetEventIndicators) LOAD(GetContinuousStates)
    }
    size_t n = (size_t)(argc - 7);
    fmi2ValueReference *vr = calloc(n, sizeof *vr);
    for (size_t i = 0; i < n; i++) vr[i] = (fmi2ValueReference)strtoul(argv[7 + i], NULL, 10);
    int rc = run(argv[2], argv[3], atof(argv[4]), atof(argv[5]),
                 (fmi2ValueReference)strtoul(argv[6], NULL, 10), vr, n);
    free(vr);
    lib_close(lib);
    return rc;
}
