//! `usmd reproduce family --out DIR`: the report as family.json (the line
//! `--json` prints) and its heat maps as SVG and PNG figures.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};
use usmd::reproduce::family::FamilyReport;
use usmd::reproduce::family_figures::{overshoot_map, settle_map};

/// The figures, by file name without the extension.
const FIGURES: [&str; 2] = ["family-settle", "family-overshoot"];

const ACCEPTED: &str = "give a directory usmd can write to (made if missing)";

/// Makes `dir` (and its parents) before the family runs, so a bad `--out`
/// fails at once.
pub fn prepare(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(anyhow!(
            "--out {}: not a directory; {ACCEPTED}",
            dir.display()
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        anyhow!(
            "--out {}: cannot create the directory ({e}); {ACCEPTED}",
            dir.display()
        )
    })
}

/// Writes `json` (the report as one line) and the figures of `report` into
/// `dir`; the paths written, in order.
pub fn write(report: &FamilyReport, json: &str, dir: &Path) -> Result<Vec<PathBuf>> {
    let path = dir.join("family.json");
    std::fs::write(&path, format!("{json}\n"))
        .map_err(|e| anyhow!("--out: cannot write {} ({e}); {ACCEPTED}", path.display()))?;
    let mut written = vec![path];
    for (name, map) in FIGURES
        .iter()
        .zip([settle_map(report), overshoot_map(report)])
    {
        for extension in ["svg", "png"] {
            let path = dir.join(format!("{name}.{extension}"));
            usm_plot::draw_heat_map(&map, &path).map_err(|e| anyhow!("--out: {e}; {ACCEPTED}"))?;
            written.push(path);
        }
    }
    Ok(written)
}
