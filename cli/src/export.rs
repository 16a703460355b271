//! `tandem export RUN.mcap`: the channels of a recording with their counts (`--list`), or one
//! channel as CSV with every field flattened (`header.seq`, `q.3`, `channels.0.x.1`).

use serde::Serialize;
use serde_json::Value;
use std::fmt::Write;
use std::path::Path;
use tandem_recorder::read::{is_topic, read_file, scan, Contents, Message};

/// One channel of a recording.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelInfo {
    pub topic: String,
    pub schema: String,
    pub messages: u64,
    /// Sender-stamp span of the messages (from the recorder's counts), s.
    pub span_s: f64,
}

/// The channels of a recording, sorted by topic.
pub fn list(c: &Contents) -> Vec<ChannelInfo> {
    c.counts
        .iter()
        .map(|(t, &n)| ChannelInfo {
            topic: t.clone(),
            schema: c.schemas.get(t).cloned().unwrap_or_default(),
            messages: n,
            span_s: c
                .recorder
                .iter()
                .flatten()
                .find(|s| &s.topic == t)
                .map_or(0.0, |s| {
                    s.last_stamp_ns.saturating_sub(s.first_stamp_ns) as f64 * 1e-9
                }),
        })
        .collect()
}

/// The channels of the recording at `path`.
pub fn list_file(path: &Path) -> Result<Vec<ChannelInfo>, String> {
    let bytes = read_file(path)?;
    let c = scan(&bytes, |_| false, |_, _| {}).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(list(&c))
}

/// Resolves `channel` (a full topic or its tail after the deployment, `plant/wmm/state`).
pub fn resolve(c: &Contents, channel: &str) -> Result<String, String> {
    if c.counts.contains_key(channel) {
        return Ok(channel.to_owned());
    }
    let tail = channel.trim_start_matches('/');
    let hits: Vec<&String> = c.counts.keys().filter(|t| is_topic(t, tail)).collect();
    match hits.as_slice() {
        [t] => Ok((*t).clone()),
        _ => Err(format!(
            "--channel = {channel:?}: one of {:?}",
            c.counts.keys().collect::<Vec<_>>()
        )),
    }
}

/// CSV of one channel of the recording at `path`, and its row count.
pub fn csv_file(path: &Path, channel: &str) -> Result<(String, usize), String> {
    let bytes = read_file(path)?;
    let e = |x: tandem_runtime::Error| format!("{}: {x}", path.display());
    let c = scan(&bytes, |_| false, |_, _| {}).map_err(e)?;
    let topic = resolve(&c, channel)?;
    let mut b = CsvBuilder::default();
    scan(&bytes, |t| t == topic, |_, m| b.add(&m)).map_err(e)?;
    let rows = b.rows.len();
    Ok((b.finish(), rows))
}

/// Appends `(path, leaf)` pairs of `v` to `out`.
pub fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_owned()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                flatten(&join(k), x, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten(&join(&i.to_string()), x, out);
            }
        }
        _ => out.push((prefix.to_owned(), v.clone())),
    }
}

fn cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) if s.contains([',', '"', '\n']) => {
            format!("\"{}\"", s.replace('"', "\"\""))
        }
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Builds a CSV: `log_time_ns,publish_time_ns`, then every flattened field (the union over all
/// messages, in order of first appearance); one row per message.
#[derive(Default)]
pub struct CsvBuilder {
    columns: Vec<String>,
    index: std::collections::HashMap<String, usize>,
    rows: Vec<Row>,
}

/// log_time, publish_time, (column, cell) pairs.
type Row = (u64, u64, Vec<(usize, String)>);

impl CsvBuilder {
    /// Adds one message as a row.
    pub fn add(&mut self, m: &Message) {
        let mut fields = Vec::new();
        flatten("", &m.value, &mut fields);
        let row = fields
            .into_iter()
            .map(|(k, v)| {
                let i = match self.index.get(&k) {
                    Some(&i) => i,
                    None => {
                        self.columns.push(k.clone());
                        self.index.insert(k, self.columns.len() - 1);
                        self.columns.len() - 1
                    }
                };
                (i, cell(&v))
            })
            .collect();
        self.rows.push((m.log_time, m.publish_time, row));
    }

    /// The CSV text.
    pub fn finish(self) -> String {
        let mut s = String::from("log_time_ns,publish_time_ns");
        for c in &self.columns {
            s.push(',');
            s.push_str(c);
        }
        s.push('\n');
        let mut line = vec![String::new(); self.columns.len()];
        for (log, publish, row) in self.rows {
            line.iter_mut().for_each(String::clear);
            for (i, v) in row {
                line[i] = v;
            }
            let _ = write!(s, "{log},{publish}");
            for c in &line {
                s.push(',');
                s.push_str(c);
            }
            s.push('\n');
        }
        s
    }
}

/// CSV of `messages` (see [`CsvBuilder`]).
pub fn csv(messages: &[Message]) -> String {
    let mut b = CsvBuilder::default();
    messages.iter().for_each(|m| b.add(m));
    b.finish()
}

/// Human-readable channel list.
pub fn render_list(chs: &[ChannelInfo]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<48} {:<28} {:>9} {:>9}",
        "channel", "schema", "messages", "span s"
    );
    for c in chs {
        let _ = writeln!(
            s,
            "{:<48} {:<28} {:>9} {:>9.3}",
            c.topic, c.schema, c.messages, c.span_s
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn flattens_nested_fields() {
        let msgs = vec![
            Message {
                log_time: 1,
                publish_time: 2,
                value: json!({"header": {"seq": 1}, "q": [0.5, 1.0], "name": "a,b"}),
            },
            Message {
                log_time: 3,
                publish_time: 4,
                value: json!({"header": {"seq": 2}, "q": [0.25, null]}),
            },
        ];
        let text = csv(&msgs);
        assert!(text.lines().nth(1).unwrap().contains("\"a,b\""));
        let text = text.replace("\"a,b\"", "ab");
        let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(lines.len(), 3);
        let col = |name: &str| lines[0].iter().position(|c| *c == name).unwrap();
        assert_eq!(&lines[0][..2], &["log_time_ns", "publish_time_ns"]);
        assert_eq!(lines[1][col("header.seq")], "1");
        assert_eq!(lines[1][col("q.1")], "1.0");
        assert_eq!(lines[2][col("q.0")], "0.25");
        assert_eq!(lines[2][col("q.1")], "");
        assert_eq!(lines[2][col("name")], "");
        assert!(lines.iter().all(|l| l.len() == lines[0].len()));
    }
}
