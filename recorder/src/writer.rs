//! The non-real-time side: a thread that empties the queue into an MCAP file (JSON-schema
//! channels, JSON messages; topic = service name, log_time = sender stamp, publish_time =
//! receive time) and counts what it wrote per channel.
//!
//! With a split interval (`tandem-record --split-s`, for soaks of hours) the recording is a
//! series of files, `run.mcap`, `run-001.mcap`, `run-002.mcap`, …: a new one starts when a
//! message's stamp is the interval past the first stamp of the current file. Every file is a
//! complete MCAP on its own (deployment metadata, schemas, channels, its own counts in
//! `tandem.recorder`); the exit summary gives the counts over all of them.
//!
//! Besides the tandem channels every file has the derived ones of [`crate::viz_msgs`]
//! (`/robot_description` and the fixed joints at its first stamp, then `/tf` and
//! `/joint_states` from the plant's and devices' samples), made here from each entry.

use crate::channels::{ChannelSpec, Entry, Payload};
use crate::json;
use crate::viz::{Scene, Viz};
use crate::viz_msgs::{self, Topic, VizChannels};
use crossbeam::queue::ArrayQueue;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use tandem_runtime::clock::{monotonic_ns, thread_cpu_ns};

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

/// One open file of the recording and its channels' counts.
struct Segment {
    writer: mcap::Writer<BufWriter<File>>,
    channels: Vec<Channel>,
    /// First sender stamp written to this file.
    first_stamp_ns: Option<u64>,
    /// The derived channels (none when the deployment has nothing to draw).
    viz: Option<VizChannels>,
    /// Derived messages written, and refused by the MCAP writer.
    derived: u64,
    derived_errors: u64,
}

/// The recording: the open file, the counts over every file, and what a new file needs.
pub struct McapSink {
    seg: Segment,
    /// Counts over the whole recording (all files).
    totals: Vec<Channel>,
    buf: String,
    path: PathBuf,
    specs: Vec<ChannelSpec>,
    deployment: BTreeMap<String, String>,
    split_ns: Option<u64>,
    files: Vec<PathBuf>,
    /// The last descriptor of each channel, repeated at the start of every new file.
    latched: Vec<Option<Entry>>,
    /// Turns entries into the derived channels' messages.
    viz: Viz,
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
impl From<SinkError> for tandem_runtime::Error {
    fn from(e: SinkError) -> Self {
        Self::new(e)
    }
}

/// The path of file `index` of a recording at `path`: `path` itself for 0, else
/// `<stem>-<index:03>.<ext>` beside it.
pub fn segment_path(path: &Path, index: usize) -> PathBuf {
    if index == 0 {
        return path.to_path_buf();
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}-{index:03}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{index:03}"),
    };
    path.with_file_name(name)
}

/// Uncompressed bytes per MCAP chunk. The writer keeps one chunk index (about 0.8 KiB with our
/// 19 channels) per chunk until the file ends, so the index grows with the file: at the
/// default 1 MiB a 10-min file of the default deployment has about 3 100 chunks, 2.5 MiB of
/// index. 4 MiB chunks cut that to a quarter; the chunk's buffer (4 MiB) is allocated once.
pub const CHUNK_BYTES: u64 = 4 * 1024 * 1024;

fn new_channels(specs: &[ChannelSpec], ids: &[u16]) -> Vec<Channel> {
    specs
        .iter()
        .zip(ids)
        .map(|(s, &id)| Channel {
            id,
            stats: ChannelStats {
                topic: s.topic.clone(),
                rate_hz: s.rate_hz.unwrap_or(0.0),
                ..Default::default()
            },
            seqs: Vec::new(),
        })
        .collect()
}

impl Segment {
    /// Creates `path` and declares one schema per payload type and one channel per spec, and
    /// with `viz` the derived channels ([`viz_msgs::declare`]).
    fn create(
        path: &Path,
        specs: &[ChannelSpec],
        deployment: &BTreeMap<String, String>,
        viz: bool,
    ) -> Result<Self, SinkError> {
        let e = |what: &str, err: &dyn core::fmt::Display| {
            SinkError(format!("{}: {what}: {err}", path.display()))
        };
        let file = File::create(path).map_err(|x| e("create", &x))?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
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
        let mut ids = Vec::with_capacity(specs.len());
        for s in specs {
            let schema = json::schema(s.payload).to_string();
            let sid = writer
                .add_schema(s.payload.type_name(), "jsonschema", schema.as_bytes())
                .map_err(|x| e("schema", &x))?;
            let mut meta = BTreeMap::new();
            meta.insert("qos".into(), format!("{:?}", s.qos));
            ids.push(
                writer
                    .add_channel(sid, &s.topic, "json", &meta)
                    .map_err(|x| e("channel", &x))?,
            );
        }
        let viz = if viz {
            Some(viz_msgs::declare(&mut writer).map_err(|x| e("derived channels", &x))?)
        } else {
            None
        };
        Ok(Self {
            writer,
            channels: new_channels(specs, &ids),
            first_stamp_ns: None,
            viz,
            derived: 0,
            derived_errors: 0,
        })
    }

    /// Writes one derived message (`log_time` = `publish_time` = the stamp of the sample it
    /// was made from).
    fn write_derived(&mut self, t: Topic, log_time: u64, json: &str) {
        let Some(ids) = self.viz else {
            return;
        };
        let header = mcap::records::MessageHeader {
            channel_id: ids.id(t),
            sequence: self.derived as u32,
            log_time,
            publish_time: log_time,
        };
        match self.writer.write_to_known_channel(&header, json.as_bytes()) {
            Ok(()) => self.derived += 1,
            Err(_) => self.derived_errors += 1,
        }
    }

    /// Stores `stats` as the file's `tandem.recorder` metadata and closes it.
    fn close(mut self, stats: &[ChannelStats]) -> Result<(), SinkError> {
        let text = serde_json::to_string(stats).map_err(|e| SinkError(e.to_string()))?;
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
            .map(|_| ())
            .map_err(|e| SinkError(format!("finish: {e}")))
    }

    fn stats(&self) -> Vec<ChannelStats> {
        self.channels.iter().map(|c| c.stats.clone()).collect()
    }

    /// Says how many derived messages the MCAP writer refused, if any.
    fn warn_derived(&self) {
        if self.derived_errors > 0 {
            tracing::warn!(
                refused = self.derived_errors,
                written = self.derived,
                "derived channels (/tf, /joint_states): messages not written"
            );
        }
    }
}

impl McapSink {
    /// Creates `path` (the first file of the recording). `split_s`: start a new file every
    /// that many seconds of sender stamps (`None`: one file). `scene`: what the derived
    /// channels draw ([`Scene::of`]; an empty one: no derived channels).
    pub fn create(
        path: &Path,
        specs: &[ChannelSpec],
        deployment: &BTreeMap<String, String>,
        split_s: Option<f64>,
        scene: Scene,
    ) -> Result<Self, SinkError> {
        let viz = Viz::new(scene, specs.len());
        let seg = Segment::create(path, specs, deployment, !viz.is_empty())?;
        let ids: Vec<u16> = seg.channels.iter().map(|c| c.id).collect();
        Ok(Self {
            totals: new_channels(specs, &ids),
            seg,
            buf: String::with_capacity(4096),
            path: path.to_path_buf(),
            specs: specs.to_vec(),
            deployment: deployment.clone(),
            split_ns: split_s.map(|s| (s * 1e9).max(1.0) as u64),
            files: vec![path.to_path_buf()],
            latched: vec![None; specs.len()],
            viz,
        })
    }

    /// The files written so far, in order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Closes the current file and opens the next one.
    fn rotate(&mut self) -> Result<(), SinkError> {
        let next = segment_path(&self.path, self.files.len());
        let seg = Segment::create(&next, &self.specs, &self.deployment, !self.viz.is_empty())?;
        let old = std::mem::replace(&mut self.seg, seg);
        let stats = old.stats();
        old.warn_derived();
        old.close(&stats)?;
        self.files.push(next);
        // each file stands alone: it starts with the latched descriptors
        for e in self.latched.clone().into_iter().flatten() {
            self.write_to_segment(&e);
        }
        Ok(())
    }

    /// Writes `e` into the current file only (its own counts).
    fn write_to_segment(&mut self, e: &Entry) -> bool {
        let h = *e.payload.header();
        json::encode(&e.payload, &mut self.buf);
        let ch = &mut self.seg.channels[e.channel as usize];
        let header = mcap::records::MessageHeader {
            channel_id: ch.id,
            sequence: h.seq as u32,
            log_time: h.stamp_ns,
            publish_time: e.recv_ns,
        };
        let ok = self
            .seg
            .writer
            .write_to_known_channel(&header, self.buf.as_bytes())
            .is_ok();
        if ok {
            ch.account(h.source_id, h.seq, h.stamp_ns);
            ch.stats.recorded += 1;
        } else {
            ch.stats.write_errors += 1;
        }
        ok
    }

    /// Writes one entry.
    pub fn write(&mut self, e: &Entry) {
        let i = e.channel as usize;
        if i >= self.totals.len() {
            return;
        }
        let h = *e.payload.header();
        // a latched descriptor is stamped once, before its sender's loop (on the wall clock
        // even in a stepped run): it does not drive the split, and every new file repeats it
        if matches!(e.payload, Payload::Descriptor(_)) {
            self.latched[i] = Some(*e);
        } else {
            if let (Some(split), Some(first)) = (self.split_ns, self.seg.first_stamp_ns) {
                if h.stamp_ns >= first.saturating_add(split) {
                    if let Err(err) = self.rotate() {
                        tracing::error!("{err}; recording on in {}", self.path.display());
                        self.split_ns = None;
                    }
                }
            }
            if self.seg.first_stamp_ns.is_none() {
                self.seg.first_stamp_ns = Some(h.stamp_ns);
                // a file opens with the robot description and the fixed joints
                let (viz, seg) = (&mut self.viz, &mut self.seg);
                viz.start(h.stamp_ns, |t, ns, m| seg.write_derived(t, ns, m));
            }
        }
        let ok = self.write_to_segment(e);
        let (viz, seg) = (&mut self.viz, &mut self.seg);
        viz.derive(e, |t, ns, m| seg.write_derived(t, ns, m));
        let t = &mut self.totals[i];
        if ok {
            t.account(h.source_id, h.seq, h.stamp_ns);
            t.stats.recorded += 1;
        } else {
            t.stats.write_errors += 1;
        }
    }

    /// Adds a metadata record to the current file.
    pub fn metadata(
        &mut self,
        name: &str,
        metadata: BTreeMap<String, String>,
    ) -> Result<(), SinkError> {
        self.seg
            .writer
            .write_metadata(&mcap::records::Metadata {
                name: name.into(),
                metadata,
            })
            .map_err(|e| SinkError(format!("metadata {name}: {e}")))
    }

    /// Per-channel counts over the whole recording so far.
    pub fn stats(&self) -> Vec<ChannelStats> {
        self.totals.iter().map(|c| c.stats.clone()).collect()
    }

    /// Adds the loop's counts (`received`, `queue_drops` per channel, over the whole recording),
    /// stores them with the last file's own counts as its metadata (a one-file recording: the
    /// totals) and closes it. Returns the counts over the whole recording.
    pub fn finish(
        mut self,
        received: &[u64],
        queue_drops: &[u64],
    ) -> Result<Vec<ChannelStats>, SinkError> {
        for (i, c) in self.totals.iter_mut().enumerate() {
            c.stats.received = received.get(i).copied().unwrap_or(0);
            c.stats.queue_drops = queue_drops.get(i).copied().unwrap_or(0);
        }
        let totals = self.stats();
        let last = if self.files.len() == 1 {
            totals.clone()
        } else {
            self.seg.stats()
        };
        self.seg.warn_derived();
        self.seg.close(&last)?;
        Ok(totals)
    }
}

/// What the writer thread feeds: the recording, the flight recorder, or both.
pub struct Outputs {
    pub recording: Option<McapSink>,
    pub flight: Option<crate::flight::Flight>,
    /// Flight-recorder dumps written so far (read by the loop for its status record).
    pub dumps: Arc<AtomicU64>,
    /// The writer thread's CPU time and wall time, s, measured when it hands the outputs back:
    /// their ratio is its load (1 = a whole core; above the machine's spare share, the queue
    /// fills and drops).
    pub cpu_s: f64,
    pub wall_s: f64,
    /// The writer thread's SCHED_FIFO priority, if it got one.
    pub fifo_priority: Option<u8>,
    /// The longest time one entry took (encoding, a file write that blocked, a dump slice, or
    /// the thread preempted meanwhile), and the latest the thread woke from its pause between
    /// drains (the scheduler starved it), ns: which of the two was long says why a queue filled.
    pub longest_entry_ns: u64,
    pub longest_late_wake_ns: u64,
}

/// The writer's pause when the queue is empty.
const PAUSE_NS: u64 = 2_000_000;

impl Outputs {
    pub fn new(
        recording: Option<McapSink>,
        flight: Option<crate::flight::Flight>,
        dumps: Arc<AtomicU64>,
    ) -> Self {
        Self {
            recording,
            flight,
            dumps,
            cpu_s: 0.0,
            wall_s: 0.0,
            fifo_priority: None,
            longest_entry_ns: 0,
            longest_late_wake_ns: 0,
        }
    }
}

impl Outputs {
    /// Empties `queue` into the outputs until `done` is set and the queue is empty; the
    /// flight recorder's checks and a slice of the dump it is writing run between drains (and
    /// every 1024 entries of a long one).
    pub fn drain_until(&mut self, queue: &ArrayQueue<Entry>, done: &AtomicBool) {
        loop {
            let mut n = 0u32;
            let mut t = monotonic_ns();
            while let Some(e) = queue.pop() {
                if let Some(r) = &mut self.recording {
                    r.write(&e);
                }
                if let Some(f) = &mut self.flight {
                    f.push(&e);
                }
                n += 1;
                if n.is_multiple_of(1024) {
                    self.tick();
                }
                let now = monotonic_ns();
                self.longest_entry_ns = self.longest_entry_ns.max(now.saturating_sub(t));
                t = now;
            }
            self.tick();
            if n == 0 {
                if done.load(Ordering::Acquire) && queue.is_empty() {
                    if let Some(f) = &mut self.flight {
                        f.finish();
                        self.dumps.store(f.dumps.len() as u64, Ordering::Relaxed);
                    }
                    return;
                }
                // a dump being written goes on at once (it is written between drains)
                if !self.flight.as_ref().is_some_and(|f| f.dumping()) {
                    let t = monotonic_ns();
                    std::thread::sleep(std::time::Duration::from_nanos(PAUSE_NS));
                    let late = monotonic_ns().saturating_sub(t + PAUSE_NS);
                    self.longest_late_wake_ns = self.longest_late_wake_ns.max(late);
                }
            }
        }
    }

    fn tick(&mut self) {
        if let Some(f) = &mut self.flight {
            f.tick();
            self.dumps.store(f.dumps.len() as u64, Ordering::Relaxed);
        }
    }
}

/// SCHED_FIFO priority of the writer thread when the deployment runs real-time: the lowest,
/// so that no ordinary process (a build, a test harness) can starve it into queue drops while
/// every loop still preempts it. Its load is a few per cent of a core (`writer_load`).
pub const WRITER_FIFO_PRIORITY: u8 = 1;

/// The writer thread: owns the outputs while the loop runs, hands them back when `done` is set.
/// `fifo`: its SCHED_FIFO priority, if any (refused when unprivileged: it then runs as an
/// ordinary thread, and says so in the summary).
pub fn spawn(
    mut out: Outputs,
    queue: Arc<ArrayQueue<Entry>>,
    done: Arc<AtomicBool>,
    fifo: Option<u8>,
) -> Result<std::thread::JoinHandle<Outputs>, SinkError> {
    std::thread::Builder::new()
        .name("mcap-writer".into())
        .spawn(move || {
            if let Some(p) = fifo {
                match tandem_runtime::rt::set_thread_fifo(p) {
                    Ok(()) => out.fifo_priority = Some(p),
                    Err(e) => tracing::debug!("writer thread: {e}; it runs unprioritised"),
                }
            }
            let (cpu0, wall0) = (thread_cpu_ns(), monotonic_ns());
            out.drain_until(&queue, &done);
            out.cpu_s = thread_cpu_ns().saturating_sub(cpu0) as f64 * 1e-9;
            out.wall_s = monotonic_ns().saturating_sub(wall0) as f64 * 1e-9;
            out
        })
        .map_err(|e| SinkError(format!("cannot start the writer thread: {e}")))
}

#[cfg(test)]
mod tests {
    use super::segment_path;
    use std::path::{Path, PathBuf};

    #[test]
    fn split_files_are_numbered_beside_the_first() {
        let p = Path::new("out/run.mcap");
        assert_eq!(segment_path(p, 0), PathBuf::from("out/run.mcap"));
        assert_eq!(segment_path(p, 1), PathBuf::from("out/run-001.mcap"));
        assert_eq!(segment_path(p, 12), PathBuf::from("out/run-012.mcap"));
        assert_eq!(segment_path(Path::new("run"), 3), PathBuf::from("run-003"));
    }
}
