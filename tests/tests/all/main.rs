//! Cross-process integration tests in one binary, one module per topic: real processes over real
//! iceoryx2 shared memory. Tests run two at a time (the default of 2 test threads on this 2-core
//! machine); every deployment gets a unique name, so tests never share a resource.

mod already_running;
mod bad_input;
#[path = "../../../fuzz/src/bodies.rs"]
mod bodies;
mod chaos;
mod deploy;
mod door;
mod faults;
mod flight;
mod pipeline;
mod record;
mod relay;
mod scenarios;
mod security;
mod seed001;
mod seed001_faults;
mod seed001_wall;
mod seed003;
mod service;
mod soak;
mod status;
mod stepped;
mod topology;
mod viz;
