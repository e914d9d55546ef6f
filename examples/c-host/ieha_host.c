/*
 * A minimal FMI Co-Simulation host in C, as a third-party biped simulator embeds the IEHA
 * FMU: it loads the binary of an extracted FMU with dlopen, reads the GUID (instantiation
 * token) and the value references from modelDescription.xml by name, and runs one gait cycle
 * of a knee at 1 kHz with the kinematic coupling (load.mode = 1): the host owns the joint
 * motion, gives the rod position and velocity each step, and reads the rod force back. The
 * same source is an FMI 2.0 host and, built with -DFMI_VERSION=3 against the FMI 3.0 headers,
 * an FMI 3.0 host (of target/fmu/ieha-fmi3.fmu).
 *
 *   cc -std=c99 -Wall -Wextra -I <fmi2 headers> ieha_host.c -ldl -lm -o ieha_host
 *   cc -std=c99 -Wall -Wextra -DFMI_VERSION=3 -I <fmi3 headers> ieha_host.c -ldl -lm -o ieha_host3
 *   ./ieha_host <extracted fmu dir> [name=value ...]
 *
 * The name=value pairs are start values of parameters (a preset such as
 * presets/biped_knee.ssv); Real or Integer as the XML declares. Output: a CSV row every
 * 10 ms on stdout (time, knee angle, wanted angle, rod position, spool, storage, rod force,
 * p_A, p_Rp),
 * then a summary line. Exit status 0 only if every FMI call returned OK.
 *
 * The gait (synthetic, documented in docs/examples.md, "C host"): swing of 0.52 s, a knee
 * flexion of 60 degrees in 0.25 s then its extension in 0.27 s, each a smootherstep, then
 * a stance of 0.78 s with the knee held and the actuator in storage mode (storage.active),
 * the spool at -0.95 Emax so that the pump recharges the accumulator to its initial
 * pressure (pump.supply_pressure), then at 0. The rod moves r * (angle - 30 deg), r = 3 cm (lever arm),
 * centred in the stroke. The host integrates the shank (its own multibody model) under the
 * rod force and gravity, and commands the spool with the flow feedforward of the wanted
 * rod speed plus a proportional correction of the angle error: E = Q / (2 N Sp f) with
 * Q = v * ScylA (or ScylB), X = -E for v > 0 (thesis sign: X < 0 feeds chamber A and moves
 * the rod towards +Y).
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The official types and function types (fmi-sys ships the headers of both standards). */
#if FMI_VERSION == 3
#include "fmi3FunctionTypes.h"
typedef fmi3ValueReference ValueReference;
typedef fmi3Status Status;
#define STATUS_OK fmi3OK
#define BINARY "binaries/x86_64-linux/ieha.so"
#define TOKEN "instantiationToken"
#else
#include "fmi2FunctionTypes.h"
typedef fmi2ValueReference ValueReference;
typedef fmi2Status Status;
#define STATUS_OK fmi2OK
#define BINARY "binaries/linux64/ieha.so"
#define TOKEN "guid"
#endif

static const double PI = 3.14159265358979323846;

/* ---------------------------------------------------------------------------------------- */
/* modelDescription.xml, read just enough: the GUID and each variable's value reference and
 * type. A real host would use an XML parser; the FMU's XML is machine-written and regular. */

static char *read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *text = malloc((size_t)n + 1);
    if (text && fread(text, 1, (size_t)n, f) != (size_t)n) {
        free(text);
        text = NULL;
    }
    if (text) text[n] = '\0';
    fclose(f);
    return text;
}

/* Copies the value of attribute `name` of the element starting at `element` into `out`. */
static int attribute(const char *element, const char *name, char *out, size_t size) {
    const char *end = strchr(element, '>');
    char key[64];
    snprintf(key, sizeof key, " %s=\"", name);
    const char *at = strstr(element, key);
    if (!at || (end && at > end)) return 0;
    at += strlen(key);
    const char *close = strchr(at, '"');
    if (!close || (size_t)(close - at) >= size) return 0;
    memcpy(out, at, (size_t)(close - at));
    out[close - at] = '\0';
    return 1;
}

typedef enum { REAL, INTEGER, BOOLEAN, UNKNOWN } Kind;

typedef struct {
    ValueReference vr;
    Kind kind;
} Variable;

/* The element that declares variable `name` (FMI 2.0: its ScalarVariable, whose child is the
 * type; FMI 3.0: the type element itself), or NULL. */
static const char *declaration(const char *xml, const char *name) {
    char key[160];
    snprintf(key, sizeof key, " name=\"%s\"", name);
    for (const char *at = strstr(xml, key); at; at = strstr(at + 1, key)) {
        const char *open = at;
        while (open > xml && *open != '<') open--;
        if (!strncmp(open, "<ScalarVariable ", 16) || !strncmp(open, "<Float64 ", 9) || !strncmp(open, "<Int32 ", 7) ||
            !strncmp(open, "<Boolean ", 9))
            return open;
    }
    return NULL;
}

/* The element that carries the type and the start value. */
static const char *typed(const char *element) {
    if (strncmp(element, "<ScalarVariable ", 16)) return element;
    const char *body = strchr(element, '>');
    while (body && (body[1] == '\n' || body[1] == ' ' || body[1] == '\r')) body++;
    return body ? strchr(body, '<') : NULL;
}

static Variable variable(const char *xml, const char *name) {
    Variable v = {0, UNKNOWN};
    char number[32];
    const char *at = declaration(xml, name);
    if (!at || !attribute(at, "valueReference", number, sizeof number)) return v;
    v.vr = (ValueReference)strtoul(number, NULL, 10);
    const char *type = typed(at);
    if (type && (!strncmp(type, "<Real", 5) || !strncmp(type, "<Float64", 8))) v.kind = REAL;
    else if (type && (!strncmp(type, "<Integer", 8) || !strncmp(type, "<Int32", 6))) v.kind = INTEGER;
    else if (type && !strncmp(type, "<Boolean", 8)) v.kind = BOOLEAN;
    return v;
}

static double real_start(const char *xml, const char *name) {
    char value[64];
    const char *at = declaration(xml, name);
    const char *type = at ? typed(at) : NULL;
    return type && attribute(type, "start", value, sizeof value) ? strtod(value, NULL) : NAN;
}

/* ---------------------------------------------------------------------------------------- */

#if FMI_VERSION == 3
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "[%s status %d] %s\n", category ? category : "?", (int)status, message);
}
#else
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s %s status %d] ", instance ? instance : "?", category ? category : "?", (int)status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}
#endif

static int failures = 0;

static void check(Status status, const char *what) {
    if (status != STATUS_OK) {
        fprintf(stderr, "%s returned status %d\n", what, (int)status);
        failures++;
    }
}

/* 6 s^5 - 15 s^4 + 10 s^3 and its derivative, for s in [0, 1]. */
static double smootherstep(double s, double *rate) {
    if (s <= 0.0 || s >= 1.0) {
        *rate = 0.0;
        return s <= 0.0 ? 0.0 : 1.0;
    }
    *rate = 30.0 * s * s * (s - 1.0) * (s - 1.0);
    return s * s * s * (s * (6.0 * s - 15.0) + 10.0);
}

/* Knee flexion [rad] and its rate over one gait cycle; true in stance. */
static int gait(double t, double *angle, double *rate) {
    const double flexion = 60.0 * PI / 180.0, up = 0.25, down = 0.27;
    double r;
    if (t < up) {
        *angle = flexion * smootherstep(t / up, &r);
        *rate = flexion * r / up;
        return 0;
    }
    if (t < up + down) {
        *angle = flexion * (1.0 - smootherstep((t - up) / down, &r));
        *rate = -flexion * r / down;
        return 0;
    }
    *angle = 0.0;
    *rate = 0.0;
    return 1;
}

/* ---------------------------------------------------------------------------------------- */
/* The calls the host makes, in either standard: the functions from the library, and the
 * few places where the two differ (instantiation, the experiment, value counts, Booleans,
 * the step's out-arguments). */

#define FMI(name) static name##TYPE *name
#define LOAD(name) (name = (name##TYPE *)dlsym(so, #name)) != NULL

#if FMI_VERSION == 3
typedef fmi3Instance Instance;
FMI(fmi3InstantiateCoSimulation);
FMI(fmi3EnterInitializationMode);
FMI(fmi3ExitInitializationMode);
FMI(fmi3SetFloat64);
FMI(fmi3SetInt32);
FMI(fmi3SetBoolean);
FMI(fmi3GetFloat64);
FMI(fmi3DoStep);
FMI(fmi3Terminate);
FMI(fmi3FreeInstance);

static int load(void *so) {
    return LOAD(fmi3InstantiateCoSimulation) && LOAD(fmi3EnterInitializationMode) && LOAD(fmi3ExitInitializationMode) &&
           LOAD(fmi3SetFloat64) && LOAD(fmi3SetInt32) && LOAD(fmi3SetBoolean) && LOAD(fmi3GetFloat64) &&
           LOAD(fmi3DoStep) && LOAD(fmi3Terminate) && LOAD(fmi3FreeInstance);
}
static Instance instantiate(const char *token, const char *resources) {
    return fmi3InstantiateCoSimulation("knee", token, resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL,
                                       logger, NULL);
}
static Status start(Instance c, double stop) { return fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3True, stop); }
static Status exit_initialization(Instance c) { return fmi3ExitInitializationMode(c); }
static Status set_real(Instance c, const ValueReference *vr, size_t n, const double *v) {
    return fmi3SetFloat64(c, vr, n, v, n);
}
static Status set_integer(Instance c, ValueReference vr, int value) {
    fmi3Int32 n = value;
    return fmi3SetInt32(c, &vr, 1, &n, 1);
}
static Status set_boolean(Instance c, ValueReference vr, int value) {
    fmi3Boolean b = value != 0;
    return fmi3SetBoolean(c, &vr, 1, &b, 1);
}
static Status get_real(Instance c, const ValueReference *vr, size_t n, double *v) {
    return fmi3GetFloat64(c, vr, n, v, n);
}
static Status do_step(Instance c, double t, double h) {
    fmi3Boolean event, terminate, early;
    fmi3Float64 reached;
    return fmi3DoStep(c, t, h, fmi3True, &event, &terminate, &early, &reached);
}
static Status terminate(Instance c) { return fmi3Terminate(c); }
static void free_instance(Instance c) { fmi3FreeInstance(c); }
#else
typedef fmi2Component Instance;
FMI(fmi2Instantiate);
FMI(fmi2SetupExperiment);
FMI(fmi2EnterInitializationMode);
FMI(fmi2ExitInitializationMode);
FMI(fmi2SetReal);
FMI(fmi2SetInteger);
FMI(fmi2SetBoolean);
FMI(fmi2GetReal);
FMI(fmi2DoStep);
FMI(fmi2Terminate);
FMI(fmi2FreeInstance);

static int load(void *so) {
    return LOAD(fmi2Instantiate) && LOAD(fmi2SetupExperiment) && LOAD(fmi2EnterInitializationMode) &&
           LOAD(fmi2ExitInitializationMode) && LOAD(fmi2SetReal) && LOAD(fmi2SetInteger) && LOAD(fmi2SetBoolean) &&
           LOAD(fmi2GetReal) && LOAD(fmi2DoStep) && LOAD(fmi2Terminate) && LOAD(fmi2FreeInstance);
}
static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
static Instance instantiate(const char *guid, const char *resources) {
    return fmi2Instantiate("knee", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
}
static Status start(Instance c, double stop) {
    Status s = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, stop);
    return s == fmi2OK ? fmi2EnterInitializationMode(c) : s;
}
static Status exit_initialization(Instance c) { return fmi2ExitInitializationMode(c); }
static Status set_real(Instance c, const ValueReference *vr, size_t n, const double *v) {
    return fmi2SetReal(c, vr, n, v);
}
static Status set_integer(Instance c, ValueReference vr, int value) {
    fmi2Integer n = value;
    return fmi2SetInteger(c, &vr, 1, &n);
}
static Status set_boolean(Instance c, ValueReference vr, int value) {
    fmi2Boolean b = value ? fmi2True : fmi2False;
    return fmi2SetBoolean(c, &vr, 1, &b);
}
static Status get_real(Instance c, const ValueReference *vr, size_t n, double *v) { return fmi2GetReal(c, vr, n, v); }
static Status do_step(Instance c, double t, double h) { return fmi2DoStep(c, t, h, fmi2True); }
static Status terminate(Instance c) { return fmi2Terminate(c); }
static void free_instance(Instance c) { fmi2FreeInstance(c); }
#endif

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s <extracted fmu dir> [name=value ...]\n", argv[0]);
        return 2;
    }
    const char *dir = argv[1];
    char path[4096];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    char *xml = read_file(path);
    if (!xml) {
        fprintf(stderr, "cannot read %s\n", path);
        return 2;
    }
    char guid[128];
    const char *root = strstr(xml, "<fmiModelDescription");
    if (!root || !attribute(root, TOKEN, guid, sizeof guid)) {
        fprintf(stderr, "no %s in %s\n", TOKEN, path);
        return 2;
    }
    snprintf(path, sizeof path, "%s/%s", dir, BINARY);
    void *so = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!so) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
    if (!load(so)) {
        fprintf(stderr, "%s lacks a function the host calls\n", path);
        return 2;
    }

    const char *inputs[] = {"spool.position", "load.position", "load.velocity", "storage.active", "load.mode"};
    const char *outputs[] = {"rod.force", "rod.position", "cylinder.p_a", "accumulator.pressure"};
    Variable in[5], out_vars[4];
    for (int k = 0; k < 5; k++) {
        in[k] = variable(xml, inputs[k]);
        if (in[k].kind == UNKNOWN) {
            fprintf(stderr, "%s is not in the model description\n", inputs[k]);
            return 2;
        }
    }
    ValueReference out_vr[4];
    for (int k = 0; k < 4; k++) {
        out_vars[k] = variable(xml, outputs[k]);
        out_vr[k] = out_vars[k].vr;
        if (out_vars[k].kind != REAL) {
            fprintf(stderr, "%s is not a Real of the model description\n", outputs[k]);
            return 2;
        }
    }

    /* The parameters the spool feedforward needs, with the start values given on the
     * command line applied over the XML's. */
    double pistons = 20.0, piston_area = real_start(xml, "pump.piston_area"), speed = real_start(xml, "pump.speed");
    double area_a = real_start(xml, "cylinder.area_a"), area_b = real_start(xml, "cylinder.area_b");
    double e_max = real_start(xml, "carriage.e_max");
    /* Rp's initial pressure: the storage mode recharges it to that, then stops pumping. */
    double rp_target = real_start(xml, "pump.supply_pressure");

    snprintf(path, sizeof path, "file://%s/resources", dir);
    Instance c = instantiate(guid, path);
    if (!c) {
        fprintf(stderr, "the instantiation failed\n");
        return 1;
    }
    const double h = 1e-3, cycle = 1.3;
    check(start(c, cycle), "the experiment and initialization mode");
    check(set_integer(c, in[4].vr, 1), "set load.mode");
    for (int k = 2; k < argc; k++) {
        char name[160];
        const char *eq = strchr(argv[k], '=');
        if (!eq || (size_t)(eq - argv[k]) >= sizeof name) {
            fprintf(stderr, "not name=value: %s\n", argv[k]);
            return 2;
        }
        memcpy(name, argv[k], (size_t)(eq - argv[k]));
        name[eq - argv[k]] = '\0';
        Variable v = variable(xml, name);
        double value = strtod(eq + 1, NULL);
        if (v.kind == REAL) {
            check(set_real(c, &v.vr, 1, &value), name);
        } else if (v.kind == INTEGER) {
            check(set_integer(c, v.vr, (int)value), name);
        } else {
            fprintf(stderr, "%s: not a Real or Integer parameter\n", name);
            return 2;
        }
        if (!strcmp(name, "pump.pistons")) pistons = value;
        if (!strcmp(name, "pump.piston_area")) piston_area = value;
        if (!strcmp(name, "pump.speed")) speed = value;
        if (!strcmp(name, "cylinder.area_a")) area_a = value;
        if (!strcmp(name, "cylinder.area_b")) area_b = value;
        if (!strcmp(name, "carriage.e_max")) e_max = value;
        if (!strcmp(name, "pump.supply_pressure")) rp_target = value;
    }
    /* The rod's starting position must be in place before initialization. */
    const double lever = 0.03, centre = 30.0 * PI / 180.0;
    double y0 = -lever * centre, zero = 0.0;
    check(set_real(c, &in[1].vr, 1, &y0), "set load.position");
    check(set_real(c, &in[2].vr, 1, &zero), "set load.velocity");
    check(exit_initialization(c), "the end of initialization");

    /* Flow of the pump per metre of eccentricity (2.9): Q = 2 N Sp E f. */
    const double flow_per_e = 2.0 * pistons * piston_area * speed / (2.0 * PI);
    /* The host's own multibody model: the shank and foot about the knee (1.0 kg, centre of
     * mass 0.2 m from the knee, 0.034 kg.m2), hanging from a vertical thigh, driven by the
     * rod force on the lever arm. Semi-implicit Euler at the communication step. */
    const double inertia = 0.034, mass = 1.0, reach = 0.2, g = 9.81, servo_time = 0.02;
    double angle = 0.0, rate = 0.0, rp = rp_target;
    int steps = (int)(cycle / h + 0.5);
    double force_peak = 0.0, error_peak = 0.0, rp_min = INFINITY, rp_max = -INFINITY, rp_swing_end = NAN;
    printf("time,knee_angle_deg,wanted_deg,rod_position,spool_position,storage,rod_force,p_a,p_rp\n");
    for (int k = 0; k < steps; k++) {
        double t = k * h, wanted, wanted_rate;
        int stance = gait(t + h, &wanted, &wanted_rate);
        /* The spool: flow feedforward of the wanted rod speed plus a correction of the angle
         * error over servo_time, E = Q / (2 N Sp f), X = -E for a rod moving towards +Y. */
        double v = lever * (wanted_rate + (wanted - angle) / servo_time);
        double e = v >= 0.0 ? v * area_a / flow_per_e : v * area_b / flow_per_e;
        double x = fmax(-e_max, fmin(e_max, -e));
        /* In stance the knee is held (storage mode blocks the cylinder): the eccentricity
         * then only sets how fast the pump recharges Rp from Ratm, up to its initial
         * pressure. */
        if (stance) x = rp < rp_target ? -0.95 * e_max : 0.0;
        int storage = stance;
        /* The rod where the host's joint is, moving at its rate (kinematic coupling). */
        double in_values[3] = {x, lever * (angle - centre), lever * rate};
        check(set_real(c, (ValueReference[]){in[0].vr, in[1].vr, in[2].vr}, 3, in_values), "set the inputs");
        check(set_boolean(c, in[3].vr, storage), "set storage.active");
        check(do_step(c, t, h), "the step");
        double o[4];
        check(get_real(c, out_vr, 4, o), "get the outputs");
        if (failures) break;
        rp = o[3];
        /* The joint under the rod's torque and gravity. */
        double torque = lever * o[0] - mass * g * reach * sin(angle);
        rate += h * torque / inertia;
        angle += h * rate;
        force_peak = fmax(force_peak, fabs(o[0]));
        if (!stance) error_peak = fmax(error_peak, fabs(angle - wanted));
        rp_min = fmin(rp_min, o[3]);
        rp_max = fmax(rp_max, o[3]);
        if (!stance) rp_swing_end = o[3];
        if ((k + 1) % 10 == 0) {
            printf("%.3f,%.2f,%.2f,%.6f,%.6e,%d,%.3f,%.1f,%.1f\n", t + h, angle * 180.0 / PI, wanted * 180.0 / PI, o[1], x,
                   storage, o[0], o[2], o[3]);
        }
    }
    double rp_end;
    check(get_real(c, &out_vr[3], 1, &rp_end), "get accumulator.pressure");
    check(terminate(c), "the termination");
    free_instance(c);
    dlclose(so);
    free(xml);
    printf("# steps %d, failed calls %d, peak |rod.force| %.1f N, peak tracking error %.2f deg, Rp %.2f bar after the "
           "swing, %.2f bar at the end, min %.2f max %.2f bar\n",
           steps, failures, force_peak, error_peak * 180.0 / PI, rp_swing_end / 1e5, rp_end / 1e5, rp_min / 1e5,
           rp_max / 1e5);
    return failures ? 1 : 0;
}
