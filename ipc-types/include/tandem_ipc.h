#ifndef TANDEM_IPC_H
#define TANDEM_IPC_H

/* Generated from ipc-types/src by cbindgen (test `c_header_in_sync`); do not edit. Regenerate with TANDEM_BLESS=1 cargo test -p tandem-ipc --test all c_header. */

#include <stdint.h>

/**
 * Longest deployment name accepted.
 */
#define tandem_MAX_DEPLOYMENT_LEN 48

/**
 * Joint capacity of every joint-space payload (the WMM uses 11 inputs, 10 coordinates).
 */
#define tandem_MAX_JOINTS 16

/**
 * Largest Cartesian task dimension carried by a teleoperation channel.
 */
#define tandem_MAX_TASK_DIM 6

/**
 * Number of task channels in one teleoperation packet.
 */
#define tandem_MAX_CHANNELS 4

/**
 * Length of fixed-size name fields (NUL-padded UTF-8).
 */
#define tandem_NAME_LEN 32

/**
 * Length of a joint name in a [`DeviceDescriptor`] (NUL-padded UTF-8).
 */
#define tandem_JOINT_NAME_LEN 24

/**
 * Capacity of a [`PlantTruth`] vector.
 */
#define tandem_MAX_TRUTH_VALUES 64

/**
 * The sender vouches for the content (its inputs were fresh and its state active).
 */
#define tandem_VALID (1 << 0)

/**
 * The link corrupted this sample (set by the relay's corruption model): reject it.
 */
#define tandem_CORRUPT (1 << 1)

/**
 * The sender is in its safe state.
 */
#define tandem_SAFE_STATE (1 << 2)

/**
 * An e-stop is latched at the sender.
 */
#define tandem_ESTOP (1 << 3)

/**
 * The sample is a duplicate emitted by the relay's duplication model.
 */
#define tandem_DUPLICATE (1 << 4)

/**
 * `tandemd`: kind byte; the instance is the site's index in the deployment file.
 */
#define tandem_DAEMON 1

#define tandem_RELAY 3

/**
 * `tandem-plant`: kind byte; the instance is the plant's index in the deployment file.
 */
#define tandem_PLANT 4

#define tandem_RECORDER 5

/**
 * `tandem-link` (the inter-host link endpoint of a host).
 */
#define tandem_LINK 6

/**
 * Shims: `SHIM_BASE + device index`.
 */
#define tandem_SHIM_BASE 16

#define tandem_CLI 32

/**
 * `torque` holds joint torques (N·m) or forces (N).
 */
#define tandem_TORQUE 0

/**
 * `velocity` holds joint velocity set-points (rad/s); `torque` is ignored.
 */
#define tandem_VELOCITY 1

/**
 * Joints `0..mixed_split` follow `velocity`, the rest follow `torque`.
 */
#define tandem_MIXED 2

#define tandem_HAPTIC 1

#define tandem_ARM 2

#define tandem_PLATFORM 3

#define tandem_MOBILE_MANIPULATOR 4

/**
 * Revolute joints: rad, rad/s, N·m; prismatic: m, m/s, N.
 */
#define tandem_SI 0

#define tandem_UNCONFIGURED 0

#define tandem_INACTIVE 1

#define tandem_ACTIVE 2

#define tandem_FINALIZED 3

/**
 * Clear a latched e-stop.
 */
#define tandem_RESET 2

/**
 * Write the flight recorder's ring to a file now (`tandem dump`); sites ignore it.
 */
#define tandem_DUMP 3

/**
 * An orderly stop of the whole deployment begins (`tandem up` at its end): the watchdog
 * trips and silent processes that follow are the stop, not faults, for the flight
 * recorder; sites ignore it.
 */
#define tandem_STOPPING 4

/**
 * Common header of every payload.
 */
struct tandem_Header {
  /**
   * Per-publisher sequence number, starting at 1 and increasing by one per sample.
   */
  uint64_t seq;
  /**
   * Sender's monotonic clock (CLOCK_MONOTONIC or the stepped clock) at publication, ns.
   */
  uint64_t stamp_ns;
  /**
   * Identifies the sending component (see [`source`]).
   */
  uint32_t source_id;
  /**
   * Validity bits, see [`flags`].
   */
  uint32_t flags;
};

/**
 * Measured joint state of a device or of the WMM, published by a shim or the plant every cycle.
 */
struct tandem_JointState {
  struct tandem_Header header;
  /**
   * Number of valid entries in `q` and `qd` (≤ [`MAX_JOINTS`]).
   */
  uint32_t count;
  /**
   * Number of valid entries in `wrench` (0, 2, 3 or 6).
   */
  uint32_t wrench_count;
  /**
   * Joint positions (rad or m). For the WMM: the 4 wheel angles, then the 7 arm joints.
   */
  double q[tandem_MAX_JOINTS];
  /**
   * Joint velocities (rad/s). For the WMM: v_re = [v_mp (4 wheel speeds); v_ma (7)].
   */
  double qd[tandem_MAX_JOINTS];
  /**
   * Measured force/torque at the handle or EE sensor, world frame (N, N·m).
   */
  double wrench[6];
  /**
   * Mobile base pose (x, y, φ) from odometry, world frame (m, rad); zero for fixed devices.
   * With it the WMM's q_re = [base_pose; q[4..11]] of the paper's eq. (8).
   */
  double base_pose[3];
  uint64_t _reserved;
};

/**
 * Joint command from a controller to a shim or the plant.
 */
struct tandem_JointCommand {
  struct tandem_Header header;
  /**
   * Number of valid entries (≤ [`MAX_JOINTS`]).
   */
  uint32_t count;
  /**
   * One of [`command_mode`].
   */
  uint32_t mode;
  /**
   * In `MIXED` mode: joints `0..mixed_split` are velocity-driven, the rest torque-driven
   * (the WMM: 4 wheel velocities, 7 arm torques).
   */
  uint32_t mixed_split;
  /**
   * How old the receiver's own state was when this command was computed from it: the
   * command's stamp minus that state's stamp, ns (saturated at `u32::MAX`; 0: unknown). With
   * it the receiver measures its loop's sensor-to-actuator latency: apply time − stamp + this.
   */
  uint32_t state_age_ns;
  /**
   * Joint torques, N·m.
   */
  double torque[tandem_MAX_JOINTS];
  /**
   * Joint velocity set-points, rad/s.
   */
  double velocity[tandem_MAX_JOINTS];
};

/**
 * One task-space signal set of a teleoperation packet: filtered position x̃, velocity x̃̇, force f̃.
 */
struct tandem_TaskSignal {
  /**
   * Task dimension (≤ [`MAX_TASK_DIM`]); 0 marks an unused channel.
   */
  uint32_t dim;
  uint32_t _reserved;
  /**
   * Filtered position x̃ (m).
   */
  double x[tandem_MAX_TASK_DIM];
  /**
   * Filtered velocity x̃̇ (m/s).
   */
  double xd[tandem_MAX_TASK_DIM];
  /**
   * Filtered force f̃ (N).
   */
  double f[tandem_MAX_TASK_DIM];
};

/**
 * One inter-site teleoperation packet: N task channels of (x̃, x̃̇, f̃), each with its dimension.
 * Which channel means what is the scheme's contract between two site roles (e.g. seed 000's
 * operator → robot link: channel 0 = device 1 (x̃_1lo, x̃̇_1lo, f̃_1h), channel 1 = device 2;
 * robot → operator: channel 0 = EE (x̃_ee, x̃̇_ee, f̃_ee), channel 1 = MP). A consumer checks the
 * channel count and every channel's dimension against what its role expects.
 */
struct tandem_TaskPacket {
  struct tandem_Header header;
  /**
   * Channels in use (≤ [`MAX_CHANNELS`]).
   */
  uint32_t channel_count;
  uint32_t _reserved;
  struct tandem_TaskSignal channels[tandem_MAX_CHANNELS];
};

/**
 * What a shim (or the plant) announces about its device: the contract a controller checks
 * before it activates the device's law.
 */
struct tandem_DeviceDescriptor {
  struct tandem_Header header;
  /**
   * NUL-padded device name, e.g. `phantom-premium-1.5a`.
   */
  uint8_t name[tandem_NAME_LEN];
  /**
   * One of [`device_kind`].
   */
  uint32_t kind;
  /**
   * Joint count (≤ [`MAX_JOINTS`]).
   */
  uint32_t dof;
  /**
   * Cartesian dimension of the handle/EE the device controls.
   */
  uint32_t task_dim;
  /**
   * One of [`units`].
   */
  uint32_t units;
  /**
   * Rate the shim runs at, Hz.
   */
  double rate_hz;
  double q_min[tandem_MAX_JOINTS];
  double q_max[tandem_MAX_JOINTS];
  double qd_max[tandem_MAX_JOINTS];
  double torque_max[tandem_MAX_JOINTS];
  /**
   * NUL-padded joint names, `dof` of them (e.g. `gen3_joint_1`), so a consumer can check it
   * is driving the joints it thinks it is.
   */
  uint8_t joint_names[tandem_MAX_JOINTS][tandem_JOINT_NAME_LEN];
};

/**
 * Periodic health record of a process (~10 Hz on the status service).
 */
struct tandem_Status {
  struct tandem_Header header;
  /**
   * NUL-padded process name, e.g. `tandemd-remote`.
   */
  uint8_t process[tandem_NAME_LEN];
  /**
   * One of [`lifecycle`].
   */
  uint32_t lifecycle;
  /**
   * Bit set of [`flags`] (`SAFE_STATE`, `ESTOP`).
   */
  uint32_t state_flags;
  uint64_t cycles;
  uint64_t overruns;
  uint64_t samples_received;
  uint64_t samples_rejected;
  uint64_t watchdog_trips;
  /**
   * Period error percentiles (actual wake-up minus deadline), ns.
   */
  uint64_t period_err_p50_ns;
  uint64_t period_err_p99_ns;
  uint64_t period_err_p999_ns;
  uint64_t period_err_max_ns;
  /**
   * Compute time per cycle, ns.
   */
  uint64_t compute_p99_ns;
  uint64_t compute_max_ns;
  /**
   * Age of the newest input at use, ns (p99).
   */
  uint64_t input_age_p99_ns;
  /**
   * Process-specific figures (relay: measured T1/T2 medians in ms and drops; plant: door
   * angle...). Meaning documented by the producer.
   */
  double extra[8];
};

/**
 * The plant's ground truth, for tests and reports (never used by a controller).
 */
struct tandem_GroundTruth {
  struct tandem_Header header;
  /**
   * EE (tool point) position, world frame, m.
   */
  double x_ee[3];
  /**
   * Platform pose (x, y, φ), m and rad.
   */
  double mp_pose[3];
  /**
   * Door opening angle, rad.
   */
  double door_angle;
  /**
   * Contact force on the EE, world frame, N.
   */
  double contact_force[3];
  /**
   * MP–obstacle collision events so far.
   */
  uint64_t collisions;
  /**
   * 1 while the MP footprint intersects the obstacle.
   */
  uint32_t in_collision;
  /**
   * 1 while the EE touches the door/handle.
   */
  uint32_t in_contact;
  /**
   * Simulated time, s.
   */
  double sim_time_s;
};

/**
 * Ground truth of a plant model other than the WMM, for tests and reports (never used by a
 * controller): `count` values whose meaning is the model's named index layout (documented by the
 * model, e.g. `tandem_model::<model>::truth`). Published on `plant/<p>/truth` by every plant
 * whose model is not `wmm` (which publishes [`GroundTruth`]).
 */
struct tandem_PlantTruth {
  struct tandem_Header header;
  /**
   * Number of meaningful entries of `values`.
   */
  uint32_t count;
  uint32_t _reserved;
  /**
   * Simulated time, s.
   */
  double sim_time_s;
  double values[tandem_MAX_TRUTH_VALUES];
};

/**
 * A control request (e-stop, reset), published by `tandem estop`/`tandem reset` or any process.
 */
struct tandem_ControlRequest {
  struct tandem_Header header;
  /**
   * One of [`control_command`].
   */
  uint32_t command;
  uint32_t _reserved;
  /**
   * Why (NUL-padded).
   */
  uint8_t reason[tandem_NAME_LEN];
};

/**
 * A runtime change of one relay hop (`tandem relay set`). NaN fields keep their value.
 */
struct tandem_RelaySet {
  struct tandem_Header header;
  /**
   * NUL-padded name of the link (`[[link]] name`, e.g. `t1`).
   */
  uint8_t link[tandem_NAME_LEN];
  /**
   * New constant delay, ms (NaN: unchanged).
   */
  double delay_ms;
  /**
   * New jitter spread, ms (NaN: unchanged; 0 removes jitter).
   */
  double jitter_ms;
  /**
   * New Bernoulli loss probability (NaN: unchanged; 0 removes loss).
   */
  double loss;
};

/**
 * The relay's answer to a [`RelaySet`].
 */
struct tandem_RelaySetReply {
  struct tandem_Header header;
  /**
   * 1 if applied (from the next sample on), 0 if refused.
   */
  uint32_t applied;
  uint32_t _reserved;
  /**
   * Why it was refused, or the new configuration (NUL-padded).
   */
  uint8_t message[96];
};

#endif  /* TANDEM_IPC_H */
