//! Heat maps of a table: labelled rows, one coloured cell per column with
//! its value written in it, cells outlined where they miss a target, and a
//! colour bar under the table. PNG or compact SVG, by the file's extension.

use std::path::Path;

use plotters::prelude::*;

use crate::canvas::{Plotters, Svg};
use crate::heat_render::render;
use crate::{PlotError, Scale, compact_png, register_font};

/// A column of row labels, left of the cells.
#[derive(Debug, Clone)]
pub struct LabelColumn {
    pub header: String,
    /// Numbers read best right-aligned.
    pub right_aligned: bool,
}

/// One coloured cell.
#[derive(Debug, Clone)]
pub struct Cell {
    /// What sets the colour; None takes the scale's `missing` colour.
    pub value: Option<f64>,
    /// Written at the cell's left.
    pub text: String,
    /// Written small at the cell's right (e.g. which targets it missed).
    pub tag: String,
    /// Outlined: misses a target.
    pub marked: bool,
}

#[derive(Debug, Clone)]
pub struct HeatRow {
    /// One per label column.
    pub labels: Vec<String>,
    /// One per column.
    pub cells: Vec<Cell>,
    /// A little space above this row, to set a group apart.
    pub starts_group: bool,
}

/// A table drawn as coloured cells.
#[derive(Debug, Clone)]
pub struct HeatMap {
    pub title: String,
    pub label_columns: Vec<LabelColumn>,
    /// One per column of cells; a `\n` starts a second line.
    pub column_headers: Vec<String>,
    pub rows: Vec<HeatRow>,
    pub scale: Scale,
    /// The legend of an outlined cell.
    pub marked: String,
    /// Lines of small print under the legend.
    pub notes: Vec<String>,
}

/// Writes the heat map to `path` (.png or .svg).
pub fn draw_heat_map(map: &HeatMap, path: &Path) -> Result<(), PlotError> {
    if map.rows.is_empty() || map.column_headers.is_empty() {
        return Err(PlotError::Empty);
    }
    register_font();
    let layout = map.layout();
    let size = layout.size;
    let shown = path.display().to_string();
    let failed = |cause: String| PlotError::Draw {
        path: shown.clone(),
        cause,
    };
    match path.extension().and_then(|e| e.to_str()) {
        Some("png") => {
            let mut pixels = vec![0_u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| failed(e.to_string()))?;
                render(map, &layout, &mut Plotters(&root)).map_err(failed)?;
                root.present().map_err(|e| failed(e.to_string()))?;
            }
            compact_png::write(path, &pixels, size).map_err(failed)
        }
        Some("svg") => {
            let mut svg = Svg::new(size);
            render(map, &layout, &mut svg).map_err(failed)?;
            std::fs::write(path, svg.finish()).map_err(|e| failed(e.to_string()))
        }
        _ => Err(PlotError::Format { path: shown }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scale::tests::scale;

    #[test]
    fn draws_png_and_svg_with_every_label() {
        let dir = std::env::temp_dir().join(format!("usm-heat-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cell = |value: Option<f64>, marked| Cell {
            value,
            text: value.map_or("never".to_string(), |v| format!("{v:.2}")),
            tag: if marked {
                "o".to_string()
            } else {
                String::new()
            },
            marked,
        };
        let map = HeatMap {
            title: "test <&>".to_string(),
            label_columns: vec![LabelColumn {
                header: "motor".to_string(),
                right_aligned: false,
            }],
            column_headers: vec!["a\nfirst".to_string(), "b".to_string()],
            rows: vec![
                HeatRow {
                    labels: vec!["fast 300°/s".to_string()],
                    cells: vec![cell(Some(1.05), false), cell(None, true)],
                    starts_group: false,
                },
                HeatRow {
                    labels: vec!["slow 100°/s".to_string()],
                    cells: vec![cell(Some(2.5), true), cell(Some(1.2), false)],
                    starts_group: true,
                },
            ],
            scale: scale(),
            marked: "misses a target".to_string(),
            notes: vec!["o = overshoot".to_string()],
        };
        for name in ["h.png", "h.svg"] {
            let path = dir.join(name);
            draw_heat_map(&map, &path).unwrap();
            assert!(std::fs::metadata(&path).unwrap().len() > 1000, "{name}");
        }
        let svg = std::fs::read_to_string(dir.join("h.svg")).unwrap();
        for label in [
            ">fast 300°/s<",
            ">slow 100°/s<",
            ">never<",
            ">misses a target<",
            ">test &lt;&amp;&gt;<",
        ] {
            assert!(svg.contains(label), "{label} missing from the SVG");
        }
        let error = draw_heat_map(&map, &dir.join("h.jpg")).unwrap_err();
        assert!(error.to_string().contains("use a .png or .svg"), "{error}");
        let empty = HeatMap {
            rows: Vec::new(),
            ..map
        };
        assert!(draw_heat_map(&empty, &dir.join("e.svg")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
