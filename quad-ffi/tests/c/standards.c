/* Compiles quad.h in every supported C and C++ standard (quad-ffi/tests/c_layout.rs builds it
 * with -std=c89, c99, c11, and as C++ with -std=c++98 and c++11, -Wall -Wextra -Wpedantic
 * -Werror). Uses each declaration once so that the compiler checks it; links nothing. */
#include "quad.h"

int main(void) {
    quad_config config;
    quad_controller *controller = 0;
    quad_sample sample = {0.005, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 30.0f, 1};
    quad_setpoint setpoint = {0.0f, 0.0f, 0.0f, 80.0f, 0, 0.0f, 0.0f};
    quad_output out;
    quad_status (*step)(quad_controller *, const quad_sample *, const quad_setpoint *,
                        const quad_position_fix *, quad_output *) = quad_controller_step;
    size_t (*size)(void) = quad_controller_size;
    quad_status (*track)(quad_controller *, const quad_trajectory_sample *) = quad_controller_track;
    quad_trajectory_sample reference = {0.0f, 0.0f, 0.5f, 0.0f, 0.0f, 0.0f};
    quad_mode mode = QUAD_MODE_MOTORS_OFF;
    (void)config;
    (void)controller;
    (void)sample;
    (void)setpoint;
    (void)out;
    (void)step;
    (void)size;
    (void)track;
    (void)reference;
    return (int)mode + QUAD_STATUS_OK + QUAD_VERSION_MAJOR;
}
