//! The plant's exit summary (`extra.plant` of `TANDEM_SUMMARY`): the task's outcome (door,
//! obstacle, grasp), the command gate's counters and its watchdog.

use crate::PlantProcess;
use serde::{Deserialize, Serialize};
use tandem_runtime::watchdog::CommandWatchdogSummary;

/// A plant's summary: `ProcessSummary<PlantSummary>`.
pub type Summary = tandem_runtime::ProcessSummary<PlantSummary>;

/// The plant kind's figures of the exit summary.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlantSummary {
    /// The plant's gate and watchdog, and the WMM's task figures (zero for other models).
    pub plant: PlantFigures,
    /// The seed-003 dual arm's figures (model `dual-arm` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dual_arm: Option<DualArmFigures>,
    /// The seed-001 virtual environment's figures (model `virtual-env` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub virtual_env: Option<VeFigures>,
}

/// What the `virtual-env` plant reports at exit, besides its gate in [`PlantFigures`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct VeFigures {
    /// Closest approach of the ball to each path point (start, mid-points), m.
    pub closest_approach_m: Vec<f64>,
    /// The path points, m.
    pub points: Vec<[f64; 3]>,
    /// Path segment the ball is on at the end.
    pub segment: usize,
    /// Ball position at the end, m.
    pub final_ball_m: [f64; 3],
}

/// What the `dual-arm` plant reports at exit, besides its gate in [`PlantFigures`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DualArmFigures {
    /// Surface of the run (`none`, `flat`, `curved`).
    pub surface: String,
    /// The grasp tore (object dropped).
    pub torn: bool,
    /// Cycles with tip contact.
    pub contacts: u64,
    /// Largest closure-constraint residual, m.
    pub max_residual: f64,
    /// Internal and contact force at the end, N.
    pub lambda_i_n: f64,
    pub lambda_t_n: f64,
    /// Tip pose and object COM at the end (world frame).
    pub final_tip: Vec<f64>,
    pub final_com: Vec<f64>,
}

/// What a plant reports at exit.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlantFigures {
    pub door_angle_rad: f64,
    pub door_angle_max_rad: f64,
    pub door_latched: bool,
    pub collisions: u64,
    pub cycles_in_collision: u64,
    pub max_penetration_m: f64,
    pub grasps: u64,
    pub grasp_releases: u64,
    pub commands_applied: u64,
    pub commands_rejected: u64,
    pub commands_clamped: u64,
    pub safe_entries: u64,
    pub cycles_in_safe: u64,
    pub publish_failures: u64,
    pub watchdog: CommandWatchdogSummary,
    pub max_f_ee_n: f64,
    pub limit_hits: u64,
    pub model_errors: u64,
    pub final_x_ee_m: [f64; 3],
    pub final_mp_pose: [f64; 3],
    pub sim_time_s: f64,
}

impl PlantSummary {
    /// The figures of a plant at the end of its run.
    pub fn of(p: &PlantProcess) -> Self {
        let pl = &p.plant;
        let c = &p.gate.counters;
        Self {
            plant: PlantFigures {
                door_angle_rad: pl.door.angle,
                door_angle_max_rad: pl.max_door_angle,
                door_latched: pl.door.latched,
                collisions: pl.obstacle.collisions,
                cycles_in_collision: pl.obstacle.cycles_in_collision,
                max_penetration_m: pl.obstacle.max_depth_m,
                grasps: pl.grasp.grasps,
                grasp_releases: pl.grasp.releases,
                commands_applied: c.commands_applied,
                commands_rejected: c.commands_rejected,
                commands_clamped: c.commands_clamped,
                safe_entries: c.safe_entries,
                cycles_in_safe: c.cycles_in_safe,
                publish_failures: c.publish_failures,
                watchdog: p.gate.watchdog.summary(p.gate.resume_ratio_max),
                max_f_ee_n: pl.max_force_n,
                limit_hits: pl.limit_hits,
                model_errors: pl.model_errors,
                final_x_ee_m: [pl.x_ee.x, pl.x_ee.y, pl.x_ee.z],
                final_mp_pose: pl.base_pose(),
                sim_time_s: pl.time_s,
            },
            dual_arm: None,
            virtual_env: None,
        }
    }

    /// The figures of a `dual-arm` plant at the end of its run.
    pub fn of_dual_arm(p: &crate::dual_arm_process::DualArmProcess) -> Self {
        let pl = &p.plant;
        let c = &p.gate.counters;
        let (lambda_i_n, lambda_t_n) = pl.lambdas();
        Self {
            plant: PlantFigures {
                commands_applied: c.commands_applied,
                commands_rejected: c.commands_rejected,
                commands_clamped: c.commands_clamped,
                safe_entries: c.safe_entries,
                cycles_in_safe: c.cycles_in_safe,
                publish_failures: c.publish_failures,
                watchdog: p.gate.watchdog.summary(0.0),
                model_errors: pl.model_errors,
                sim_time_s: pl.time_s,
                ..Default::default()
            },
            dual_arm: Some(DualArmFigures {
                surface: pl.cfg.surface.name().to_owned(),
                torn: pl.torn,
                contacts: pl.contacts,
                max_residual: pl.max_residual,
                lambda_i_n,
                lambda_t_n,
                final_tip: pl.tip().as_slice().to_vec(),
                final_com: pl.x_o.as_slice().to_vec(),
            }),
            virtual_env: None,
        }
    }

    /// The figures of a `virtual-env` plant at the end of its run.
    pub fn of_ve(p: &crate::ve::VeProcess) -> Self {
        let c = &p.counters;
        let n = p.ve.params.point_count;
        Self {
            plant: PlantFigures {
                commands_applied: c.commands_applied,
                commands_rejected: c.commands_rejected,
                commands_clamped: c.commands_clamped,
                safe_entries: c.safe_entries,
                cycles_in_safe: c.cycles_in_safe,
                publish_failures: c.publish_failures,
                watchdog: p.watchdog.summary(0.0),
                model_errors: p.ve.model_errors,
                sim_time_s: p.ve.time_s,
                ..Default::default()
            },
            dual_arm: None,
            virtual_env: Some(VeFigures {
                closest_approach_m: p.closest_m[..n].to_vec(),
                points: p.ve.params.points[..n].to_vec(),
                segment: p.ve.segment,
                final_ball_m: [p.ve.ball.x, p.ve.ball.y, p.ve.ball.z],
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_runtime::summary::{round_trip, NoExtra};
    use tandem_runtime::ProcessSummary;

    #[test]
    fn plant_summary_round_trips_with_its_json_keys() {
        let mut f = PlantFigures {
            door_angle_max_rad: 0.6,
            collisions: 2,
            final_mp_pose: [1.0, 2.0, 0.5],
            ..Default::default()
        };
        f.watchdog.liveness.startup_waits = 1;
        f.watchdog.resumes = 1;
        let s = ProcessSummary::<NoExtra>::default().with_kind(PlantSummary {
            plant: f,
            dual_arm: None,
            virtual_env: None,
        });
        assert_eq!(round_trip(&s).unwrap(), s);
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v["extra"]["plant"]["door_angle_max_rad"], 0.6);
        assert_eq!(v["extra"]["plant"]["watchdog"]["startup_waits"], 1);
        assert_eq!(v["extra"]["plant"]["watchdog"]["resumes"], 1);
    }
}
