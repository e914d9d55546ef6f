/*
 * A minimal FMI 2.0 Co-Simulation host in C, as a third-party biped simulator embeds the
 * IEHA FMU: it loads binaries/linux64/ieha.so from an extracted FMU with dlopen, reads the
 * GUID and the value references from modelDescription.xml by name, and runs one gait cycle
 * of a knee at 1 kHz with the kinematic coupling (load.mode = 1): the host owns the joint
 * motion, gives the rod position and velocity each step, and reads the rod force back.
 *
 *   cc -std=c99 -Wall -Wextra -I <fmi2 headers> ieha_host.c -ldl -o ieha_host
 *   ./ieha_host <extracted fmu dir> [name=value ...]
 *
 * The name=value pairs are start values of parameters (a preset such as
 * presets/biped_knee.ssv); Real or Integer as the XML declares. Output: a CSV row every
 * 10 ms on stdout (time, knee angle, wanted angle, rod position, spool, storage, rod force,
 * p_A, p_Rp),
 * then a summary line. Exit status 0 only if every FMI call returned fmi2OK.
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

/* The official FMI 2.0 types and function types (fmi-sys ships the headers). */
#include "fmi2FunctionTypes.h"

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
    fmi2ValueReference vr;
    Kind kind;
} Variable;

static Variable variable(const char *xml, const char *name) {
    Variable v = {0, UNKNOWN};
    char key[160], number[32];
    snprintf(key, sizeof key, "<ScalarVariable name=\"%s\"", name);
    const char *at = strstr(xml, key);
    if (!at || !attribute(at, "valueReference", number, sizeof number)) return v;
    v.vr = (fmi2ValueReference)strtoul(number, NULL, 10);
    const char *body = strchr(at, '>');
    while (body && (body[1] == '\n' || body[1] == ' ' || body[1] == '\r')) body++;
    const char *type = body ? strchr(body, '<') : NULL;
    if (type && !strncmp(type, "<Real", 5)) v.kind = REAL;
    else if (type && !strncmp(type, "<Integer", 8)) v.kind = INTEGER;
    else if (type && !strncmp(type, "<Boolean", 8)) v.kind = BOOLEAN;
    return v;
}

static double real_start(const char *xml, const char *name) {
    char key[160], value[64];
    snprintf(key, sizeof key, "<ScalarVariable name=\"%s\"", name);
    const char *at = strstr(xml, key);
    const char *type = at ? strstr(at, "<Real") : NULL;
    return type && attribute(type, "start", value, sizeof value) ? strtod(value, NULL) : NAN;
}

/* ---------------------------------------------------------------------------------------- */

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

static int failures = 0;

static void check(fmi2Status status, const char *what) {
    if (status != fmi2OK) {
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

#define FMI(name) name##TYPE *name = (name##TYPE *)dlsym(so, #name)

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
    if (!root || !attribute(root, "guid", guid, sizeof guid)) {
        fprintf(stderr, "no guid in %s\n", path);
        return 2;
    }
    snprintf(path, sizeof path, "%s/binaries/linux64/ieha.so", dir);
    void *so = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!so) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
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
    if (!fmi2Instantiate || !fmi2SetupExperiment || !fmi2EnterInitializationMode || !fmi2ExitInitializationMode ||
        !fmi2SetReal || !fmi2SetInteger || !fmi2SetBoolean || !fmi2GetReal || !fmi2DoStep || !fmi2Terminate ||
        !fmi2FreeInstance) {
        fprintf(stderr, "%s lacks an FMI 2.0 function\n", path);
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
    fmi2ValueReference out_vr[4];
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

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    snprintf(path, sizeof path, "file://%s/resources", dir);
    fmi2Component c = fmi2Instantiate("knee", fmi2CoSimulation, guid, path, &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 1;
    }
    const double h = 1e-3, cycle = 1.3;
    check(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, cycle), "fmi2SetupExperiment");
    check(fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode");
    fmi2Integer kinematic = 1;
    check(fmi2SetInteger(c, &in[4].vr, 1, &kinematic), "fmi2SetInteger(load.mode)");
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
            check(fmi2SetReal(c, &v.vr, 1, &value), name);
        } else if (v.kind == INTEGER) {
            fmi2Integer n = (fmi2Integer)value;
            check(fmi2SetInteger(c, &v.vr, 1, &n), name);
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
    check(fmi2SetReal(c, &in[1].vr, 1, &y0), "fmi2SetReal(load.position)");
    check(fmi2SetReal(c, &in[2].vr, 1, &zero), "fmi2SetReal(load.velocity)");
    check(fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode");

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
        fmi2Boolean storage = stance ? fmi2True : fmi2False;
        /* The rod where the host's joint is, moving at its rate (kinematic coupling). */
        double in_values[3] = {x, lever * (angle - centre), lever * rate};
        check(fmi2SetReal(c, (fmi2ValueReference[]){in[0].vr, in[1].vr, in[2].vr}, 3, in_values), "fmi2SetReal");
        check(fmi2SetBoolean(c, &in[3].vr, 1, &storage), "fmi2SetBoolean(storage.active)");
        check(fmi2DoStep(c, t, h, fmi2True), "fmi2DoStep");
        double o[4];
        check(fmi2GetReal(c, out_vr, 4, o), "fmi2GetReal");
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
                   (int)storage, o[0], o[2], o[3]);
        }
    }
    double rp_end;
    check(fmi2GetReal(c, &out_vr[3], 1, &rp_end), "fmi2GetReal");
    check(fmi2Terminate(c), "fmi2Terminate");
    fmi2FreeInstance(c);
    dlclose(so);
    free(xml);
    printf("# steps %d, failed calls %d, peak |rod.force| %.1f N, peak tracking error %.2f deg, Rp %.2f bar after the "
           "swing, %.2f bar at the end, min %.2f max %.2f bar\n",
           steps, failures, force_peak, error_peak * 180.0 / PI, rp_swing_end / 1e5, rp_end / 1e5, rp_min / 1e5,
           rp_max / 1e5);
    return failures ? 1 : 0;
}
