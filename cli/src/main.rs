//! `tandem`: the operator CLI.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tandem_cli::{check, control, export, report, soak, status, up};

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

// The doc comments below are clap's help text, plain text rather than markdown: `<file stem>`
// and `[relay]` are meant literally.
#[allow(rustdoc::invalid_html_tags, rustdoc::broken_intra_doc_links)]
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
        /// Record every channel to an MCAP file (default: <deployment>-<unix time>.mcap).
        #[arg(long, num_args = 0..=1, default_missing_value = "", value_name = "PATH")]
        record: Option<PathBuf>,
        /// With --record: start a new file every SECS seconds (run.mcap, run-001.mcap, …).
        #[arg(long, value_name = "SECS")]
        record_split: Option<f64>,
        /// Time base, overriding the file's `clock`: wall (real time) or stepped (the whole
        /// deployment in lockstep by simulated time, as fast as it goes; --duration is simulated).
        #[arg(long, value_name = "wall|stepped")]
        clock: Option<String>,
        /// Run the flight recorder: the last 30 s of every channel, written to an MCAP file in
        /// DIR on an e-stop, a watchdog trip, a process death or stall, or `tandem dump`.
        #[arg(long, value_name = "DIR")]
        flight: Option<PathBuf>,
        /// Run every process of the deployment as a task of this one process, in one thread,
        /// on the stepped clock (implied): the same digests as separate processes, many times
        /// faster; for sweeps. The report adds each task's cycle cost and the compute floor.
        #[arg(long)]
        single_process: bool,
        /// Start only this host's share of a file with [[host]] entries: its sites with their
        /// devices and plants, its relay, and its tandem-link to the other hosts.
        #[arg(long, value_name = "NAME")]
        host: Option<String>,
    },
    /// Ask a running deployment's flight recorder to write its ring to a file now.
    Dump {
        /// Deployment name.
        #[arg(long, default_value = "door-opening-delay")]
        deployment: String,
        /// Why (goes into the file's metadata).
        #[arg(long, default_value = "tandem dump")]
        reason: String,
    },
    /// Export a recording: the channels with their counts (--list), or one channel as CSV.
    Export {
        /// The MCAP file (`tandem up --record`).
        file: PathBuf,
        /// Channel: full service name or its tail (`plant/wmm/state`, `teleop/t1/rx`).
        #[arg(long)]
        channel: Option<String>,
        /// CSV output file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
        /// List the channels and their message counts.
        #[arg(long)]
        list: bool,
        #[arg(long)]
        json: bool,
    },
    /// Plots (PNG) in the manner of the paper's figures and a Table III-style table.
    Report {
        /// The MCAP file (`tandem up --record`).
        file: PathBuf,
        /// Directory for the PNGs (default: <file stem>-report next to the file).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Same as `--format json`.
        #[arg(long)]
        json: bool,
        /// text (stdout), json (stdout), or html: one self-contained page, `report.html` in the
        /// output directory, figures inline (its path is printed).
        #[arg(long, value_enum, default_value_t = ReportFormat::Text)]
        format: ReportFormat,
        /// Further recordings to tabulate beside this one (seed 003: AHPF against CHPF per
        /// scenario); repeatable.
        #[arg(long)]
        compare: Vec<PathBuf>,
    },
    /// Run a deployment for hours with injected delay/jitter/loss and looping operator scripts.
    Soak {
        /// Deployment file (default: the embedded default).
        config: Option<PathBuf>,
        /// How long, e.g. 3600, 90s, 30m, 1h.
        #[arg(long, default_value = "1h")]
        duration: String,
        /// jitter-loss (default), bursty, sine, or a TOML file with a [relay] table.
        #[arg(long)]
        delay_profile: Option<String>,
        /// Override the deployment name.
        #[arg(long)]
        name: Option<String>,
        /// Directory for the recording.
        #[arg(long, default_value = ".")]
        out: PathBuf,
        /// Seconds between checkpoint lines in the log.
        #[arg(long, default_value_t = 60.0)]
        checkpoint: f64,
        /// Seconds of recording per file (a soak of hours is a series of MCAP files).
        #[arg(long, default_value_t = 600.0)]
        split: f64,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        #[arg(long)]
        json: bool,
        /// Inject faults at seeded random times: SIGKILL + restart, SIGSTOP/SIGCONT stalls and
        /// relay profile switches of every process but the recorder; the report gets a fault
        /// table (detected, time to safe state, recovered, resume torque ratio).
        #[arg(long)]
        chaos: bool,
        /// --chaos: seed of the fault schedule (times, kinds, targets, lengths).
        #[arg(long, default_value_t = tandem_cli::chaos::DEFAULT_SEED)]
        seed: u64,
        /// --chaos: mean seconds between a recovery and the next fault (exponential gaps, at
        /// least 2 s; the first fault 10 s after the start, none in the last 12 s).
        #[arg(long, default_value_t = tandem_cli::chaos::DEFAULT_INTERVAL_S)]
        chaos_interval: f64,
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

/// What `tandem report` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum ReportFormat {
    Text,
    Json,
    Html,
}

#[derive(Subcommand)]
enum RelayCmd {
    /// Set delay, jitter or loss of one link (applies from the next sample).
    Set {
        #[arg(long, default_value = "door-opening-delay")]
        deployment: String,
        /// The link's name (`[[link]] name`; t1 operator→robot, t2 robot→operator in a two-site
        /// file). `--direction` is the earlier spelling.
        #[arg(long, alias = "direction")]
        link: String,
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

fn json<T: serde::Serialize>(v: &T) -> Result<String, tandem_runtime::Error> {
    Ok(serde_json::to_string_pretty(v)?)
}

/// A flag set by SIGINT/SIGTERM.
fn stop_flag() -> Result<Arc<AtomicBool>, tandem_runtime::Error> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }
    Ok(stop)
}

/// `3600`, `90s`, `30m`, `1h` → seconds.
fn parse_duration(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, scale) = match t.char_indices().last() {
        Some((i, 'h')) => (&t[..i], 3600.0),
        Some((i, 'm')) => (&t[..i], 60.0),
        Some((i, 's')) => (&t[..i], 1.0),
        _ => (t, 1.0),
    };
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v * scale),
        _ => Err(format!(
            "--duration = {s:?}: a positive number of seconds, or with s, m or h"
        )),
    }
}

fn run(cli: Cli) -> Result<bool, tandem_runtime::Error> {
    match cli.cmd {
        Cmd::Up {
            config,
            duration,
            json: as_json,
            name,
            record,
            record_split,
            clock,
            flight,
            single_process,
            host,
        } => {
            let stop = stop_flag()?;
            let clock = match (clock, single_process) {
                (None, true) => Some("stepped".to_owned()),
                (c, _) => c,
            };
            let opts = up::UpOptions {
                config,
                duration_s: duration,
                name,
                bin_dir: None,
                record,
                record_split_s: record_split,
                clock,
                flight,
                injections: None,
                single_process,
                host,
            };
            let report = up::up(&opts, &stop)?;
            if as_json {
                println!("{}", json(&report)?);
            } else {
                print!("{}", up::render(&report));
            }
            Ok(report.ok)
        }
        Cmd::Export {
            file,
            channel,
            out,
            list,
            json: as_json,
        } => {
            if list || channel.is_none() {
                let chs = export::list_file(&file)?;
                if as_json {
                    println!("{}", json(&chs)?);
                } else {
                    print!("{}", export::render_list(&chs));
                }
                return Ok(true);
            }
            let channel = channel.unwrap_or_default();
            let (csv, rows) = export::csv_file(&file, &channel)?;
            match out {
                Some(p) => {
                    std::fs::write(&p, csv).map_err(|e| format!("{}: {e}", p.display()))?;
                    eprintln!("{rows} rows of {channel} written to {}", p.display());
                }
                None => print!("{csv}"),
            }
            Ok(true)
        }
        Cmd::Report {
            file,
            out,
            json: as_json,
            format,
            compare,
        } => {
            let dir = out.unwrap_or_else(|| report::default_out_dir(&file));
            let r = report::report_file(&file, &dir, &compare)?;
            match (as_json, format) {
                (true, _) | (_, ReportFormat::Json) => println!("{}", json(&r)?),
                (_, ReportFormat::Text) => print!("{}", report::render(&r)),
                (_, ReportFormat::Html) => {
                    let (page, missing) = report::html::render(&r);
                    let path = dir.join("report.html");
                    std::fs::write(&path, page).map_err(|e| format!("{}: {e}", path.display()))?;
                    for m in &missing {
                        eprintln!("warning: figure not embedded: {m}");
                    }
                    println!("{}", path.display());
                }
            }
            Ok(true)
        }
        Cmd::Soak {
            config,
            duration,
            delay_profile,
            name,
            out,
            checkpoint,
            split,
            quiet,
            json: as_json,
            chaos,
            seed,
            chaos_interval,
        } => {
            let stop = stop_flag()?;
            let opts = soak::SoakOptions {
                config,
                duration_s: parse_duration(&duration)?,
                delay_profile,
                name,
                bin_dir: None,
                out_dir: out,
                checkpoint_s: checkpoint,
                split_s: split,
                progress: !quiet,
                chaos: chaos.then_some(tandem_cli::chaos::ChaosOptions {
                    seed,
                    interval_s: chaos_interval,
                }),
            };
            let r = soak::soak(&opts, stop)?;
            if as_json {
                println!("{}", json(&r)?);
            } else {
                print!("{}", soak::render(&r));
            }
            Ok(r.ok)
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
        } => {
            if !watch || as_json {
                let snap = status::snapshot(&deployment, Duration::from_millis(300))?;
                if as_json {
                    println!("{}", json(&snap)?);
                } else {
                    print!("{}", status::render(&snap));
                }
                return Ok(true);
            }
            let stop = stop_flag()?;
            let mut w = status::Watch::open(&deployment)?;
            let mut next = Instant::now();
            while !stop.load(Ordering::Relaxed) {
                w.poll();
                if Instant::now() >= next {
                    // home, draw, clear to the end of the screen: no flicker
                    let screen = status::render_watch(&deployment, &w, Instant::now());
                    print!("\x1b[H{}\x1b[J", screen.replace('\n', "\x1b[K\n"));
                    std::io::Write::flush(&mut std::io::stdout())?;
                    next += Duration::from_millis(500);
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            Ok(true)
        }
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
            let r = tandem_model::model_report(&robot, &q).map_err(tandem_runtime::Error::new)?;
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
                    link,
                    delay,
                    jitter,
                    loss,
                },
        } => {
            let delay = delay.as_deref().map(control::parse_ms).transpose()?;
            let jitter = jitter.as_deref().map(control::parse_ms).transpose()?;
            let msg = control::relay_set(&deployment, &link, delay, jitter, loss)?;
            println!("relay of {deployment}: {msg}");
            Ok(true)
        }
        Cmd::Dump { deployment, reason } => {
            let n = control::dump(&deployment, &reason)?;
            println!("{deployment}: the flight recorder wrote dump {n} (its log and summary name the file)");
            Ok(true)
        }
        Cmd::Reset { deployment } => {
            control::send(&deployment, tandem_ipc::control_command::RESET, "reset")?;
            println!("reset sent to {deployment}");
            Ok(true)
        }
    }
}
