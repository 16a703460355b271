//! Delay traces: a recorded delay time series replayed as the base delay.
//!
//! Two formats, detected from the first data line:
//! - **per-sample**: one delay in ms per line, one line per input sample (at the link's input
//!   rate; sample-and-hold between lines);
//! - **CSV** `time_s,delay_ms`: strictly increasing times, linear interpolation between rows,
//!   the first value before the first row. An optional header line (no digits, e.g.
//!   `time_s,delay_ms`) is skipped.
//!
//! Blank lines are skipped and `#` starts a comment. After the end the last value holds, or the
//! trace starts over if the profile sets `repeat`. [`parse_trace`] never panics, whatever the
//! input; errors carry the 1-based line number.

use std::fmt;

use super::config::MAX_DELAY_MS;

/// Most data lines a trace may have (about 2.8 h at 1 kHz).
pub const MAX_TRACE_LINES: usize = 10_000_000;

/// A parsed delay trace.
#[derive(Debug, Clone, PartialEq)]
pub enum Trace {
    /// One delay (ms) per input sample.
    PerSample(Vec<f64>),
    /// `(time_s, delay_ms)` rows, times strictly increasing.
    Timed(Vec<(f64, f64)>),
}

/// A trace parse error, with its line.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceError {
    /// 1-based line number; 0 for errors about the whole file.
    pub line: usize,
    /// What is wrong.
    pub kind: TraceErrorKind,
}

/// What is wrong with a trace line.
#[derive(Debug, Clone, PartialEq)]
pub enum TraceErrorKind {
    /// The file could not be read.
    Io(String),
    /// No data lines.
    Empty,
    /// Wrong number of comma-separated fields.
    FieldCount {
        /// Fields the format needs.
        expected: usize,
        /// Fields found.
        found: usize,
    },
    /// A field is not a number.
    NotANumber {
        /// Column name.
        column: &'static str,
        /// The text (truncated to 40 characters).
        text: String,
    },
    /// A number is out of range (or not finite).
    OutOfRange {
        /// Column name.
        column: &'static str,
        /// The value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A time is not after the previous row's time.
    NotIncreasing {
        /// This row's time, s.
        time_s: f64,
        /// The previous row's time, s.
        previous_s: f64,
    },
    /// More than [`MAX_TRACE_LINES`] data lines.
    TooLong,
}

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "line {}: ", self.line)?;
        }
        match &self.kind {
            TraceErrorKind::Io(e) => write!(f, "cannot read the trace: {e}"),
            TraceErrorKind::Empty => f.write_str("the trace has no data lines"),
            TraceErrorKind::FieldCount { expected: 1, found } => write!(
                f,
                "expected one delay in ms per line (per-sample format, set by the first data \
                 line), found {found} comma-separated fields"
            ),
            TraceErrorKind::FieldCount { expected, found } => write!(
                f,
                "expected {expected} fields `time_s,delay_ms` (CSV format, set by the first data \
                 line), found {found}"
            ),
            TraceErrorKind::NotANumber { column, text } => {
                write!(f, "{column} {text:?} is not a number")
            }
            TraceErrorKind::OutOfRange {
                column,
                value,
                allowed,
            } => write!(f, "{column} = {value} is not allowed: {allowed}"),
            TraceErrorKind::NotIncreasing { time_s, previous_s } => write!(
                f,
                "time_s = {time_s} is not after the previous row's {previous_s} (times must \
                 increase)"
            ),
            TraceErrorKind::TooLong => {
                write!(f, "more than {MAX_TRACE_LINES} data lines")
            }
        }
    }
}

impl std::error::Error for TraceError {}

fn err(line: usize, kind: TraceErrorKind) -> TraceError {
    TraceError { line, kind }
}

fn number(line: usize, column: &'static str, text: &str) -> Result<f64, TraceError> {
    text.parse::<f64>().map_err(|_| {
        err(
            line,
            TraceErrorKind::NotANumber {
                column,
                text: text.chars().take(40).collect(),
            },
        )
    })
}

fn delay(line: usize, text: &str) -> Result<f64, TraceError> {
    let v = number(line, "delay_ms", text)?;
    if v.is_finite() && (0.0..=MAX_DELAY_MS).contains(&v) {
        Ok(v)
    } else {
        Err(err(
            line,
            TraceErrorKind::OutOfRange {
                column: "delay_ms",
                value: v,
                allowed: "a finite delay in [0, 10000] ms",
            },
        ))
    }
}

/// Parses a trace (see the [module docs](self) for the formats).
pub fn parse_trace(text: &str) -> Result<Trace, TraceError> {
    let mut csv: Option<bool> = None;
    let mut per_sample = Vec::new();
    let mut timed: Vec<(f64, f64)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let fields = content.split(',').count();
        let is_csv = match csv {
            Some(c) => c,
            None => {
                let c = fields > 1;
                csv = Some(c);
                if !content.bytes().any(|b| b.is_ascii_digit())
                    && content.split(',').any(|f| f.trim().parse::<f64>().is_err())
                {
                    // Header line.
                    continue;
                }
                c
            }
        };
        if per_sample.len() + timed.len() >= MAX_TRACE_LINES {
            return Err(err(line, TraceErrorKind::TooLong));
        }
        if is_csv {
            if fields != 2 {
                return Err(err(
                    line,
                    TraceErrorKind::FieldCount {
                        expected: 2,
                        found: fields,
                    },
                ));
            }
            let mut it = content.split(',');
            let t_text = it.next().unwrap_or("").trim();
            let d_text = it.next().unwrap_or("").trim();
            let t = number(line, "time_s", t_text)?;
            if !(t.is_finite() && t >= 0.0) {
                return Err(err(
                    line,
                    TraceErrorKind::OutOfRange {
                        column: "time_s",
                        value: t,
                        allowed: "a finite time ≥ 0 s",
                    },
                ));
            }
            if let Some(&(prev, _)) = timed.last() {
                if t <= prev {
                    return Err(err(
                        line,
                        TraceErrorKind::NotIncreasing {
                            time_s: t,
                            previous_s: prev,
                        },
                    ));
                }
            }
            let d = delay(line, d_text)?;
            timed.push((t, d));
        } else {
            if fields != 1 {
                return Err(err(
                    line,
                    TraceErrorKind::FieldCount {
                        expected: 1,
                        found: fields,
                    },
                ));
            }
            per_sample.push(delay(line, content)?);
        }
    }
    match csv {
        Some(true) if !timed.is_empty() => Ok(Trace::Timed(timed)),
        Some(false) if !per_sample.is_empty() => Ok(Trace::PerSample(per_sample)),
        _ => Err(err(0, TraceErrorKind::Empty)),
    }
}

/// Reads and parses a trace file (construction time only).
pub fn load_trace(path: &std::path::Path) -> Result<Trace, TraceError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| err(0, TraceErrorKind::Io(e.to_string())))?;
    parse_trace(&text)
}

impl Trace {
    /// Number of data points.
    pub fn len(&self) -> usize {
        match self {
            Trace::PerSample(v) => v.len(),
            Trace::Timed(v) => v.len(),
        }
    }

    /// Whether the trace has no data (never true for a parsed trace).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Largest delay in the trace, ms.
    pub fn max_ms(&self) -> f64 {
        match self {
            Trace::PerSample(v) => v.iter().copied().fold(0.0, f64::max),
            Trace::Timed(v) => v.iter().map(|p| p.1).fold(0.0, f64::max),
        }
    }

    /// Delay at time `t_s` after the start, for an input rate `rate_hz` (per-sample format).
    /// No allocation; O(1) per-sample, O(log n) CSV.
    pub fn value_at(&self, t_s: f64, rate_hz: f64, repeat: bool) -> f64 {
        let t_s = if t_s.is_finite() { t_s.max(0.0) } else { 0.0 };
        match self {
            Trace::PerSample(v) => {
                let n = v.len();
                if n == 0 {
                    return 0.0;
                }
                // Small epsilon so a stepped clock exactly on the sample grid maps to its index.
                let idx = (t_s * rate_hz + 1e-6).floor();
                let idx = if idx.is_finite() && idx > 0.0 {
                    idx as u64
                } else {
                    0
                };
                let i = if repeat {
                    (idx % n as u64) as usize
                } else {
                    (idx.min(n as u64 - 1)) as usize
                };
                v.get(i).copied().unwrap_or(0.0)
            }
            Trace::Timed(v) => {
                let (Some(&first), Some(&last)) = (v.first(), v.last()) else {
                    return 0.0;
                };
                let t = if repeat && last.0 > 0.0 {
                    t_s % last.0
                } else {
                    t_s
                };
                if t <= first.0 {
                    return first.1;
                }
                if t >= last.0 {
                    return last.1;
                }
                let i = v.partition_point(|p| p.0 <= t);
                match (v.get(i.wrapping_sub(1)), v.get(i)) {
                    (Some(&(t0, d0)), Some(&(t1, d1))) if t1 > t0 => {
                        d0 + (d1 - d0) * ((t - t0) / (t1 - t0))
                    }
                    (Some(&(_, d0)), _) => d0,
                    _ => last.1,
                }
            }
        }
    }
}
