/* Prints the C compiler's size and field offsets of every struct of quad.h, one per line, so
 * that quad-ffi/tests/c_driver_loop.rs can compare them with Rust's #[repr(C)] layouts and
 * .ci/ffi.sh can compare the host's with the ARM compiler's. */
#include <stddef.h>
#include <stdio.h>

#include "quad.h"

#define SIZE(t) printf("%s %u %u\n", #t, (unsigned)sizeof(t), (unsigned)_Alignof(t))
#define FIELD(t, f) printf("%s.%s %u\n", #t, #f, (unsigned)offsetof(t, f))

int main(void) {
    SIZE(quad_pid_gains);
    FIELD(quad_pid_gains, kd);
    SIZE(quad_config);
    FIELD(quad_config, position_filter);
    FIELD(quad_config, height_gains);
    FIELD(quad_config, y_gains);
    FIELD(quad_config, nominal_dt_s);
    FIELD(quad_config, failsafe_after_rejected);
    FIELD(quad_config, fix_timeout_s);
    FIELD(quad_config, height_reacquire_readings);
    FIELD(quad_config, motor_fault_cutoff_m);
    SIZE(quad_sample);
    FIELD(quad_sample, ax_g);
    FIELD(quad_sample, h_cm);
    FIELD(quad_sample, h_meas);
    SIZE(quad_sample_si);
    FIELD(quad_sample_si, ax_m_s2);
    FIELD(quad_sample_si, h_meas);
    SIZE(quad_setpoint);
    FIELD(quad_setpoint, height_cm);
    FIELD(quad_setpoint, position_hold);
    FIELD(quad_setpoint, y_target_m);
    SIZE(quad_setpoint_si);
    FIELD(quad_setpoint_si, y_target_m);
    SIZE(quad_position_fix);
    FIELD(quad_position_fix, y_m);
    SIZE(quad_trajectory_sample);
    FIELD(quad_trajectory_sample, vx_m_s);
    FIELD(quad_trajectory_sample, ay_m_s2);
    SIZE(quad_estimate);
    FIELD(quad_estimate, body_rate_rad_s);
    FIELD(quad_estimate, height_m);
    FIELD(quad_estimate, fix_age_s);
    SIZE(quad_reference);
    FIELD(quad_reference, yaw_rad);
    FIELD(quad_reference, height_m);
    SIZE(quad_output);
    FIELD(quad_output, pwm);
    FIELD(quad_output, motor_speed_rad_s);
    FIELD(quad_output, mode);
    FIELD(quad_output, rejected_in_row);
    FIELD(quad_output, estimate);
    FIELD(quad_output, reference);
    FIELD(quad_output, faults);
    SIZE(quad_status);
    SIZE(quad_mode);
    return 0;
}
