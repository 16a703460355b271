//! The wire layout is the contract with separately built processes and C drivers: sizes,
//! alignments and field offsets are pinned here. Changing one means bumping the type's version.

use core::mem::{align_of, offset_of, size_of};
use iceoryx2::prelude::ZeroCopySend;
use tandem_ipc::*;

#[test]
fn header_layout() {
    assert_eq!(size_of::<Header>(), 24);
    assert_eq!(align_of::<Header>(), 8);
    assert_eq!(offset_of!(Header, seq), 0);
    assert_eq!(offset_of!(Header, stamp_ns), 8);
    assert_eq!(offset_of!(Header, source_id), 16);
    assert_eq!(offset_of!(Header, flags), 20);
}

#[test]
fn joint_state_layout() {
    assert_eq!(offset_of!(JointState, header), 0);
    assert_eq!(offset_of!(JointState, count), 24);
    assert_eq!(offset_of!(JointState, wrench_count), 28);
    assert_eq!(offset_of!(JointState, q), 32);
    assert_eq!(offset_of!(JointState, qd), 32 + 8 * MAX_JOINTS);
    assert_eq!(offset_of!(JointState, wrench), 32 + 16 * MAX_JOINTS);
    assert_eq!(offset_of!(JointState, base_pose), 32 + 16 * MAX_JOINTS + 48);
    assert_eq!(size_of::<JointState>(), 32 + 16 * MAX_JOINTS + 48 + 32);
}

#[test]
fn joint_command_layout() {
    assert_eq!(offset_of!(JointCommand, count), 24);
    assert_eq!(offset_of!(JointCommand, mode), 28);
    assert_eq!(offset_of!(JointCommand, mixed_split), 32);
    assert_eq!(offset_of!(JointCommand, torque), 40);
    assert_eq!(offset_of!(JointCommand, velocity), 40 + 8 * MAX_JOINTS);
    assert_eq!(size_of::<JointCommand>(), 40 + 16 * MAX_JOINTS);
}

#[test]
fn teleop_layout() {
    assert_eq!(size_of::<TaskSignal>(), 8 + 3 * 8 * MAX_TASK_DIM);
    assert_eq!(offset_of!(TaskSignal, x), 8);
    assert_eq!(offset_of!(TaskSignal, xd), 8 + 8 * MAX_TASK_DIM);
    assert_eq!(offset_of!(TaskSignal, f), 8 + 16 * MAX_TASK_DIM);
    assert_eq!(offset_of!(TaskPacket, channels), 32);
    assert_eq!(
        size_of::<TaskPacket>(),
        32 + MAX_CHANNELS * size_of::<TaskSignal>()
    );
}

#[test]
fn descriptor_status_truth_layout() {
    assert_eq!(offset_of!(DeviceDescriptor, name), 24);
    assert_eq!(offset_of!(DeviceDescriptor, kind), 24 + NAME_LEN);
    assert_eq!(offset_of!(DeviceDescriptor, rate_hz), 24 + NAME_LEN + 16);
    assert_eq!(offset_of!(DeviceDescriptor, q_min), 24 + NAME_LEN + 24);
    assert_eq!(
        offset_of!(DeviceDescriptor, joint_names),
        24 + NAME_LEN + 24 + 4 * 8 * MAX_JOINTS
    );
    assert_eq!(
        size_of::<DeviceDescriptor>(),
        24 + NAME_LEN + 24 + 4 * 8 * MAX_JOINTS + JOINT_NAME_LEN * MAX_JOINTS
    );
    assert_eq!(offset_of!(Status, process), 24);
    assert_eq!(offset_of!(Status, cycles), 24 + NAME_LEN + 8);
    assert_eq!(offset_of!(Status, extra), 24 + NAME_LEN + 8 + 12 * 8);
    assert_eq!(size_of::<Status>(), 24 + NAME_LEN + 8 + 12 * 8 + 64);
    assert_eq!(offset_of!(GroundTruth, x_ee), 24);
    assert_eq!(offset_of!(GroundTruth, door_angle), 72);
    assert_eq!(size_of::<GroundTruth>(), 24 + 48 + 8 + 24 + 8 + 8 + 8);
    assert_eq!(size_of::<ControlRequest>(), 24 + 8 + NAME_LEN);
    assert_eq!(offset_of!(PlantTruth, sim_time_s), 32);
    assert_eq!(offset_of!(PlantTruth, values), 40);
    assert_eq!(size_of::<PlantTruth>(), 40 + 8 * MAX_TRUTH_VALUES);
    for a in [
        align_of::<JointState>(),
        align_of::<JointCommand>(),
        align_of::<TaskPacket>(),
        align_of::<DeviceDescriptor>(),
        align_of::<Status>(),
        align_of::<GroundTruth>(),
        align_of::<PlantTruth>(),
    ] {
        assert_eq!(a, 8);
    }
}

#[test]
fn type_names_are_versioned() {
    // SAFETY: type_name only returns the static name string.
    let names = unsafe {
        [
            JointState::type_name(),
            JointCommand::type_name(),
            TaskPacket::type_name(),
            DeviceDescriptor::type_name(),
            Status::type_name(),
            GroundTruth::type_name(),
            PlantTruth::type_name(),
            ControlRequest::type_name(),
        ]
    };
    for n in names {
        assert!(n.starts_with("tandem.") && n.contains(".v"), "{n}");
    }
}

#[test]
fn names_round_trip() {
    let mut buf = [0u8; NAME_LEN];
    write_name(&mut buf, "phantom-premium-1.5a");
    assert_eq!(read_name(&buf), "phantom-premium-1.5a");
    write_name(&mut buf, &"é".repeat(40));
    assert!(read_name(&buf).len() < NAME_LEN);
}
