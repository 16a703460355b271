//! iceoryx2 set-up for tandem processes: one node per process, isolated per deployment, and one
//! builder per channel kind so both ends of a channel always agree on its quality of service.
//!
//! | kind | publishers | history | subscriber buffer | use |
//! |---|---|---|---|---|
//! | `State` | 1 | 1 | 4 | joint states (latest value) |
//! | `Command` | **1** | 0 | 4 | joint commands: exactly one writer, a second is refused |
//! | `Stream` | 1 | 0 | 64 | teleop packets and ground truth: every sample matters |
//! | `Latched` | 1 | 1 | 1 | descriptors |
//! | `Shared` | 32 ([`MAX_NODES`]) | 0 | 64 | status and control (many writers) |
//!
//! Safe overflow is on everywhere: a slow subscriber loses the oldest samples, never blocks the
//! publisher.
//!
//! The service's maximum subscriber buffer is [`RECORDER_BUFFER`] on every kind, so a recorder
//! ([`Ports::recorder_subscriber`]) can take every sample even when its drain slips by up to a
//! hundred cycles; the real consumers ([`Ports::subscriber`]) keep the small buffer of the table.

use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use std::fmt::Debug;
use tandem_ipc::{DeploymentName, ServiceNames};

/// The iceoryx2 service flavour used everywhere (inter-process, shared memory).
pub type Svc = ipc::Service;
/// A tandem publisher.
pub type Pub<T> = Publisher<Svc, T, ()>;
/// A tandem subscriber.
pub type Sub<T> = Subscriber<Svc, T, ()>;

/// Quality-of-service class of a channel (see the module table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelKind {
    State,
    Command,
    Stream,
    Latched,
    Shared,
}

/// A port set-up failure, with the service it concerns.
#[derive(Debug)]
pub struct PortError {
    pub what: String,
    pub service: String,
}

impl core::fmt::Display for PortError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} ({})", self.what, self.service)
    }
}
impl std::error::Error for PortError {}

fn err(what: impl Debug, service: &ServiceName) -> PortError {
    PortError {
        what: format!("{what:?}"),
        service: service.as_str().to_owned(),
    }
}

/// One process's iceoryx2 node and the deployment's names.
pub struct Ports {
    pub node: Node<Svc>,
    pub names: ServiceNames,
}

impl Ports {
    /// Creates the process's node (signal handling left to tandem) and removes resources of dead
    /// nodes of this deployment, so a restarted process comes back without manual clean-up.
    pub fn open(deployment: &str, process: &str) -> Result<Self, PortError> {
        let dep = DeploymentName::new(deployment).map_err(|e| PortError {
            what: e.to_string(),
            service: String::new(),
        })?;
        let names = ServiceNames::new(dep);
        let config = names.iceoryx_config().map_err(|e| PortError {
            what: e.to_string(),
            service: String::new(),
        })?;
        let node_name = names.node_name(process).map_err(|e| PortError {
            what: e.to_string(),
            service: String::new(),
        })?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|e| PortError {
                what: format!("node: {e:?}"),
                service: node_name.to_string(),
            })?;
        restrict_global_segment(&names.deployment().resource_prefix());
        let cleaned = node.try_cleanup_dead_nodes();
        if cleaned.cleanups > 0 || cleaned.failed_cleanups > 0 {
            tracing::info!(
                cleanups = cleaned.cleanups,
                failed = cleaned.failed_cleanups,
                "removed dead nodes"
            );
        }
        Ok(Self { node, names })
    }

    /// Opens (or creates) a publish-subscribe service with the QoS of `kind`.
    pub fn service<T: Debug + Copy + ZeroCopySend + 'static>(
        &self,
        name: &ServiceName,
        kind: ChannelKind,
    ) -> Result<PortFactory<Svc, T, ()>, PortError> {
        let (publishers, history, _) = qos(kind);
        self.node
            .service_builder(name)
            .publish_subscribe::<T>()
            .max_publishers(publishers)
            .max_subscribers(8)
            .history_size(history)
            .subscriber_max_buffer_size(RECORDER_BUFFER)
            .enable_safe_overflow(true)
            .max_nodes(MAX_NODES)
            .open_or_create()
            .map_err(|e| err(e, name))
    }

    /// A publisher on `name`. For `Command` channels a second publisher is refused.
    pub fn publisher<T: Debug + Copy + ZeroCopySend + 'static>(
        &self,
        name: &ServiceName,
        kind: ChannelKind,
    ) -> Result<Pub<T>, PortError> {
        self.service::<T>(name, kind)?
            .publisher_builder()
            .create()
            .map_err(|e| err(e, name))
    }

    /// A subscriber on `name`.
    pub fn subscriber<T: Debug + Copy + ZeroCopySend + 'static>(
        &self,
        name: &ServiceName,
        kind: ChannelKind,
    ) -> Result<Sub<T>, PortError> {
        self.service::<T>(name, kind)?
            .subscriber_builder()
            .buffer_size(qos(kind).2)
            .create()
            .map_err(|e| err(e, name))
    }

    /// A subscriber on `name` with the largest buffer ([`RECORDER_BUFFER`]), for a recorder
    /// that must not lose samples while it drains once per cycle.
    pub fn recorder_subscriber<T: Debug + Copy + ZeroCopySend + 'static>(
        &self,
        name: &ServiceName,
        kind: ChannelKind,
    ) -> Result<Sub<T>, PortError> {
        self.service::<T>(name, kind)?
            .subscriber_builder()
            .buffer_size(RECORDER_BUFFER)
            .create()
            .map_err(|e| err(e, name))
    }
}

/// Nodes per service, and publishers of a shared channel (status, control): every process of
/// the largest deployment the tests run (one site with 16 device shims) plus the tools beside it.
pub const MAX_NODES: usize = 32;

/// Subscriber buffer of a recorder, and the service maximum of every channel: 128 samples,
/// 128 ms at 1 kHz (the publishers' shared-memory pools grow with it, so keep it modest).
pub const RECORDER_BUFFER: usize = 128;

/// (publishers, history, subscriber buffer) of a channel kind (the module table).
const fn qos(kind: ChannelKind) -> (usize, usize, usize) {
    match kind {
        ChannelKind::State => (1, 1, 4),
        ChannelKind::Command => (1, 0, 4),
        ChannelKind::Stream => (1, 0, 64),
        ChannelKind::Latched => (1, 1, 1),
        ChannelKind::Shared => (MAX_NODES, 0, 64),
    }
}

/// Makes the deployment's global management segment (`/dev/shm/<prefix>…global_mgmt`)
/// owner-only. iceoryx2 0.10 creates it read-write for everyone; every other resource it creates
/// is owner-only already. tandem's processes of one deployment run as one user, so nothing of
/// theirs needs the wider access; another user can then neither read nor write any of the
/// deployment's shared memory (see `tests/tests/all/security.rs`).
fn restrict_global_segment(prefix: &str) {
    use std::os::unix::fs::PermissionsExt;
    for p in crate::cleanup::global_segments(prefix) {
        let _ = std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o600));
    }
}

/// The relay's runtime-control service (request-response), with the QoS both ends share:
/// one server (the relay), up to four clients.
pub type RelayControl = iceoryx2::service::port_factory::request_response::PortFactory<
    Svc,
    tandem_ipc::RelaySet,
    (),
    tandem_ipc::RelaySetReply,
    (),
>;

impl Ports {
    /// Opens (or creates) the relay control service.
    pub fn relay_control(&self) -> Result<RelayControl, PortError> {
        let name = self.names.relay_control().map_err(|e| PortError {
            what: e.to_string(),
            service: String::new(),
        })?;
        self.node
            .service_builder(&name)
            .request_response::<tandem_ipc::RelaySet, tandem_ipc::RelaySetReply>()
            .max_servers(1)
            .max_clients(4)
            .open_or_create()
            .map_err(|e| err(e, &name))
    }
}

/// Publishes a copy of `value` (loan, write, send). iceoryx2 0.10 makes one small heap
/// allocation per loan; it is counted as a transport allocation (see [`crate::alloc::transport`]).
/// The sample goes into the process's [`crate::digest`]. Returns false on failure.
#[inline]
pub fn publish<T: Debug + Copy + ZeroCopySend + 'static>(p: &Pub<T>, value: &T) -> bool {
    crate::digest::record(value);
    crate::alloc::transport(|| match p.loan_uninit() {
        Ok(s) => s.write_payload(*value).send().is_ok(),
        Err(_) => false,
    })
}

/// Hands every pending sample to `f`, oldest first; returns how many were received.
///
/// `receive` allocates nothing in steady state, but iceoryx2 0.10 allocates when it connects the
/// subscriber to a publisher that appeared since the last call (a process started or restarted);
/// that is counted as a transport allocation. `f` runs outside it, so its allocations count as
/// tandem's own.
#[inline]
pub fn drain<T: Debug + Copy + ZeroCopySend + 'static>(s: &Sub<T>, mut f: impl FnMut(&T)) -> u64 {
    let mut n = 0;
    while let Ok(Some(sample)) = crate::alloc::transport(|| s.receive()) {
        f(&*sample);
        n += 1;
    }
    n
}
