/* The golden vectors through the C ABI: a C program as firmware would use it.
 *
 *   golden <dir with inputs.txt q24.txt f32.txt>...
 *
 * Builds the f32 and the Q7.24 controller from the parameter lines of
 * inputs.txt (SI units, the names Python uses), steps both over every input
 * row and compares every output column (current i d tau_dis_hat tau_ext_hat)
 * bit for bit with q24.txt and f32.txt. Prints one line per precision and
 * exits 1 on the first mismatch or a refused config. Controllers and states
 * are static: nothing is allocated.
 *
 * Built by .ci/run against the host staticlib with gcc, and for the
 * Cortex-M4F with arm-none-eabi-gcc, run under QEMU with file access over
 * semihosting (examples/run-qemu.sh, with examples/qemu/vectors.c). Plain
 * C11 and newlib: no %zu (Debian's newlib lacks the C99 formats).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stribeck.h"

#define MAX_ROWS 4000

static StribeckConfigF32 config_f32;
static StribeckConfigQ24 config_q24;
static StribeckStateF32 state_f32;
static StribeckStateQ24 state_q24;
static double rows[MAX_ROWS][2];

static FILE *open_in(const char *dir, const char *name) {
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "r");
    if (!f) {
        printf("cannot open %s\n", path);
        exit(1);
    }
    return f;
}

/* One `key = value` parameter line into the C parameters. */
static int set_param(StribeckParams *p, const char *key, const char *text) {
    double v = strtod(text, NULL);
    struct { const char *key; double *field; } reals[] = {
        {"ts", &p->ts},
        {"velocity_pid.kp", &p->velocity_pid.kp},
        {"velocity_pid.ki", &p->velocity_pid.ki},
        {"velocity_pid.kd", &p->velocity_pid.kd},
        {"velocity_pid.derivative_filter", &p->velocity_pid.derivative_filter},
        {"velocity_pid.integral_limit", &p->velocity_pid.integral_limit},
        {"position_pid.kp", &p->position_pid.kp},
        {"position_pid.ki", &p->position_pid.ki},
        {"position_pid.kd", &p->position_pid.kd},
        {"position_pid.derivative_filter", &p->position_pid.derivative_filter},
        {"position_pid.integral_limit", &p->position_pid.integral_limit},
        {"observer.nominal_inertia", &p->nominal_inertia},
        {"observer.nominal_torque_constant", &p->nominal_torque_constant},
        {"observer.cutoff", &p->cutoff},
        {"observer.reaction_cutoff", &p->reaction_cutoff},
        {"friction_model.coulomb", &p->friction.coulomb},
        {"friction_model.static", &p->friction.breakaway},
        {"friction_model.viscous", &p->friction.viscous},
        {"friction_model.coulomb_negative", &p->friction.coulomb_negative},
        {"friction_model.static_negative", &p->friction.breakaway_negative},
        {"friction_model.viscous_negative", &p->friction.viscous_negative},
        {"friction_model.stribeck_velocity", &p->friction.stribeck_velocity},
        {"friction_model.stribeck_exponent", &p->friction.stribeck_exponent},
        {"friction_model.zero_speed_band", &p->zero_speed_band},
        {"current_limit", &p->current_limit},
        {"speed_limit", &p->speed_limit},
        {"ranges.speed", &p->speed_range},
        {"ranges.position", &p->position_range},
        {"demand_band", &p->demand_band},
        {"friction_model.bristle_stiffness", &p->bristle_stiffness},
        {"friction_model.bristle_damping", &p->bristle_damping},
        {"adaptation.memory", &p->adaptation_memory},
        {"adaptation.band", &p->adaptation_band},
        {"adaptation.speed", &p->adaptation_speed},
    };
    for (size_t k = 0; k < sizeof reals / sizeof reals[0]; k++) {
        if (strcmp(key, reals[k].key) == 0) {
            *reals[k].field = strcmp(text, "inf") == 0 ? INFINITY : v;
            return 1;
        }
    }
    if (strcmp(key, "controller") == 0) {
        p->mode = strcmp(text, "velocity") == 0 ? STRIBECK_MODE_VELOCITY
                : strcmp(text, "position") == 0 ? STRIBECK_MODE_POSITION : STRIBECK_MODE_TORQUE;
    } else if (strcmp(key, "compensation") == 0) {
        p->compensation = strcmp(text, "lugre") == 0      ? STRIBECK_COMPENSATION_LUGRE
                        : strcmp(text, "dob_rtob") == 0 ? STRIBECK_COMPENSATION_DOB_RTOB
                        : strcmp(text, "dob") == 0      ? STRIBECK_COMPENSATION_DOB
                        : strcmp(text, "model") == 0    ? STRIBECK_COMPENSATION_MODEL
                                                        : STRIBECK_COMPENSATION_NONE;
    } else if (strcmp(key, "observer.method") == 0) {
        p->method = strcmp(text, "bilinear") == 0        ? STRIBECK_METHOD_BILINEAR
                  : strcmp(text, "backward_diff") == 0 ? STRIBECK_METHOD_BACKWARD_DIFF
                                                       : STRIBECK_METHOD_ZOH;
    } else if (strcmp(key, "low_speed") == 0) {
        p->low_speed = strcmp(text, "demand") == 0      ? STRIBECK_LOW_SPEED_DEMAND
                     : strcmp(text, "reference") == 0 ? STRIBECK_LOW_SPEED_REFERENCE
                                                      : STRIBECK_LOW_SPEED_RAMP;
    } else if (strcmp(key, "friction_model.model") == 0) {
        return strcmp(text, "lugre") == 0; /* the bristle lines say the rest */
    } else if (strcmp(key, "friction_from_reference") == 0) {
        p->friction_from_reference = strcmp(text, "true") == 0;
    } else {
        return 0;
    }
    return 1;
}

/* Parameters and input rows of inputs.txt; returns the number of rows. */
static size_t read_inputs(const char *dir, StribeckParams *p) {
    FILE *f = open_in(dir, "inputs.txt");
    char line[256], key[128], value[128];
    size_t n = 0;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || strncmp(line, "omega omega_ref", 15) == 0) {
            continue;
        }
        if (sscanf(line, "%127s = %127s", key, value) == 2) {
            if (!set_param(p, key, value)) {
                printf("unknown parameter %s\n", key);
                exit(1);
            }
        } else if (n < MAX_ROWS && sscanf(line, "%lf %lf", &rows[n][0], &rows[n][1]) == 2) {
            n++;
        }
    }
    fclose(f);
    return n;
}

/* The next data row of an output file: five values, decimal or hex. */
static int next_row(FILE *f, int hex, unsigned long out[5]) {
    char line[256];
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || strncmp(line, "current", 7) == 0) {
            continue;
        }
        if (hex) {
            return sscanf(line, "%lx %lx %lx %lx %lx", &out[0], &out[1], &out[2], &out[3], &out[4]) == 5;
        }
        long v[5];
        if (sscanf(line, "%ld %ld %ld %ld %ld", &v[0], &v[1], &v[2], &v[3], &v[4]) != 5) {
            return 0;
        }
        for (int c = 0; c < 5; c++) {
            out[c] = (unsigned long)(uint32_t)(int32_t)v[c];
        }
        return 1;
    }
    return 0;
}

static void refuse(const char *what, const StribeckError *e) {
    printf("%s config refused (code %d): %s = %g must be %s\n", what, (int)e->code, e->parameter, e->value,
           e->allowed);
    exit(1);
}

static unsigned long f32_bits(float x) {
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

/* A speed in rad/s as Q7.24 bits of its unit, rounded as the core rounds. */
static int32_t q24_speed(double omega, const StribeckScaling *s) {
    double x = round(omega * (1.0 / s->omega) * 16777216.0);
    return x >= 2147483647.0 ? INT32_MAX : x <= -2147483648.0 ? INT32_MIN : (int32_t)x;
}

static const char *COLUMNS[5] = {"current", "i", "d", "tau_dis_hat", "tau_ext_hat"};

static int mismatch(const char *what, size_t k, int c, unsigned long got, unsigned long want) {
    printf("%s: step %lu, %s: got %08lx, golden %08lx\n", what, (unsigned long)k, COLUMNS[c], got, want);
    return 1;
}

/* One folder of golden vectors; 0 when every bit matches. */
static int replay(const char *dir) {
    StribeckParams params;
    memset(&params, 0, sizeof params);
    size_t n = read_inputs(dir, &params);
    StribeckError error;
    if (stribeck_config_f32_init(&config_f32, &params, &error) != STRIBECK_OK) {
        refuse("f32", &error);
    }
    if (stribeck_config_q24_init(&config_q24, &params, &error) != STRIBECK_OK) {
        refuse("Q7.24", &error);
    }
    StribeckScaling units;
    stribeck_config_q24_scaling(&config_q24, &units);
    stribeck_state_f32_reset(&state_f32);
    stribeck_state_q24_reset(&state_q24);

    FILE *ff = open_in(dir, "f32.txt");
    FILE *fq = open_in(dir, "q24.txt");
    int bad = 0;
    for (size_t k = 0; k < n && !bad; k++) {
        unsigned long want[5];
        StribeckInputF32 in = {(float)rows[k][0], 0.0f, (float)rows[k][1], 0.0f};
        StribeckOutputF32 out;
        stribeck_step_f32(&config_f32, &state_f32, &in, &out);
        if (!next_row(ff, 1, want)) {
            printf("f32.txt ends at step %lu\n", (unsigned long)k);
            return 1;
        }
        unsigned long got[5] = {f32_bits(out.current), f32_bits(out.i), f32_bits(out.d),
                                f32_bits(out.tau_dis_hat), f32_bits(out.tau_ext_hat)};
        for (int c = 0; c < 5 && !bad; c++) {
            bad = got[c] != want[c] && mismatch("f32", k, c, got[c], want[c]);
        }

        StribeckInputQ24 qin = {q24_speed(rows[k][0], &units), 0, q24_speed(rows[k][1], &units), 0};
        StribeckOutputQ24 qout;
        stribeck_step_q24(&config_q24, &state_q24, &qin, &qout);
        if (!next_row(fq, 0, want)) {
            printf("q24.txt ends at step %lu\n", (unsigned long)k);
            return 1;
        }
        int32_t q[5] = {qout.current, qout.i, qout.d, qout.tau_dis_hat, qout.tau_ext_hat};
        for (int c = 0; c < 5 && !bad; c++) {
            unsigned long g = (unsigned long)(uint32_t)q[c];
            bad = g != want[c] && mismatch("Q7.24", k, c, g, want[c]);
        }
    }
    fclose(ff);
    fclose(fq);
    if (bad || n != 3000) {
        printf("golden vectors through the C ABI: FAILED (%lu rows)\n", (unsigned long)n);
        return 1;
    }
    printf("golden vectors through the C ABI (%s): f32 and Q7.24 bit-exact over %lu steps\n", dir,
           (unsigned long)n);
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        printf("usage: golden <golden folder>...\n");
        return 2;
    }
    for (int k = 1; k < argc; k++) {
        if (replay(argv[k]) != 0) {
            return 1;
        }
    }
    return 0;
}
