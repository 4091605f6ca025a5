/* Steps one controller in a steady hover N times (argument, default 1000): the program whose
 * instructions .ci/ffi.sh and quad-ffi/benches count per quad_controller_step under qemu
 * ((run of 2N - run of N) / N, so start-up and the take-off cancel). Prints the last command.
 *
 * Usage: step_count [N]
 */
#include <stdio.h>
#include <stdlib.h>

#include "quad.h"

int main(int argc, char **argv) {
    long n = argc > 1 ? strtol(argv[1], NULL, 10) : 1000;
    long i;
    quad_config config;
    quad_controller *controller = NULL;
    quad_output out;
    quad_setpoint setpoint = {0.0f, 0.0f, 0.0f, 80.0f, 0, 0.0f, 0.0f};
    quad_sample sample = {0.005, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 30.0f, 1};

    if (quad_config_default(&config) != QUAD_STATUS_OK ||
        quad_controller_new(&config, &controller) != QUAD_STATUS_OK) {
        fprintf(stderr, "step_count: cannot create the controller\n");
        return 1;
    }
    /* Take off and settle (3 s), then the counted steps: a new sonar height every 8th sample
     * (25 Hz), a small rocking on the gyro so that no branch sees exact zeros. */
    for (i = 0; i < 600 + n; ++i) {
        sample.h_meas = (i % 8) == 0;
        sample.h_cm = i < 300 ? 30.0f + 0.15f * (float)i : 75.0f;
        sample.gx_rad_s = (i % 2) ? 0.001f : -0.001f;
        if (quad_controller_step(controller, &sample, &setpoint, NULL, &out) >=
            QUAD_STATUS_NULL_POINTER) {
            fprintf(stderr, "step_count: step %ld rejected\n", i);
            quad_controller_free(controller);
            return 1;
        }
    }
    printf("mode %d pwm %u %u %u %u\n", (int)out.mode, (unsigned)out.pwm[0], (unsigned)out.pwm[1],
           (unsigned)out.pwm[2], (unsigned)out.pwm[3]);
    quad_controller_free(controller);
    return 0;
}
