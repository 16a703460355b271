//! tandem-relay: impairment models and the delay queue.
