//! The door-opening task of the default deployment (`config/door-opening-delay.toml`), closed
//! in one process: the two simulated devices with their scripted operators (the shim library),
//! both seed-000 site controllers, the WMM plant with door, obstacle and F/T sensor (the plant
//! library), and a delay line of T1 / T2 cycles between the sites. No transport: the same
//! libraries the processes run, stepped one 1 ms cycle at a time, so the task's outcome is
//! checked deterministically and fast; the cross-process run is `tests/tests/all/door.rs`.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use tandem_daemon::config::{ControllerConfig, TaskFrames};
use tandem_daemon::controller::seed000::{Seed000Operator, Seed000Robot};
use tandem_daemon::controller::{
    OperatorController, OperatorIn, OperatorOut, RobotController, RobotIn, RobotOut,
};
use tandem_ipc::{JointState, TaskPacket};
use tandem_model::gen3::GEN3_EFFORT_LIMITS;
use tandem_model::{Pantograph, Phantom};
use tandem_plant::process::safe_input;
use tandem_plant::{Plant, PlantConfig, PlantInput};
use tandem_runtime::DeploymentConfig;
use tandem_shim::sim::haptic::{HapticModel, PANTOGRAPH_GUESS, PHANTOM_GUESS};
use tandem_shim::sim::scenario::sim_device;
use tandem_shim::sim::{pantograph_info, phantom_info, SimHaptic};
use tandem_shim::Driver;

fn config_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../config")
}

/// A simulated device with the torque limit of its descriptor.
struct Device<M: HapticModel<N>, const N: usize> {
    sim: SimHaptic<M, N>,
    torque_max: [f64; tandem_ipc::MAX_JOINTS],
    state: JointState,
}

impl<M: HapticModel<N>, const N: usize> Device<M, N> {
    fn new(sim: SimHaptic<M, N>) -> Self {
        let d = sim.descriptor();
        Self {
            sim,
            torque_max: d.torque_max,
            state: JointState::zeroed(),
        }
    }
    fn read(&mut self, dt: f64, into: &mut tandem_daemon::controller::DeviceIn) {
        self.sim.read(0, dt, &mut self.state).expect("device model");
        into.dof = N;
        into.q = self.state.q;
        into.qd = self.state.qd;
        into.f_h = self.state.wrench;
        into.fresh = true;
    }
    fn write(&mut self, tau: &[f64; tandem_ipc::MAX_JOINTS]) {
        let mut t = *tau;
        for (x, m) in t.iter_mut().zip(self.torque_max) {
            *x = x.clamp(-m, m);
        }
        self.sim.write(&t).expect("device write");
    }
}

/// What a run reached.
#[derive(Debug, Clone, Copy, Default)]
struct Outcome {
    door_max_deg: f64,
    collisions: u64,
    max_f_ee_n: f64,
    grasped: bool,
    diverged_at_s: Option<f64>,
    /// The scenario's `success_door_angle_deg`.
    success_deg: f64,
    /// Largest |τ − τ_hold|/τ_max of the arm on the first cycle after the fault's hold, τ_hold
    /// the plant's safe input at that moment (what the plant measures on a resume).
    resume_ratio: f64,
    /// Largest change of an arm torque from one cycle to the next, over the second after the
    /// resume, as a fraction of that joint's limit (a blend that only moved the jump shows here).
    resume_step_max: f64,
    /// The robot's task origin (EE, MP) just before the fault, at the end, and its largest
    /// step in one cycle after the resume, m.
    origin_before: Option<([f64; 3], [f64; 2])>,
    origin_end: ([f64; 3], [f64; 2]),
    origin_step_max_m: f64,
}

/// A robot-site fault during the run: at `at_s` the robot controller stops for `hold_s` (the
/// plant holds in its safe state meanwhile); then the same controller is re-activated
/// (a stall) or a new one is built and activated (a kill and restart).
#[derive(Debug, Clone, Copy)]
struct Fault {
    at_s: f64,
    hold_s: f64,
    restart: bool,
    /// The plant restarts too, in its initial pose (what the chaos soak's plant kill does).
    plant_reset: bool,
}

fn origin_of(rob: &Seed000Robot) -> ([f64; 3], [f64; 2]) {
    let (e, m) = rob.origin();
    ([e.x, e.y, e.z], [m.x, m.y])
}

/// Runs the deployment `file` for `seconds`, printing a trace every `trace_s` (0: none); the
/// robot-site controller is re-activated at `reactivate_s` (as after a stale plant sample).
fn run(file: &str, seconds: f64, trace_s: f64, fault: Option<Fault>) -> Outcome {
    let dir = config_dir();
    let dep = DeploymentConfig::load(&dir.join(file)).expect("deployment");
    let (ctl, gains) = ControllerConfig::from_deployment(&dep, Some(&dir)).expect("controller");
    let frames = TaskFrames::from_deployment(&dep, &dir).expect("frames");
    let mut op = Seed000Operator::new(&gains)
        .expect("operator")
        .with_frames(frames);
    let mut rob = Seed000Robot::new(&gains, ctl.robot_options()).expect("robot");
    let dev = |task: &str| {
        dep.devices
            .iter()
            .enumerate()
            .find(|(_, d)| d.task == task)
            .expect("device for task")
    };
    let (i1, d1) = dev("primary");
    let (i2, d2) = dev("secondary");
    let mut phantom = Device::new(
        sim_device(
            Phantom::as_built(),
            phantom_info(&d1.name, dep.rate_hz),
            PHANTOM_GUESS,
            &dep,
            d1,
            i1,
            &dir,
        )
        .expect("phantom"),
    );
    let mut panto = Device::new(
        sim_device(
            Pantograph::default(),
            pantograph_info(&d2.name, dep.rate_hz),
            PANTOGRAPH_GUESS,
            &dep,
            d2,
            i2,
            &dir,
        )
        .expect("pantograph"),
    );
    let mut plant = Plant::new(PlantConfig::for_plant(&dep.plants[0]).expect("plant"));
    let delay = |d: &str| dep.link_delay_ms(d).round() as usize;
    let (t1, t2) = (delay("t1"), delay("t2"));
    let dt = 1.0 / dep.rate_hz;
    let mut to_robot: VecDeque<TaskPacket> = VecDeque::new();
    let mut to_op: VecDeque<TaskPacket> = VecDeque::new();
    let mut oi = OperatorIn::default();
    let mut oo = OperatorOut::default();
    let mut ro = RobotOut::default();
    let mut out = Outcome::default();
    let mut prev_tau = [0.0; 7];
    let n = (seconds / dt).round() as usize;
    let every = (trace_s / dt).round() as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        oi.t_s = t;
        oi.dt_s = dt;
        phantom.read(dt, &mut oi.devices[0]);
        panto.read(dt, &mut oi.devices[1]);
        oi.robot_fresh = false;
        if to_op.len() > t2 {
            oi.robot = to_op.pop_front().expect("queued");
            oi.robot_fresh = true;
        }
        let f_meas = plant.ft.measure(&plant.f_ee);
        let mut ri = RobotIn {
            t_s: t,
            dt_s: dt,
            q_re: [0.0; 10],
            v_re: [0.0; 11],
            f_ee: [f_meas.x, f_meas.y, f_meas.z],
            plant_fresh: true,
            plant_safe: false,
            plant_seq: 0,
            operator: TaskPacket::zeroed(),
            operator_fresh: false,
        };
        ri.q_re.copy_from_slice(plant.q.as_slice());
        ri.v_re.copy_from_slice(plant.v.as_slice());
        if to_robot.len() > t1 {
            ri.operator = to_robot.pop_front().expect("queued");
            ri.operator_fresh = true;
        }
        if k == 0 {
            op.activate(&oi);
            rob.activate(&ri);
        }
        let held =
            fault.is_some_and(|f| t >= f.at_s - 0.5 * dt && t < f.at_s + f.hold_s - 0.5 * dt);
        let resumed = fault.is_some_and(|f| (t - f.at_s - f.hold_s).abs() < 0.5 * dt);
        if fault.is_some_and(|f| (t - f.at_s).abs() < 0.5 * dt) {
            out.origin_before = Some(origin_of(&rob));
        }
        if resumed {
            // the plant held its safe state until now, and says so in its state; it has
            // published one state per cycle (a restarted plant starts counting again)
            ri.plant_safe = true;
            ri.plant_seq = if fault.is_some_and(|f| f.plant_reset) {
                1
            } else {
                k as u64
            };
            if fault.is_some_and(|f| f.restart) {
                rob = Seed000Robot::new(&gains, ctl.robot_options()).expect("robot");
            }
            if fault.is_some_and(|f| f.plant_reset) {
                plant = Plant::new(PlantConfig::for_plant(&dep.plants[0]).expect("plant"));
                ri.q_re.copy_from_slice(plant.q.as_slice());
                ri.v_re.copy_from_slice(plant.v.as_slice());
            }
            rob.activate(&ri);
        }
        let origin_prev = origin_of(&rob);
        op.step(&oi, &mut oo);
        to_robot.push_back(oo.packet);
        if held {
            // the robot site is silent: the plant holds, the operator site sees no packets
            let hold = safe_input(&plant, dt);
            phantom.write(&oo.torque[0]);
            panto.write(&oo.torque[1]);
            plant.step(&hold, dt);
            continue;
        }
        rob.step(&ri, &mut ro);
        if fault.is_some_and(|f| t > f.at_s + f.hold_s) {
            let o = origin_of(&rob);
            let d = (0..3)
                .map(|i| (o.0[i] - origin_prev.0[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            let dm = (0..2)
                .map(|i| (o.1[i] - origin_prev.1[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            out.origin_step_max_m = out.origin_step_max_m.max(d).max(dm);
        }
        to_op.push_back(ro.packet);
        phantom.write(&oo.torque[0]);
        panto.write(&oo.torque[1]);
        let mut input = PlantInput::default();
        for ((t, &tau), m) in input
            .arm_torque
            .iter_mut()
            .zip(&ro.arm_torque)
            .zip(GEN3_EFFORT_LIMITS)
        {
            *t = tau.clamp(-m, m);
        }
        for i in 0..4 {
            input.wheel_speed[i] = ro.wheel_velocity[i].clamp(-20.0, 20.0);
        }
        if fault.is_some_and(|f| t > f.at_s + f.hold_s && t <= f.at_s + f.hold_s + 1.0) {
            for ((t, p), m) in input
                .arm_torque
                .iter()
                .zip(prev_tau)
                .zip(GEN3_EFFORT_LIMITS)
            {
                out.resume_step_max = out.resume_step_max.max((t - p).abs() / m);
            }
        }
        prev_tau = input.arm_torque;
        if resumed {
            let hold = safe_input(&plant, dt);
            for ((t, h), m) in input
                .arm_torque
                .iter()
                .zip(hold.arm_torque)
                .zip(GEN3_EFFORT_LIMITS)
            {
                out.resume_ratio = out.resume_ratio.max((t - h).abs() / m);
            }
            eprintln!(
                "resume: tau {:.2?} hold {:.2?}",
                input.arm_torque, hold.arm_torque
            );
        }
        plant.step(&input, dt);
        if !plant.is_finite() {
            out.diverged_at_s = Some(t);
            break;
        }
        out.door_max_deg = out.door_max_deg.max(plant.door.angle.to_degrees());
        out.max_f_ee_n = out.max_f_ee_n.max(plant.f_ee.norm());
        out.grasped |= plant.grasp.grasped;
        if every > 0 && k % every == 0 {
            let d = rob.diag;
            let o = op.diag;
            eprintln!(
                "tau fb {:.1?} model {:.1?} scale {:.2}",
                d.arm_tau_feedback.as_slice(),
                d.arm_tau_model.as_slice(),
                d.arm_gain_scale
            );
            eprintln!(
                "t {t:5.1} x1lo {:+.3} {:+.3} {:+.3} | x_ee {:+.3} {:+.3} {:+.3} | x2lo {:+.3} {:+.3} | mp {:+.3} {:+.3} {:+.2} | door {:4.1} f {:5.1} grasp {} coll {} hold {}/{}",
                o.x1.x, o.x1.y, o.x1.z,
                plant.x_ee.x, plant.x_ee.y, plant.x_ee.z,
                o.x2.x, o.x2.y,
                plant.q[0], plant.q[1], plant.q[2],
                plant.door.angle.to_degrees(),
                plant.f_ee.norm(),
                plant.grasp.grasped as u8,
                plant.obstacle.collisions,
                o.holding as u8,
                d.holding as u8,
            );
        }
    }
    out.collisions = plant.obstacle.collisions;
    out.origin_end = origin_of(&rob);
    let (scenario, _) = dep.resolved_scenario(&dir).expect("scenario");
    out.success_deg = scenario
        .get("success_door_angle_deg")
        .and_then(|v| v.as_float())
        .expect("scenario.success_door_angle_deg");
    out
}

/// Simulated seconds of a door run: the yielding operators open the door past the success
/// angle at about 70 s (`config/scenarios/door-opening.toml`: the scripts end at 74 s of the
/// operators' own clocks; measured 30.7° at 70 s, 35.6° at 80 s in a release run), so 85 s
/// leaves 15 s of margin.
const DOOR_S: f64 = 85.0;

fn check(r: &Outcome) {
    eprintln!("{r:?}");
    assert_eq!(r.diverged_at_s, None);
    assert!(r.grasped, "{r:?}");
    assert_eq!(r.collisions, 0, "{r:?}");
    assert!(r.door_max_deg > r.success_deg, "{r:?}");
}

/// The default deployment (T1 = 50 ms, T2 = 70 ms) opens the door past the scenario's success
/// angle without an MP–obstacle collision, and the EE grasped the handle.
#[test]
fn door_opens_without_collision_with_delay() {
    check(&run("door-opening-delay.toml", DOOR_S, 1.0, None));
}

/// The same without delay (`config/door-opening.toml`).
#[test]
fn door_opens_without_collision_without_delay() {
    check(&run("door-opening.toml", DOOR_S, 0.0, None));
}

/// A robot-site re-activation mid-sidestep (what a stale plant sample causes) keeps the task
/// origin: the MP does not end up offset from the operator's command and the task succeeds.
#[test]
fn robot_reactivation_mid_task_keeps_the_origin() {
    let f = Fault {
        at_s: 14.0,
        hold_s: 0.0,
        restart: false,
        plant_reset: false,
    };
    check(&run("door-opening-delay.toml", DOOR_S, 0.0, Some(f)));
}

/// A stall of the robot site (hold 0.3 s, then re-activation of the same law) and a kill and
/// restart (a new law) mid-task: the first torque after the hold stays within a quarter of each
/// joint's limit of the plant's safe hold (what `tests/tests/all/faults.rs` measures across
/// processes), and the task still succeeds.
#[test]
fn robot_stall_and_restart_resume_without_a_torque_jump() {
    for restart in [false, true] {
        let f = Fault {
            at_s: 14.0,
            hold_s: 0.3,
            restart,
            plant_reset: false,
        };
        let r = run("door-opening-delay.toml", DOOR_S, 0.0, Some(f));
        eprintln!("restart {restart}: {r:?}");
        assert!(r.resume_ratio <= 0.25, "restart {restart}: {r:?}");
        check(&r);
        if !restart {
            // the re-indexed origin walked back: the task's correspondence is the first one
            assert_eq!(Some(r.origin_end), r.origin_before, "{r:?}");
        }
    }
}

/// The plant restarted mid-task in its initial pose while the robot site kept running (the
/// chaos soak's plant kill): the law re-activates, the origin re-indexes against the operators'
/// packets so that the coupling error is zero (before, the first torques were 1.35–1.75 of the
/// limits; here 0.47 without the re-indexing, 0.23 with it: what is left is the operators' own
/// motion at that moment), and walks back to the task's correspondence at `REINDEX_RETURN_M_S`
/// at most. No task outcome is asserted: the restarted plant's door is shut again and its MP
/// walks back across the obstacle's corner (a plant that forgets the world is not a task).
#[test]
fn plant_restarted_in_another_pose_resumes_without_a_torque_jump() {
    // at the handle (the MP 0.6 m from its start): the restarted plant is that far from the
    // operators' correspondence; 22 s more give the origin time to walk back
    let f = Fault {
        at_s: 35.0,
        hold_s: 1.0,
        restart: false,
        plant_reset: true,
    };
    let r = run("door-opening-delay.toml", 57.0, 0.0, Some(f));
    eprintln!("{r:?}");
    assert_eq!(r.diverged_at_s, None);
    assert!(r.resume_ratio <= 0.25, "{r:?}");
    let bound = tandem_daemon::controller::seed000::REINDEX_RETURN_M_S * 1e-3;
    assert!(r.origin_step_max_m > 0.0, "the origin moved back: {r:?}");
    assert!(r.origin_step_max_m <= bound * (1.0 + 1e-9), "{r:?}");
    assert_eq!(
        Some(r.origin_end),
        r.origin_before,
        "back to the first correspondence: {r:?}"
    );
}

/// While the operator pushes the door (50 s, about 13° open): a stall of the robot site (1 s, the plant holds
/// gravity in its safe state), a plant restarted in its initial pose, and a robot site
/// restarted (a new law, first activated on a plant that ran 51 s). Before the resume blend
/// (`RESUME_BLEND_S`) the first command after the first two stood 0.70 and 0.88 of a joint's
/// limit off the plant's hold, because the law's force term (61) asked for the push at once. With the
/// blend it starts at the hold and rises over 0.5 s: no cycle-to-cycle step above 2 % of a limit,
/// and after the stall the door still opens.
#[test]
fn resuming_mid_push_blends_from_the_plants_hold() {
    for (restart, plant_reset) in [(false, false), (false, true), (true, false)] {
        let f = Fault {
            at_s: 50.0,
            hold_s: 1.0,
            restart,
            plant_reset,
        };
        let r = run("door-opening-delay.toml", DOOR_S, 0.0, Some(f));
        eprintln!("restart {restart}, plant reset {plant_reset}: {r:?}");
        assert_eq!(r.diverged_at_s, None, "{r:?}");
        assert!(r.resume_ratio <= 0.05, "plant reset {plant_reset}: {r:?}");
        assert!(
            r.resume_step_max <= 0.02,
            "plant reset {plant_reset}: {r:?}"
        );
        if !plant_reset && !restart {
            // (a restarted plant starts over with the door shut and the robot at its start,
            // which the scripted operators do not repeat; a restarted site takes the pose it
            // finds as its new origin, so the scripted push ends short of the success angle)
            assert!(r.door_max_deg >= r.success_deg, "{r:?}");
            assert_eq!(r.collisions, 0, "{r:?}");
        }
    }
}
