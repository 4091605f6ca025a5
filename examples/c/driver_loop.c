/* A driver main loop, shaped like the AR.Drone navboard/motorboard driver's: read one navboard
 * sample, run the control step, command the four motors; once per sample (200 Hz).
 *
 * Here the navboard is a CSV log (navlog.csv, made by quad-ffi/examples/make_navlog.rs) and the
 * motor board is stdout: one line per sample with the status, the mode, the four PWM commands
 * and the four fractions, then a summary. Floats are printed with %.9g, which round-trips a float, so a
 * test can compare them bit for bit with the Rust FlightController.
 *
 * Usage: driver_loop [navlog.csv]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "quad.h"

/* One line of the log: the navboard sample, the set points the driver sends, and an optional
 * camera fix. */
typedef struct navlog_row {
    quad_sample sample;
    quad_setpoint setpoint;
    int has_fix;
    quad_position_fix fix;
} navlog_row;

enum { NAVLOG_FIELDS = 20 };

/* Reads the next data row; returns 1 on success, 0 at the end, -1 on a malformed line. */
static int navboard_read(FILE *log, navlog_row *row, long *line_no) {
    char line[512];
    double v[NAVLOG_FIELDS];
    while (fgets(line, (int)sizeof line, log) != NULL) {
        char *p = line;
        int n = 0;
        ++*line_no;
        if (line[0] == '#' || line[0] == 't' || line[0] == '\n') {
            continue; /* comment or header (starts with "t_s") */
        }
        while (n < NAVLOG_FIELDS) {
            char *end = NULL;
            /* Floats with strtof (correctly rounded to float, as the log was written from
             * floats); the timestamp and dt with strtod (the driver keeps them in doubles). */
            v[n] = (n <= 1) ? strtod(p, &end) : (double)strtof(p, &end);
            if (end == p) {
                return -1;
            }
            ++n;
            p = end;
            if (*p == ',') {
                ++p;
            }
        }
        /* v[0] is the timestamp (s), kept in a double by the driver; the step needs only dt. */
        row->sample.dt_s = v[1];
        row->sample.ax_g = (float)v[2];
        row->sample.ay_g = (float)v[3];
        row->sample.az_g = (float)v[4];
        row->sample.gx_rad_s = (float)v[5];
        row->sample.gy_rad_s = (float)v[6];
        row->sample.gz_rad_s = (float)v[7];
        row->sample.h_cm = (float)v[8];
        row->sample.h_meas = (int32_t)v[9];
        row->setpoint.pitch_rad = (float)v[10];
        row->setpoint.roll_rad = (float)v[11];
        row->setpoint.yaw_rad = (float)v[12];
        row->setpoint.height_cm = (float)v[13];
        row->setpoint.position_hold = (int32_t)v[14];
        row->setpoint.x_target_m = (float)v[15];
        row->setpoint.y_target_m = (float)v[16];
        row->has_fix = v[17] != 0.0;
        row->fix.x_m = (float)v[18];
        row->fix.y_m = (float)v[19];
        return 1;
    }
    return 0;
}

/* The motor board: here, one line on stdout. */
static void motorboard_send(long i, quad_status status, const quad_output *out) {
    printf("%ld %d %d %u %u %u %u %.9g %.9g %.9g %.9g\n", i, (int)status, (int)out->mode,
           (unsigned)out->pwm[0],
           (unsigned)out->pwm[1], (unsigned)out->pwm[2], (unsigned)out->pwm[3],
           (double)out->motor[0], (double)out->motor[1], (double)out->motor[2],
           (double)out->motor[3]);
}

int main(int argc, char **argv) {
    const char *path = argc > 1 ? argv[1] : "navlog.csv";
    FILE *log = fopen(path, "r");
    quad_config config;
    quad_controller *controller = NULL;
    navlog_row row;
    quad_output out;
    quad_reference flown = {0.0f, 0.0f, 0.0f, 0.0f};
    long line_no = 0, samples = 0, rejected = 0, warned = 0;
    unsigned pwm_min = QUAD_PWM_MAX, pwm_max = 0;
    double pwm_sum = 0.0;
    int r, m;

    if (log == NULL) {
        fprintf(stderr, "driver_loop: cannot open %s\n", path);
        return 1;
    }
    if (strcmp(quad_version(), QUAD_VERSION_STRING) != 0) {
        fprintf(stderr, "driver_loop: header %s but library %s\n", QUAD_VERSION_STRING,
                quad_version());
        fclose(log);
        return 1;
    }
    if (quad_config_default(&config) != QUAD_STATUS_OK ||
        quad_controller_new(&config, &controller) != QUAD_STATUS_OK) {
        fprintf(stderr, "driver_loop: cannot create the controller\n");
        fclose(log);
        return 1;
    }

    printf("# i status mode pwm_fl pwm_fr pwm_rr pwm_rl m_fl m_fr m_rr m_rl\n");
    while ((r = navboard_read(log, &row, &line_no)) == 1) {
        quad_status status = quad_controller_step(controller, &row.sample, &row.setpoint,
                                                  row.has_fix ? &row.fix : NULL, &out);
        if (status >= QUAD_STATUS_NULL_POINTER) {
            ++rejected; /* out holds the command to send anyway (in flight the last one levelled) */
        } else if (status != QUAD_STATUS_OK) {
            ++warned; /* set point clamped, or camera fix dropped */
        }
        motorboard_send(samples, status, &out);
        if (out.mode == QUAD_MODE_FLYING) {
            flown = out.reference; /* the set points the loops flew: log next to the estimate */
        }
        for (m = 0; m < 4; ++m) {
            pwm_min = out.pwm[m] < pwm_min ? out.pwm[m] : pwm_min;
            pwm_max = out.pwm[m] > pwm_max ? out.pwm[m] : pwm_max;
            pwm_sum += out.pwm[m];
        }
        ++samples;
    }
    fclose(log);
    if (r < 0) {
        fprintf(stderr, "driver_loop: %s:%ld: malformed line\n", path, line_no);
        quad_controller_free(controller);
        return 1;
    }

    printf("# summary: samples %ld rejected %ld clamped-or-fix-dropped %ld pwm min %u max %u "
           "mean %.3f\n",
           samples, rejected, warned, pwm_min, pwm_max,
           samples > 0 ? pwm_sum / (4.0 * (double)samples) : 0.0);
    printf("# final estimate: roll %.6f rad pitch %.6f rad yaw %.6f rad height %.4f m "
           "vz %.4f m/s x %.4f m y %.4f m\n",
           (double)out.estimate.roll_rad, (double)out.estimate.pitch_rad,
           (double)out.estimate.yaw_rad, (double)out.estimate.height_m,
           (double)out.estimate.vertical_speed_m_s, (double)out.estimate.x_m,
           (double)out.estimate.y_m);
    /* What the loops aimed at in the last closed-loop flying step (out.reference is zero once
     * the motors are off). */
    printf("# last flying reference: roll %.6f rad pitch %.6f rad yaw %.6f rad height %.4f m\n",
           (double)flown.roll_rad, (double)flown.pitch_rad, (double)flown.yaw_rad,
           (double)flown.height_m);
    quad_controller_free(controller);
    return 0;
}
