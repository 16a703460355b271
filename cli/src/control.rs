//! `tandem estop` / `tandem reset`: publish a control request to every site of a deployment.

use tandem_ipc::{source, write_name, ControlRequest, Header};
use tandem_runtime::ports::{publish, ChannelKind, Ports};

/// Sends `command` (one of [`tandem_ipc::control_command`]) with a reason on the deployment's control service.
pub fn send(deployment: &str, command: u32, reason: &str) -> Result<(), tandem_runtime::Error> {
    let ports = Ports::open(deployment, &format!("tandem-cli-{}", std::process::id()))?;
    let name = ports.names.control()?;
    let p = ports.publisher::<ControlRequest>(&name, ChannelKind::Shared)?;
    let mut r = ControlRequest::zeroed();
    r.header = Header::valid(1, tandem_runtime::clock::monotonic_ns(), source::CLI);
    r.command = command;
    write_name(&mut r.reason, reason);
    // subscribers connect on their next cycle; give them time to see the publisher first
    std::thread::sleep(std::time::Duration::from_millis(50));
    for _ in 0..3 {
        if publish(&p, &r) {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        r.header.seq += 1;
    }
    Ok(())
}

/// How long `tandem dump` waits for the flight recorder's answer: its trigger waits the
/// post-trigger time (2 s by default) before it writes, and writing 30 s takes a few seconds.
const DUMP_WAIT: std::time::Duration = std::time::Duration::from_secs(30);

/// `tandem dump`: asks the deployment's flight recorder to write its ring now and waits until
/// its status counts the dump; returns the dump's number. A deployment without a flight
/// recorder is an error that says how to run one.
pub fn dump(deployment: &str, reason: &str) -> Result<u64, tandem_runtime::Error> {
    let mut w = crate::status::Watch::open(deployment)?;
    // the recorder's status: extra[3] dumps written, extra[4] 1 while a flight recorder
    let dumps = |w: &crate::status::Watch| {
        w.seen()
            .get("tandem-record")
            .map(|s| (s.status.extra[3] as u64, s.status.extra[4] == 1.0))
    };
    let t = std::time::Instant::now();
    let before = loop {
        w.poll();
        match dumps(&w) {
            Some((n, true)) => break n,
            Some((_, false)) => {
                return Err(format!(
                    "deployment {deployment}: its tandem-record is no flight recorder; run \
                     `tandem up --flight DIR` (or `tandem-record --flight-dir DIR`)"
                )
                .into())
            }
            None => {}
        }
        if t.elapsed() > std::time::Duration::from_secs(2) {
            return Err(format!(
                "deployment {deployment}: no tandem-record publishes status; run the flight \
                 recorder with `tandem up --flight DIR` (or `tandem-record --flight-dir DIR`)"
            )
            .into());
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    send(deployment, tandem_ipc::control_command::DUMP, reason)?;
    let t = std::time::Instant::now();
    while t.elapsed() < DUMP_WAIT {
        w.poll();
        if let Some((n, _)) = dumps(&w).filter(|(n, _)| *n > before) {
            return Ok(n);
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    Err(format!(
        "deployment {deployment}: the flight recorder did not write a dump within {} s (its \
         log says why)",
        DUMP_WAIT.as_secs()
    )
    .into())
}

/// Parses a duration in ms: `80ms`, `0.08s`, `80` (ms).
pub fn parse_ms(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, scale) = if let Some(v) = t.strip_suffix("ms") {
        (v, 1.0)
    } else if let Some(v) = t.strip_suffix('s') {
        (v, 1000.0)
    } else {
        (t, 1.0)
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("{s:?}: a duration like 80ms, 0.08s or 80"))?;
    if !v.is_finite() || v < 0.0 {
        return Err(format!("{s:?}: a non-negative duration"));
    }
    Ok(v * scale)
}

/// `tandem relay set`: changes one relay hop (a `[[link]]`, by name) at runtime; returns the
/// relay's answer (it refuses a name it does not serve, listing the ones it does).
pub fn relay_set(
    deployment: &str,
    link: &str,
    delay_ms: Option<f64>,
    jitter_ms: Option<f64>,
    loss: Option<f64>,
) -> Result<String, tandem_runtime::Error> {
    use tandem_ipc::RelaySet;
    if !tandem_ipc::names::is_component_name(link) {
        return Err(format!("--link {link:?}: a link name (1–31 characters of [a-z0-9_-])").into());
    }
    let ports = Ports::open(deployment, &format!("tandem-cli-{}", std::process::id()))?;
    let client = ports
        .relay_control()?
        .client_builder()
        .create()
        .map_err(|e| format!("relay control client: {e:?}"))?;
    let mut r = RelaySet::zeroed();
    r.header = Header::valid(1, tandem_runtime::clock::monotonic_ns(), source::CLI);
    tandem_ipc::write_name(&mut r.link, link);
    r.delay_ms = delay_ms.unwrap_or(f64::NAN);
    r.jitter_ms = jitter_ms.unwrap_or(f64::NAN);
    r.loss = loss.unwrap_or(f64::NAN);
    let pending = client.send_copy(r).map_err(|e| format!("send: {e:?}"))?;
    let t = std::time::Instant::now();
    while t.elapsed() < std::time::Duration::from_secs(3) {
        if let Ok(Some(reply)) = pending.receive() {
            let m = &reply.payload().message;
            let end = m.iter().position(|&b| b == 0).unwrap_or(m.len());
            let msg = String::from_utf8_lossy(&m[..end]).into_owned();
            return if reply.payload().applied == 1 {
                Ok(msg)
            } else {
                Err(format!("relay refused: {msg}").into())
            };
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    Err(
        format!("no answer from the relay of deployment {deployment} within 3 s (is it running?)")
            .into(),
    )
}
