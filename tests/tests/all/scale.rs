//! Scale: one site serving 1, 4 and 16 simulated Phantoms (the joint-PD scheme's `hold` role,
//! one `tandem-shim` process per device), each run on the wall clock as real processes over
//! real iceoryx2. Asserts counts, and that the site's CPU per cycle per device does not grow
//! with the number of devices, nor a shim's with the number of shims (ratios of the loop
//! threads' CPU time, which preemption by the other processes does not inflate). The table it
//! prints (`scripts/scale.sh`) is the README's.

use tandem_tests::{json, process, tandem, unique_name};

/// Device counts of the runs.
const COUNTS: [usize; 3] = [1, 4, 16];
/// Wall-clock seconds of each run.
const SECONDS: &str = "3";

/// A deployment of one `hold` site with `n` simulated Phantoms.
fn bench(name: &str, n: usize) -> String {
    let mut s = format!(
        "name = \"{name}\"\n\
         description = \"one site holding {n} simulated Phantoms (the scale test)\"\n\
         rate_hz = 1000.0\n\n\
         [rt]\nmode = \"best-effort\"\n\n\
         [[site]]\nname = \"bench\"\nrole = \"hold\"\nscheme = \"joint-pd\"\n"
    );
    for i in 1..=n {
        s.push_str(&format!(
            "\n[[device]]\nname = \"p{i}\"\nmodel = \"phantom\"\nsite = \"bench\"\n\
             task = \"hold-{i}\"\ndriver = \"sim\"\n"
        ));
    }
    s
}

/// One run's figures.
#[derive(Debug, Clone, Copy)]
struct Row {
    n: usize,
    /// The site's loop CPU per cycle, ns (its thread's CPU time over its cycles).
    site_cpu: f64,
    /// The site's step time per cycle (wall, so it includes preemption), p50 and p99, ns.
    site_p50: u64,
    site_p99: u64,
    /// The site's wake-up lateness p99, ns.
    site_wake_p99: u64,
    /// The median shim's loop CPU per cycle, ns, and the largest wake-up p99 of the shims.
    shim_cpu: f64,
    shim_wake_p99: u64,
}

/// Loop CPU per cycle of one process's summary, ns.
fn cpu_per_cycle(s: &serde_json::Value) -> f64 {
    s["loop_cpu_s"].as_f64().unwrap_or(0.0) * 1e9 / s["cycles"].as_f64().unwrap_or(1.0).max(1.0)
}

fn u(v: &serde_json::Value) -> u64 {
    v.as_u64().unwrap_or(0)
}

fn run(n: usize, dir: &std::path::Path) -> Row {
    let name = unique_name(&format!("scale-{n}"));
    let file = dir.join(format!("bench-{n}.toml"));
    std::fs::write(&file, bench(&name, n)).unwrap();
    let out = tandem(&[
        "up",
        file.to_str().unwrap(),
        "--duration",
        SECONDS,
        "--json",
    ]);
    let r = json(&out);
    assert!(
        out.status.success() && r["ok"] == true,
        "{n} devices: {r:#}"
    );
    assert_eq!(
        r["processes"].as_array().map(Vec::len),
        Some(n + 1),
        "{r:#}"
    );
    let site = &process(&r, "tandemd-bench")["summary"];
    assert!(u(&site["cycles"]) >= 2500, "{site:#}");
    assert_eq!(site["cycle_allocations"], 0, "{site:#}");
    let mut shim_cpu = Vec::new();
    let mut shim_wake_p99 = 0;
    for i in 1..=n {
        let s = &process(&r, &format!("tandem-shim-p{i}"))["summary"];
        assert_eq!(s["cycle_allocations"], 0, "p{i}: {s:#}");
        // every device was held by the site's law: its shim applied the site's commands
        let applied = u(&s["extra"]["shim"]["commands_applied"]);
        assert!(applied >= 2000, "p{i} applied {applied} commands: {s:#}");
        assert_eq!(s["extra"]["shim"]["commands_rejected"], 0, "p{i}: {s:#}");
        shim_cpu.push(cpu_per_cycle(s));
        shim_wake_p99 = shim_wake_p99.max(u(&s["period_error_ns"]["p99_ns"]));
    }
    shim_cpu.sort_by(f64::total_cmp);
    Row {
        n,
        site_cpu: cpu_per_cycle(site),
        site_p50: u(&site["compute_ns"]["p50_ns"]),
        site_p99: u(&site["compute_ns"]["p99_ns"]),
        site_wake_p99: u(&site["period_error_ns"]["p99_ns"]),
        shim_cpu: shim_cpu[shim_cpu.len() / 2],
        shim_wake_p99,
    }
}

#[test]
fn one_site_serves_1_4_and_16_devices_at_a_constant_cost_per_device() {
    let _alone = crate::alone();
    let dir = std::env::temp_dir().join(unique_name("scale"));
    std::fs::create_dir_all(&dir).unwrap();
    let rows: Vec<Row> = COUNTS.iter().map(|&n| run(n, &dir)).collect();
    let _ = std::fs::remove_dir_all(&dir);
    let us = |ns: u64| ns as f64 * 1e-3;
    eprintln!(
        "| devices | site CPU / cycle | site CPU / cycle / device | site step p50 / p99 | site wake-up p99 | shim CPU / cycle (median) | shims' wake-up p99 (max) |"
    );
    eprintln!("|---|---|---|---|---|---|---|");
    for r in &rows {
        eprintln!(
            "| {} | {:.1} µs | {:.2} µs | {:.1} / {:.1} µs | {:.0} µs | {:.1} µs | {:.0} µs |",
            r.n,
            r.site_cpu * 1e-3,
            r.site_cpu * 1e-3 / r.n as f64,
            us(r.site_p50),
            us(r.site_p99),
            us(r.site_wake_p99),
            r.shim_cpu * 1e-3,
            us(r.shim_wake_p99)
        );
    }
    // the site's CPU per device does not grow with the count (its fixed part is shared)
    let per = |r: &Row| r.site_cpu / r.n as f64;
    assert!(
        rows.iter().all(|r| r.site_cpu > 0.0 && r.shim_cpu > 0.0),
        "{rows:?}"
    );
    assert!(per(&rows[2]) <= 1.25 * per(&rows[1]), "{rows:?}");
    assert!(per(&rows[1]) <= 1.25 * per(&rows[0]), "{rows:?}");
    // and a shim's CPU is its own: the median shim's at 16 devices within 1.5x of the one's
    assert!(rows[2].shim_cpu <= 1.5 * rows[0].shim_cpu, "{rows:?}");
}
