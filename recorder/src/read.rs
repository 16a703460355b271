//! Reading a recording back: one pass over the file that hands each message of the wanted
//! topics to a callback as a JSON value (so a long recording is never held decoded in memory),
//! plus the file's metadata and per-topic counts.

use crate::writer::{ChannelStats, META_DEPLOYMENT, META_RECORDER};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// One decoded message.
#[derive(Debug, Clone)]
pub struct Message {
    /// Sender's stamp, ns.
    pub log_time: u64,
    /// Receive time, ns.
    pub publish_time: u64,
    pub value: Value,
}

/// What a recording holds besides its messages.
#[derive(Debug, Clone, Default)]
pub struct Contents {
    /// Messages per topic (every topic, wanted or not).
    pub counts: BTreeMap<String, u64>,
    /// Schema name per topic.
    pub schemas: BTreeMap<String, String>,
    /// First and last sender stamp over all messages, ns.
    pub first_ns: u64,
    pub last_ns: u64,
    /// The `tandem.deployment` metadata (`toml`, `dir`, `name`, `rate_hz`).
    pub deployment: BTreeMap<String, String>,
    /// The recorder's final per-channel counts (absent if it did not finish).
    pub recorder: Option<Vec<ChannelStats>>,
    /// Why reading stopped early (an unfinished file), if it did.
    pub truncated: Option<String>,
    /// A flight-recorder dump's `tandem.flight` metadata (JSON: the triggers), if it is one.
    pub flight: Option<String>,
}

impl Contents {
    /// Duration covered by the messages (descriptors aside), s.
    pub fn span_s(&self) -> f64 {
        self.last_ns.saturating_sub(self.first_ns) as f64 * 1e-9
    }
}

/// Reads the file at `path` into memory.
pub fn read_file(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Passes every message of the topics `wanted` accepts to `f(topic, message)`, in file order.
pub fn scan(
    bytes: &[u8],
    wanted: impl Fn(&str) -> bool,
    mut f: impl FnMut(&str, Message),
) -> Result<Contents, tandem_runtime::Error> {
    let mut c = Contents {
        first_ns: u64::MAX,
        ..Default::default()
    };
    let stream = mcap::read::ChunkFlattener::new(bytes).map_err(tandem_runtime::Error::new)?;
    let mut channels: BTreeMap<u16, (String, bool)> = BTreeMap::new();
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut any = false;
    for rec in stream {
        let rec = match rec {
            Ok(rec) => rec,
            // an unfinished file (the recorder was killed): keep what was read
            Err(e) if any => {
                c.truncated = Some(e.to_string());
                break;
            }
            Err(e) => return Err(tandem_runtime::Error::new(e)),
        };
        match rec {
            mcap::records::Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            mcap::records::Record::Channel(ch) => {
                if let Some(s) = schemas.get(&ch.schema_id) {
                    c.schemas.insert(ch.topic.clone(), s.clone());
                }
                c.counts.entry(ch.topic.clone()).or_default();
                let w = wanted(&ch.topic);
                channels.insert(ch.id, (ch.topic, w));
            }
            mcap::records::Record::Message { header, data } => {
                let Some((topic, w)) = channels.get(&header.channel_id) else {
                    continue;
                };
                any = true;
                *c.counts.entry(topic.clone()).or_default() += 1;
                // a latched descriptor is stamped once, before its sender's loop runs (on the
                // wall clock even in a stepped run): it does not bound the run's span
                if !is_topic(topic, "descriptor") {
                    c.first_ns = c.first_ns.min(header.log_time);
                    c.last_ns = c.last_ns.max(header.log_time);
                }
                if *w {
                    let value: Value = serde_json::from_slice(&data)
                        .map_err(|e| format!("{topic}: message is not JSON: {e}"))?;
                    f(
                        topic,
                        Message {
                            log_time: header.log_time,
                            publish_time: header.publish_time,
                            value,
                        },
                    );
                }
            }
            mcap::records::Record::Metadata(m) => {
                if m.name == META_DEPLOYMENT {
                    c.deployment = m.metadata;
                } else if m.name == META_RECORDER {
                    let text = m.metadata.get("json").map(String::as_str).unwrap_or("[]");
                    c.recorder = serde_json::from_str(text).ok();
                } else if m.name == crate::flight::META_FLIGHT {
                    c.flight = m.metadata.get("json").cloned();
                }
            }
            _ => {}
        }
    }
    if c.first_ns > c.last_ns {
        c.first_ns = 0;
    }
    Ok(c)
}

/// The topic whose name ends with `/tail` (`plant/truth`), if `topic` is it.
pub fn is_topic(topic: &str, tail: &str) -> bool {
    topic
        .strip_suffix(tail)
        .is_some_and(|head| head.ends_with('/'))
}
