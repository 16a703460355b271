//! What the main job did: the task's outcome at the end of `tandem up`, one line per task, each
//! scheme its own lines.
//!
//! - **seed000**: the door (largest angle against the scenario's `success_door_angle_deg`,
//!   latch, grasps, platform–obstacle collisions) from the plant's exit summary, and each
//!   task's error, measured live the way `tandem report` measures it from a recording: at every
//!   robot packet, k_p1 x_1lo (the operator's newest packet by sender stamp, held) against
//!   x_ee, k_f1 f_1h against f_ee, k_p2 x_2lo against x_mp ([`Seed000Errors`]). An observer
//!   thread of `tandem up` subscribes the two `teleop/<link>/tx` channels over iceoryx2 (a
//!   process outside the cycles, like the recorder; nothing in the loops changes).
//! - **seed001**: the ball's closest approach to each mid-point, from the virtual
//!   environment's exit summary.
//! - **seed003**: the grasp (held or torn), the tip contact, and the internal and contact forces
//!   at the end against the paper's λ_Id = 20 N and λ_td = 15 N, from the dual-arm plant's
//!   summary.
//! - **joint-pd**: the plant's door figures when it drives the WMM.

use crate::report::seed000::{scales_of, Topics};
use crate::summary::Summary;
use serde::Serialize;
use std::collections::VecDeque;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;
use tandem_ipc::names::LinkEnd;
use tandem_ipc::TaskPacket;
use tandem_runtime::ports::{drain, ChannelKind, Ports, Sub};
use tandem_runtime::DeploymentConfig;

/// One line of the outcome.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct OutcomeLine {
    pub scheme: String,
    /// `door`, `primary (EE)`, `ball`, …
    pub task: String,
    pub text: String,
}

/// Running maximum and RMS of an error norm.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct ErrorStat {
    pub samples: u64,
    pub max: f64,
    pub rms: f64,
    #[serde(skip)]
    sum_sq: f64,
}

impl ErrorStat {
    /// Adds one error (a non-finite one is not counted).
    pub fn add(&mut self, e: f64) {
        if e.is_finite() {
            self.samples += 1;
            self.max = self.max.max(e);
            self.sum_sq += e * e;
            self.rms = (self.sum_sq / self.samples as f64).sqrt();
        }
    }
}

/// The seed-000 task errors of a run, measured as `tandem report` measures them.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct Seed000Errors {
    /// |k_p1 x_1lo − x_ee|, m.
    pub primary: ErrorStat,
    /// |k_f1 f_1h − f_ee|, N.
    pub force: ErrorStat,
    /// |k_p2 x_2lo − x_mp|, m.
    pub secondary: ErrorStat,
    /// Packets the observer received from the operator and the robot site.
    pub operator_packets: u64,
    pub robot_packets: u64,
    /// Packets lost to the observer (sequence gaps: its buffer overflowed).
    pub missed: u64,
}

/// Operator packets kept to pair with later robot packets (≥ 2 polls at 1 kHz).
const HELD: usize = 256;

fn dist(a: &[f64], b: &[f64], k: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(k.iter().chain(std::iter::repeat(&1.0)))
        .map(|((a, b), k)| (k * a - b).powi(2))
        .sum::<f64>()
        .sqrt()
}

impl Seed000Errors {
    /// Pairs each robot packet with the newest operator packet stamped at or before it (the
    /// report's held reference); robot packets newer than every operator packet wait in
    /// `robot` for the next call.
    fn fold(
        &mut self,
        ops: &mut VecDeque<TaskPacket>,
        robot: &mut VecDeque<TaskPacket>,
        k: &[Vec<f64>; 3],
    ) {
        let newest_op = ops.back().map_or(0, |p| p.header.stamp_ns);
        while let Some(r) = robot.front().copied() {
            if r.header.stamp_ns > newest_op {
                break;
            }
            robot.pop_front();
            while ops.len() > 1 && ops[1].header.stamp_ns <= r.header.stamp_ns {
                ops.pop_front();
            }
            let Some(o) = ops.front() else { break };
            if o.header.stamp_ns > r.header.stamp_ns {
                continue;
            }
            let (oc, rc) = (&o.channels, &r.channels);
            if o.channel_count >= 1 && r.channel_count >= 1 && oc[0].dim >= 3 && rc[0].dim >= 3 {
                self.primary.add(dist(&oc[0].x[..3], &rc[0].x[..3], &k[0]));
                self.force.add(dist(&oc[0].f[..3], &rc[0].f[..3], &k[1]));
            }
            if o.channel_count >= 2 && r.channel_count >= 2 && oc[1].dim >= 2 && rc[1].dim >= 2 {
                self.secondary
                    .add(dist(&oc[1].x[..2], &rc[1].x[..2], &k[2]));
            }
        }
    }
}

/// The live part of the outcome: a thread of `tandem up` that subscribes what the schemes'
/// outcomes measure, until [`Observer::finish`]; or, for a run hosted in `up`'s own thread
/// ([`crate::hosted`]), the same subscriptions drained by that thread between ticks
/// ([`Observer::poll`]), so a run faster than the thread's 2-ms polls misses nothing.
pub struct Observer {
    done: Arc<AtomicBool>,
    handle: Option<JoinHandle<Option<Seed000Errors>>>,
    inline: Option<Box<Watch>>,
}

/// The subscriptions and the errors folded so far.
struct Watch {
    ports: Ports,
    op: Sub<TaskPacket>,
    robot: Sub<TaskPacket>,
    k: [Vec<f64>; 3],
    e: Seed000Errors,
    ops: VecDeque<TaskPacket>,
    rob: VecDeque<TaskPacket>,
    op_seq: Option<u64>,
    robot_seq: Option<u64>,
}

impl Watch {
    /// Opens the subscriptions of `dep`'s operator and robot links (`None`: nothing to observe).
    fn open(dep: &DeploymentConfig, dir: &Path) -> Option<Self> {
        let (topics, operator, _) = Topics::of(dep)?;
        let operator = operator?;
        let s = scales_of(dep, dir, Some(operator), &mut Vec::new());
        let ports = Ports::open(&dep.name, &format!("tandem-up-{}", std::process::id())).ok()?;
        let sub = |link: &str| -> Option<Sub<TaskPacket>> {
            let n = ports.names.link(link, LinkEnd::Tx).ok()?;
            ports.recorder_subscriber(&n, ChannelKind::Stream).ok()
        };
        let (op, robot) = (sub(&topics.links[0])?, sub(&topics.links[1])?);
        Some(Self {
            ports,
            op,
            robot,
            k: [s.k_p1, s.k_f1, s.k_p2],
            e: Seed000Errors::default(),
            ops: VecDeque::with_capacity(HELD),
            rob: VecDeque::with_capacity(HELD),
            op_seq: None,
            robot_seq: None,
        })
    }

    /// Takes what arrived and folds every matched pair in.
    fn poll(&mut self) {
        let e = &mut self.e;
        e.operator_packets += drain(&self.op, |p| {
            take(&mut self.ops, &mut self.op_seq, &mut e.missed, p)
        });
        e.robot_packets += drain(&self.robot, |p| {
            take(&mut self.rob, &mut self.robot_seq, &mut e.missed, p)
        });
        e.fold(&mut self.ops, &mut self.rob, &self.k);
    }

    fn finish(self) -> Seed000Errors {
        let Self {
            ports,
            op,
            robot,
            e,
            ..
        } = self;
        drop((op, robot, ports));
        e
    }
}

impl Observer {
    /// Starts observing `dep` on a thread of its own (nothing to observe: no thread). Call
    /// before the processes start, so the first packets are seen.
    pub fn start(dep: &DeploymentConfig, dir: &Path) -> Self {
        let done = Arc::new(AtomicBool::new(false));
        let (dep, dir) = (dep.clone(), dir.to_path_buf());
        let stop = Arc::clone(&done);
        // iceoryx2 ports stay on the thread that opened them: opened there, and the start
        // waits until they are (so the first packets are seen)
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let handle = std::thread::Builder::new()
            .name("outcome".into())
            .spawn(move || {
                let watch = Watch::open(&dep, &dir);
                let _ = ready_tx.send(watch.is_some());
                let mut w = watch?;
                while !stop.load(Ordering::Relaxed) {
                    w.poll();
                    std::thread::sleep(Duration::from_millis(2));
                }
                w.poll();
                Some(w.finish())
            })
            .ok()
            .and_then(|h| ready_rx.recv().ok().filter(|ok| *ok).map(|_| h));
        Self {
            done,
            handle,
            inline: None,
        }
    }

    /// Observes `dep` on the calling thread, which calls [`Observer::poll`] often enough
    /// (within 128 packets).
    pub fn inline(dep: &DeploymentConfig, dir: &Path) -> Self {
        Self {
            done: Arc::new(AtomicBool::new(false)),
            handle: None,
            inline: Watch::open(dep, dir).map(Box::new),
        }
    }

    /// An inline observer's drain (a threaded one's is its thread's).
    pub fn poll(&mut self) {
        if let Some(w) = self.inline.as_mut() {
            w.poll();
        }
    }

    /// Stops observing (its iceoryx2 node is gone when this returns).
    pub fn finish(mut self) -> Option<Seed000Errors> {
        if let Some(mut w) = self.inline.take() {
            w.poll();
            return Some(w.finish());
        }
        self.done.store(true, Ordering::Relaxed);
        self.handle.take()?.join().ok().flatten()
    }
}

impl Drop for Observer {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// Queues a valid packet (the oldest goes when full), counting sequence gaps in `missed`.
fn take(q: &mut VecDeque<TaskPacket>, last: &mut Option<u64>, missed: &mut u64, p: &TaskPacket) {
    if !p.header.is_valid() {
        return;
    }
    if let Some(l) = *last {
        *missed += p.header.seq.saturating_sub(l + 1);
    }
    *last = Some(p.header.seq);
    if q.len() == HELD {
        q.pop_front();
    }
    q.push_back(*p);
}

/// The outcome lines of a finished run: one per task, by each site's scheme.
pub fn lines(
    dep: &DeploymentConfig,
    dir: &Path,
    summaries: &[Option<&Summary>],
    seed000: Option<&Seed000Errors>,
) -> Vec<OutcomeLine> {
    let mut schemes: Vec<&str> = Vec::new();
    for s in &dep.sites {
        if let Ok((sc, _)) = tandem_daemon::scheme::site_role(dep, s) {
            if !schemes.contains(&sc.name()) {
                schemes.push(sc.name());
            }
        }
    }
    let plants: Vec<&tandem_plant::summary::PlantSummary> = summaries
        .iter()
        .flatten()
        .filter_map(|s| match s {
            Summary::Plant(p) => Some(&p.extra.kind),
            _ => None,
        })
        .collect();
    let mut out = Vec::new();
    let mut line = |scheme: &str, task: &str, text: String| {
        out.push(OutcomeLine {
            scheme: scheme.into(),
            task: task.into(),
            text,
        })
    };
    for scheme in schemes {
        match scheme {
            "seed000" | "joint-pd" => {
                let success = success_angle_deg(dep, dir);
                for p in plants
                    .iter()
                    .filter(|p| p.dual_arm.is_none() && p.virtual_env.is_none())
                {
                    if let Some(t) = door_line(&p.plant, success) {
                        line(scheme, "door", t);
                    }
                }
                if scheme == "seed000" {
                    for (task, t) in seed000.map(seed000_lines).unwrap_or_default() {
                        line(scheme, task, t);
                    }
                }
            }
            "seed001" => {
                for v in plants.iter().filter_map(|p| p.virtual_env.as_ref()) {
                    line(scheme, "ball", ball_line(v));
                }
            }
            "seed003" => {
                for d in plants.iter().filter_map(|p| p.dual_arm.as_ref()) {
                    line(scheme, "object", object_line(d));
                }
            }
            _ => {}
        }
    }
    out
}

fn success_angle_deg(dep: &DeploymentConfig, dir: &Path) -> Option<f64> {
    let (scenario, _) = dep.resolved_scenario(dir).ok()?;
    scenario.get("success_door_angle_deg")?.as_float()
}

/// The door line; `None` for a run without a door task (no success angle, door never moved).
fn door_line(p: &tandem_plant::summary::PlantFigures, success_deg: Option<f64>) -> Option<String> {
    let max = p.door_angle_max_rad.to_degrees();
    if success_deg.is_none() && max < 0.1 {
        return None;
    }
    let verdict = match success_deg {
        Some(s) if max >= s => format!(" (success angle {s:.1}°: reached)"),
        Some(s) => format!(" (success angle {s:.1}°: NOT reached)"),
        None => String::new(),
    };
    Some(format!(
        "door opened to {max:.1}°{verdict}, {}, handle grasped {}×, {} platform–obstacle collision{}",
        if p.door_latched { "still latched" } else { "unlatched" },
        p.grasps,
        p.collisions,
        if p.collisions == 1 { "" } else { "s" }
    ))
}

fn seed000_lines(e: &Seed000Errors) -> Vec<(&'static str, String)> {
    let mut v = Vec::new();
    let missed = if e.missed > 0 {
        format!(", {} packets missed by the observer", e.missed)
    } else {
        String::new()
    };
    if e.primary.samples > 0 {
        v.push((
            "primary (EE)",
            format!(
                "k_p1 x_1lo vs x_ee: max {:.2} mm, RMS {:.2} mm; force k_f1 f_1h vs f_ee: max {:.2} N, RMS {:.2} N ({} samples{missed})",
                e.primary.max * 1e3,
                e.primary.rms * 1e3,
                e.force.max,
                e.force.rms,
                e.primary.samples
            ),
        ));
    }
    if e.secondary.samples > 0 {
        v.push((
            "secondary (MP)",
            format!(
                "k_p2 x_2lo vs x_mp: max {:.2} mm, RMS {:.2} mm ({} samples)",
                e.secondary.max * 1e3,
                e.secondary.rms * 1e3,
                e.secondary.samples
            ),
        ));
    }
    v
}

fn ball_line(v: &tandem_plant::summary::VeFigures) -> String {
    // point 0 is the start; the rest are the mid-points
    let mids: Vec<String> = v
        .closest_approach_m
        .iter()
        .skip(1)
        .map(|d| format!("{:.2}", d * 1e3))
        .collect();
    format!(
        "closest approach to the mid-points {} mm; on path segment {} at the end",
        mids.join(" / "),
        v.segment
    )
}

fn object_line(d: &tandem_plant::summary::DualArmFigures) -> String {
    format!(
        "grasp {}, surface {}, tip in contact {} cycles; at the end λ_I {:.2} N (λ_Id 20 N), λ_t {:.2} N (λ_td 15 N); closure residual max {:.2e} m",
        if d.torn { "TORN (object dropped)" } else { "held" },
        d.surface,
        d.contacts,
        d.lambda_i_n,
        d.lambda_t_n,
        d.max_residual
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet(stamp_ns: u64, x: [f64; 3], f: [f64; 3], mp: [f64; 2]) -> TaskPacket {
        let mut p = TaskPacket::zeroed();
        p.header = tandem_ipc::Header::valid(1, stamp_ns, 1);
        p.channel_count = 2;
        p.channels[0].dim = 3;
        p.channels[0].x[..3].copy_from_slice(&x);
        p.channels[0].f[..3].copy_from_slice(&f);
        p.channels[1].dim = 2;
        p.channels[1].x[..2].copy_from_slice(&mp);
        p
    }

    #[test]
    fn each_robot_packet_meets_the_newest_operator_packet_before_it_scaled() {
        let k = [vec![2.0; 3], vec![0.5; 3], vec![1.0; 2]];
        let mut e = Seed000Errors::default();
        let mut ops: VecDeque<_> = [
            packet(10, [0.1, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 0.0]),
            packet(20, [0.2, 0.0, 0.0], [0.0, 0.0, 0.0], [0.3, 0.0]),
        ]
        .into();
        let mut rob: VecDeque<_> = [
            // before every operator packet: no reference yet, skipped
            packet(5, [9.0, 0.0, 0.0], [0.0; 3], [0.0, 0.0]),
            // held: the packet of 10 → k_p x = 0.2, error 0.1; k_f f = 2, f_ee 1 → 1 N
            packet(15, [0.1, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0]),
            // the packet of 20 → 0.4 vs 0.4: 0; MP 0.3 vs 0: 0.3
            packet(20, [0.4, 0.0, 0.0], [0.0; 3], [0.0, 0.0]),
            // newer than every operator packet: waits
            packet(30, [0.0; 3], [0.0; 3], [0.0, 0.0]),
        ]
        .into();
        e.fold(&mut ops, &mut rob, &k);
        assert_eq!(e.primary.samples, 2);
        assert!((e.primary.max - 0.1).abs() < 1e-12);
        assert!((e.primary.rms - (0.01f64 / 2.0).sqrt()).abs() < 1e-12);
        assert!((e.force.max - 1.0).abs() < 1e-12);
        assert!((e.secondary.max - 0.3).abs() < 1e-12);
        assert_eq!(
            rob.len(),
            1,
            "the packet of 30 waits for a newer operator packet"
        );
        assert_eq!(ops.len(), 1, "only the held packet is kept");
    }

    #[test]
    fn the_door_line_says_whether_the_success_angle_was_reached() {
        let mut p = tandem_plant::summary::PlantFigures {
            door_angle_max_rad: 34.4f64.to_radians(),
            grasps: 1,
            ..Default::default()
        };
        let l = door_line(&p, Some(30.0)).unwrap();
        assert!(
            l.contains("34.4°") && l.contains("reached") && !l.contains("NOT"),
            "{l}"
        );
        assert!(l.contains("0 platform–obstacle collisions"), "{l}");
        p.door_angle_max_rad = 0.2f64.to_radians();
        p.collisions = 1;
        let l = door_line(&p, Some(30.0)).unwrap();
        assert!(l.contains("NOT reached"), "{l}");
        assert!(l.ends_with("1 platform–obstacle collision"), "{l}");
        // a tracking run: no door task
        p.door_angle_max_rad = 0.0;
        assert!(door_line(&p, None).is_none());
    }
}
