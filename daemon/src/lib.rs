//! tandemd: the real-time control daemon (one instance per site).
//!
//! [`site`] is the runtime of each site (ports, watchdogs, lifecycle, conditioning), generic over
//! what a [`scheme`] declares; [`scheme`] the scheme interface and the schemes `tandemd` hosts;
//! [`controller`] the seed-000 and joint-PD controllers as plain structs; [`laws`] the seed-000
//! equations; [`gains`] the named gain profiles; [`analysis`] the delay-stability analyzer;
//! [`reload`] what a running site takes from its re-read config file on SIGHUP; [`summary`] a
//! site's exit summary; [`process`] the `tandemd` binary's hooks of the runtime's process
//! skeleton.

pub mod analysis;
pub mod config;
pub mod controller;
pub mod gains;
pub mod laws;
pub mod process;
pub mod reload;
pub mod scheme;
pub mod site;
pub mod summary;
