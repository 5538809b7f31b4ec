/*
 * The interface alone on the Cortex-M4F, no C library: the built-in pass decided in steps of
 * 10 units, the way a flight stack's 5 Hz task would. Its flash and RAM (arm-none-eabi-size)
 * and stack high-water mark are what linking the planner costs; run-tests.sh reports them.
 * Exit status 0 when every call succeeds and the decision finishes with commands.
 */
#include <stddef.h>
#include <stdint.h>

#include "cropdust.h"

static union {
    uint64_t align;
    unsigned char bytes[CROPDUST_WORKSPACE_SIZE];
} workspace;

int main(void) {
    CropdustConfig cfg;
    CropdustFlightState s = {0};
    CropdustProgress p;
    CropdustCommands c;
    uint32_t calls = 0;
    if (cropdust_abi_version() != CROPDUST_ABI_VERSION ||
        cropdust_default_config(&cfg) != CROPDUST_STATUS_OK ||
        cropdust_init(workspace.bytes, sizeof workspace.bytes, &cfg) != CROPDUST_STATUS_OK) {
        return 1;
    }
    s.timestamp_us = 5000000u;
    s.position_ned[0] = -40.0f;
    s.position_ned[1] = 125.0f;
    s.position_ned[2] = -150.0f;
    s.velocity_ned[0] = 70.0f;
    if (cropdust_start(workspace.bytes, sizeof workspace.bytes, &s, 0) != CROPDUST_STATUS_OK) {
        return 1;
    }
    do {
        if (cropdust_step(workspace.bytes, sizeof workspace.bytes, 10, &p) != CROPDUST_STATUS_OK) {
            return 1;
        }
    } while (!p.done && ++calls < 1000u);
    if (cropdust_commands(workspace.bytes, sizeof workspace.bytes, &c) != CROPDUST_STATUS_OK) {
        return 1;
    }
    return c.current == 1 && c.evaluations == p.units_total ? 0 : 1;
}
