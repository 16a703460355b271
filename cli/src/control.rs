//! `tandem estop` / `tandem reset`: publish a control request to every site of a deployment.

use tandem_ipc::{source, write_name, ControlRequest, Header};
use tandem_runtime::ports::{publish, ChannelKind, Ports};

/// Sends `command` (one of [`control_command`]) with a reason on the deployment's control service.
pub fn send(deployment: &str, command: u32, reason: &str) -> Result<(), String> {
    let ports = Ports::open(deployment, &format!("tandem-cli-{}", std::process::id()))
        .map_err(|e| e.to_string())?;
    let name = ports.names.control().map_err(|e| e.to_string())?;
    let p = ports
        .publisher::<ControlRequest>(&name, ChannelKind::Shared)
        .map_err(|e| e.to_string())?;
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
