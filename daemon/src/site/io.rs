//! What a site hands its role controller each cycle, and what it takes back: the generic
//! inputs and outputs every scheme's controllers are written against. Endpoints are ordered as
//! the role declares them ([`crate::scheme::RoleSpec`]): devices by input name, plants and links
//! in slot order. Everything is fixed-size, so a cycle never allocates.

use tandem_ipc::{command_mode, JointState, TaskPacket, MAX_JOINTS};
use tandem_runtime::topology::{MAX_SITE_DEVICES, MAX_SITE_LINKS, MAX_SITE_PLANTS};

/// The latest accepted state of one device or plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointIn {
    /// Whether the slot is served at this site (the deployment file names an endpoint for it).
    pub present: bool,
    /// Fresh and valid this cycle.
    pub fresh: bool,
    /// The state (positions, velocities, wrench, base pose) as published.
    pub state: JointState,
}

impl Default for JointIn {
    fn default() -> Self {
        Self {
            present: false,
            fresh: false,
            state: JointState::zeroed(),
        }
    }
}

/// The latest accepted packet of one incoming link.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkIn {
    pub present: bool,
    /// Within the link's budget (configured delay + `watchdog.teleop_margin_ms`).
    pub fresh: bool,
    pub packet: TaskPacket,
}

/// One site cycle's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SiteIn {
    /// Time since the site's first cycle, s.
    pub t_s: f64,
    /// This cycle's period, s.
    pub dt_s: f64,
    pub devices: [JointIn; MAX_SITE_DEVICES],
    pub plants: [JointIn; MAX_SITE_PLANTS],
    pub links: [LinkIn; MAX_SITE_LINKS],
}

/// One joint command as the controller means it; the site conditions it (finite, limited by
/// the endpoint's descriptor) and gates it by the lifecycle before it leaves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointOut {
    /// One of [`command_mode`].
    pub mode: u32,
    /// In `MIXED` mode: joints `0..mixed_split` follow `velocity`, the rest `torque`.
    pub mixed_split: u32,
    pub torque: [f64; MAX_JOINTS],
    pub velocity: [f64; MAX_JOINTS],
}

impl Default for JointOut {
    fn default() -> Self {
        Self {
            mode: command_mode::TORQUE,
            mixed_split: 0,
            torque: [0.0; MAX_JOINTS],
            velocity: [0.0; MAX_JOINTS],
        }
    }
}

/// One site cycle's outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SiteOut {
    pub devices: [JointOut; MAX_SITE_DEVICES],
    pub plants: [JointOut; MAX_SITE_PLANTS],
    /// Packets towards the other sites, one per outgoing link slot (header set by the site).
    pub links: [TaskPacket; MAX_SITE_LINKS],
}
