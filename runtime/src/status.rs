//! Publishing the ~10 Hz health record every process sends on the deployment's status service.

use crate::metrics::LoopMetrics;
use crate::ports::{publish, ChannelKind, PortError, Ports, Pub};
use tandem_ipc::{write_name, Header, Status};

/// A process's status publisher with its preallocated record.
pub struct StatusReporter {
    publisher: Pub<Status>,
    /// The record; set `lifecycle`, `state_flags` and `extra` before [`StatusReporter::publish`].
    pub record: Status,
    seq: u64,
    source_id: u32,
}

impl StatusReporter {
    pub fn open(ports: &Ports, process: &str, source_id: u32) -> Result<Self, PortError> {
        let name = ports.names.status().map_err(|e| PortError {
            what: e.to_string(),
            service: String::new(),
        })?;
        let publisher = ports.publisher::<Status>(&name, ChannelKind::Shared)?;
        let mut record = Status::zeroed();
        write_name(&mut record.process, process);
        Ok(Self {
            publisher,
            record,
            seq: 0,
            source_id,
        })
    }

    /// Fills the metrics in and publishes (no allocation).
    pub fn publish(&mut self, now_ns: u64, metrics: &LoopMetrics, overruns: u64) {
        metrics.fill_status(&mut self.record, overruns);
        self.seq += 1;
        self.record.header = Header::valid(self.seq, now_ns, self.source_id);
        publish(&self.publisher, &self.record);
    }
}
