//! The non-real-time side: a thread that empties the queue into an MCAP file (JSON-schema
//! channels, JSON messages; topic = service name, log_time = sender stamp, publish_time =
//! receive time) and counts what it wrote per channel.

use crate::channels::{ChannelSpec, Entry};
use crate::json;
use crossbeam::queue::ArrayQueue;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// MCAP metadata record holding the deployment (`toml`, `dir`, `name`, `rate_hz`).
pub const META_DEPLOYMENT: &str = "tandem.deployment";
/// MCAP metadata record holding the recorder's per-channel counts (`json`: [`ChannelStats`]s).
pub const META_RECORDER: &str = "tandem.recorder";

/// What was recorded on one channel.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct ChannelStats {
    pub topic: String,
    /// Samples taken from iceoryx2 by the loop.
    pub received: u64,
    /// Samples lost because the queue was full (counted by the loop).
    pub queue_drops: u64,
    /// Messages written to the file.
    pub recorded: u64,
    /// Sequence numbers skipped, summed over publishers (on `teleop/*/rx`: the relay's losses).
    pub seq_gaps: u64,
    /// Samples the publishers sent while recorded (last − first sequence + 1, per publisher).
    pub expected: u64,
    pub first_stamp_ns: u64,
    pub last_stamp_ns: u64,
    /// Nominal rate, Hz (0: sporadic).
    pub rate_hz: f64,
    /// Messages the MCAP writer refused.
    pub write_errors: u64,
}

impl ChannelStats {
    /// recorded / expected (1 when nothing was expected).
    pub fn ratio(&self) -> f64 {
        if self.expected == 0 {
            1.0
        } else {
            self.recorded as f64 / self.expected as f64
        }
    }
}

/// Sequence tracking of one publisher on a channel.
#[derive(Debug, Clone, Copy)]
struct SeqTrack {
    source: u32,
    first: u64,
    last: u64,
}

struct Channel {
    id: u16,
    stats: ChannelStats,
    seqs: Vec<SeqTrack>,
}

impl Channel {
    fn account(&mut self, source: u32, seq: u64, stamp: u64) {
        let s = &mut self.stats;
        if s.recorded == 0 || stamp < s.first_stamp_ns {
            s.first_stamp_ns = stamp;
        }
        s.last_stamp_ns = s.last_stamp_ns.max(stamp);
        match self.seqs.iter_mut().find(|t| t.source == source) {
            Some(t) => {
                if seq > t.last {
                    s.seq_gaps += seq - t.last - 1;
                    t.last = seq;
                }
                t.first = t.first.min(seq);
            }
            None => self.seqs.push(SeqTrack {
                source,
                first: seq,
                last: seq,
            }),
        }
        s.expected = self.seqs.iter().map(|t| t.last - t.first + 1).sum();
    }
}

/// The open file and its channels.
pub struct McapSink {
    writer: mcap::Writer<BufWriter<File>>,
    channels: Vec<Channel>,
    buf: String,
}

/// Why the recording could not be written.
#[derive(Debug)]
pub struct SinkError(pub String);

impl core::fmt::Display for SinkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for SinkError {}

impl McapSink {
    /// Creates `path` and declares one schema per payload type and one channel per spec.
    pub fn create(
        path: &Path,
        specs: &[ChannelSpec],
        deployment: &BTreeMap<String, String>,
    ) -> Result<Self, SinkError> {
        let e = |what: &str, err: &dyn core::fmt::Display| {
            SinkError(format!("{}: {what}: {err}", path.display()))
        };
        let file = File::create(path).map_err(|x| e("create", &x))?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library("tandem-record")
            .create(BufWriter::new(file))
            .map_err(|x| e("mcap header", &x))?;
        writer
            .write_metadata(&mcap::records::Metadata {
                name: META_DEPLOYMENT.into(),
                metadata: deployment.clone(),
            })
            .map_err(|x| e("metadata", &x))?;
        let mut channels = Vec::with_capacity(specs.len());
        for s in specs {
            let schema = json::schema(s.payload).to_string();
            let sid = writer
                .add_schema(s.payload.type_name(), "jsonschema", schema.as_bytes())
                .map_err(|x| e("schema", &x))?;
            let mut meta = BTreeMap::new();
            meta.insert("qos".into(), format!("{:?}", s.qos));
            let id = writer
                .add_channel(sid, &s.topic, "json", &meta)
                .map_err(|x| e("channel", &x))?;
            channels.push(Channel {
                id,
                stats: ChannelStats {
                    topic: s.topic.clone(),
                    rate_hz: s.rate_hz.unwrap_or(0.0),
                    ..Default::default()
                },
                seqs: Vec::new(),
            });
        }
        Ok(Self {
            writer,
            channels,
            buf: String::with_capacity(4096),
        })
    }

    /// Writes one entry.
    pub fn write(&mut self, e: &Entry) {
        let Some(ch) = self.channels.get_mut(e.channel as usize) else {
            return;
        };
        let h = *e.payload.header();
        json::encode(&e.payload, &mut self.buf);
        let header = mcap::records::MessageHeader {
            channel_id: ch.id,
            sequence: h.seq as u32,
            log_time: h.stamp_ns,
            publish_time: e.recv_ns,
        };
        match self
            .writer
            .write_to_known_channel(&header, self.buf.as_bytes())
        {
            Ok(()) => {
                ch.account(h.source_id, h.seq, h.stamp_ns);
                ch.stats.recorded += 1;
            }
            Err(_) => ch.stats.write_errors += 1,
        }
    }

    /// Empties `queue` into the file until `done` is set and the queue is empty.
    pub fn drain_until(&mut self, queue: &ArrayQueue<Entry>, done: &AtomicBool) {
        loop {
            let mut any = false;
            while let Some(e) = queue.pop() {
                self.write(&e);
                any = true;
            }
            if !any {
                if done.load(Ordering::Acquire) && queue.is_empty() {
                    return;
                }
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        }
    }

    /// Per-channel counts so far.
    pub fn stats(&self) -> Vec<ChannelStats> {
        self.channels.iter().map(|c| c.stats.clone()).collect()
    }

    /// Adds the loop's counts (`received`, `queue_drops` per channel), stores the final counts
    /// as metadata and closes the file. Returns the counts.
    pub fn finish(
        mut self,
        received: &[u64],
        queue_drops: &[u64],
    ) -> Result<Vec<ChannelStats>, SinkError> {
        for (i, c) in self.channels.iter_mut().enumerate() {
            c.stats.received = received.get(i).copied().unwrap_or(0);
            c.stats.queue_drops = queue_drops.get(i).copied().unwrap_or(0);
        }
        let stats = self.stats();
        let text = serde_json::to_string(&stats).map_err(|e| SinkError(e.to_string()))?;
        let mut meta = BTreeMap::new();
        meta.insert("json".into(), text);
        self.writer
            .write_metadata(&mcap::records::Metadata {
                name: META_RECORDER.into(),
                metadata: meta,
            })
            .map_err(|e| SinkError(format!("metadata: {e}")))?;
        self.writer
            .finish()
            .map_err(|e| SinkError(format!("finish: {e}")))?;
        Ok(stats)
    }
}

/// The writer thread: owns the sink while the loop runs, hands it back when `done` is set.
pub fn spawn(
    mut sink: McapSink,
    queue: Arc<ArrayQueue<Entry>>,
    done: Arc<AtomicBool>,
) -> Result<std::thread::JoinHandle<McapSink>, SinkError> {
    std::thread::Builder::new()
        .name("mcap-writer".into())
        .spawn(move || {
            sink.drain_until(&queue, &done);
            sink
        })
        .map_err(|e| SinkError(format!("cannot start the writer thread: {e}")))
}
