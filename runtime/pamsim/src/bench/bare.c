/* The benchmark's bare master: the FMI 2.0 calls of a pamsim run (fmi_cosim's PlainRun) made
 * through the libraries' function pointers, with the values in one array and nothing else
 * (no recording, no metrics, no checks but the statuses). What a loop through it costs beyond
 * the direct loop is what the FMUs cost when the master costs next to nothing.
 *
 * Usage: bare PLAN RUNS. PLAN holds one item per line (strings are the rest of the line):
 *   start T | stop T | step H | steps N | record_every R | slots S
 *   instance NAME, then library PATH, token GUID, resources URI, real VR VALUE (start values)
 *   get I AT E N VR...      fmi2GetReal of instance I into the array from AT: of the first E
 *                           of the N values at every point, of all N at a recorded point
 *                           (n a multiple of R, or the last); no call for none
 *   copy FROM TO            a copy within the array, made before the next set
 *   set I AT N VR...        fmi2SetReal of N values of instance I from the array from AT
 * Each run instantiates every instance, initializes, steps the loop (timed) and frees them;
 * it prints "run NANOSECONDS", and the last run also "slots V..." (%.17g: every bit).
 * Any failure prints one line on stderr and exits 1. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *Component;
typedef int Status; /* fmi2Status: fmi2OK 0, fmi2Warning 1 */
typedef void (*Logger)(void *, const char *, Status, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void (*step_finished)(void *, Status);
    void *environment;
} Callbacks;

typedef Component (*Instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
typedef void (*FreeInstance)(Component);
typedef Status (*Setup)(Component, int, double, double, int, double);
typedef Status (*Plain)(Component);
typedef Status (*GetReal)(Component, const unsigned *, size_t, double *);
typedef Status (*SetReal)(Component, const unsigned *, size_t, const double *);
typedef Status (*DoStep)(Component, double, double, int);

enum { MAX_INSTANCES = 16, MAX_LINE = 8192 };

typedef struct {
    char name[256], library[4096], token[256], resources[4096];
    unsigned *start_vrs;
    double *start_values;
    size_t starts;
    Instantiate instantiate;
    FreeInstance free_instance;
    Setup setup;
    Plain enter, exit, terminate;
    GetReal get;
    SetReal set;
    DoStep step;
    Component c;
} Instance;

typedef struct {
    int set; /* 0 get, 1 set */
    int instance;
    size_t at, every, n;
    unsigned *vrs;
    size_t copies;
    size_t *from, *to;
} Call;

static void fail(const char *what, const char *detail) {
    fprintf(stderr, "bare master: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(1);
}

static void logger(void *environment, const char *name, Status status, const char *category, const char *message, ...) {
    (void)environment;
    (void)category;
    if (status <= 1) return;
    char text[1024];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    for (char *p = text; *p; p++)
        if (*p == '\n' || *p == '\r') *p = ' ';
    fprintf(stderr, "bare master: %s logged status %d: %s\n", name, status, text);
}

static const Callbacks callbacks = {logger, calloc, free, NULL, NULL};

static void *grow(void *p, size_t n, size_t size) {
    void *q = realloc(p, n * size);
    if (!q && n) fail("out of memory", NULL);
    return q;
}

static void check(Status status, const Instance *i, const char *call) {
    if (status != 0 && status != 1) {
        char detail[512];
        snprintf(detail, sizeof detail, "%s of %s returned status %d", call, i->name, status);
        fail("a call failed", detail);
    }
}

static void *symbol(void *library, const char *name, const char *path) {
    void *f = dlsym(library, name);
    if (!f) fail(name, path);
    return f;
}

static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 3) fail("usage: bare PLAN RUNS", NULL);
    FILE *plan = fopen(argv[1], "r");
    if (!plan) fail("cannot open the plan", argv[1]);
    long runs = strtol(argv[2], NULL, 10);
    if (runs < 1) fail("RUNS must be at least 1", argv[2]);

    Instance instances[MAX_INSTANCES];
    memset(instances, 0, sizeof instances);
    int n_instances = 0;
    Call *calls = NULL;
    size_t n_calls = 0, slots = 0, pending = 0;
    size_t *pending_from = NULL, *pending_to = NULL;
    double start = 0, stop = 0, h = 0;
    unsigned long long steps = 0, record_every = 1;
    char line[MAX_LINE];
    while (fgets(line, sizeof line, plan)) {
        line[strcspn(line, "\n")] = 0;
        char *rest = strchr(line, ' ');
        if (!rest) continue;
        *rest++ = 0;
        Instance *last = n_instances ? &instances[n_instances - 1] : NULL;
        if (!strcmp(line, "start")) start = strtod(rest, NULL);
        else if (!strcmp(line, "stop")) stop = strtod(rest, NULL);
        else if (!strcmp(line, "step")) h = strtod(rest, NULL);
        else if (!strcmp(line, "steps")) steps = strtoull(rest, NULL, 10);
        else if (!strcmp(line, "record_every")) record_every = strtoull(rest, NULL, 10);
        else if (!strcmp(line, "slots")) slots = strtoul(rest, NULL, 10);
        else if (!strcmp(line, "instance")) {
            if (n_instances == MAX_INSTANCES) fail("too many instances", NULL);
            snprintf(instances[n_instances++].name, sizeof last->name, "%s", rest);
        } else if (last && !strcmp(line, "library")) snprintf(last->library, sizeof last->library, "%s", rest);
        else if (last && !strcmp(line, "token")) snprintf(last->token, sizeof last->token, "%s", rest);
        else if (last && !strcmp(line, "resources")) snprintf(last->resources, sizeof last->resources, "%s", rest);
        else if (last && !strcmp(line, "real")) {
            char *end;
            last->start_vrs = grow(last->start_vrs, last->starts + 1, sizeof(unsigned));
            last->start_values = grow(last->start_values, last->starts + 1, sizeof(double));
            last->start_vrs[last->starts] = (unsigned)strtoul(rest, &end, 10);
            last->start_values[last->starts++] = strtod(end, NULL);
        } else if (!strcmp(line, "copy")) {
            char *end;
            pending_from = grow(pending_from, pending + 1, sizeof(size_t));
            pending_to = grow(pending_to, pending + 1, sizeof(size_t));
            pending_from[pending] = strtoul(rest, &end, 10);
            pending_to[pending++] = strtoul(end, NULL, 10);
        } else if (!strcmp(line, "get") || !strcmp(line, "set")) {
            char *end;
            calls = grow(calls, n_calls + 1, sizeof(Call));
            Call *c = &calls[n_calls++];
            memset(c, 0, sizeof *c);
            c->set = line[0] == 's';
            c->instance = (int)strtol(rest, &end, 10);
            c->at = strtoul(end, &end, 10);
            if (!c->set) c->every = strtoul(end, &end, 10);
            c->n = strtoul(end, &end, 10);
            if (c->set) c->every = c->n;
            c->vrs = grow(NULL, c->n ? c->n : 1, sizeof(unsigned));
            for (size_t k = 0; k < c->n; k++) c->vrs[k] = (unsigned)strtoul(end, &end, 10);
            if (c->instance < 0 || c->instance >= n_instances || c->at + c->n > slots || c->every > c->n)
                fail("a call outside the plan", rest);
            if (c->set) {
                c->copies = pending;
                c->from = pending_from;
                c->to = pending_to;
                pending = 0;
                pending_from = pending_to = NULL;
            }
        } else fail("an unknown line in the plan", line);
    }
    fclose(plan);
    for (size_t k = 0; k < n_calls; k++)
        for (size_t j = 0; j < calls[k].copies; j++)
            if (calls[k].from[j] >= slots || calls[k].to[j] >= slots) fail("a copy outside the plan", NULL);
    if (!n_instances || !steps || !record_every || !(h > 0)) fail("an incomplete plan", argv[1]);

    for (int i = 0; i < n_instances; i++) {
        Instance *in = &instances[i];
        void *library = dlopen(in->library, RTLD_NOW | RTLD_LOCAL);
        if (!library) fail("cannot load", dlerror());
        in->instantiate = (Instantiate)symbol(library, "fmi2Instantiate", in->library);
        in->free_instance = (FreeInstance)symbol(library, "fmi2FreeInstance", in->library);
        in->setup = (Setup)symbol(library, "fmi2SetupExperiment", in->library);
        in->enter = (Plain)symbol(library, "fmi2EnterInitializationMode", in->library);
        in->exit = (Plain)symbol(library, "fmi2ExitInitializationMode", in->library);
        in->terminate = (Plain)symbol(library, "fmi2Terminate", in->library);
        in->get = (GetReal)symbol(library, "fmi2GetReal", in->library);
        in->set = (SetReal)symbol(library, "fmi2SetReal", in->library);
        in->step = (DoStep)symbol(library, "fmi2DoStep", in->library);
    }

    double *values = grow(NULL, slots ? slots : 1, sizeof(double));
    for (long run = 0; run < runs; run++) {
        memset(values, 0, (slots ? slots : 1) * sizeof(double));
        for (int i = 0; i < n_instances; i++) {
            Instance *in = &instances[i];
            in->c = in->instantiate(in->name, 1 /* fmi2CoSimulation */, in->token, in->resources, &callbacks, 0, 0);
            if (!in->c) fail("fmi2Instantiate returned NULL", in->name);
            for (size_t k = 0; k < in->starts; k++) check(in->set(in->c, &in->start_vrs[k], 1, &in->start_values[k]), in, "fmi2SetReal");
            check(in->setup(in->c, 0, 0.0, start, 1, stop), in, "fmi2SetupExperiment");
            check(in->enter(in->c), in, "fmi2EnterInitializationMode");
        }
        for (int i = 0; i < n_instances; i++) check(instances[i].exit(instances[i].c), &instances[i], "fmi2ExitInitializationMode");
        double began = now_ns();
        for (unsigned long long n = 0;; n++) {
            double t = start + (double)n * h;
            int recorded = n % record_every == 0 || n == steps;
            for (size_t k = 0; k < n_calls; k++) {
                const Call *c = &calls[k];
                Instance *in = &instances[c->instance];
                if (c->set) {
                    for (size_t j = 0; j < c->copies; j++) values[c->to[j]] = values[c->from[j]];
                    check(in->set(in->c, c->vrs, c->n, values + c->at), in, "fmi2SetReal");
                } else {
                    size_t count = recorded ? c->n : c->every;
                    if (count) check(in->get(in->c, c->vrs, count, values + c->at), in, "fmi2GetReal");
                }
            }
            if (n == steps) break;
            for (int i = 0; i < n_instances; i++) check(instances[i].step(instances[i].c, t, h, 1), &instances[i], "fmi2DoStep");
        }
        double elapsed = now_ns() - began;
        for (int i = 0; i < n_instances; i++) {
            check(instances[i].terminate(instances[i].c), &instances[i], "fmi2Terminate");
            instances[i].free_instance(instances[i].c);
        }
        printf("run %.0f\n", elapsed);
    }
    printf("slots");
    for (size_t k = 0; k < slots; k++) printf(" %.17g", values[k]);
    printf("\n");
    return 0;
}
