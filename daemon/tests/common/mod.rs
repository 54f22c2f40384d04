//! Pieces the daemon's tests share (and its bench, by path).

pub mod state_reader;
