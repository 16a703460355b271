//! Arbitrary bytes as every payload type into the validators and the command consumers.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let mut c = tandem_fuzz::Consumers::new();
    // a few commands per input so the watchdogs see streams, not single samples
    for chunk in data.chunks(core::mem::size_of::<tandem_ipc::JointCommand>().max(1)) {
        tandem_fuzz::payload_bytes(chunk, &mut c);
    }
});
