//! Shared-memory payloads. Layout is part of the contract: see `tests/all/layout.rs` and the generated
//! C header `include/tandem_ipc.h`.

use iceoryx2::prelude::ZeroCopySend;

/// Joint capacity of every joint-space payload (the WMM uses 11 inputs, 10 coordinates).
pub const MAX_JOINTS: usize = 16;
/// Largest Cartesian task dimension carried by a teleoperation channel.
pub const MAX_TASK_DIM: usize = 6;
/// Number of task channels in one teleoperation packet.
pub const MAX_CHANNELS: usize = 4;
/// Length of fixed-size name fields (NUL-padded UTF-8).
pub const NAME_LEN: usize = 32;
/// Length of a joint name in a [`DeviceDescriptor`] (NUL-padded UTF-8).
pub const JOINT_NAME_LEN: usize = 24;
/// Capacity of a [`PlantTruth`] vector.
pub const MAX_TRUTH_VALUES: usize = 64;

/// Bits of [`Header::flags`].
pub mod flags {
    /// The sender vouches for the content (its inputs were fresh and its state active).
    pub const VALID: u32 = 1 << 0;
    /// The link corrupted this sample (set by the relay's corruption model): reject it.
    pub const CORRUPT: u32 = 1 << 1;
    /// The sender is in its safe state.
    pub const SAFE_STATE: u32 = 1 << 2;
    /// An e-stop is latched at the sender.
    pub const ESTOP: u32 = 1 << 3;
    /// The sample is a duplicate emitted by the relay's duplication model.
    pub const DUPLICATE: u32 = 1 << 4;
}

/// Common header of every payload.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("tandem.Header.v1")]
pub struct Header {
    /// Per-publisher sequence number, starting at 1 and increasing by one per sample.
    pub seq: u64,
    /// Sender's monotonic clock (CLOCK_MONOTONIC or the stepped clock) at publication, ns.
    pub stamp_ns: u64,
    /// Identifies the sending component (see [`source`]).
    pub source_id: u32,
    /// Validity bits, see [`flags`].
    pub flags: u32,
}

impl Header {
    /// A header with the given sequence, stamp and source, flagged valid.
    pub const fn valid(seq: u64, stamp_ns: u64, source_id: u32) -> Self {
        Self {
            seq,
            stamp_ns,
            source_id,
            flags: flags::VALID,
        }
    }
    /// True if `VALID` is set and `CORRUPT` is not.
    pub const fn is_valid(&self) -> bool {
        self.flags & flags::VALID != 0 && self.flags & flags::CORRUPT == 0
    }
}

/// Well-known source ids (the low byte is the process kind, the next byte an instance).
pub mod source {
    /// `tandemd`: kind byte; the instance is the site's index in the deployment file.
    pub const DAEMON: u32 = 0x01;
    pub const RELAY: u32 = 0x03;
    /// `tandem-plant`: kind byte; the instance is the plant's index in the deployment file.
    pub const PLANT: u32 = 0x04;
    pub const RECORDER: u32 = 0x05;
    /// `tandem-link` (the inter-host link endpoint of a host).
    pub const LINK: u32 = 0x06;
    /// Shims: `SHIM_BASE + device index`.
    pub const SHIM_BASE: u32 = 0x10;
    pub const CLI: u32 = 0x20;

    /// Source id of the `tandemd` of the `index`-th site.
    pub const fn site(index: usize) -> u32 {
        DAEMON | ((index as u32 & 0xff) << 8)
    }
    /// Source id of the `index`-th plant.
    pub const fn plant(index: usize) -> u32 {
        PLANT | ((index as u32 & 0xff) << 8)
    }
}

/// Measured joint state of a device or of the WMM, published by a shim or the plant every cycle.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("tandem.JointState.v1")]
pub struct JointState {
    pub header: Header,
    /// Number of valid entries in `q` and `qd` (≤ [`MAX_JOINTS`]).
    pub count: u32,
    /// Number of valid entries in `wrench` (0, 2, 3 or 6).
    pub wrench_count: u32,
    /// Joint positions (rad or m). For the WMM: the 4 wheel angles, then the 7 arm joints.
    pub q: [f64; MAX_JOINTS],
    /// Joint velocities (rad/s). For the WMM: v_re = [v_mp (4 wheel speeds); v_ma (7)].
    pub qd: [f64; MAX_JOINTS],
    /// Measured force/torque at the handle or EE sensor, world frame (N, N·m).
    pub wrench: [f64; 6],
    /// Mobile base pose (x, y, φ) from odometry, world frame (m, rad); zero for fixed devices.
    /// With it the WMM's q_re = [base_pose; q[4..11]] of the paper's eq. (8).
    pub base_pose: [f64; 3],
    pub _reserved: u64,
}

/// What the command's values mean.
pub mod command_mode {
    /// `torque` holds joint torques (N·m) or forces (N).
    pub const TORQUE: u32 = 0;
    /// `velocity` holds joint velocity set-points (rad/s); `torque` is ignored.
    pub const VELOCITY: u32 = 1;
    /// Joints `0..mixed_split` follow `velocity`, the rest follow `torque`.
    pub const MIXED: u32 = 2;
}

/// Joint command from a controller to a shim or the plant.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("tandem.JointCommand.v2")]
pub struct JointCommand {
    pub header: Header,
    /// Number of valid entries (≤ [`MAX_JOINTS`]).
    pub count: u32,
    /// One of [`command_mode`].
    pub mode: u32,
    /// In `MIXED` mode: joints `0..mixed_split` are velocity-driven, the rest torque-driven
    /// (the WMM: 4 wheel velocities, 7 arm torques).
    pub mixed_split: u32,
    /// How old the receiver's own state was when this command was computed from it: the
    /// command's stamp minus that state's stamp, ns (saturated at `u32::MAX`; 0: unknown). With
    /// it the receiver measures its loop's sensor-to-actuator latency: apply time − stamp + this.
    pub state_age_ns: u32,
    /// Joint torques, N·m.
    pub torque: [f64; MAX_JOINTS],
    /// Joint velocity set-points, rad/s.
    pub velocity: [f64; MAX_JOINTS],
}

/// One task-space signal set of a teleoperation packet: filtered position x̃, velocity x̃̇, force f̃.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("tandem.TaskSignal.v1")]
pub struct TaskSignal {
    /// Task dimension (≤ [`MAX_TASK_DIM`]); 0 marks an unused channel.
    pub dim: u32,
    pub _reserved: u32,
    /// Filtered position x̃ (m).
    pub x: [f64; MAX_TASK_DIM],
    /// Filtered velocity x̃̇ (m/s).
    pub xd: [f64; MAX_TASK_DIM],
    /// Filtered force f̃ (N).
    pub f: [f64; MAX_TASK_DIM],
}

/// One inter-site teleoperation packet: N task channels of (x̃, x̃̇, f̃), each with its dimension.
/// Which channel means what is the scheme's contract between two site roles (e.g. seed 000's
/// operator → robot link: channel 0 = device 1 (x̃_1lo, x̃̇_1lo, f̃_1h), channel 1 = device 2;
/// robot → operator: channel 0 = EE (x̃_ee, x̃̇_ee, f̃_ee), channel 1 = MP). A consumer checks the
/// channel count and every channel's dimension against what its role expects.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("tandem.TaskPacket.v2")]
pub struct TaskPacket {
    pub header: Header,
    /// Channels in use (≤ [`MAX_CHANNELS`]).
    pub channel_count: u32,
    pub _reserved: u32,
    pub channels: [TaskSignal; MAX_CHANNELS],
}

/// Kinds of device a shim can announce.
pub mod device_kind {
    pub const HAPTIC: u32 = 1;
    pub const ARM: u32 = 2;
    pub const PLATFORM: u32 = 3;
    pub const MOBILE_MANIPULATOR: u32 = 4;
}

/// Unit conventions of a device's joint values.
pub mod units {
    /// Revolute joints: rad, rad/s, N·m; prismatic: m, m/s, N.
    pub const SI: u32 = 0;
}

/// What a shim (or the plant) announces about its device: the contract a controller checks
/// before it activates the device's law.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("tandem.DeviceDescriptor.v2")]
pub struct DeviceDescriptor {
    pub header: Header,
    /// NUL-padded device name, e.g. `phantom-premium-1.5a`.
    pub name: [u8; NAME_LEN],
    /// One of [`device_kind`].
    pub kind: u32,
    /// Joint count (≤ [`MAX_JOINTS`]).
    pub dof: u32,
    /// Cartesian dimension of the handle/EE the device controls.
    pub task_dim: u32,
    /// One of [`units`].
    pub units: u32,
    /// Rate the shim runs at, Hz.
    pub rate_hz: f64,
    pub q_min: [f64; MAX_JOINTS],
    pub q_max: [f64; MAX_JOINTS],
    pub qd_max: [f64; MAX_JOINTS],
    pub torque_max: [f64; MAX_JOINTS],
    /// NUL-padded joint names, `dof` of them (e.g. `gen3_joint_1`), so a consumer can check it
    /// is driving the joints it thinks it is.
    pub joint_names: [[u8; JOINT_NAME_LEN]; MAX_JOINTS],
}

/// Lifecycle states (ros2_control-style), shared by every component.
pub mod lifecycle {
    pub const UNCONFIGURED: u32 = 0;
    pub const INACTIVE: u32 = 1;
    pub const ACTIVE: u32 = 2;
    pub const FINALIZED: u32 = 3;
}

/// Periodic health record of a process (~10 Hz on the status service).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("tandem.Status.v1")]
pub struct Status {
    pub header: Header,
    /// NUL-padded process name, e.g. `tandemd-remote`.
    pub process: [u8; NAME_LEN],
    /// One of [`lifecycle`].
    pub lifecycle: u32,
    /// Bit set of [`flags`] (`SAFE_STATE`, `ESTOP`).
    pub state_flags: u32,
    pub cycles: u64,
    pub overruns: u64,
    pub samples_received: u64,
    pub samples_rejected: u64,
    pub watchdog_trips: u64,
    /// Period error percentiles (actual wake-up minus deadline), ns.
    pub period_err_p50_ns: u64,
    pub period_err_p99_ns: u64,
    pub period_err_p999_ns: u64,
    pub period_err_max_ns: u64,
    /// Compute time per cycle, ns.
    pub compute_p99_ns: u64,
    pub compute_max_ns: u64,
    /// Age of the newest input at use, ns (p99).
    pub input_age_p99_ns: u64,
    /// Process-specific figures (relay: measured T1/T2 medians in ms and drops; plant: door
    /// angle...). Meaning documented by the producer.
    pub extra: [f64; 8],
}

/// The plant's ground truth, for tests and reports (never used by a controller).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("tandem.GroundTruth.v1")]
pub struct GroundTruth {
    pub header: Header,
    /// EE (tool point) position, world frame, m.
    pub x_ee: [f64; 3],
    /// Platform pose (x, y, φ), m and rad.
    pub mp_pose: [f64; 3],
    /// Door opening angle, rad.
    pub door_angle: f64,
    /// Contact force on the EE, world frame, N.
    pub contact_force: [f64; 3],
    /// MP–obstacle collision events so far.
    pub collisions: u64,
    /// 1 while the MP footprint intersects the obstacle.
    pub in_collision: u32,
    /// 1 while the EE touches the door/handle.
    pub in_contact: u32,
    /// Simulated time, s.
    pub sim_time_s: f64,
}

/// Ground truth of a plant model other than the WMM, for tests and reports (never used by a
/// controller): `count` values whose meaning is the model's named index layout (documented by the
/// model, e.g. `tandem_model::<model>::truth`). Published on `plant/<p>/truth` by every plant
/// whose model is not `wmm` (which publishes [`GroundTruth`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("tandem.PlantTruth.v1")]
pub struct PlantTruth {
    pub header: Header,
    /// Number of meaningful entries of `values`.
    pub count: u32,
    pub _reserved: u32,
    /// Simulated time, s.
    pub sim_time_s: f64,
    pub values: [f64; MAX_TRUTH_VALUES],
}

/// Requests on the control service.
pub mod control_command {
    /// Latch every site into safe state.
    pub const ESTOP: u32 = 1;
    /// Clear a latched e-stop.
    pub const RESET: u32 = 2;
    /// Write the flight recorder's ring to a file now (`tandem dump`); sites ignore it.
    pub const DUMP: u32 = 3;
    /// An orderly stop of the whole deployment begins (`tandem up` at its end): the watchdog
    /// trips and silent processes that follow are the stop, not faults, for the flight
    /// recorder; sites ignore it.
    pub const STOPPING: u32 = 4;
}

/// A control request (e-stop, reset), published by `tandem estop`/`tandem reset` or any process.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("tandem.ControlRequest.v1")]
pub struct ControlRequest {
    pub header: Header,
    /// One of [`control_command`].
    pub command: u32,
    pub _reserved: u32,
    /// Why (NUL-padded).
    pub reason: [u8; NAME_LEN],
}

/// A runtime change of one relay hop (`tandem relay set`). NaN fields keep their value.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("tandem.RelaySet.v2")]
pub struct RelaySet {
    pub header: Header,
    /// NUL-padded name of the link (`[[link]] name`, e.g. `t1`).
    pub link: [u8; NAME_LEN],
    /// New constant delay, ms (NaN: unchanged).
    pub delay_ms: f64,
    /// New jitter spread, ms (NaN: unchanged; 0 removes jitter).
    pub jitter_ms: f64,
    /// New Bernoulli loss probability (NaN: unchanged; 0 removes loss).
    pub loss: f64,
}

/// The relay's answer to a [`RelaySet`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("tandem.RelaySetReply.v1")]
pub struct RelaySetReply {
    pub header: Header,
    /// 1 if applied (from the next sample on), 0 if refused.
    pub applied: u32,
    pub _reserved: u32,
    /// Why it was refused, or the new configuration (NUL-padded).
    pub message: [u8; 96],
}

/// Writes `s` into a NUL-padded fixed field, truncating at a char boundary.
pub fn write_name<const N: usize>(dst: &mut [u8; N], s: &str) {
    *dst = [0; N];
    let mut end = s.len().min(N - 1);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    dst[..end].copy_from_slice(&s.as_bytes()[..end]);
}

/// Reads a NUL-padded fixed field (invalid UTF-8 is replaced).
pub fn read_name<const N: usize>(src: &[u8; N]) -> String {
    let end = src.iter().position(|&b| b == 0).unwrap_or(N);
    String::from_utf8_lossy(&src[..end]).into_owned()
}

macro_rules! zeroed {
    ($($t:ty),*) => {$(
        impl $t {
            /// All fields zero (flags clear: not valid).
            pub const fn zeroed() -> Self {
                // SAFETY: every field is an integer, a float or an array of them; all-zero bits
                // are a valid value of each.
                unsafe { core::mem::zeroed() }
            }
        }
        impl Default for $t {
            fn default() -> Self { Self::zeroed() }
        }
    )*};
}
zeroed!(
    JointState,
    JointCommand,
    TaskPacket,
    DeviceDescriptor,
    Status,
    GroundTruth,
    PlantTruth,
    ControlRequest,
    RelaySet,
    RelaySetReply
);

/// Payloads that carry a [`Header`].
pub trait HasHeader {
    fn header(&self) -> &Header;
    fn header_mut(&mut self) -> &mut Header;
}

macro_rules! has_header {
    ($($t:ty),*) => {$(
        impl HasHeader for $t {
            fn header(&self) -> &Header { &self.header }
            fn header_mut(&mut self) -> &mut Header { &mut self.header }
        }
    )*};
}
has_header!(
    JointState,
    JointCommand,
    TaskPacket,
    DeviceDescriptor,
    Status,
    GroundTruth,
    PlantTruth,
    ControlRequest,
    RelaySet,
    RelaySetReply
);
