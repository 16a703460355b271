//! tandem-model: robot kinematics and dynamics.
