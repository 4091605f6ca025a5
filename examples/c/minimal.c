/* The smallest complete use of libquad_ffi: one controller, one step, four motor commands.
 * Build: make -C examples/c minimal    (links ../../target/release/libquad_ffi.a) */
#include <stdio.h>

#include "quad.h"

int main(void) {
    quad_config config;
    quad_controller *controller = NULL;
    quad_output out;
    quad_status status;
    /* One navboard sample at rest, level, in the AR.Drone 1 driver's units. */
    quad_sample sample = {0.005, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 30.0f, 1};
    /* Pitch, roll, yaw 0 rad, climb to 80 cm (0 would mean motors off), no position hold. */
    quad_setpoint setpoint = {0.0f, 0.0f, 0.0f, 80.0f, 0, 0.0f, 0.0f};

    if (quad_config_default(&config) != QUAD_STATUS_OK ||
        quad_controller_new(&config, &controller) != QUAD_STATUS_OK) {
        fprintf(stderr, "cannot create the controller\n");
        return 1;
    }
    status = quad_controller_step(controller, &sample, &setpoint, NULL, &out);
    printf("quad %s: status %d (%s)\n", quad_version(), (int)status, quad_status_str(status));
    printf("pwm FL %u FR %u RR %u RL %u\n", (unsigned)out.pwm[0], (unsigned)out.pwm[1],
           (unsigned)out.pwm[2], (unsigned)out.pwm[3]);
    quad_controller_free(controller);
    return status == QUAD_STATUS_OK ? 0 : 1;
}
