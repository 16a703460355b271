//! The relay process: for each link of the deployment, subscribe to what the sending site
//! publishes (`teleop/<link>/tx`), hold every sample in its [`Link`] and publish it unchanged
//! (original header: sequence number and sender's stamp) on `teleop/<link>/rx` when it is due, so receivers measure the
//! real delay. The loop runs at the deployment rate on the runtime's pacer; a sample is released
//! on the first cycle at or after its release time.

use crate::impair::{Delivered, Link, RelayConfig};
use crate::{Corruptible, DelayHistogram};
use tandem_ipc::names::LinkEnd;
use tandem_ipc::{flags, TaskPacket};
use tandem_runtime::ports::{drain, publish, ChannelKind, Ports, Pub, Sub};

impl Corruptible for TaskPacket {
    /// Flags the sample CORRUPT and flips bits of one position value, as a damaged frame whose
    /// checksum failed would be marked by a real link layer.
    fn corrupt(&mut self, bits: u64) {
        self.header.flags |= flags::CORRUPT;
        let ch = (bits as usize) % self.channels.len();
        let i = ((bits >> 8) as usize) % self.channels[ch].x.len();
        let v = self.channels[ch].x[i].to_bits() ^ (bits | 1);
        self.channels[ch].x[i] = f64::from_bits(v);
    }
}

/// One relayed link: ports, link model and the measured end-to-end delay (release − sender
/// stamp).
pub struct Hop<T = TaskPacket>
where
    T: Copy + Corruptible + core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static,
{
    /// The link's name (`[[link]] name`).
    pub name: String,
    pub link: Link<T>,
    rx_from_site: Sub<T>,
    tx_to_site: Pub<T>,
    /// Release time minus the sender's stamp, ms.
    pub measured: DelayHistogram,
    /// Delivery minus intended release (the relay's own added latency), ms.
    pub lateness: DelayHistogram,
    pub publish_failures: u64,
    /// The relay's loop period, ns.
    pub period_ns: u64,
    /// How far before this cycle a sender's stamp may place a sample, ns: one period on one
    /// host; for a link arriving from another host ([`Hop::across_hosts`]) the configured delay,
    /// so that the delay is a total target from the sender's stamp, the network's share included.
    pub window_ns: u64,
    /// The link arrives from another host (its stamps are mapped to this host's clock by
    /// `tandem-link`).
    pub across_hosts: bool,
}

/// Header access the hop needs.
pub trait Stamped {
    fn stamp_ns(&self) -> u64;
}
impl Stamped for TaskPacket {
    fn stamp_ns(&self) -> u64 {
        self.header.stamp_ns
    }
}

impl<T> Hop<T>
where
    T: Copy + Corruptible + Stamped + core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static,
{
    /// Opens the ports of link `index` of `cfg` (`teleop/<name>/tx` in, `teleop/<name>/rx` out)
    /// and builds its link model.
    pub fn open(
        ports: &Ports,
        cfg: &RelayConfig,
        index: usize,
        rate_hz: f64,
    ) -> Result<Self, tandem_runtime::Error> {
        let name = cfg.links[index].name.clone();
        let n = &ports.names;
        let tx = n.link(&name, LinkEnd::Tx)?;
        let rx = n.link(&name, LinkEnd::Rx)?;
        let link = cfg.build_link(index, rate_hz)?;
        let period_ns = (1e9 / rate_hz.max(1.0)) as u64;
        Ok(Self {
            name,
            link,
            rx_from_site: ports.subscriber::<T>(&tx, ChannelKind::Stream)?,
            tx_to_site: ports.publisher::<T>(&rx, ChannelKind::Stream)?,
            measured: DelayHistogram::new(),
            lateness: DelayHistogram::new(),
            publish_failures: 0,
            period_ns,
            window_ns: period_ns,
            across_hosts: false,
        })
    }

    /// Marks the hop as arriving from another host: the configured delay becomes a total
    /// target from the sender's stamp ([`Self::window_ns`]).
    pub fn across_hosts(mut self, delay_ms: f64) -> Self {
        self.across_hosts = true;
        self.set_delay(delay_ms);
        self
    }

    /// Takes a new configured delay into the stamp window (a hop across hosts).
    pub fn set_delay(&mut self, delay_ms: f64) {
        if self.across_hosts {
            self.window_ns = ((delay_ms.max(0.0) * 1e6) as u64).max(self.period_ns);
        }
    }

    /// One cycle: take in everything that arrived, release everything due. Returns (received,
    /// delivered). No allocation.
    pub fn step(&mut self, now_ns: u64) -> (u64, u64) {
        let link = &mut self.link;
        let window = self.window_ns;
        let received = drain(&self.rx_from_site, |s| {
            // The delay runs from the moment the site sent the sample (its stamp, on this host's
            // clock), not from when the relay picked it up: clamp the stamp to the window (one
            // period on one host) so a skewed or bogus stamp can shift a release by at most that.
            let sent = s.stamp_ns().clamp(now_ns.saturating_sub(window), now_ns);
            let _ = link.push(sent, *s);
        });
        let mut delivered = 0;
        while let Some(Delivered {
            sample,
            intended_release_ns,
            ..
        }) = self.link.pop_due(now_ns)
        {
            if publish(&self.tx_to_site, &sample) {
                delivered += 1;
            } else {
                self.publish_failures += 1;
            }
            self.measured
                .record(now_ns.saturating_sub(sample.stamp_ns()) as f64 * 1e-6);
            self.lateness
                .record(now_ns.saturating_sub(intended_release_ns) as f64 * 1e-6);
        }
        (received, delivered)
    }
}
