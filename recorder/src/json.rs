//! JSON encoding of the payloads and their JSON Schemas (what Foxglove and PlotJuggler decode).
//!
//! Arrays are cut to their valid length (`count`, `dim`, `channel_count`), so a plot shows only
//! real values; non-finite numbers become `null`. Runs on the writer thread, never in a cycle.

use crate::channels::{Payload, PayloadKind};
use serde_json::{json, Value};
use std::fmt::Write;
use tandem_ipc::{read_name, Header, TaskSignal};

/// A small JSON writer into a reused buffer.
struct J<'a> {
    s: &'a mut String,
    first: bool,
}

impl<'a> J<'a> {
    fn obj(s: &'a mut String) -> Self {
        s.push('{');
        Self { s, first: true }
    }
    fn key(&mut self, k: &str) -> &mut String {
        if !self.first {
            self.s.push(',');
        }
        self.first = false;
        let _ = write!(self.s, "\"{k}\":");
        self.s
    }
    fn num(&mut self, k: &str, v: f64) {
        num(self.key(k), v);
    }
    fn int(&mut self, k: &str, v: u64) {
        let _ = write!(self.key(k), "{v}");
    }
    fn arr(&mut self, k: &str, v: &[f64]) {
        let s = self.key(k);
        s.push('[');
        for (i, x) in v.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            num(s, *x);
        }
        s.push(']');
    }
    fn texts(&mut self, k: &str, v: impl Iterator<Item = String>) {
        let a: Vec<Value> = v.map(Value::String).collect();
        self.key(k).push_str(&Value::Array(a).to_string());
    }
    fn text(&mut self, k: &str, v: &str) {
        let escaped = Value::String(v.to_owned()).to_string();
        self.key(k).push_str(&escaped);
    }
    fn header(&mut self, h: &Header) {
        let s = self.key("header");
        let mut o = J::obj(s);
        o.int("seq", h.seq);
        o.int("stamp_ns", h.stamp_ns);
        o.int("source_id", u64::from(h.source_id));
        o.int("flags", u64::from(h.flags));
        o.end();
    }
    fn end(self) {
        self.s.push('}');
    }
}

/// Appends `v` as a JSON number (`null` if not finite).
pub(crate) fn num(s: &mut String, v: f64) {
    if v.is_finite() {
        // Debug prints the shortest round-trip form, with an exponent for tiny/huge values.
        let _ = write!(s, "{v:?}");
    } else {
        s.push_str("null");
    }
}

fn upto(n: u32, cap: usize) -> usize {
    (n as usize).min(cap)
}

fn signals(o: &mut J, count: u32, ch: &[TaskSignal]) {
    let s = o.key("channels");
    s.push('[');
    for (i, c) in ch.iter().take(upto(count, ch.len())).enumerate() {
        if i > 0 {
            s.push(',');
        }
        let d = upto(c.dim, c.x.len());
        let mut t = J::obj(s);
        t.int("dim", u64::from(c.dim));
        t.arr("x", &c.x[..d]);
        t.arr("xd", &c.xd[..d]);
        t.arr("f", &c.f[..d]);
        t.end();
    }
    s.push(']');
}

/// Encodes `p` as one JSON object into `out` (cleared first).
pub fn encode(p: &Payload, out: &mut String) {
    out.clear();
    let mut o = J::obj(out);
    o.header(p.header());
    match p {
        Payload::State(s) => {
            let n = upto(s.count, s.q.len());
            o.int("count", u64::from(s.count));
            o.arr("q", &s.q[..n]);
            o.arr("qd", &s.qd[..n]);
            o.arr("wrench", &s.wrench[..upto(s.wrench_count, 6)]);
            o.arr("base_pose", &s.base_pose);
        }
        Payload::Command(c) => {
            let n = upto(c.count, c.torque.len());
            o.int("count", u64::from(c.count));
            o.int("mode", u64::from(c.mode));
            o.int("mixed_split", u64::from(c.mixed_split));
            o.int("state_age_ns", u64::from(c.state_age_ns));
            o.arr("torque", &c.torque[..n]);
            o.arr("velocity", &c.velocity[..n]);
        }
        Payload::Descriptor(d) => {
            let n = upto(d.dof, d.q_min.len());
            o.text("name", &read_name(&d.name));
            o.int("kind", u64::from(d.kind));
            o.int("dof", u64::from(d.dof));
            o.int("task_dim", u64::from(d.task_dim));
            o.num("rate_hz", d.rate_hz);
            o.arr("q_min", &d.q_min[..n]);
            o.arr("q_max", &d.q_max[..n]);
            o.arr("qd_max", &d.qd_max[..n]);
            o.arr("torque_max", &d.torque_max[..n]);
            o.texts("joint_names", d.joint_names[..n].iter().map(read_name));
        }
        Payload::Truth(t) => {
            o.arr("x_ee", &t.x_ee);
            o.arr("mp_pose", &t.mp_pose);
            o.num("door_angle", t.door_angle);
            o.arr("contact_force", &t.contact_force);
            o.int("collisions", t.collisions);
            o.int("in_collision", u64::from(t.in_collision));
            o.int("in_contact", u64::from(t.in_contact));
            o.num("sim_time_s", t.sim_time_s);
        }
        Payload::TruthVector(t) => {
            o.num("sim_time_s", t.sim_time_s);
            o.arr("values", &t.values[..upto(t.count, t.values.len())]);
        }
        Payload::Task(p) => signals(&mut o, p.channel_count, &p.channels),
        Payload::Status(s) => {
            o.text("process", &read_name(&s.process));
            o.int("lifecycle", u64::from(s.lifecycle));
            o.int("state_flags", u64::from(s.state_flags));
            o.int("cycles", s.cycles);
            o.int("overruns", s.overruns);
            o.int("samples_received", s.samples_received);
            o.int("samples_rejected", s.samples_rejected);
            o.int("watchdog_trips", s.watchdog_trips);
            o.int("period_err_p99_ns", s.period_err_p99_ns);
            o.int("period_err_max_ns", s.period_err_max_ns);
            o.int("compute_p99_ns", s.compute_p99_ns);
            o.int("input_age_p99_ns", s.input_age_p99_ns);
            o.arr("extra", &s.extra);
        }
        Payload::Control(c) => {
            o.int("command", u64::from(c.command));
            o.text("reason", &read_name(&c.reason));
        }
    }
    o.end();
}

fn numbers() -> Value {
    json!({"type": "array", "items": {"type": ["number", "null"]}})
}

fn ints(names: &[&str]) -> serde_json::Map<String, Value> {
    names
        .iter()
        .map(|n| ((*n).to_owned(), json!({"type": "integer"})))
        .collect()
}

/// JSON Schema (draft 2020-12) of a payload kind's messages.
pub fn schema(kind: PayloadKind) -> Value {
    let mut p = serde_json::Map::new();
    p.insert(
        "header".into(),
        json!({"type": "object", "properties": ints(&["seq", "stamp_ns", "source_id", "flags"])}),
    );
    let arrays = |p: &mut serde_json::Map<String, Value>, names: &[&str]| {
        for n in names {
            p.insert((*n).into(), numbers());
        }
    };
    match kind {
        PayloadKind::State => {
            p.extend(ints(&["count"]));
            arrays(&mut p, &["q", "qd", "wrench", "base_pose"]);
        }
        PayloadKind::Command => {
            p.extend(ints(&["count", "mode", "mixed_split", "state_age_ns"]));
            arrays(&mut p, &["torque", "velocity"]);
        }
        PayloadKind::Descriptor => {
            p.insert("name".into(), json!({"type": "string"}));
            p.extend(ints(&["kind", "dof", "task_dim"]));
            p.insert("rate_hz".into(), json!({"type": "number"}));
            arrays(&mut p, &["q_min", "q_max", "qd_max", "torque_max"]);
            p.insert(
                "joint_names".into(),
                json!({"type": "array", "items": {"type": "string"}}),
            );
        }
        PayloadKind::Truth => {
            arrays(&mut p, &["x_ee", "mp_pose", "contact_force"]);
            p.insert("door_angle".into(), json!({"type": ["number", "null"]}));
            p.insert("sim_time_s".into(), json!({"type": ["number", "null"]}));
            p.extend(ints(&["collisions", "in_collision", "in_contact"]));
        }
        PayloadKind::TruthVector => {
            arrays(&mut p, &["values"]);
            p.insert("sim_time_s".into(), json!({"type": ["number", "null"]}));
        }
        PayloadKind::Task => {
            let mut sig = ints(&["dim"]);
            arrays(&mut sig, &["x", "xd", "f"]);
            p.insert(
                "channels".into(),
                json!({"type": "array", "items": {"type": "object", "properties": sig}}),
            );
        }
        PayloadKind::Status => {
            p.insert("process".into(), json!({"type": "string"}));
            p.extend(ints(&[
                "lifecycle",
                "state_flags",
                "cycles",
                "overruns",
                "samples_received",
                "samples_rejected",
                "watchdog_trips",
                "period_err_p99_ns",
                "period_err_max_ns",
                "compute_p99_ns",
                "input_age_p99_ns",
            ]));
            arrays(&mut p, &["extra"]);
        }
        PayloadKind::Control => {
            p.extend(ints(&["command"]));
            p.insert("reason".into(), json!({"type": "string"}));
        }
    }
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": kind.type_name(),
        "type": "object",
        "properties": p,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tandem_ipc::{JointState, TaskPacket};

    #[test]
    fn encodes_valid_json_cut_to_count() {
        let mut s = JointState::zeroed();
        s.header = Header::valid(7, 123, 4);
        s.count = 2;
        s.q[0] = 1.5;
        s.q[1] = f64::NAN;
        s.q[2] = 9.0;
        s.qd[0] = 1e-9;
        let mut out = String::new();
        encode(&Payload::State(s), &mut out);
        let v: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["header"]["seq"], 7);
        assert_eq!(v["q"].as_array().unwrap().len(), 2);
        assert!(v["q"][1].is_null());
        assert_eq!(v["qd"][0].as_f64(), Some(1e-9));

        let mut p = TaskPacket::zeroed();
        p.channel_count = 1;
        p.channels[0].dim = 3;
        p.channels[0].x = [0.1, 0.2, 0.3, 9.0, 9.0, 9.0];
        encode(&Payload::Task(p), &mut out);
        let v: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["channels"][0]["x"][2].as_f64(), Some(0.3));
        assert_eq!(v["channels"].as_array().unwrap().len(), 1);
    }

    #[test]
    fn schemas_are_objects() {
        for k in [
            PayloadKind::State,
            PayloadKind::Command,
            PayloadKind::Descriptor,
            PayloadKind::Truth,
            PayloadKind::TruthVector,
            PayloadKind::Task,
            PayloadKind::Status,
            PayloadKind::Control,
        ] {
            assert_eq!(schema(k)["type"], "object");
        }
    }
}
