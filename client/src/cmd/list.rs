//! `usmctl list`: the axes there are. On this host, every instance whose
//! usmd answers; with `--connect`, every axis of every host the gateways
//! make reachable, as `HOST/INSTANCE`.

use std::process::ExitCode;

use anyhow::Result;
use usm_client::{Axis, format};

use super::Target;

pub fn run(target: &Target) -> Result<ExitCode> {
    match &target.remote {
        Some(remote) => {
            let axes = remote.list()?;
            if axes.is_empty() {
                println!("no axis is reachable through {}", remote.via());
            }
            for axis in axes {
                println!("{}/{}", axis.host, axis.instance);
            }
        }
        None => {
            let mut found = 0;
            for instance in usm_client::connection::local_instances() {
                // A directory left by a daemon that stopped is no axis.
                let Ok(mut axis) = Axis::open_instance(&instance) else {
                    continue;
                };
                let Ok(sample) = axis.state() else { continue };
                found += 1;
                println!(
                    "{instance}  {}  position {} counts",
                    format::mode_name(&sample),
                    sample.position_counts
                );
            }
            if found == 0 {
                println!("no usmd runs on this host for this user (start one with `usmd`)");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
