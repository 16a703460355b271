//! The wire format of one link message: a fixed prefix, then a data, ping or pong body.
//!
//! Every integer is little-endian and every field is written one by one, so the format does not
//! depend on the host's layout. A frame is:
//!
//! | offset | bytes | field |
//! |-------:|------:|-------|
//! | 0      | 4     | magic `b"TDLK"` |
//! | 4      | 2     | [`WIRE_VERSION`] |
//! | 6      | 1     | [`Kind`]: 1 = data, 2 = ping, 3 = pong |
//! | 7      | 1     | reserved: 0 on send, ignored on receipt |
//! | 8      | 48    | deployment name, zero-padded |
//! | 56     | 32    | sender host name, zero-padded |
//! | 88     | 32    | payload type, zero-padded: [`PAYLOAD_TYPE`] in data frames, empty (and ignored) in ping and pong |
//! | 120    | 8     | frame seq, per sender and kind, from 1 |
//! | 128    | 8     | sent_ns: the sender's `CLOCK_MONOTONIC` when it handed the frame to the network |
//! | 136    | …     | body |
//!
//! Bodies: data = link name (32, zero-padded `[a-z0-9_-]`) + the [`TaskPacket`], every field in
//! declaration order, `_reserved` included; ping = `t1_ns` + the pinger's [`SysClock`]; pong =
//! `t1_ns`, `t2_ns`, `t3_ns`, the ping's seq + the responder's [`SysClock`]. A [`SysClock`] is
//! `rt_minus_mono_ns: i64, maxerror_ns: u64`, with `maxerror_ns == u64::MAX` meaning "not
//! synchronised" (`None`).
//!
//! [`Codec::decode`] refuses a frame that is not for us with a [`Refusal`] and never allocates or
//! panics; it does not validate the packet's values (a NaN passes through bit-exactly: validation
//! is the consumer's job).

#![forbid(unsafe_code)]

use core::fmt;

use tandem_ipc::names::MAX_DEPLOYMENT_LEN;
use tandem_ipc::{Header, TaskPacket, TaskSignal, MAX_CHANNELS, MAX_TASK_DIM};

use crate::clock::SysClock;

/// First four bytes of every frame.
pub const MAGIC: [u8; 4] = *b"TDLK";
/// Version of this format; a frame of another version is refused.
pub const WIRE_VERSION: u16 = 1;
/// Payload type of data frames: the `type_name` of [`TaskPacket`].
pub const PAYLOAD_TYPE: &str = "tandem.TaskPacket.v2";
/// Longest sender host name, bytes.
pub const MAX_HOST_LEN: usize = 32;
/// Length of the payload-type field.
pub const PAYLOAD_TYPE_LEN: usize = 32;
/// Longest link name, bytes.
pub const LINK_NAME_LEN: usize = 32;

/// Length of the prefix every frame starts with.
pub const PREFIX_LEN: usize =
    4 + 2 + 1 + 1 + MAX_DEPLOYMENT_LEN + MAX_HOST_LEN + PAYLOAD_TYPE_LEN + 8 + 8;
const SYS_CLOCK_LEN: usize = 8 + 8;
const TASK_SIGNAL_LEN: usize = 4 + 4 + 3 * MAX_TASK_DIM * 8;
/// Encoded length of a [`TaskPacket`].
pub const TASK_PACKET_LEN: usize = 8 + 8 + 4 + 4 + 4 + 4 + MAX_CHANNELS * TASK_SIGNAL_LEN;
const DATA_BODY_LEN: usize = LINK_NAME_LEN + TASK_PACKET_LEN;
const PING_BODY_LEN: usize = 8 + SYS_CLOCK_LEN;
const PONG_BODY_LEN: usize = 8 * 4 + SYS_CLOCK_LEN;
/// Largest encoded frame (a data frame): encode into a `[u8; MAX_FRAME]`.
pub const MAX_FRAME: usize = PREFIX_LEN + DATA_BODY_LEN;

const _: () = assert!(PAYLOAD_TYPE.len() <= PAYLOAD_TYPE_LEN);
const _: () = assert!(PREFIX_LEN + PING_BODY_LEN <= MAX_FRAME);
const _: () = assert!(PREFIX_LEN + PONG_BODY_LEN <= MAX_FRAME);

/// What a frame carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    Data,
    Ping,
    Pong,
}

impl Kind {
    /// The kind byte on the wire.
    pub const fn as_u8(self) -> u8 {
        match self {
            Kind::Data => 1,
            Kind::Ping => 2,
            Kind::Pong => 3,
        }
    }
    /// The kind of a kind byte, if it is one.
    pub const fn from_u8(b: u8) -> Option<Self> {
        match b {
            1 => Some(Kind::Data),
            2 => Some(Kind::Ping),
            3 => Some(Kind::Pong),
            _ => None,
        }
    }
    /// Exact encoded length of a frame of this kind, prefix included.
    pub const fn frame_len(self) -> usize {
        PREFIX_LEN
            + match self {
                Kind::Data => DATA_BODY_LEN,
                Kind::Ping => PING_BODY_LEN,
                Kind::Pong => PONG_BODY_LEN,
            }
    }
    /// Lower-case name: `data`, `ping`, `pong`.
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Data => "data",
            Kind::Ping => "ping",
            Kind::Pong => "pong",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A zero-padded fixed-size text field as it is on the wire. The text ends at the first NUL (or
/// fills the field); bytes after that NUL are ignored. Display is lossy (U+FFFD for invalid
/// UTF-8), Debug is quoted and escaped; neither allocates.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Text<const N: usize>([u8; N]);

impl<const N: usize> Text<N> {
    /// The empty text.
    pub const EMPTY: Self = Self([0; N]);

    /// `s` in a field of `N` bytes; `None` if it is longer than `N` bytes or contains a NUL.
    pub fn new(s: &str) -> Option<Self> {
        if s.len() > N || s.as_bytes().contains(&0) {
            return None;
        }
        let mut raw = [0; N];
        raw[..s.len()].copy_from_slice(s.as_bytes());
        Some(Self(raw))
    }
    /// The field exactly as received.
    pub const fn from_raw(raw: [u8; N]) -> Self {
        Self(raw)
    }
    /// The field's bytes, padding included.
    pub const fn raw(&self) -> &[u8; N] {
        &self.0
    }
    /// The text's bytes, up to the first NUL.
    pub fn as_bytes(&self) -> &[u8] {
        let end = self.0.iter().position(|&b| b == 0).unwrap_or(N);
        &self.0[..end]
    }
    /// The text, if it is valid UTF-8.
    pub fn to_str(&self) -> Option<&str> {
        core::str::from_utf8(self.as_bytes()).ok()
    }
    /// The text; if it is not valid UTF-8, its longest valid prefix. (Every name in a decoded
    /// [`Frame`] is valid.)
    pub fn as_str(&self) -> &str {
        let b = self.as_bytes();
        match core::str::from_utf8(b) {
            Ok(s) => s,
            Err(e) => core::str::from_utf8(&b[..e.valid_up_to()]).unwrap_or(""),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.0.first().is_none_or(|&b| b == 0)
    }
}

impl<const N: usize> fmt::Display for Text<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for chunk in self.as_bytes().utf8_chunks() {
            f.write_str(chunk.valid())?;
            if !chunk.invalid().is_empty() {
                f.write_str("\u{FFFD}")?;
            }
        }
        Ok(())
    }
}

impl<const N: usize> fmt::Debug for Text<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("\"")?;
        for chunk in self.as_bytes().utf8_chunks() {
            write!(f, "{}", chunk.valid().escape_debug())?;
            for b in chunk.invalid() {
                write!(f, "\\x{b:02x}")?;
            }
        }
        f.write_str("\"")
    }
}

/// True if `b` is a valid sender host name: 1–[`MAX_HOST_LEN`] bytes of UTF-8 without control
/// characters.
fn is_host(b: &[u8]) -> bool {
    !b.is_empty()
        && b.len() <= MAX_HOST_LEN
        && core::str::from_utf8(b).is_ok_and(|s| !s.chars().any(char::is_control))
}

/// True if `b` is a valid link name: 1–[`LINK_NAME_LEN`] characters of `[a-z0-9_-]`.
fn is_link_name(b: &[u8]) -> bool {
    !b.is_empty()
        && b.len() <= LINK_NAME_LEN
        && b.iter()
            .all(|&c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == b'-' || c == b'_')
}

/// A validated link name: 1–[`LINK_NAME_LEN`] characters of `[a-z0-9_-]`.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct LinkName(Text<LINK_NAME_LEN>);

impl LinkName {
    pub fn new(name: &str) -> Result<Self, String> {
        match Text::new(name) {
            Some(t) if is_link_name(name.as_bytes()) => Ok(Self(t)),
            _ => Err(format!(
                "link name {name:?} is invalid: use 1–{LINK_NAME_LEN} characters of [a-z0-9_-]"
            )),
        }
    }
    pub fn as_str(&self) -> &str {
        self.0.as_str()
    }
    pub const fn text(&self) -> &Text<LINK_NAME_LEN> {
        &self.0
    }
}

impl fmt::Display for LinkName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

impl fmt::Debug for LinkName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&self.0, f)
    }
}

/// The prefix fields a receiver needs (the deployment and payload type were checked).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Prefix {
    pub kind: Kind,
    /// The sender's host name.
    pub host: Text<MAX_HOST_LEN>,
    /// Per sender and kind, from 1.
    pub seq: u64,
    /// The sender's `CLOCK_MONOTONIC` when it sent the frame, ns.
    pub sent_ns: u64,
}

/// A clock-exchange request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ping {
    /// The pinger's clock at sending (also the prefix's `sent_ns`).
    pub t1_ns: u64,
    /// The pinger's system clock, if it is synchronised.
    pub sys: Option<SysClock>,
}

/// The answer to a [`Ping`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pong {
    /// The ping's `t1_ns`, echoed.
    pub t1_ns: u64,
    /// The responder's clock at receipt of the ping.
    pub t2_ns: u64,
    /// The responder's clock at sending the pong (also the prefix's `sent_ns`).
    pub t3_ns: u64,
    /// The ping's frame seq, echoed.
    pub ping_seq: u64,
    /// The responder's system clock, if it is synchronised.
    pub sys: Option<SysClock>,
}

/// A frame's body.
// By value on purpose: decoding allocates nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Body {
    Data { link: LinkName, packet: TaskPacket },
    Ping(Ping),
    Pong(Pong),
}

/// A decoded frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub prefix: Prefix,
    pub body: Body,
}

/// Number of [`Refusal`] kinds: counters indexed by [`Refusal::index`].
pub const REFUSAL_KINDS: usize = 10;
/// Name of each refusal kind, by [`Refusal::index`].
pub const REFUSAL_NAMES: [&str; REFUSAL_KINDS] = [
    "short",
    "magic",
    "wire_version",
    "kind",
    "deployment",
    "payload_type",
    "length",
    "host",
    "link_name",
    "from_self",
];

/// Why [`Codec::decode`] refused a frame. Holds no heap data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// Shorter than the prefix.
    Short {
        len: usize,
        need: usize,
    },
    Magic {
        got: [u8; 4],
    },
    WireVersion {
        got: u16,
    },
    Kind {
        got: u8,
    },
    /// From another deployment.
    Deployment {
        got: Text<MAX_DEPLOYMENT_LEN>,
        ours: Text<MAX_DEPLOYMENT_LEN>,
    },
    /// A data frame of another payload type.
    PayloadType {
        got: Text<PAYLOAD_TYPE_LEN>,
    },
    /// Not the exact length of a frame of its kind.
    Length {
        kind: Kind,
        len: usize,
        need: usize,
    },
    /// The sender host name is empty, not UTF-8 or has control characters.
    Host {
        got: Text<MAX_HOST_LEN>,
    },
    /// The link name of a data frame is not 1–32 characters of `[a-z0-9_-]`.
    LinkName {
        got: Text<LINK_NAME_LEN>,
    },
    /// Sent by this host (a loop, or two hosts with one name).
    FromSelf {
        host: Text<MAX_HOST_LEN>,
    },
}

impl Refusal {
    /// Counter index, `< REFUSAL_KINDS`.
    pub const fn index(&self) -> usize {
        match self {
            Refusal::Short { .. } => 0,
            Refusal::Magic { .. } => 1,
            Refusal::WireVersion { .. } => 2,
            Refusal::Kind { .. } => 3,
            Refusal::Deployment { .. } => 4,
            Refusal::PayloadType { .. } => 5,
            Refusal::Length { .. } => 6,
            Refusal::Host { .. } => 7,
            Refusal::LinkName { .. } => 8,
            Refusal::FromSelf { .. } => 9,
        }
    }
    /// The kind's name, e.g. `deployment`.
    pub const fn name(&self) -> &'static str {
        REFUSAL_NAMES[self.index()]
    }
    /// The name of counter `i` (`"?"` if out of range).
    pub fn name_of(i: usize) -> &'static str {
        REFUSAL_NAMES.get(i).copied().unwrap_or("?")
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::Short { len, need } => {
                write!(f, "frame of {len} bytes (a frame is at least {need} bytes)")
            }
            Refusal::Magic { got } => write!(
                f,
                "magic b\"{}\" (a tandem link frame starts with b\"TDLK\")",
                got.escape_ascii()
            ),
            Refusal::WireVersion { got } => {
                write!(f, "wire version {got} (this link speaks version {WIRE_VERSION})")
            }
            Refusal::Kind { got } => {
                write!(f, "frame kind {got} (expected 1 = data, 2 = ping or 3 = pong)")
            }
            Refusal::Deployment { got, ours } => {
                write!(f, "deployment {got:?} (this link serves {ours:?})")
            }
            Refusal::PayloadType { got } => {
                write!(f, "payload type {got:?} (this link carries {PAYLOAD_TYPE:?})")
            }
            Refusal::Length { kind, len, need } => {
                write!(f, "{kind} frame of {len} bytes (a {kind} frame is {need} bytes)")
            }
            Refusal::Host { got } => write!(
                f,
                "sender host {got:?} (expected 1–{MAX_HOST_LEN} bytes of UTF-8 without control characters)"
            ),
            Refusal::LinkName { got } => write!(
                f,
                "link name {got:?} (expected 1–{LINK_NAME_LEN} characters of [a-z0-9_-])"
            ),
            Refusal::FromSelf { host } => write!(
                f,
                "sender host {host:?} is this host (a loop, or two hosts with one name)"
            ),
        }
    }
}

impl std::error::Error for Refusal {}

/// Writes little-endian fields at increasing offsets; writes past the end are dropped (never
/// happens: every frame fits [`MAX_FRAME`]).
struct Writer<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) {
        let end = self.pos.saturating_add(b.len());
        if let Some(dst) = self.buf.get_mut(self.pos..end) {
            dst.copy_from_slice(b);
        }
        self.pos = end;
    }
    fn u8(&mut self, v: u8) {
        self.bytes(&[v]);
    }
    fn u16(&mut self, v: u16) {
        self.bytes(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    fn i64(&mut self, v: i64) {
        self.bytes(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.u64(x.to_bits());
        }
    }
    fn sys(&mut self, s: Option<SysClock>) {
        match s {
            Some(s) => {
                self.i64(s.rt_minus_mono_ns);
                self.u64(s.maxerror_ns);
            }
            None => {
                self.i64(0);
                self.u64(u64::MAX);
            }
        }
    }
}

/// Reads little-endian fields at increasing offsets; reads past the end give zeros (never
/// happens: lengths are checked first).
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn array<const N: usize>(&mut self) -> [u8; N] {
        let mut a = [0; N];
        let end = self.pos.saturating_add(N);
        if let Some(src) = self.buf.get(self.pos..end) {
            a.copy_from_slice(src);
        }
        self.pos = end;
        a
    }
    fn u8(&mut self) -> u8 {
        self.array::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.array())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.array())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.array())
    }
    fn i64(&mut self) -> i64 {
        i64::from_le_bytes(self.array())
    }
    fn f64s<const N: usize>(&mut self) -> [f64; N] {
        let mut v = [0.0; N];
        for x in &mut v {
            *x = f64::from_bits(self.u64());
        }
        v
    }
    fn sys(&mut self) -> Option<SysClock> {
        let rt_minus_mono_ns = self.i64();
        let maxerror_ns = self.u64();
        (maxerror_ns != u64::MAX).then_some(SysClock {
            rt_minus_mono_ns,
            maxerror_ns,
        })
    }
}

fn write_packet(w: &mut Writer<'_>, p: &TaskPacket) {
    w.u64(p.header.seq);
    w.u64(p.header.stamp_ns);
    w.u32(p.header.source_id);
    w.u32(p.header.flags);
    w.u32(p.channel_count);
    w.u32(p._reserved);
    for c in &p.channels {
        w.u32(c.dim);
        w.u32(c._reserved);
        w.f64s(&c.x);
        w.f64s(&c.xd);
        w.f64s(&c.f);
    }
}

fn read_signal(r: &mut Reader<'_>) -> TaskSignal {
    TaskSignal {
        dim: r.u32(),
        _reserved: r.u32(),
        x: r.f64s(),
        xd: r.f64s(),
        f: r.f64s(),
    }
}

fn read_packet(r: &mut Reader<'_>) -> TaskPacket {
    TaskPacket {
        header: Header {
            seq: r.u64(),
            stamp_ns: r.u64(),
            source_id: r.u32(),
            flags: r.u32(),
        },
        channel_count: r.u32(),
        _reserved: r.u32(),
        channels: core::array::from_fn(|_| read_signal(r)),
    }
}

/// The local end of the link: what it stamps on every frame it sends and what it requires of
/// every frame it receives (the same deployment, another host).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Codec {
    deployment: Text<MAX_DEPLOYMENT_LEN>,
    host: Text<MAX_HOST_LEN>,
}

impl Codec {
    /// The codec of `host` in `deployment`. The deployment must be a valid
    /// [`DeploymentName`](tandem_ipc::DeploymentName); the host 1–32 bytes without control
    /// characters, and distinct from every other host of the link (a frame stamped with our own
    /// host name is refused as a loop).
    pub fn new(deployment: &str, host: &str) -> Result<Self, String> {
        tandem_ipc::DeploymentName::new(deployment).map_err(|e| e.to_string())?;
        let deployment = Text::new(deployment)
            .ok_or_else(|| format!("deployment name {deployment:?} is too long"))?;
        if !is_host(host.as_bytes()) {
            return Err(format!(
                "host name {host:?} is invalid: use 1–{MAX_HOST_LEN} bytes without control characters"
            ));
        }
        let host = Text::new(host).ok_or_else(|| format!("host name {host:?} is invalid"))?;
        Ok(Self { deployment, host })
    }
    pub fn deployment(&self) -> &str {
        self.deployment.as_str()
    }
    pub fn host(&self) -> &str {
        self.host.as_str()
    }

    fn prefix(&self, w: &mut Writer<'_>, kind: Kind, seq: u64, sent_ns: u64) {
        w.bytes(&MAGIC);
        w.u16(WIRE_VERSION);
        w.u8(kind.as_u8());
        w.u8(0);
        w.bytes(self.deployment.raw());
        w.bytes(self.host.raw());
        match kind {
            Kind::Data => w.bytes(
                Text::<PAYLOAD_TYPE_LEN>::new(PAYLOAD_TYPE)
                    .unwrap_or(Text::EMPTY)
                    .raw(),
            ),
            Kind::Ping | Kind::Pong => w.bytes(Text::<PAYLOAD_TYPE_LEN>::EMPTY.raw()),
        }
        w.u64(seq);
        w.u64(sent_ns);
    }

    /// Encodes a data frame into `out`; returns its length ([`Kind::frame_len`] of `Data`).
    pub fn encode_data(
        &self,
        seq: u64,
        sent_ns: u64,
        link: &LinkName,
        packet: &TaskPacket,
        out: &mut [u8; MAX_FRAME],
    ) -> usize {
        let mut w = Writer { buf: out, pos: 0 };
        self.prefix(&mut w, Kind::Data, seq, sent_ns);
        w.bytes(link.0.raw());
        write_packet(&mut w, packet);
        w.pos
    }

    /// Encodes a ping frame (its `sent_ns` is `ping.t1_ns`) into `out`; returns its length.
    pub fn encode_ping(&self, seq: u64, ping: &Ping, out: &mut [u8; MAX_FRAME]) -> usize {
        let mut w = Writer { buf: out, pos: 0 };
        self.prefix(&mut w, Kind::Ping, seq, ping.t1_ns);
        w.u64(ping.t1_ns);
        w.sys(ping.sys);
        w.pos
    }

    /// Encodes a pong frame (its `sent_ns` is `pong.t3_ns`) into `out`; returns its length.
    pub fn encode_pong(&self, seq: u64, pong: &Pong, out: &mut [u8; MAX_FRAME]) -> usize {
        let mut w = Writer { buf: out, pos: 0 };
        self.prefix(&mut w, Kind::Pong, seq, pong.t3_ns);
        w.u64(pong.t1_ns);
        w.u64(pong.t2_ns);
        w.u64(pong.t3_ns);
        w.u64(pong.ping_seq);
        w.sys(pong.sys);
        w.pos
    }

    /// Decodes one frame. Checks, in order: length ≥ prefix, magic, wire version, kind,
    /// deployment, payload type (data), exact length, host name, link name (data), not from
    /// this host.
    pub fn decode(&self, bytes: &[u8]) -> Result<Frame, Refusal> {
        if bytes.len() < PREFIX_LEN {
            return Err(Refusal::Short {
                len: bytes.len(),
                need: PREFIX_LEN,
            });
        }
        let mut r = Reader { buf: bytes, pos: 0 };
        let magic: [u8; 4] = r.array();
        if magic != MAGIC {
            return Err(Refusal::Magic { got: magic });
        }
        let version = r.u16();
        if version != WIRE_VERSION {
            return Err(Refusal::WireVersion { got: version });
        }
        let kind_byte = r.u8();
        let kind = Kind::from_u8(kind_byte).ok_or(Refusal::Kind { got: kind_byte })?;
        let _reserved = r.u8();
        let deployment = Text::<MAX_DEPLOYMENT_LEN>::from_raw(r.array());
        if deployment.as_bytes() != self.deployment.as_bytes() {
            return Err(Refusal::Deployment {
                got: deployment,
                ours: self.deployment,
            });
        }
        let host = Text::<MAX_HOST_LEN>::from_raw(r.array());
        let payload_type = Text::<PAYLOAD_TYPE_LEN>::from_raw(r.array());
        if kind == Kind::Data && payload_type.as_bytes() != PAYLOAD_TYPE.as_bytes() {
            return Err(Refusal::PayloadType { got: payload_type });
        }
        let seq = r.u64();
        let sent_ns = r.u64();
        let need = kind.frame_len();
        if bytes.len() != need {
            return Err(Refusal::Length {
                kind,
                len: bytes.len(),
                need,
            });
        }
        if !is_host(host.as_bytes()) {
            return Err(Refusal::Host { got: host });
        }
        let link = match kind {
            Kind::Data => {
                let link = Text::<LINK_NAME_LEN>::from_raw(r.array());
                if !is_link_name(link.as_bytes()) {
                    return Err(Refusal::LinkName { got: link });
                }
                Some(LinkName(link))
            }
            Kind::Ping | Kind::Pong => None,
        };
        if host.as_bytes() == self.host.as_bytes() {
            return Err(Refusal::FromSelf { host });
        }
        let body = match (kind, link) {
            (Kind::Data, Some(link)) => Body::Data {
                link,
                packet: read_packet(&mut r),
            },
            (Kind::Ping, _) => Body::Ping(Ping {
                t1_ns: r.u64(),
                sys: r.sys(),
            }),
            (Kind::Pong, _) | (Kind::Data, None) => Body::Pong(Pong {
                t1_ns: r.u64(),
                t2_ns: r.u64(),
                t3_ns: r.u64(),
                ping_seq: r.u64(),
                sys: r.sys(),
            }),
        };
        Ok(Frame {
            prefix: Prefix {
                kind,
                host,
                seq,
                sent_ns,
            },
            body,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn codec(host: &str) -> Codec {
        Codec::new("lab-1", host).unwrap()
    }

    fn sample_packet() -> TaskPacket {
        let mut p = TaskPacket::zeroed();
        p.header = Header {
            seq: 0x0102_0304_0506_0708,
            stamp_ns: u64::MAX - 5,
            source_id: 0xdead_beef,
            flags: 0x8000_0001,
        };
        p.channel_count = 2;
        p._reserved = 0x1234_5678;
        for (c, ch) in p.channels.iter_mut().enumerate() {
            ch.dim = c as u32 + 1;
            ch._reserved = 0xa5a5_0000 + c as u32;
            for i in 0..MAX_TASK_DIM {
                ch.x[i] = (c * 100 + i) as f64 + 0.25;
                ch.xd[i] = -((c * 100 + i) as f64) - 0.5;
                ch.f[i] = 1e-300 * (i as f64 + 1.0);
            }
        }
        // Special values that must survive bit-exactly.
        p.channels[0].x[0] = f64::from_bits(0x7ff0_0000_0000_0001); // signalling NaN
        p.channels[0].x[1] = f64::from_bits(0xfff8_dead_beef_0001); // negative quiet NaN, payload
        p.channels[0].x[2] = -0.0;
        p.channels[0].x[3] = f64::INFINITY;
        p.channels[0].x[4] = f64::NEG_INFINITY;
        p.channels[0].x[5] = f64::from_bits(1); // smallest subnormal
        p
    }

    fn packet_bits(p: &TaskPacket) -> Vec<u64> {
        let mut v = vec![
            p.header.seq,
            p.header.stamp_ns,
            p.header.source_id as u64,
            p.header.flags as u64,
            p.channel_count as u64,
            p._reserved as u64,
        ];
        for c in &p.channels {
            v.push(c.dim as u64);
            v.push(c._reserved as u64);
            v.extend(c.x.iter().chain(&c.xd).chain(&c.f).map(|x| x.to_bits()));
        }
        v
    }

    fn data_frame(from: &Codec, packet: &TaskPacket) -> Vec<u8> {
        let mut out = [0; MAX_FRAME];
        let n = from.encode_data(7, 99, &LinkName::new("t1").unwrap(), packet, &mut out);
        out[..n].to_vec()
    }

    fn all_refusals() -> Vec<Refusal> {
        vec![
            Refusal::Short {
                len: 3,
                need: PREFIX_LEN,
            },
            Refusal::Magic { got: *b"XXXX" },
            Refusal::WireVersion { got: 2 },
            Refusal::Kind { got: 9 },
            Refusal::Deployment {
                got: Text::new("a").unwrap(),
                ours: Text::new("b").unwrap(),
            },
            Refusal::PayloadType {
                got: Text::new("x").unwrap(),
            },
            Refusal::Length {
                kind: Kind::Ping,
                len: 1,
                need: 2,
            },
            Refusal::Host { got: Text::EMPTY },
            Refusal::LinkName {
                got: Text::new("A").unwrap(),
            },
            Refusal::FromSelf {
                host: Text::new("h").unwrap(),
            },
        ]
    }

    #[test]
    fn sizes() {
        assert_eq!(PREFIX_LEN, 136);
        assert_eq!(TASK_PACKET_LEN, 640);
        // Every byte of the repr(C) packet is a field we encode (no padding, nothing skipped).
        assert_eq!(TASK_PACKET_LEN, core::mem::size_of::<TaskPacket>());
        assert_eq!(MAX_FRAME, 808);
        assert_eq!(Kind::Data.frame_len(), MAX_FRAME);
        assert_eq!(Kind::Ping.frame_len(), 160);
        assert_eq!(Kind::Pong.frame_len(), 184);
    }

    #[test]
    fn payload_type_is_the_type_name_of_task_packet() {
        // `ZeroCopySend::type_name` is an `unsafe fn`; read the attribute from the source.
        let src = include_str!("../../ipc-types/src/payload.rs");
        let at = src
            .find("pub struct TaskPacket {")
            .expect("TaskPacket in payload.rs");
        let attr = "#[type_name(\"";
        let start = src[..at].rfind(attr).expect("type_name attribute") + attr.len();
        let end = start + src[start..].find('"').unwrap();
        assert!(
            !src[end..at].contains("pub struct"),
            "the attribute belongs to TaskPacket"
        );
        assert_eq!(&src[start..end], PAYLOAD_TYPE);
    }

    #[test]
    fn layout_is_explicit_little_endian() {
        let c = codec("alpha");
        let p = sample_packet();
        let f = data_frame(&c, &p);
        assert_eq!(f.len(), MAX_FRAME);
        assert_eq!(&f[0..4], b"TDLK");
        assert_eq!(&f[4..6], &[1, 0]);
        assert_eq!(f[6], 1);
        assert_eq!(f[7], 0);
        assert_eq!(&f[8..13], b"lab-1");
        assert!(f[13..56].iter().all(|&b| b == 0));
        assert_eq!(&f[56..61], b"alpha");
        assert!(f[61..88].iter().all(|&b| b == 0));
        assert_eq!(&f[88..88 + PAYLOAD_TYPE.len()], PAYLOAD_TYPE.as_bytes());
        assert!(f[88 + PAYLOAD_TYPE.len()..120].iter().all(|&b| b == 0));
        assert_eq!(&f[120..128], &7u64.to_le_bytes());
        assert_eq!(&f[128..136], &99u64.to_le_bytes());
        assert_eq!(&f[136..138], b"t1");
        assert!(f[138..168].iter().all(|&b| b == 0));
        assert_eq!(&f[168..176], &[8, 7, 6, 5, 4, 3, 2, 1]);
        assert_eq!(&f[176..184], &(u64::MAX - 5).to_le_bytes());
        assert_eq!(&f[184..188], &[0xef, 0xbe, 0xad, 0xde]);
        assert_eq!(&f[188..192], &0x8000_0001u32.to_le_bytes());
        assert_eq!(&f[192..196], &2u32.to_le_bytes());
        assert_eq!(&f[196..200], &0x1234_5678u32.to_le_bytes());
        // channel 0 at 200: dim, reserved, x[0]
        assert_eq!(&f[200..204], &1u32.to_le_bytes());
        assert_eq!(&f[204..208], &0xa5a5_0000u32.to_le_bytes());
        assert_eq!(&f[208..216], &0x7ff0_0000_0000_0001u64.to_le_bytes());
        // xd[0] after the 6 x's, f[5] ends the channel; channel 1 starts at 200 + 152.
        assert_eq!(&f[256..264], &(-0.5f64).to_bits().to_le_bytes());
        assert_eq!(&f[344..352], &(6e-300f64).to_bits().to_le_bytes());
        assert_eq!(&f[352..356], &2u32.to_le_bytes());
        assert_eq!(&f[360..368], &100.25f64.to_bits().to_le_bytes());
    }

    #[test]
    fn data_roundtrip_is_bit_exact() {
        let (a, b) = (codec("alpha"), codec("beta"));
        let p = sample_packet();
        let frame = b.decode(&data_frame(&a, &p)).unwrap();
        assert_eq!(frame.prefix.kind, Kind::Data);
        assert_eq!(frame.prefix.host.as_str(), "alpha");
        assert_eq!((frame.prefix.seq, frame.prefix.sent_ns), (7, 99));
        let Body::Data { link, packet } = frame.body else {
            panic!("not data: {frame:?}")
        };
        assert_eq!(link.as_str(), "t1");
        assert_eq!(packet_bits(&packet), packet_bits(&p));
        assert!(packet.channels[0].x[0].is_nan());
    }

    #[test]
    fn ping_pong_roundtrip() {
        let (a, b) = (codec("alpha"), codec("beta"));
        let mut out = [0; MAX_FRAME];
        let sys = SysClock {
            rt_minus_mono_ns: -42,
            maxerror_ns: 1_500,
        };
        for s in [Some(sys), None] {
            let ping = Ping { t1_ns: 123, sys: s };
            let n = a.encode_ping(3, &ping, &mut out);
            assert_eq!(n, Kind::Ping.frame_len());
            assert_eq!(&out[88..120], &[0; 32], "ping frames carry no payload type");
            let f = b.decode(&out[..n]).unwrap();
            assert_eq!(f.prefix.kind, Kind::Ping);
            assert_eq!((f.prefix.seq, f.prefix.sent_ns), (3, 123));
            assert_eq!(f.body, Body::Ping(ping));

            let pong = Pong {
                t1_ns: 123,
                t2_ns: u64::MAX,
                t3_ns: 1 << 63,
                ping_seq: 3,
                sys: s,
            };
            let n = b.encode_pong(4, &pong, &mut out);
            assert_eq!(n, Kind::Pong.frame_len());
            let f = a.decode(&out[..n]).unwrap();
            assert_eq!(f.prefix.kind, Kind::Pong);
            assert_eq!((f.prefix.seq, f.prefix.sent_ns), (4, 1 << 63));
            assert_eq!(f.prefix.host.as_str(), "beta");
            assert_eq!(f.body, Body::Pong(pong));
        }
        // A SysClock whose error is u64::MAX is "not synchronised".
        let ping = Ping {
            t1_ns: 1,
            sys: Some(SysClock {
                rt_minus_mono_ns: 5,
                maxerror_ns: u64::MAX,
            }),
        };
        let n = a.encode_ping(1, &ping, &mut out);
        let Body::Ping(got) = b.decode(&out[..n]).unwrap().body else {
            panic!()
        };
        assert_eq!(got.sys, None);
    }

    #[test]
    fn refuses_short_frames() {
        let c = codec("beta");
        let f = data_frame(&codec("alpha"), &sample_packet());
        for len in [0, 1, 4, PREFIX_LEN - 1] {
            assert_eq!(
                c.decode(&f[..len]),
                Err(Refusal::Short {
                    len,
                    need: PREFIX_LEN
                })
            );
        }
    }

    #[test]
    fn refuses_bad_magic_version_kind() {
        let c = codec("beta");
        let good = data_frame(&codec("alpha"), &sample_packet());

        let mut f = good.clone();
        f[3] = b'X';
        f[4] = 9; // a bad version too: magic is checked first
        assert_eq!(c.decode(&f), Err(Refusal::Magic { got: *b"TDLX" }));

        let mut f = good.clone();
        f[4..6].copy_from_slice(&2u16.to_le_bytes());
        f[6] = 0; // a bad kind too: the version is checked first
        assert_eq!(c.decode(&f), Err(Refusal::WireVersion { got: 2 }));
        let mut f = good.clone();
        f[4..6].copy_from_slice(&0x0100u16.to_le_bytes()); // big-endian 1
        assert_eq!(c.decode(&f), Err(Refusal::WireVersion { got: 0x0100 }));

        for k in [0u8, 4, 255] {
            let mut f = good.clone();
            f[6] = k;
            f[8] = b'z'; // a bad deployment too: the kind is checked first
            assert_eq!(c.decode(&f), Err(Refusal::Kind { got: k }));
        }

        let mut f = good.clone();
        f[7] = 0xff; // the reserved byte is ignored
        assert!(c.decode(&f).is_ok());
    }

    #[test]
    fn refuses_another_deployment() {
        let other = Codec::new("foo", "alpha").unwrap();
        let ours = Codec::new("bar", "beta").unwrap();
        let mut f = data_frame(&other, &sample_packet());
        f[88] = b'X'; // a bad payload type too: the deployment is checked first
        let r = ours.decode(&f).unwrap_err();
        assert_eq!(
            r.to_string(),
            r#"deployment "foo" (this link serves "bar")"#
        );
        assert_eq!(r.name(), "deployment");
        // A prefix of ours is not ours.
        let longer = Codec::new("bar-2", "alpha").unwrap();
        let mut out = [0; MAX_FRAME];
        let n = longer.encode_ping(
            1,
            &Ping {
                t1_ns: 1,
                sys: None,
            },
            &mut out,
        );
        assert!(matches!(
            ours.decode(&out[..n]),
            Err(Refusal::Deployment { .. })
        ));
    }

    #[test]
    fn refuses_another_payload_type() {
        let c = codec("beta");
        let mut f = data_frame(&codec("alpha"), &sample_packet());
        let v1 = b"tandem.TaskPacket.v1";
        f[88..88 + v1.len()].copy_from_slice(v1);
        f.push(0); // a bad length too: the payload type is checked first
        let r = c.decode(&f).unwrap_err();
        assert_eq!(
            r.to_string(),
            r#"payload type "tandem.TaskPacket.v1" (this link carries "tandem.TaskPacket.v2")"#
        );
        // An empty payload type (what ping and pong carry) is not a data frame's.
        let mut f = data_frame(&codec("alpha"), &sample_packet());
        f[88..120].fill(0);
        assert_eq!(c.decode(&f), Err(Refusal::PayloadType { got: Text::EMPTY }));
        // Ping and pong ignore the field.
        let mut out = [0; MAX_FRAME];
        let n = codec("alpha").encode_ping(
            1,
            &Ping {
                t1_ns: 1,
                sys: None,
            },
            &mut out,
        );
        out[88..92].copy_from_slice(b"junk");
        assert!(c.decode(&out[..n]).is_ok());
    }

    #[test]
    fn refuses_wrong_lengths() {
        let (a, c) = (codec("alpha"), codec("beta"));
        let mut f = data_frame(&a, &sample_packet());
        f.push(0);
        assert_eq!(
            c.decode(&f),
            Err(Refusal::Length {
                kind: Kind::Data,
                len: MAX_FRAME + 1,
                need: MAX_FRAME
            })
        );
        f.truncate(MAX_FRAME - 1);
        let r = c.decode(&f).unwrap_err();
        assert_eq!(
            r,
            Refusal::Length {
                kind: Kind::Data,
                len: MAX_FRAME - 1,
                need: MAX_FRAME
            }
        );
        assert_eq!(
            r.to_string(),
            "data frame of 807 bytes (a data frame is 808 bytes)"
        );
        // A ping padded to a pong's length is still a ping of the wrong length.
        let mut out = [0; MAX_FRAME];
        let n = a.encode_ping(
            1,
            &Ping {
                t1_ns: 1,
                sys: None,
            },
            &mut out,
        );
        assert_eq!(
            c.decode(&out[..Kind::Pong.frame_len()]),
            Err(Refusal::Length {
                kind: Kind::Ping,
                len: 184,
                need: n
            })
        );
        // The prefix alone.
        assert!(matches!(
            c.decode(&out[..PREFIX_LEN]),
            Err(Refusal::Length {
                kind: Kind::Ping,
                len: PREFIX_LEN,
                ..
            })
        ));
    }

    #[test]
    fn refuses_bad_names() {
        let c = codec("beta");
        let good = data_frame(&codec("alpha"), &sample_packet());
        let host = |bytes: &[u8]| {
            let mut f = good.clone();
            f[56..88].fill(0);
            f[56..56 + bytes.len()].copy_from_slice(bytes);
            c.decode(&f)
        };
        assert!(matches!(host(b""), Err(Refusal::Host { .. })));
        assert!(matches!(host(b"al\xffpha"), Err(Refusal::Host { .. })));
        assert!(matches!(host(b"al\npha"), Err(Refusal::Host { .. })));
        let r = host(b"\xc3").unwrap_err();
        assert_eq!(
            r.to_string(),
            "sender host \"\\xc3\" (expected 1–32 bytes of UTF-8 without control characters)"
        );
        assert!(host("hôte.example".as_bytes()).is_ok());
        assert!(
            host(&[b'h'; 32]).is_ok(),
            "a full field needs no terminator"
        );

        let link = |bytes: &[u8]| {
            let mut f = good.clone();
            f[136..168].fill(0);
            f[136..136 + bytes.len()].copy_from_slice(bytes);
            c.decode(&f)
        };
        for bad in [&b""[..], b"T1", b"t 1", b"t.1", b"\xff"] {
            assert!(
                matches!(link(bad), Err(Refusal::LinkName { .. })),
                "{bad:?}"
            );
        }
        assert!(link(b"op_to-robot_2").is_ok());
        assert!(link(&[b'a'; 32]).is_ok());
        assert_eq!(
            link(b"T1").unwrap_err().to_string(),
            r#"link name "T1" (expected 1–32 characters of [a-z0-9_-])"#
        );
        // Bytes after the terminating NUL are ignored.
        let mut f = good.clone();
        f[140] = b'x';
        assert!(c.decode(&f).is_ok());
    }

    #[test]
    fn refuses_own_frames() {
        let c = codec("alpha");
        let f = data_frame(&c, &sample_packet());
        let r = c.decode(&f).unwrap_err();
        assert_eq!(
            r,
            Refusal::FromSelf {
                host: Text::new("alpha").unwrap()
            }
        );
        assert_eq!(
            r.to_string(),
            r#"sender host "alpha" is this host (a loop, or two hosts with one name)"#
        );
        // The length is checked before the host: a truncated own frame is a length refusal.
        assert!(matches!(
            c.decode(&f[..f.len() - 1]),
            Err(Refusal::Length { .. })
        ));
        // A host whose name has ours as a prefix is another host.
        assert!(codec("alpha2").decode(&f).is_ok());
    }

    #[test]
    fn refusal_counters_and_messages() {
        let all = all_refusals();
        assert_eq!(all.len(), REFUSAL_KINDS);
        for (i, r) in all.iter().enumerate() {
            assert_eq!(r.index(), i);
            assert_eq!(r.name(), REFUSAL_NAMES[i]);
            assert_eq!(Refusal::name_of(i), REFUSAL_NAMES[i]);
            let msg = r.to_string();
            assert!(!msg.contains('\n'), "{msg}");
            assert!(msg.contains('('), "says what is expected: {msg}");
        }
        assert_eq!(Refusal::name_of(REFUSAL_KINDS), "?");
        let mut names = REFUSAL_NAMES.to_vec();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), REFUSAL_KINDS);
        assert_eq!(
            Refusal::Magic {
                got: [0, b'D', 0xff, b'"']
            }
            .to_string(),
            r#"magic b"\x00D\xff\"" (a tandem link frame starts with b"TDLK")"#
        );
        assert_eq!(
            Refusal::WireVersion { got: 7 }.to_string(),
            "wire version 7 (this link speaks version 1)"
        );
        assert!(core::mem::size_of::<Refusal>() <= 128);
    }

    #[test]
    fn codec_and_link_name_validation() {
        let e = Codec::new(&"d".repeat(49), "h").unwrap_err();
        assert!(e.contains("deployment"), "{e}");
        assert!(Codec::new(&"d".repeat(48), "h").is_ok());
        let e = Codec::new("Lab", "h").unwrap_err();
        assert!(e.contains("deployment"), "{e}");
        let e = Codec::new("lab", &"h".repeat(33)).unwrap_err();
        assert!(e.contains("host"), "{e}");
        assert!(Codec::new("lab", &"h".repeat(32)).is_ok());
        assert!(Codec::new("lab", "").unwrap_err().contains("host"));
        assert!(Codec::new("lab", "a\0b").unwrap_err().contains("host"));
        assert!(Codec::new("lab", "a\tb").unwrap_err().contains("host"));
        let c = Codec::new("lab", "Host-1.example").unwrap();
        assert_eq!((c.deployment(), c.host()), ("lab", "Host-1.example"));

        assert!(LinkName::new("t1").is_ok());
        assert!(LinkName::new(&"a".repeat(32)).is_ok());
        for bad in ["", "T1", "t 1", "t\u{e9}", &"a".repeat(33)] {
            let e = LinkName::new(bad).unwrap_err();
            assert!(e.contains("link name"), "{e}");
        }
    }

    #[test]
    fn text_is_lossy_and_never_panics() {
        let t = Text::<4>::from_raw([b'a', 0xff, b'b', 0]);
        assert_eq!(t.as_bytes(), b"a\xffb");
        assert_eq!(t.to_str(), None);
        assert_eq!(t.as_str(), "a");
        assert_eq!(t.to_string(), "a\u{FFFD}b");
        assert_eq!(format!("{t:?}"), r#""a\xffb""#);
        let full = Text::<2>::from_raw(*b"ab");
        assert_eq!(full.as_str(), "ab");
        assert!(!full.is_empty());
        assert!(Text::<2>::EMPTY.is_empty());
        assert_eq!(Text::<2>::new("abc"), None);
        assert_eq!(Text::<2>::new("a\0"), None);
        assert_eq!(
            format!("{:?}", Text::<8>::new("a\"b\n").unwrap()),
            r#""a\"b\n""#
        );
    }

    fn arb_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<u64>(),
            // NaN and infinities with arbitrary payloads and signs
            any::<u64>().prop_map(|b| b | 0x7ff0_0000_0000_0000),
            Just(0x8000_0000_0000_0000u64),
        ]
        .prop_map(f64::from_bits)
    }

    fn arb_signal() -> impl Strategy<Value = TaskSignal> {
        (
            any::<(u32, u32)>(),
            prop::array::uniform6(arb_f64()),
            prop::array::uniform6(arb_f64()),
            prop::array::uniform6(arb_f64()),
        )
            .prop_map(|((dim, _reserved), x, xd, f)| TaskSignal {
                dim,
                _reserved,
                x,
                xd,
                f,
            })
    }

    fn arb_packet() -> impl Strategy<Value = TaskPacket> {
        (
            any::<(u64, u64, u32, u32, u32, u32)>(),
            prop::array::uniform4(arb_signal()),
        )
            .prop_map(
                |((seq, stamp_ns, source_id, flags, channel_count, _reserved), channels)| {
                    TaskPacket {
                        header: Header {
                            seq,
                            stamp_ns,
                            source_id,
                            flags,
                        },
                        channel_count,
                        _reserved,
                        channels,
                    }
                },
            )
    }

    fn arb_sys() -> impl Strategy<Value = Option<SysClock>> {
        prop::option::of(
            (any::<i64>(), 0..u64::MAX).prop_map(|(rt_minus_mono_ns, maxerror_ns)| SysClock {
                rt_minus_mono_ns,
                maxerror_ns,
            }),
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn data_roundtrips_any_packet(
            p in arb_packet(),
            seq in any::<u64>(),
            sent in any::<u64>(),
            link in "[a-z0-9_-]{1,32}",
        ) {
            let (a, b) = (codec("alpha"), codec("beta"));
            let link = LinkName::new(&link).unwrap();
            let mut out = [0; MAX_FRAME];
            let n = a.encode_data(seq, sent, &link, &p, &mut out);
            prop_assert_eq!(n, MAX_FRAME);
            let f = b.decode(&out[..n]).unwrap();
            prop_assert_eq!((f.prefix.seq, f.prefix.sent_ns), (seq, sent));
            let Body::Data { link: l, packet } = f.body else { panic!("not data") };
            prop_assert_eq!(l, link);
            prop_assert_eq!(packet_bits(&packet), packet_bits(&p));
        }

        #[test]
        fn clock_frames_roundtrip(
            t in any::<(u64, u64, u64, u64, u64)>(),
            s1 in arb_sys(),
            s2 in arb_sys(),
        ) {
            let (a, b) = (codec("alpha"), codec("beta"));
            let mut out = [0; MAX_FRAME];
            let ping = Ping { t1_ns: t.0, sys: s1 };
            let n = a.encode_ping(t.4, &ping, &mut out);
            prop_assert_eq!(b.decode(&out[..n]).unwrap().body, Body::Ping(ping));
            let pong = Pong { t1_ns: t.0, t2_ns: t.1, t3_ns: t.2, ping_seq: t.3, sys: s2 };
            let n = b.encode_pong(t.4, &pong, &mut out);
            prop_assert_eq!(a.decode(&out[..n]).unwrap().body, Body::Pong(pong));
        }

        #[test]
        fn decode_never_panics_on_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..1200)) {
            let _ = codec("beta").decode(&bytes);
        }

        #[test]
        fn decode_never_panics_behind_a_valid_prefix(
            kind in 0u8..5,
            body in prop::collection::vec(any::<u8>(), 0..900),
        ) {
            let a = codec("alpha");
            let mut f = data_frame(&a, &sample_packet());
            f.truncate(PREFIX_LEN);
            f[6] = kind;
            f.extend_from_slice(&body);
            if let Ok(frame) = codec("beta").decode(&f) {
                prop_assert_eq!(f.len(), frame.prefix.kind.frame_len());
            }
        }

        #[test]
        fn decode_never_panics_on_mutated_frames(
            kind in 0usize..3,
            edits in prop::collection::vec((any::<usize>(), any::<u8>()), 1..8),
            cut in any::<usize>(),
        ) {
            let a = codec("alpha");
            let mut out = [0; MAX_FRAME];
            let n = match kind {
                0 => a.encode_data(1, 2, &LinkName::new("t1").unwrap(), &sample_packet(), &mut out),
                1 => a.encode_ping(1, &Ping { t1_ns: 2, sys: None }, &mut out),
                _ => a.encode_pong(1, &Pong { t1_ns: 1, t2_ns: 2, t3_ns: 3, ping_seq: 4, sys: None }, &mut out),
            };
            let mut f = out[..n].to_vec();
            for (i, b) in edits {
                let i = i % n;
                f[i] = b;
            }
            f.truncate(cut % (n + 1));
            if let Ok(frame) = codec("beta").decode(&f) {
                prop_assert_eq!(f.len(), frame.prefix.kind.frame_len());
            }
        }
    }
}
