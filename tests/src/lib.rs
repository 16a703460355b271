//! Helpers for the cross-process tests: build and locate the binaries, run `tandem` as a real
//! process, parse its JSON.

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The workspace's target directory for the current profile (where the binaries are).
pub fn bin_dir() -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        // tests run from target/<profile>/deps/<test>-hash
        let exe = std::env::current_exe().expect("test executable path");
        let deps = exe.parent().expect("deps dir");
        let dir = deps.parent().expect("profile dir").to_path_buf();
        // the process binaries belong to other packages: make sure they are built (once). With
        // `--tests` the build resolves features as `cargo test` did, so the binaries that
        // `cargo test --workspace` just built are fresh and nothing compiles again (without
        // it, a clean CI rebuilt every binary with the non-test features: 85 s)
        let profile_release = dir.ends_with("release");
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.args(["build", "--workspace", "--bins", "--tests"]);
        if profile_release {
            cmd.arg("--release");
        }
        cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
        // the variables cargo sets for this test process are no part of the build: a build
        // script that watches one (ring's `rerun-if-env-changed=CARGO_PKG_NAME`, …) would see
        // it changed and rebuild its crate and everything above it, this test binary included
        // (CI of 2026-12-24: ring, rustls, quinn, zenoh and the test binary itself, which broke
        // the tests that copy their own executable)
        for (k, _) in std::env::vars_os() {
            let k = k.to_string_lossy();
            if [
                "CARGO_PKG_",
                "CARGO_MANIFEST_",
                "CARGO_CRATE_",
                "CARGO_BIN_",
            ]
            .iter()
            .any(|p| k.starts_with(p))
                || ["CARGO_PRIMARY_PACKAGE", "CARGO_TARGET_TMPDIR", "OUT_DIR"].contains(&&*k)
            {
                cmd.env_remove(&*k);
            }
        }
        let status = cmd.status().expect("run cargo build");
        assert!(status.success(), "cargo build --workspace --bins failed");
        dir
    })
    .clone()
}

/// Runs `tandem ARGS…` and returns its output.
pub fn tandem(args: &[&str]) -> Output {
    Command::new(bin_dir().join("tandem"))
        .args(args)
        .output()
        .expect("run tandem")
}

/// A deployment name unique to this test process and `tag`.
pub fn unique_name(tag: &str) -> String {
    format!("it-{tag}-{}", std::process::id())
}

/// Parses `tandem … --json` output.
pub fn json(out: &Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(&text).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): stdout={text}\nstderr={}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// The summary of process `name` in an `up` report.
pub fn process<'a>(report: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    report["processes"]
        .as_array()
        .and_then(|ps| ps.iter().find(|p| p["name"] == name))
        .unwrap_or_else(|| panic!("no process {name} in {report}"))
}

/// The exit summary of process `name` in an `up` report, as its kind's type
/// (`tandem_plant::summary::Summary`, `tandem_daemon::summary::Summary`, …).
pub fn summary<T: serde::de::DeserializeOwned>(report: &serde_json::Value, name: &str) -> T {
    typed(&process(report, name)["summary"])
}

/// `v` as `T` (a summary as its kind's type), or a panic showing `v`.
pub fn typed<T: serde::de::DeserializeOwned>(v: &serde_json::Value) -> T {
    serde_json::from_value(v.clone())
        .unwrap_or_else(|e| panic!("not the expected type ({e}): {v:#}"))
}
