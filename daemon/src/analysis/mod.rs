//! Delay-stability analyzer for the seed-000 scheme (Sec. V-B).
