/* A 2-DOF mass-damper "device" behind the tandem driver ABI (tests/c-driver), for the plug-in
 * test: per joint  m q'' = tau - b q',  semi-implicit Euler. Params JSON is ignored except that
 * its presence is checked. */
#include <stdlib.h>
#include <string.h>
#include "tandem_driver.h"

struct tandem_driver {
    double q[2], qd[2], tau[2];
    double mass, damping;
};

uint32_t tandem_driver_abi_version(void) { return TANDEM_DRIVER_ABI_VERSION; }

tandem_driver *tandem_driver_open(const char *params_json) {
    if (params_json == NULL) return NULL;
    tandem_driver *h = calloc(1, sizeof *h);
    if (h == NULL) return NULL;
    h->mass = 0.01;
    h->damping = 0.05;
    return h;
}

int32_t tandem_driver_descriptor(tandem_driver *h, struct tandem_DeviceDescriptor *d) {
    if (h == NULL || d == NULL) return -1;
    memset(d, 0, sizeof *d);
    strncpy((char *)d->name, "c-mass-damper", tandem_NAME_LEN - 1);
    d->kind = tandem_HAPTIC;
    d->dof = 2;
    d->task_dim = 2;
    d->units = tandem_SI;
    d->rate_hz = 1000.0;
    for (int i = 0; i < 2; i++) {
        d->q_min[i] = -100.0;
        d->q_max[i] = 100.0;
        d->qd_max[i] = 100.0;
        d->torque_max[i] = 1.0;
    }
    return 0;
}

int32_t tandem_driver_read(tandem_driver *h, uint64_t now_ns, double dt_s, struct tandem_JointState *s) {
    (void)now_ns;
    if (h == NULL || s == NULL) return -1;
    if (dt_s < 0.0) dt_s = 0.0;
    if (dt_s > 0.02) dt_s = 0.02;
    for (int i = 0; i < 2; i++) {
        double acc = (h->tau[i] - h->damping * h->qd[i]) / h->mass;
        h->qd[i] += acc * dt_s;
        h->q[i] += h->qd[i] * dt_s;
    }
    s->count = 2;
    s->wrench_count = 2;
    for (int i = 0; i < 2; i++) {
        s->q[i] = h->q[i];
        s->qd[i] = h->qd[i];
        s->wrench[i] = 0.0;
    }
    return 0;
}

int32_t tandem_driver_write(tandem_driver *h, const double *torque, uint32_t count) {
    if (h == NULL || torque == NULL || count < 2) return -1;
    h->tau[0] = torque[0];
    h->tau[1] = torque[1];
    return 0;
}

int32_t tandem_driver_safe(tandem_driver *h) {
    if (h == NULL) return -1;
    h->tau[0] = 0.0;
    h->tau[1] = 0.0;
    return 0;
}

void tandem_driver_close(tandem_driver *h) { free(h); }
