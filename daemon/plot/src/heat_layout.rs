//! Where each part of a heat map goes, measured with the embedded font:
//! the label columns, the cells, the rows, the legend and the whole size.

use crate::{FONT, HeatMap};
use plotters::style::IntoFont;

pub const MARGIN_PX: i32 = 16;
pub const TITLE_PX: i32 = 34;
pub const ROW_PX: i32 = 26;
/// Extra space before a row that starts a group.
pub const BREAK_PX: i32 = 8;
pub const COLUMN_GAP_PX: i32 = 14;
pub const HEADER_LINE_PX: i32 = 18;
pub const CELL_MIN_PX: i32 = 140;
pub const LEGEND_PX: i32 = 62;
pub const NOTE_PX: i32 = 19;
pub const BAR_WIDTH_PX: i32 = 360;
pub const SWATCH_PX: i32 = 36;
/// Text sizes as plotters takes them; chosen so that the SVG's font-size
/// (a 1.24th) is a round number.
pub const TEXT_SIZE: f64 = 14.88;
pub const TAG_SIZE: f64 = 13.64;
pub const TITLE_SIZE: f64 = 19.84;
/// A viewer's sans-serif can be wider than the embedded font the layout is
/// measured with: text columns get this much more room.
const TEXT_SLACK: f64 = 1.12;

/// Width of `text` in pixels; 0 where the font cannot lay it out.
pub fn width_px(text: &str, size: f64) -> i32 {
    (FONT, size)
        .into_font()
        .box_size(text)
        .map_or(0, |(w, _)| i32::try_from(w).unwrap_or(i32::MAX))
}

/// `width_px` with room for a wider font.
pub fn slack(width_px: i32) -> i32 {
    (f64::from(width_px) * TEXT_SLACK).ceil() as i32
}

pub struct Layout {
    /// Left edge of each label column.
    pub label_x: Vec<i32>,
    /// Left edge of the first cell, and each cell's width.
    pub cell_x: i32,
    pub cell_px: i32,
    pub header_px: i32,
    /// Top of each row.
    pub row_y: Vec<i32>,
    pub legend_y: i32,
    pub size: (u32, u32),
}

impl HeatMap {
    pub(crate) fn header_lines(&self) -> usize {
        self.column_headers
            .iter()
            .map(|h| h.lines().count())
            .max()
            .unwrap_or(1)
    }

    /// The legend's width: scale label, colour bar, the missing swatch and
    /// the outlined one, each with its text.
    pub(crate) fn legend_px(&self) -> i32 {
        let missing = self.scale.missing.as_ref().map_or(0, |(_, legend)| {
            SWATCH_PX + 8 + slack(width_px(legend, TEXT_SIZE)) + 30
        });
        slack(width_px(&self.scale.label, TEXT_SIZE))
            + 12
            + BAR_WIDTH_PX
            + 40
            + missing
            + SWATCH_PX
            + 8
            + slack(width_px(&self.marked, TEXT_SIZE))
    }

    pub(crate) fn layout(&self) -> Layout {
        let mut label_x = Vec::new();
        let mut x = MARGIN_PX;
        for (index, column) in self.label_columns.iter().enumerate() {
            label_x.push(x);
            let widest = self
                .rows
                .iter()
                .filter_map(|r| r.labels.get(index))
                .chain([&column.header])
                .map(|l| slack(width_px(l, TEXT_SIZE)))
                .max()
                .unwrap_or(0);
            x += widest + COLUMN_GAP_PX;
        }
        let cell_x = x + COLUMN_GAP_PX;
        let cell_px = self
            .rows
            .iter()
            .flat_map(|r| &r.cells)
            .map(|c| slack(width_px(&c.text, TEXT_SIZE) + width_px(&c.tag, TAG_SIZE)) + 36)
            .chain(
                self.column_headers
                    .iter()
                    .flat_map(|h| h.lines())
                    .map(|l| slack(width_px(l, TEXT_SIZE)) + 16),
            )
            .chain([CELL_MIN_PX])
            .max()
            .unwrap_or(CELL_MIN_PX);
        let header_px = HEADER_LINE_PX * self.header_lines() as i32 + 8;
        let mut y = MARGIN_PX + TITLE_PX + header_px;
        let mut row_y = Vec::new();
        for row in &self.rows {
            if row.starts_group {
                y += BREAK_PX;
            }
            row_y.push(y);
            y += ROW_PX;
        }
        let legend_y = y + 14;
        let widest = [
            cell_x + cell_px * self.column_headers.len() as i32,
            MARGIN_PX + self.legend_px(),
            MARGIN_PX + slack(width_px(&self.title, TITLE_SIZE)),
        ]
        .into_iter()
        .chain(
            self.notes
                .iter()
                .map(|n| MARGIN_PX + slack(width_px(n, TAG_SIZE))),
        )
        .max()
        .unwrap_or(cell_x);
        let height = legend_y + LEGEND_PX + NOTE_PX * self.notes.len() as i32 + MARGIN_PX;
        Layout {
            label_x,
            cell_x,
            cell_px,
            header_px,
            row_y,
            legend_y,
            size: ((widest + MARGIN_PX).max(1) as u32, height.max(1) as u32),
        }
    }
}
