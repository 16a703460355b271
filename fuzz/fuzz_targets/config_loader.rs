//! Arbitrary bytes into the deployment loader and every section validator.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    tandem_fuzz::config_bytes(data);
});
