//! What a heat map is drawn on: filled boxes and one-line text, either
//! through plotters' bitmap backend (PNG) or written as compact SVG (one
//! short element per box or text, the text's shared style set once).

use std::fmt::Write as _;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::FONT;

/// Text sizes are given as plotters takes them; SVG's font-size is this
/// much smaller for the same glyphs (plotters' own SVG backend does so).
const SVG_FONT_SCALE: f64 = 1.24;

/// The font the SVG asks the viewer for: the embedded one first (the
/// layout was measured with it), then others of about its width.
const SVG_FONTS: &str = "Ubuntu, 'Helvetica Neue', Arial, sans-serif";

pub trait Canvas {
    /// A box filled with `colour`, corners included.
    fn rect(&mut self, from: (i32, i32), to: (i32, i32), colour: RGBColor) -> Result<(), String>;
    /// One line of `text` centred on `at` vertically, anchored by `h`.
    fn text(
        &mut self,
        text: &str,
        at: (i32, i32),
        size: f64,
        colour: RGBColor,
        h: HPos,
    ) -> Result<(), String>;
}

/// A plotters drawing area (the PNG).
pub struct Plotters<'a, DB: DrawingBackend>(pub &'a DrawingArea<DB, Shift>);

impl<DB: DrawingBackend> Canvas for Plotters<'_, DB> {
    fn rect(&mut self, from: (i32, i32), to: (i32, i32), colour: RGBColor) -> Result<(), String> {
        self.0
            .draw(&Rectangle::new([from, to], colour.filled()))
            .map_err(|e| e.to_string())
    }

    fn text(
        &mut self,
        text: &str,
        at: (i32, i32),
        size: f64,
        colour: RGBColor,
        h: HPos,
    ) -> Result<(), String> {
        if text.is_empty() {
            return Ok(());
        }
        let style = TextStyle::from((FONT, size).into_font())
            .color(&colour)
            .pos(Pos::new(h, VPos::Center));
        self.0
            .draw(&Text::new(text.to_string(), at, style))
            .map_err(|e| e.to_string())
    }
}

/// SVG text, one element per call.
pub struct Svg {
    body: String,
    size: (u32, u32),
}

fn hex(RGBColor(r, g, b): RGBColor) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

fn escaped(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

impl Svg {
    pub fn new(size: (u32, u32)) -> Svg {
        Svg {
            body: String::new(),
            size,
        }
    }

    /// The whole document: white background, shared text style, the body.
    pub fn finish(self) -> String {
        let (w, h) = self.size;
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n\
             <style>text{{font-family:{SVG_FONTS};dominant-baseline:central}}.e{{text-anchor:end}}.m{{text-anchor:middle}}</style>\n\
             <rect width=\"{w}\" height=\"{h}\" fill=\"#fff\"/>\n{}</svg>\n",
            self.body
        )
    }
}

impl Canvas for Svg {
    fn rect(&mut self, from: (i32, i32), to: (i32, i32), colour: RGBColor) -> Result<(), String> {
        let (x, y) = (from.0.min(to.0), from.1.min(to.1));
        let (w, h) = ((to.0 - from.0).abs(), (to.1 - from.1).abs());
        writeln!(
            self.body,
            "<rect x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" fill=\"{}\"/>",
            hex(colour)
        )
        .map_err(|e| e.to_string())
    }

    fn text(
        &mut self,
        text: &str,
        (x, y): (i32, i32),
        size: f64,
        colour: RGBColor,
        h: HPos,
    ) -> Result<(), String> {
        if text.is_empty() {
            return Ok(());
        }
        let class = match h {
            HPos::Left => "",
            HPos::Right => " class=\"e\"",
            HPos::Center => " class=\"m\"",
        };
        let fill = if colour == BLACK {
            String::new()
        } else {
            format!(" fill=\"{}\"", hex(colour))
        };
        let font_size = size / SVG_FONT_SCALE;
        writeln!(
            self.body,
            "<text x=\"{x}\" y=\"{y}\" font-size=\"{font_size:.1}\"{class}{fill}>{}</text>",
            escaped(text)
        )
        .map_err(|e| e.to_string())
    }
}
