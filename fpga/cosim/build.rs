//! Verilates fpga/rtl/*.v (usm_core at the co-simulation's reduced clock)
//! into a static library, compiles csrc/cosim.cpp (the C interface the Rust
//! side calls) against it, and links both. Needs `verilator` (Debian's 5.006
//! is enough) and a C++ compiler.
//!
//! USM_COSIM_CLK_MHZ (default 2) sets the core's CLK_HZ.

use std::path::{Path, PathBuf};
use std::process::Command;

const RTL: [&str; 8] = [
    "usm_sync.v",
    "usm_filter.v",
    "usm_quad.v",
    "usm_mul_const.v",
    "usm_watchdog.v",
    "usm_drive.v",
    "usm_regs.v",
    "usm_core.v",
];

/// The encoder glitch filter of the build (fpga/ci.sh's fast parameters);
/// the Rust side spaces its quadrature edges by it.
const ENC_FILTER_CLKS: u32 = 4;

fn main() {
    if let Err(message) = build() {
        // One line, for a person: cargo shows it under "error: failed to run custom build command".
        eprintln!("usm-fpga-cosim build: {message}");
        std::process::exit(1);
    }
}

fn build() -> Result<(), String> {
    let manifest = PathBuf::from(env("CARGO_MANIFEST_DIR")?);
    let rtl_dir = manifest.join("../rtl");
    let out = PathBuf::from(env("OUT_DIR")?);
    let mdir = out.join("verilated");
    println!("cargo:rerun-if-env-changed=USM_COSIM_CLK_MHZ");
    println!("cargo:rerun-if-env-changed=VERILATOR");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=csrc/cosim.cpp");
    for file in RTL {
        println!("cargo:rerun-if-changed={}", rtl_dir.join(file).display());
    }
    let clk_mhz: u64 = match std::env::var("USM_COSIM_CLK_MHZ") {
        Ok(text) => text
            .trim()
            .parse()
            .ok()
            .filter(|mhz| (1..=100).contains(mhz))
            .ok_or_else(|| format!("USM_COSIM_CLK_MHZ={text} is not accepted: use 1 to 100"))?,
        Err(_) => 2,
    };
    let clk_hz = clk_mhz * 1_000_000;
    // The core needs F_MAX_HZ <= CLK_HZ / 8.
    let f_max_hz = (clk_hz / 8).min(200_000);
    let verilator = std::env::var("VERILATOR").unwrap_or_else(|_| "verilator".to_string());
    let root = Command::new(&verilator)
        .args(["--getenv", "VERILATOR_ROOT"])
        .output()
        .map_err(|e| {
            format!(
                "cannot run {verilator} ({e}): install Verilator (apt-get install verilator; fpga/ci.sh does it as root)"
            )
        })?;
    if !root.status.success() {
        return Err(format!("{verilator} --getenv VERILATOR_ROOT failed"));
    }
    let root = PathBuf::from(String::from_utf8_lossy(&root.stdout).trim().to_string());
    let _ = std::fs::remove_dir_all(&mdir);
    let jobs = std::env::var("NUM_JOBS").unwrap_or_else(|_| "2".to_string());
    let mut command = Command::new(&verilator);
    command
        .args(["--cc", "--build", "-j", &jobs, "-O3"])
        .args(["--x-assign", "fast", "--x-initial", "fast", "--noassert"])
        .args(["--top-module", "usm_core", "--Mdir"])
        .arg(&mdir)
        .arg(format!("-GCLK_HZ={clk_hz}"))
        .arg(format!("-GENC_FILTER_CLKS={ENC_FILTER_CLKS}"))
        .args([
            "-GSWITCH_DEBOUNCE_CLKS=1",
            "-GFAULT_FILTER_CLKS=3",
            "-GDEAD_CLKS=0",
        ])
        .arg(format!("-GF_MAX_HZ={f_max_hz}"))
        .args(["-MAKEFLAGS", "OPT_FAST=-O3 OPT_SLOW=-O1 OPT_GLOBAL=-O2"]);
    for file in RTL {
        command.arg(rtl_dir.join(file));
    }
    let output = command
        .output()
        .map_err(|e| format!("cannot run {verilator}: {e}"))?;
    if !output.status.success() {
        let text = String::from_utf8_lossy(&output.stderr);
        let first = text
            .lines()
            .find(|line| line.contains("%Error") || line.contains("error"))
            .unwrap_or("(no message)");
        return Err(format!("verilator failed: {first}"));
    }
    // Verilator's runtime (verilated.cpp, verilated_threads.cpp), built by its
    // own makefile with its own flags; only an --exe build would make it.
    let make = Command::new("make")
        .arg("-C")
        .arg(&mdir)
        .args(["-f", "Vusm_core.mk", "-j", &jobs, "OPT_FAST=-O2"])
        .args(["verilated.o", "verilated_threads.o"])
        .output()
        .map_err(|e| format!("cannot run make: {e}"))?;
    if !make.status.success() {
        return Err(format!(
            "make verilated.o failed: {}",
            String::from_utf8_lossy(&make.stderr)
                .lines()
                .next()
                .unwrap_or("")
        ));
    }
    let ar = Command::new("ar")
        .arg("rcs")
        .arg(mdir.join("libusm_verilated.a"))
        .arg(mdir.join("verilated.o"))
        .arg(mdir.join("verilated_threads.o"))
        .status()
        .map_err(|e| format!("cannot run ar: {e}"))?;
    if !ar.success() {
        return Err("ar of the Verilator runtime failed".to_string());
    }
    if !mdir.join("Vusm_core__ALL.a").exists() {
        return Err(format!(
            "verilator made no {}",
            mdir.join("Vusm_core__ALL.a").display()
        ));
    }
    cc::Build::new()
        .cpp(true)
        .cpp_link_stdlib(None)
        .std("c++17")
        .file(manifest.join("csrc/cosim.cpp"))
        .include(&mdir)
        .include(root.join("include"))
        .include(root.join("include/vltstd"))
        .define("USM_COSIM_CLK_HZ", Some(format!("{clk_hz}ULL").as_str()))
        .define("VM_TRACE", Some("0"))
        .opt_level(2)
        .warnings(false)
        .compile("usm_cosim");
    link_static(&mdir, "Vusm_core__ALL");
    link_static(&mdir, "usm_verilated");
    println!("cargo:rustc-link-lib=dylib=stdc++");
    println!("cargo:rustc-link-lib=dylib=atomic");
    println!("cargo:rustc-link-lib=dylib=pthread");
    println!("cargo:rustc-env=USM_COSIM_CLK_HZ={clk_hz}");
    println!("cargo:rustc-env=USM_COSIM_ENC_FILTER_CLKS={ENC_FILTER_CLKS}");
    println!("cargo:rustc-env=USM_COSIM_F_MAX_HZ={f_max_hz}");
    Ok(())
}

fn link_static(dir: &Path, name: &str) {
    println!("cargo:rustc-link-search=native={}", dir.display());
    // The archive is named lib<name>.a or <name>.a; rustc wants lib<name>.a.
    let plain = dir.join(format!("{name}.a"));
    if plain.exists() {
        let _ = std::fs::copy(&plain, dir.join(format!("lib{name}.a")));
    }
    println!("cargo:rustc-link-lib=static={name}");
}

fn env(name: &str) -> Result<String, String> {
    std::env::var(name).map_err(|_| format!("{name} is not set (run through cargo)"))
}
