//! The checked-in C header (`include/tandem_ipc.h`) must match what cbindgen generates from the
//! current Rust types, so C/C++ drivers never build against a stale layout.

use std::path::PathBuf;

#[test]
fn c_header_in_sync() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_crate(&dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates")
        .write(&mut out);
    let generated = String::from_utf8(out).expect("utf8");
    let path = dir.join("include/tandem_ipc.h");
    if std::env::var_os("TANDEM_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write header");
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/tandem_ipc.h is stale: run TANDEM_BLESS=1 cargo test -p tandem-ipc --test all c_header"
    );
}
