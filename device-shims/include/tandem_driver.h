/*
 * tandem device-driver plug-in ABI, version 1.
 *
 * A driver is a shared library exporting the functions below (C linkage). `tandem-shim
 * --driver PATH.so` (or `driver = "PATH.so"` in the deployment's [[device]] entry) loads it,
 * checks tandem_driver_abi_version() == TANDEM_DRIVER_ABI_VERSION, and calls:
 *
 *   open       once, outside the real-time loop, with the device's [device.params] table as
 *              a JSON string (NUL-terminated; "{}" when empty). Returns a handle or NULL.
 *   descriptor once after open: fills the device's announcement (name, kind, dof, limits).
 *   read       every cycle (1 kHz): fill count, q, qd, wrench_count, wrench (handle force, N,
 *              device task frame). Leave header alone (the shim stamps it). Return 0 on success.
 *   write      every cycle while commands are live: joint torques (already finite and within
 *              descriptor.torque_max). Return 0 on success.
 *   safe       every cycle while the shim holds the device safe (no/invalid commands, stop):
 *              command zero force/torque. Return 0 on success.
 *   close      once, at exit.
 *
 * read/write/safe run inside the 1 kHz cycle: no allocation, no blocking I/O, no logging.
 * A non-zero return is counted as a driver error (read errors clear VALID on the published
 * state). Structs are those of tandem_ipc.h (same layout as the shared-memory payloads).
 */
#ifndef TANDEM_DRIVER_H
#define TANDEM_DRIVER_H

#include <stdint.h>
#include "tandem_ipc.h"

#define TANDEM_DRIVER_ABI_VERSION 1u

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tandem_driver tandem_driver; /* opaque, owned by the driver */

uint32_t tandem_driver_abi_version(void);
tandem_driver *tandem_driver_open(const char *params_json);
int32_t tandem_driver_descriptor(tandem_driver *h, struct tandem_DeviceDescriptor *out);
int32_t tandem_driver_read(tandem_driver *h, uint64_t now_ns, double dt_s, struct tandem_JointState *state);
int32_t tandem_driver_write(tandem_driver *h, const double *torque, uint32_t count);
int32_t tandem_driver_safe(tandem_driver *h);
void tandem_driver_close(tandem_driver *h);

#ifdef __cplusplus
}
#endif

#endif /* TANDEM_DRIVER_H */
