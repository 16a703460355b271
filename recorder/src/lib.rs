//! `tandem-record`: records every channel of a deployment to an MCAP file.
//!
//! The loop ([`tap`]) drains one subscriber per channel every cycle into a preallocated
//! lock-free queue; a writer thread ([`writer`]) encodes the samples as JSON ([`json`], with a
//! JSON Schema per payload type, which Foxglove and PlotJuggler decode) and writes them with
//! topic = service name, log_time = the sender's stamp, publish_time = the receive time.
//! A full queue drops and counts; the counts per channel end up in the exit summary and in the
//! file's `tandem.recorder` metadata. [`read`] scans a recording back (export, report).
//! [`viz`] and [`viz_msgs`] add the channels a visualiser draws the robots from (`/tf`,
//! `/joint_states`, `/robot_description`), made on the writer thread.

pub mod channels;
pub mod flight;
pub mod json;
pub mod process;
pub mod read;
pub mod summary;
pub mod tap;
pub mod viz;
pub mod viz_msgs;
pub mod writer;

pub use channels::{deployment_channels, ChannelSpec, Entry, Payload, PayloadKind};
pub use writer::ChannelStats;

/// Default queue capacity, entries (about 3 s of a default deployment's ~11 000 samples/s).
pub const DEFAULT_QUEUE: usize = 32_768;
