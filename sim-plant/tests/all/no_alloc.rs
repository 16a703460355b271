//! No heap allocation in the plant step (simulation, environment, sensor, command gate), proven
//! with a per-thread counting global allocator.

use tandem_runtime::alloc::counted;

use tandem_ipc::{command_mode, Header, JointCommand};
use tandem_plant::config::PlantConfig;
use tandem_plant::process::{fill_state, safe_input, CommandGate};
use tandem_plant::{Plant, PlantInput, WheelMode};
use tandem_runtime::LoopMetrics;

#[test]
fn plant_step_does_not_allocate() {
    for mode in [WheelMode::Velocity, WheelMode::Torque] {
        let cfg = PlantConfig {
            wheel_mode: mode,
            ..PlantConfig::default()
        };
        let mut plant = Plant::new(cfg);
        let mut gate = CommandGate::new(mode, 12.0, 20.0, 5_000_000);
        let mut m = LoopMetrics::new();
        let mut state = tandem_ipc::JointState::zeroed();
        let mut cmd = JointCommand::zeroed();
        cmd.count = 11;
        cmd.mode = if mode == WheelMode::Velocity {
            command_mode::MIXED
        } else {
            command_mode::TORQUE
        };
        cmd.mixed_split = if mode == WheelMode::Velocity { 4 } else { 0 };
        cmd.velocity[..4].copy_from_slice(&[2.0, 2.0, 2.0, 2.0]);
        // warm-up outside the count
        plant.step(&PlantInput::default(), 1e-3);
        let ((), n) = counted(|| {
            for k in 1..=300u64 {
                cmd.header = Header::valid(k, k * 1_000_000, 1);
                let g = plant.arm_gravity();
                for i in 0..7 {
                    cmd.torque[4 + i] = g[i];
                }
                gate.accept(&cmd, k * 1_000_000, &mut m);
                let safe = gate.update(k * 1_000_000, &mut m);
                let inp = if safe {
                    safe_input(&plant, 1e-3)
                } else {
                    gate.input
                };
                plant.step(&inp, 1e-3);
                let f = plant.ft.measure(&plant.f_ee);
                fill_state(&mut plant, &mut state, &f);
            }
        });
        assert_eq!(n, 0, "{mode:?}: {n} allocations in 300 plant cycles");
        assert!(plant.is_finite());
    }
}
