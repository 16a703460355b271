//! One teleoperation task at the operator site: a device, its task's site law and what it holds.

use nalgebra::{SMatrix, SVector};
use tandem_ipc::TaskSignal;

use super::device::{DeviceKin, LocalJoint};
use super::wire::{packet_in, signal_out};
use crate::laws::adaptive::{AdaptiveConfig, AdaptiveInput};
use crate::laws::force_filter::FilteredForce;
use crate::laws::teleop_primary::{
    PointMeasurement, SitePacket, TeleopGains, TeleopSiteInput, TeleopSiteOutput,
};
use crate::laws::teleop_site::{SiteEquation, TeleopSite};
use crate::laws::{Law, LawError};

/// The per-task state of the operator site (primary: Phantom ↔ EE with (60), secondary:
/// pantograph ↔ MP with (48d)): the task's gains, its site law `E` and that law's last output,
/// the device's joint controller, the task origin and the robot packet in use.
#[derive(Debug, Clone, Copy)]
pub(super) struct TaskChannel<E, const N: usize, const P: usize> {
    pub gains: TeleopGains<N>,
    pub law: TeleopSite<E, N>,
    pub joint: LocalJoint<N, P>,
    /// The device's FK position at the first activation (task origin, see the module doc).
    pub offset: SVector<f64, N>,
    /// The robot packet this cycle: the last fresh one, held on a link loss.
    pub hold: SitePacket<N>,
    pub out: TeleopSiteOutput<N>,
}

impl<E, const N: usize, const P: usize> TaskChannel<E, N, P>
where
    E: SiteEquation<N, Input = TeleopSiteInput<N>>,
{
    pub fn new(gains: TeleopGains<N>, law: TeleopSite<E, N>, joint: LocalJoint<N, P>) -> Self {
        Self {
            gains,
            law,
            joint,
            offset: SVector::zeros(),
            hold: SitePacket::default(),
            out: TeleopSiteOutput::default(),
        }
    }

    /// New gains (validated by the caller): the law and the joint controller keep their states;
    /// the guard's 𝒦 follows the law's.
    pub fn configure(
        &mut self,
        gains: &TeleopGains<N>,
        joint: &AdaptiveConfig<N, P>,
    ) -> Result<(), LawError> {
        self.law.configure(gains)?;
        self.joint.law.configure(joint)?;
        // the discrete-time guard scales the law's 𝒦ρ: it must see the same 𝒦
        self.joint.k_gain = joint.k_gain;
        self.gains = *gains;
        Ok(())
    }

    /// Restarts the filters at `own`, the adaptive law from θ̂, and drops the held packet.
    pub fn activate(&mut self, own: PointMeasurement<N>) {
        self.law.activate(&TeleopSiteInput {
            own,
            remote: SitePacket::default(),
        });
        self.joint.law.activate(&AdaptiveInput::default());
        self.hold = SitePacket::default();
    }

    /// The robot packet to use this cycle: the fresh `packet`, or the held one with x̃̇ = 0 (if
    /// none was ever received since activation: k_p·x of the own device `x`, i.e. no pull).
    pub fn hold_remote(
        &mut self,
        packet: &TaskSignal,
        fresh: bool,
        was_fresh: bool,
        have_robot: bool,
        x: &SVector<f64, N>,
    ) {
        if fresh {
            self.hold = packet_in::<N>(packet);
        } else {
            if was_fresh || !have_robot {
                if !have_robot {
                    self.hold.kin.x_m = self.gains.k_p.component_mul(x);
                    self.hold.force = FilteredForce::default();
                }
                self.hold.kin.xdot_m_s = SVector::zeros();
            }
            self.hold.kin.xddot_m_s2 = SVector::zeros();
        }
    }

    /// One cycle of the task: the site law with the device's measurement `k` and the packet in
    /// use, then the device's joint controller → joint torques.
    pub fn step(
        &mut self,
        dt: f64,
        k: &DeviceKin<N>,
        m: &SMatrix<f64, N, N>,
        sigma: f64,
        regressor: impl Fn(&SVector<f64, N>, &SVector<f64, N>) -> Option<SMatrix<f64, N, P>>,
    ) -> SVector<f64, N> {
        let own = PointMeasurement {
            x_m: k.x,
            xdot_m_s: k.j * k.qd,
            f_n: k.f,
        };
        self.law.step(
            dt,
            &TeleopSiteInput {
                own,
                remote: self.hold,
            },
            &mut self.out,
        );
        self.joint.torque(dt, k, m, sigma, &self.out, regressor)
    }

    /// The packet channel to send to the robot site.
    pub fn signal(&self) -> TaskSignal {
        signal_out(&self.out.packet.kin, &self.out.packet.force.f_n)
    }
}
