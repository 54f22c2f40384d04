//! Draws a heat map onto a canvas at its layout: title, headers, the rows
//! of labels and cells, the colour bar and its legend, the notes.

use plotters::style::text_anchor::HPos;
use plotters::style::{BLACK, RGBColor, WHITE};

use crate::canvas::Canvas;
use crate::heat_layout::{
    BAR_WIDTH_PX, COLUMN_GAP_PX, HEADER_LINE_PX, LEGEND_PX, Layout, MARGIN_PX, NOTE_PX, ROW_PX,
    SWATCH_PX, TAG_SIZE, TEXT_SIZE, TITLE_PX, TITLE_SIZE, slack, width_px,
};
use crate::{HeatMap, HeatRow};

const BAR_HEIGHT_PX: i32 = 16;
/// The colour bar is drawn in slices this wide (one rectangle each).
const BAR_SLICE_PX: i32 = 4;
const OUTLINE_PX: i32 = 3;
/// White between two cells side by side.
const CELL_GAP_PX: i32 = 4;
const OUTLINE: RGBColor = RGBColor(20, 20, 20);
const STRIPE: RGBColor = RGBColor(242, 242, 242);

/// Black text on light colours, white on dark.
fn ink_on(background: RGBColor) -> RGBColor {
    let RGBColor(r, g, b) = background;
    let luminance = 0.299 * f64::from(r) + 0.587 * f64::from(g) + 0.114 * f64::from(b);
    if luminance < 110.0 { WHITE } else { BLACK }
}

/// A box of `colour`; outlined, it is framed `OUTLINE_PX` dark with a
/// white pixel inside, so the frame shows on dark colours too.
fn cell(
    canvas: &mut impl Canvas,
    (x0, y0): (i32, i32),
    (x1, y1): (i32, i32),
    colour: RGBColor,
    outlined: bool,
) -> Result<(), String> {
    if !outlined {
        return canvas.rect((x0, y0), (x1, y1), colour);
    }
    let inset = |by: i32| ((x0 + by, y0 + by), (x1 - by, y1 - by));
    canvas.rect((x0, y0), (x1, y1), OUTLINE)?;
    let (from, to) = inset(OUTLINE_PX);
    canvas.rect(from, to, WHITE)?;
    let (from, to) = inset(OUTLINE_PX + 1);
    canvas.rect(from, to, colour)
}

pub fn render(map: &HeatMap, layout: &Layout, canvas: &mut impl Canvas) -> Result<(), String> {
    let title_y = MARGIN_PX + TITLE_PX / 2 - 4;
    canvas.text(
        &map.title,
        (MARGIN_PX, title_y),
        TITLE_SIZE,
        BLACK,
        HPos::Left,
    )?;
    headers(map, layout, canvas)?;
    for (index, row) in map.rows.iter().enumerate() {
        table_row(map, layout, canvas, row, index)?;
    }
    legend(map, layout, canvas)
}

/// Where a label column's text is anchored, and which way.
fn label_anchor(map: &HeatMap, layout: &Layout, index: usize) -> (i32, HPos) {
    let next = layout.label_x.get(index + 1).copied();
    let right = next.unwrap_or(layout.cell_x) - COLUMN_GAP_PX;
    if map.label_columns[index].right_aligned {
        (right, HPos::Right)
    } else {
        (layout.label_x[index], HPos::Left)
    }
}

fn headers(map: &HeatMap, layout: &Layout, canvas: &mut impl Canvas) -> Result<(), String> {
    let bottom = MARGIN_PX + TITLE_PX + layout.header_px - 12;
    for (index, column) in map.label_columns.iter().enumerate() {
        let (x, h) = label_anchor(map, layout, index);
        canvas.text(&column.header, (x, bottom), TEXT_SIZE, BLACK, h)?;
    }
    let top = bottom - HEADER_LINE_PX * (map.header_lines() as i32 - 1);
    for (index, header) in map.column_headers.iter().enumerate() {
        let centre = layout.cell_x + layout.cell_px * index as i32 + layout.cell_px / 2;
        for (line, text) in header.lines().enumerate() {
            let y = top + HEADER_LINE_PX * line as i32;
            canvas.text(text, (centre, y), TEXT_SIZE, BLACK, HPos::Center)?;
        }
    }
    Ok(())
}

fn table_row(
    map: &HeatMap,
    layout: &Layout,
    canvas: &mut impl Canvas,
    row: &HeatRow,
    index: usize,
) -> Result<(), String> {
    let y = layout.row_y[index];
    // A pixel low: both renderers centre glyphs a little above the middle.
    let middle = y + ROW_PX / 2 + 1;
    if index % 2 == 1 {
        canvas.rect((MARGIN_PX - 4, y), (layout.cell_x - 4, y + ROW_PX), STRIPE)?;
    }
    for (column, label) in row.labels.iter().enumerate().take(map.label_columns.len()) {
        let (x, h) = label_anchor(map, layout, column);
        canvas.text(label, (x, middle), TEXT_SIZE, BLACK, h)?;
    }
    for (column, value) in row.cells.iter().enumerate() {
        let x0 = layout.cell_x + layout.cell_px * column as i32;
        let from = (x0 + CELL_GAP_PX / 2, y + 1);
        let to = (x0 + layout.cell_px - CELL_GAP_PX / 2, y + ROW_PX - 1);
        let colour = map.scale.colour(value.value);
        cell(canvas, from, to, colour, value.marked)?;
        let ink = ink_on(colour);
        canvas.text(&value.text, (x0 + 12, middle), TEXT_SIZE, ink, HPos::Left)?;
        let tag_x = x0 + layout.cell_px - 10;
        canvas.text(&value.tag, (tag_x, middle), TAG_SIZE, ink, HPos::Right)?;
    }
    Ok(())
}

fn legend(map: &HeatMap, layout: &Layout, canvas: &mut impl Canvas) -> Result<(), String> {
    let y = layout.legend_y;
    let middle = y + BAR_HEIGHT_PX / 2;
    let scale = &map.scale;
    canvas.text(
        &scale.label,
        (MARGIN_PX, middle),
        TEXT_SIZE,
        BLACK,
        HPos::Left,
    )?;
    let bar_x = MARGIN_PX + slack(width_px(&scale.label, TEXT_SIZE)) + 12;
    let (low, high) = scale.range();
    for px in (0..BAR_WIDTH_PX).step_by(BAR_SLICE_PX as usize) {
        let middle_px = f64::from(px) + f64::from(BAR_SLICE_PX) / 2.0;
        let value = low + (high - low) * middle_px / f64::from(BAR_WIDTH_PX);
        let to = (bar_x + px + BAR_SLICE_PX, y + BAR_HEIGHT_PX);
        canvas.rect((bar_x + px, y), to, scale.colour(Some(value)))?;
    }
    for (value, text) in &scale.ticks {
        let at = bar_x + ((value - low) / (high - low) * f64::from(BAR_WIDTH_PX)) as i32;
        canvas.rect(
            (at, y + BAR_HEIGHT_PX),
            (at + 1, y + BAR_HEIGHT_PX + 5),
            BLACK,
        )?;
        let label_y = y + BAR_HEIGHT_PX + 15;
        canvas.text(text, (at, label_y), TAG_SIZE, BLACK, HPos::Center)?;
    }
    let mut x = bar_x + BAR_WIDTH_PX + 40;
    if let Some((colour, text)) = &scale.missing {
        canvas.rect((x, y), (x + SWATCH_PX, y + BAR_HEIGHT_PX), *colour)?;
        canvas.text(
            text,
            (x + SWATCH_PX + 8, middle),
            TEXT_SIZE,
            BLACK,
            HPos::Left,
        )?;
        x += SWATCH_PX + 8 + slack(width_px(text, TEXT_SIZE)) + 30;
    }
    let swatch_to = (x + SWATCH_PX, y + BAR_HEIGHT_PX + 2);
    cell(canvas, (x, y - 2), swatch_to, WHITE, true)?;
    let marked_x = x + SWATCH_PX + 8;
    canvas.text(
        &map.marked,
        (marked_x, middle),
        TEXT_SIZE,
        BLACK,
        HPos::Left,
    )?;
    for (line, note) in map.notes.iter().enumerate() {
        let note_y = y + LEGEND_PX - 10 + NOTE_PX * line as i32;
        canvas.text(note, (MARGIN_PX, note_y), TAG_SIZE, BLACK, HPos::Left)?;
    }
    Ok(())
}
