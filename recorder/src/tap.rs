//! The real-time side: one subscriber per channel, drained every cycle into the preallocated
//! queue. A full queue drops the sample and counts it against its channel: never silent. On the
//! stepped clock ([`Backpressure::Wait`]) a full queue instead holds the recorder's tick until
//! the writer made room: simulated time has no deadline, so the recording stays complete.

use crate::channels::{ChannelSpec, Entry, Payload, PayloadKind};
use crossbeam::queue::ArrayQueue;
use tandem_ipc::{
    ControlRequest, DeviceDescriptor, GroundTruth, JointCommand, JointState, PlantTruth, Status,
    TaskPacket,
};
use tandem_runtime::ports::{drain, Ports, Sub};

/// Per-channel counters kept by the loop.
#[derive(Debug, Clone, Default)]
pub struct TapCounters {
    pub received: Vec<u64>,
    pub queue_drops: Vec<u64>,
}

/// What a full queue does to a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backpressure {
    /// Drop it and count it (the wall clock: the cycle must not wait).
    Drop,
    /// Wait for room, up to [`WAIT_LIMIT`], then drop and count it (the stepped clock).
    Wait,
}

/// Longest wait for room in the queue with [`Backpressure::Wait`] (a stuck writer).
pub const WAIT_LIMIT: std::time::Duration = std::time::Duration::from_secs(5);

/// Pushes `e`, applying `bp` when the queue is full; false if the sample was dropped.
fn push(queue: &ArrayQueue<Entry>, mut e: Entry, bp: Backpressure) -> bool {
    let mut since: Option<std::time::Instant> = None;
    loop {
        match queue.push(e) {
            Ok(()) => return true,
            Err(back) => {
                if bp == Backpressure::Drop {
                    return false;
                }
                let t = *since.get_or_insert_with(std::time::Instant::now);
                if t.elapsed() > WAIT_LIMIT {
                    return false;
                }
                e = back;
                std::thread::sleep(std::time::Duration::from_micros(100));
            }
        }
    }
}

/// A channel's subscriber, type-erased.
pub trait Tap {
    /// Moves every pending sample into `queue`; returns how many were received. No allocation.
    fn drain_into(
        &mut self,
        now_ns: u64,
        queue: &ArrayQueue<Entry>,
        bp: Backpressure,
        c: &mut TapCounters,
    ) -> u64;
}

struct Typed<T: core::fmt::Debug + Copy + iceoryx2::prelude::ZeroCopySend + 'static> {
    channel: u16,
    sub: Sub<T>,
    wrap: fn(T) -> Payload,
}

impl<T: core::fmt::Debug + Copy + iceoryx2::prelude::ZeroCopySend + 'static> Tap for Typed<T> {
    fn drain_into(
        &mut self,
        now_ns: u64,
        queue: &ArrayQueue<Entry>,
        bp: Backpressure,
        c: &mut TapCounters,
    ) -> u64 {
        let (ch, wrap) = (self.channel, self.wrap);
        let i = ch as usize;
        let mut drops = 0;
        let n = drain(&self.sub, |s| {
            let e = Entry {
                channel: ch,
                recv_ns: now_ns,
                payload: wrap(*s),
            };
            if !push(queue, e, bp) {
                drops += 1;
            }
        });
        c.received[i] += n;
        c.queue_drops[i] += drops;
        n
    }
}

fn typed<T: core::fmt::Debug + Copy + iceoryx2::prelude::ZeroCopySend + 'static>(
    ports: &Ports,
    channel: u16,
    spec: &ChannelSpec,
    wrap: fn(T) -> Payload,
) -> Result<Box<dyn Tap>, tandem_runtime::Error> {
    let name = iceoryx2::prelude::ServiceName::new(&spec.topic).map_err(|e| format!("{e:?}"))?;
    let sub = ports.recorder_subscriber::<T>(&name, spec.qos)?;
    Ok(Box::new(Typed { channel, sub, wrap }))
}

/// Opens a recording subscriber for every spec (index = channel id).
pub fn open_all(
    ports: &Ports,
    specs: &[ChannelSpec],
) -> Result<Vec<Box<dyn Tap>>, tandem_runtime::Error> {
    specs
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let i =
                u16::try_from(i).map_err(|_| tandem_runtime::Error::msg("too many channels"))?;
            match s.payload {
                PayloadKind::State => typed::<JointState>(ports, i, s, Payload::State),
                PayloadKind::Command => typed::<JointCommand>(ports, i, s, Payload::Command),
                PayloadKind::Descriptor => {
                    typed::<DeviceDescriptor>(ports, i, s, Payload::Descriptor)
                }
                PayloadKind::Truth => typed::<GroundTruth>(ports, i, s, Payload::Truth),
                PayloadKind::TruthVector => typed::<PlantTruth>(ports, i, s, Payload::TruthVector),
                PayloadKind::Task => typed::<TaskPacket>(ports, i, s, Payload::Task),
                PayloadKind::Status => typed::<Status>(ports, i, s, Payload::Status),
                PayloadKind::Control => typed::<ControlRequest>(ports, i, s, Payload::Control),
            }
        })
        .collect()
}
