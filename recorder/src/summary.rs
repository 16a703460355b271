//! The recorder's exit summary: the files written, the queue's figures and every channel's
//! counts ([`ChannelStats`]).

use crate::ChannelStats;
use serde::{Deserialize, Serialize};

/// A recorder's summary: `ProcessSummary<RecorderSummary>`.
pub type Summary = tandem_runtime::ProcessSummary<RecorderSummary>;

/// The recorder kind's figures of the exit summary.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RecorderSummary {
    /// The `--out` path.
    pub file: String,
    /// Bytes over every file.
    pub bytes: u64,
    /// Every file written, in order (more than one with `--split-s`).
    pub files: Vec<String>,
    pub queue_capacity: u64,
    pub queue_high_water: u64,
    /// Samples dropped because the queue was full, over every channel.
    pub queue_drops: u64,
    pub channels: Vec<ChannelStats>,
    /// CPU time of the writer thread (encoding, compression, derived channels, flight rings
    /// and dumps), s, and its load: CPU time over its wall time (1 = one whole core).
    #[serde(default)]
    pub writer_cpu_s: f64,
    #[serde(default)]
    pub writer_load: f64,
    /// The writer thread's SCHED_FIFO priority (none: unprivileged, or `rt.mode = "off"`).
    #[serde(default)]
    pub writer_fifo_priority: Option<u8>,
    /// The writer's longest time on one entry (a blocked file write, a dump slice, preemption)
    /// and its latest wake from a pause between drains (starved by the scheduler), ms.
    #[serde(default)]
    pub writer_longest_entry_ms: f64,
    #[serde(default)]
    pub writer_longest_late_wake_ms: f64,
    /// The flight recorder (`--flight-dir`), if it ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flight: Option<FlightSummary>,
}

/// What the flight recorder did.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FlightSummary {
    pub dir: String,
    pub window_s: f64,
    /// Memory of the rings, allocated and touched at start.
    pub ring_bytes: u64,
    /// Every dump written, in order.
    pub dumps: Vec<String>,
    pub dump_errors: u64,
}

impl FlightSummary {
    pub fn of(f: &crate::flight::Flight, dir: &std::path::Path, window_s: f64) -> Self {
        Self {
            dir: dir.display().to_string(),
            window_s,
            ring_bytes: f.ring_bytes() as u64,
            dumps: f.dumps.iter().map(|d| d.display().to_string()).collect(),
            dump_errors: f.dump_errors,
        }
    }
}

impl RecorderSummary {
    /// The figures of a finished recording: its files (sizes read from disk), the queue and the
    /// writer's per-channel `channels`.
    pub fn of(
        out: &std::path::Path,
        files: &[std::path::PathBuf],
        queue_capacity: usize,
        queue_high_water: usize,
        channels: Vec<ChannelStats>,
    ) -> Self {
        Self {
            file: out.display().to_string(),
            bytes: files
                .iter()
                .map(|f| std::fs::metadata(f).map_or(0, |m| m.len()))
                .sum(),
            files: files.iter().map(|f| f.display().to_string()).collect(),
            queue_capacity: queue_capacity as u64,
            queue_high_water: queue_high_water as u64,
            queue_drops: channels.iter().map(|c| c.queue_drops).sum(),
            channels,
            writer_cpu_s: 0.0,
            writer_load: 0.0,
            writer_fifo_priority: None,
            writer_longest_entry_ms: 0.0,
            writer_longest_late_wake_ms: 0.0,
            flight: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_runtime::summary::{round_trip, NoExtra};
    use tandem_runtime::ProcessSummary;

    #[test]
    fn recorder_summary_round_trips_with_its_json_keys() {
        let k = RecorderSummary {
            file: "run.mcap".into(),
            files: vec!["run.mcap".into()],
            queue_drops: 0,
            channels: vec![ChannelStats {
                topic: "tandem/x/status".into(),
                recorded: 10,
                ..Default::default()
            }],
            ..Default::default()
        };
        let s = ProcessSummary::<NoExtra>::default().with_kind(k);
        assert_eq!(round_trip(&s).unwrap(), s);
        let v = serde_json::to_value(&s).unwrap();
        assert_eq!(v["extra"]["files"][0], "run.mcap");
        assert_eq!(v["extra"]["channels"][0]["recorded"], 10);
    }
}
