//! Figures of runs: time-aligned panels of lines, and heat maps of a table,
//! written as PNG or SVG (by the file's extension). Text is drawn with an
//! embedded font through a pure-Rust rasteriser, so a new host needs no
//! fontconfig or system fonts. The reproduction figures and the plots of
//! recorded runs both use it.

mod canvas;
mod compact_png;
mod heat;
mod heat_layout;
mod heat_render;
mod run;
mod scale;

pub use heat::{Cell, HeatMap, HeatRow, LabelColumn, draw_heat_map};
pub use plotters::style::RGBColor;
pub use run::{decimate, run_figure};
pub use scale::Scale;

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use thiserror::Error;

/// Colours of the series of a panel, in order.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];

pub(crate) const FONT: &str = "sans-serif";
const PANEL_HEIGHT: u32 = 300;
const WIDTH: u32 = 1000;
const TITLE_HEIGHT: u32 = 40;

#[derive(Debug, Error)]
pub enum PlotError {
    #[error("cannot draw {path}: {cause}")]
    Draw { path: String, cause: String },
    #[error("{path}: use a .png or .svg file name")]
    Format { path: String },
    #[error("the figure has no panels")]
    Empty,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    Solid,
    Dashed,
    /// Points only (one marker per value), for per-step figures.
    Points,
}

#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub stroke: Stroke,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            stroke: Stroke::Solid,
        }
    }

    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            stroke: Stroke::Dashed,
        }
    }

    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            stroke: Stroke::Points,
        }
    }
}

#[derive(Debug, Clone)]
pub struct Panel {
    /// Y axis label, with its unit.
    pub y_label: String,
    pub series: Vec<Series>,
    /// Fixed y range; the data's range (with a margin) when None.
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    pub fn new(y_label: impl Into<String>, series: Vec<Series>) -> Panel {
        Panel {
            y_label: y_label.into(),
            series,
            y_range: None,
        }
    }

    pub fn with_range(mut self, low: f64, high: f64) -> Panel {
        self.y_range = Some((low, high));
        self
    }
}

/// Panels stacked one above the other, sharing the x axis.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    /// X axis label, with its unit (shown under the last panel).
    pub x_label: String,
    pub panels: Vec<Panel>,
}

/// Registers the embedded font under [`FONT`], before text is measured or
/// drawn.
pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and valid; a failure leaves text undrawn, not a crash.
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// Writes the figure to `path` (.png or .svg).
pub fn draw(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    if figure.panels.is_empty() {
        return Err(PlotError::Empty);
    }
    register_font();
    let height = TITLE_HEIGHT + PANEL_HEIGHT * figure.panels.len() as u32;
    let shown = path.display().to_string();
    let failed = |cause: String| PlotError::Draw {
        path: shown.clone(),
        cause,
    };
    match path.extension().and_then(|e| e.to_str()) {
        Some("png") => {
            let root = BitMapBackend::new(path, (WIDTH, height)).into_drawing_area();
            render(&root, figure).map_err(failed)?;
            root.present().map_err(|e| failed(e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(path, (WIDTH, height)).into_drawing_area();
            render(&root, figure).map_err(failed)?;
            root.present().map_err(|e| failed(e.to_string()))
        }
        _ => Err(PlotError::Format { path: shown }),
    }
}

fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((low, high)) => Some((low.min(v), high.max(v))),
        })
}

fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &Figure,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (title_area, body) = root.split_vertically(TITLE_HEIGHT);
    title_area
        .titled(&figure.title, (FONT, 22))
        .map_err(|e| e.to_string())?;
    let areas = body.split_evenly((figure.panels.len(), 1));
    let x_range = shared_x_range(figure);
    for (index, (panel, area)) in figure.panels.iter().zip(areas.iter()).enumerate() {
        let x_label = (index + 1 == figure.panels.len()).then_some(figure.x_label.as_str());
        render_panel(area, panel, x_range, x_label)?;
    }
    Ok(())
}

/// One x range for every panel, so their times line up.
fn shared_x_range(figure: &Figure) -> (f64, f64) {
    let x_range = bounds(
        figure
            .panels
            .iter()
            .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|p| p.0))),
    )
    .unwrap_or((0.0, 1.0));
    if x_range.1 > x_range.0 {
        x_range
    } else {
        (x_range.0, x_range.0 + 1.0)
    }
}

/// A panel's y range: as set, or its data with a margin.
fn y_range(panel: &Panel) -> (f64, f64) {
    panel.y_range.unwrap_or_else(|| {
        let (low, high) = bounds(
            panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
        )
        .unwrap_or((0.0, 1.0));
        let margin = ((high - low) * 0.08).max(1e-9);
        (low - margin, high + margin)
    })
}

/// One panel: axes (the x label on the last panel only), series, legend.
fn render_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x_range: (f64, f64),
    x_label: Option<&str>,
) -> Result<(), String> {
    let (low, high) = y_range(panel);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(if x_label.is_some() { 40 } else { 20 })
        .y_label_area_size(80)
        .build_cartesian_2d(x_range.0..x_range.1, low..high)
        .map_err(|e| e.to_string())?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(&panel.y_label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15));
    if let Some(x_label) = x_label {
        mesh.x_desc(x_label);
    }
    mesh.draw().map_err(|e| e.to_string())?;
    for (number, series) in panel.series.iter().enumerate() {
        let color = PALETTE[number % PALETTE.len()];
        let style = color.stroke_width(2);
        let points = series
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let drawn = match series.stroke {
            Stroke::Solid => chart
                .draw_series(LineSeries::new(points, style))
                .map_err(|e| e.to_string())?,
            Stroke::Dashed => chart
                .draw_series(DashedLineSeries::new(points, 8, 5, style))
                .map_err(|e| e.to_string())?,
            Stroke::Points => chart
                .draw_series(points.map(|p| Circle::new(p, 2, color.filled())))
                .map_err(|e| e.to_string())?,
        };
        if !series.label.is_empty() {
            drawn.label(series.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, 14))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_png_and_svg_and_refuses_other_names() {
        let dir = std::env::temp_dir().join(format!("usm-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let figure = Figure {
            title: "test θ φ °".to_string(),
            x_label: "time (s)".to_string(),
            panels: vec![
                Panel::new(
                    "position (°)",
                    vec![
                        Series::line("rotor", vec![(0.0, 0.0), (1.0, 36.0)]),
                        Series::dashed("command", vec![(0.0, 36.0), (1.0, 36.0)]),
                    ],
                ),
                Panel::new(
                    "phase (°)",
                    vec![Series::points("u", vec![(0.0, 90.0), (0.5, 0.0)])],
                )
                .with_range(-90.0, 90.0),
            ],
        };
        for name in ["f.png", "f.svg"] {
            let path = dir.join(name);
            draw(&figure, &path).unwrap();
            assert!(
                std::fs::metadata(&path).unwrap().len() > 1000,
                "{name} is nearly empty"
            );
        }
        let svg = std::fs::read_to_string(dir.join("f.svg")).unwrap();
        assert!(svg.contains("position"), "axis label missing from the SVG");
        let error = draw(&figure, &dir.join("f.jpg")).unwrap_err().to_string();
        assert!(error.contains("use a .png or .svg"), "{error}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
