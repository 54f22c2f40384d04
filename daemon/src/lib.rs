//! `usmd`: the real-time daemon that positions an ultrasonic motor with the
//! paper's self-tuning controller. The library holds everything but the
//! command line, so that tests, benchmarks and the offline simulator run the
//! same code as the daemon.

pub mod backend;
pub mod commands;
pub mod config;
pub mod homing;
pub mod ipc;
pub mod loop_body;
pub mod motion_config;
pub mod notify;
pub mod offline;
pub mod points;
pub mod published;
pub mod reproduce;
pub mod rt;
pub mod runner;
pub mod supervisor;
pub mod tuning;
