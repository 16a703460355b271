//! Which channels a deployment has, and the recorded sample: one variant per payload type.

use iceoryx2::prelude::ZeroCopySend;
use tandem_ipc::names::LinkEnd;
use tandem_ipc::{
    ControlRequest, DeviceDescriptor, GroundTruth, JointCommand, JointState, PlantTruth,
    ServiceNames, Status, TaskPacket,
};
use tandem_runtime::ports::ChannelKind;
use tandem_runtime::DeploymentConfig;

/// A received sample, copied out of shared memory.
// Sized by its largest variant on purpose: entries travel through a preallocated queue, and
// boxing the descriptor would allocate per sample.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
pub enum Payload {
    State(JointState),
    Command(JointCommand),
    Descriptor(DeviceDescriptor),
    Truth(GroundTruth),
    TruthVector(PlantTruth),
    Task(TaskPacket),
    Status(Status),
    Control(ControlRequest),
}

impl Payload {
    /// The payload's header.
    pub fn header(&self) -> &tandem_ipc::Header {
        match self {
            Payload::State(p) => &p.header,
            Payload::Command(p) => &p.header,
            Payload::Descriptor(p) => &p.header,
            Payload::Truth(p) => &p.header,
            Payload::TruthVector(p) => &p.header,
            Payload::Task(p) => &p.header,
            Payload::Status(p) => &p.header,
            Payload::Control(p) => &p.header,
        }
    }
}

/// One queue entry: which channel, when it was received, what.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Index into the recorder's channel list.
    pub channel: u16,
    /// Recorder's clock at reception, ns (same time base as the sender stamps).
    pub recv_ns: u64,
    pub payload: Payload,
}

/// Payload type of a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PayloadKind {
    State,
    Command,
    Descriptor,
    Truth,
    /// A non-WMM plant's truth vector.
    TruthVector,
    Task,
    Status,
    Control,
}

impl PayloadKind {
    /// The iceoryx2 type name (versioned), used as the MCAP schema name: the payload type's
    /// own `ZeroCopySend::type_name()`, so the recorder can never disagree with the wire.
    pub fn type_name(self) -> &'static str {
        // SAFETY: `type_name` only reads the name the derive attached to the type.
        unsafe {
            match self {
                PayloadKind::State => JointState::type_name(),
                PayloadKind::Command => JointCommand::type_name(),
                PayloadKind::Descriptor => DeviceDescriptor::type_name(),
                PayloadKind::Truth => GroundTruth::type_name(),
                PayloadKind::TruthVector => PlantTruth::type_name(),
                PayloadKind::Task => TaskPacket::type_name(),
                PayloadKind::Status => Status::type_name(),
                PayloadKind::Control => ControlRequest::type_name(),
            }
        }
    }
}

/// One channel to record.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    /// Full service name, the MCAP topic (`tandem/<deployment>/plant/wmm/state`).
    pub topic: String,
    pub payload: PayloadKind,
    /// QoS class the channel is opened with (must match the publishers').
    pub qos: ChannelKind,
    /// Nominal rate of each publisher, Hz (`None`: sporadic).
    pub rate_hz: Option<f64>,
}

/// Every publish-subscribe channel of a deployment: device states, commands and descriptors,
/// every plant's and its ground truth, both ends of every link (before and after the relay),
/// status and control.
pub fn deployment_channels(
    dep: &DeploymentConfig,
) -> Result<Vec<ChannelSpec>, tandem_runtime::Error> {
    let dn = tandem_ipc::DeploymentName::new(&dep.name)?;
    let n = ServiceNames::new(dn);
    let e = |r: Result<iceoryx2::prelude::ServiceName, tandem_ipc::NameError>| {
        r.map(|s| s.as_str().to_owned())
    };
    let cycle = Some(dep.rate_hz);
    let ch = |topic, payload, qos, rate_hz| ChannelSpec {
        topic,
        payload,
        qos,
        rate_hz,
    };
    let mut v = Vec::new();
    for d in &dep.devices {
        v.push(ch(
            e(n.device_state(&d.name))?,
            PayloadKind::State,
            ChannelKind::State,
            cycle,
        ));
        v.push(ch(
            e(n.device_command(&d.name))?,
            PayloadKind::Command,
            ChannelKind::Command,
            cycle,
        ));
        v.push(ch(
            e(n.device_descriptor(&d.name))?,
            PayloadKind::Descriptor,
            ChannelKind::Latched,
            None,
        ));
    }
    for p in &dep.plants {
        v.push(ch(
            e(n.plant_state(&p.name))?,
            PayloadKind::State,
            ChannelKind::State,
            cycle,
        ));
        v.push(ch(
            e(n.plant_command(&p.name))?,
            PayloadKind::Command,
            ChannelKind::Command,
            cycle,
        ));
        v.push(ch(
            e(n.plant_descriptor(&p.name))?,
            PayloadKind::Descriptor,
            ChannelKind::Latched,
            None,
        ));
        v.push(ch(
            e(n.plant_truth(&p.name))?,
            if p.publishes_wmm_truth() {
                PayloadKind::Truth
            } else {
                PayloadKind::TruthVector
            },
            ChannelKind::Stream,
            cycle,
        ));
        // seed 003's controller telemetry (estimates) on `plant/<p>-law/truth`
        if p.model == "dual-arm" {
            v.push(ch(
                e(n.plant_truth(&format!("{}-law", p.name)))?,
                PayloadKind::TruthVector,
                ChannelKind::Stream,
                cycle,
            ));
        }
    }
    for l in &dep.links {
        for end in [LinkEnd::Tx, LinkEnd::Rx] {
            v.push(ch(
                e(n.link(&l.name, end))?,
                PayloadKind::Task,
                ChannelKind::Stream,
                cycle,
            ));
        }
    }
    // ~10 Hz from each of many publishers: no single nominal rate
    v.push(ch(
        e(n.status())?,
        PayloadKind::Status,
        ChannelKind::Shared,
        None,
    ));
    v.push(ch(
        e(n.control())?,
        PayloadKind::Control,
        ChannelKind::Shared,
        None,
    ));
    Ok(v)
}
