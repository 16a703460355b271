//! `tandem`: the operator CLI.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;
use tandem_cli::{check, control, status, up};

#[derive(Parser)]
#[command(
    name = "tandem",
    version,
    about = "Operate tandem deployments: dual-user haptic teleoperation of a WMM"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Start a whole deployment (default: the embedded door-opening with T1 = 50 ms, T2 = 70 ms).
    Up {
        /// Deployment file.
        config: Option<PathBuf>,
        /// Stop after this many seconds (default: until Ctrl-C / SIGTERM).
        #[arg(long)]
        duration: Option<f64>,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
        /// Override the deployment name (isolates parallel runs on one machine).
        #[arg(long)]
        name: Option<String>,
    },
    /// Validate a deployment file and report the delay-stability analysis of its gains.
    Check {
        /// Deployment file (default: the embedded default).
        config: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Live status of a running deployment.
    Status {
        /// Deployment name.
        #[arg(long, default_value = "door-opening-delay")]
        deployment: String,
        /// Print one snapshot as JSON and exit.
        #[arg(long)]
        json: bool,
        /// Refresh until Ctrl-C.
        #[arg(long)]
        watch: bool,
    },
    /// Kinematics at a configuration: FK, position Jacobian, H, ∇H, σ_min.
    Model {
        /// wmm, gen3, phantom or quanser.
        robot: String,
        /// Comma-separated joint values (rad; wmm: x, y, φ, q1..q7).
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        #[arg(long)]
        json: bool,
    },
    /// Latch every site of a deployment into safe state.
    Estop {
        #[arg(long, default_value = "door-opening-delay")]
        deployment: String,
        #[arg(long, default_value = "operator request")]
        reason: String,
    },
    /// Change the relay of a running deployment without restart.
    Relay {
        #[command(subcommand)]
        cmd: RelayCmd,
    },
    /// Clear a latched e-stop.
    Reset {
        #[arg(long, default_value = "door-opening-delay")]
        deployment: String,
    },
}

#[derive(Subcommand)]
enum RelayCmd {
    /// Set delay, jitter or loss of one direction (applies from the next sample).
    Set {
        #[arg(long, default_value = "door-opening-delay")]
        deployment: String,
        /// t1 (operator→robot) or t2 (robot→operator).
        #[arg(long)]
        direction: String,
        /// Constant delay, e.g. 80ms.
        #[arg(long)]
        delay: Option<String>,
        /// Jitter spread, e.g. 5ms (0 removes jitter).
        #[arg(long)]
        jitter: Option<String>,
        /// Bernoulli loss probability 0..1 (0 removes loss).
        #[arg(long)]
        loss: Option<f64>,
    },
}

fn main() -> ExitCode {
    tandem_runtime::logging::init("tandem");
    match run(Cli::parse()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn json<T: serde::Serialize>(v: &T) -> Result<String, String> {
    serde_json::to_string_pretty(v).map_err(|e| e.to_string())
}

fn run(cli: Cli) -> Result<bool, String> {
    match cli.cmd {
        Cmd::Up {
            config,
            duration,
            json: as_json,
            name,
        } => {
            let stop = Arc::new(AtomicBool::new(false));
            for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
                signal_hook::flag::register(sig, Arc::clone(&stop)).map_err(|e| e.to_string())?;
            }
            let opts = up::UpOptions {
                config,
                duration_s: duration,
                name,
                bin_dir: None,
            };
            let report = up::up(&opts, &stop)?;
            if as_json {
                println!("{}", json(&report)?);
            } else {
                print!("{}", up::render(&report));
            }
            Ok(report.ok)
        }
        Cmd::Check {
            config,
            json: as_json,
        } => {
            let r = check::check(config.as_deref())?;
            if as_json {
                println!("{}", json(&r)?);
            } else {
                print!("{}", check::render(&r));
            }
            Ok(true)
        }
        Cmd::Status {
            deployment,
            json: as_json,
            watch,
        } => loop {
            let snap = status::snapshot(&deployment, Duration::from_millis(300))?;
            if as_json {
                println!("{}", json(&snap)?);
                return Ok(true);
            }
            if watch {
                print!("\x1b[2J\x1b[H");
            }
            print!("{}", status::render(&snap));
            if !watch {
                return Ok(true);
            }
        },
        Cmd::Model {
            robot,
            q,
            json: as_json,
        } => {
            let q: Vec<f64> = q
                .split(',')
                .map(|v| {
                    v.trim()
                        .parse::<f64>()
                        .map_err(|e| format!("--q: {v:?} is not a number ({e})"))
                })
                .collect::<Result<_, _>>()?;
            let r = tandem_model::model_report(&robot, &q).map_err(|e| e.to_string())?;
            if as_json {
                println!("{}", json(&r)?);
            } else {
                println!("{robot} at q = {q:?}");
                println!("  position      {:?}", r.position);
                println!("  Jacobian      ");
                for row in &r.position_jacobian {
                    println!(
                        "    {}",
                        row.iter()
                            .map(|v| format!("{v:>9.4}"))
                            .collect::<Vec<_>>()
                            .join(" ")
                    );
                }
                println!("  H = det(JJᵀ)  {:.6}", r.manipulability);
                println!("  ∇H            {:?}", r.manipulability_gradient);
                println!("  σ_min         {:.6}", r.sigma_min);
            }
            Ok(true)
        }
        Cmd::Estop { deployment, reason } => {
            control::send(&deployment, tandem_ipc::control_command::ESTOP, &reason)?;
            println!("e-stop sent to {deployment}");
            Ok(true)
        }
        Cmd::Relay {
            cmd:
                RelayCmd::Set {
                    deployment,
                    direction,
                    delay,
                    jitter,
                    loss,
                },
        } => {
            let delay = delay.as_deref().map(control::parse_ms).transpose()?;
            let jitter = jitter.as_deref().map(control::parse_ms).transpose()?;
            let msg = control::relay_set(&deployment, &direction, delay, jitter, loss)?;
            println!("relay of {deployment}: {msg}");
            Ok(true)
        }
        Cmd::Reset { deployment } => {
            control::send(&deployment, tandem_ipc::control_command::RESET, "reset")?;
            println!("reset sent to {deployment}");
            Ok(true)
        }
    }
}
