//! The colour scale of a heat map: values to colours through stops, with a
//! colour of its own for a cell without a value.

use plotters::style::RGBColor;

/// How values map to colours.
#[derive(Debug, Clone)]
pub struct Scale {
    /// What the colour stands for, with its unit.
    pub label: String,
    /// (value, colour), values increasing: colours are interpolated between
    /// stops, a value given twice makes a step, and values past either end
    /// take that end's colour.
    pub stops: Vec<(f64, RGBColor)>,
    /// Values marked under the colour bar, with their text.
    pub ticks: Vec<(f64, String)>,
    /// The colour of a cell without a value, and its legend; None when
    /// every cell has one (such a cell is then drawn white).
    pub missing: Option<(RGBColor, String)>,
}

impl Scale {
    pub fn colour(&self, value: Option<f64>) -> RGBColor {
        let Some(value) = value.filter(|v| v.is_finite()) else {
            return self.missing_colour();
        };
        let (Some(first), Some(last)) = (self.stops.first(), self.stops.last()) else {
            return self.missing_colour();
        };
        if value <= first.0 {
            return first.1;
        }
        for pair in self.stops.windows(2) {
            let ((low, from), (high, to)) = (pair[0], pair[1]);
            if value <= high && high > low {
                let t = (value - low) / (high - low);
                let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * t) as u8;
                return RGBColor(mix(from.0, to.0), mix(from.1, to.1), mix(from.2, to.2));
            }
        }
        last.1
    }

    fn missing_colour(&self) -> RGBColor {
        self.missing
            .as_ref()
            .map_or(RGBColor(255, 255, 255), |m| m.0)
    }

    /// The values the colour bar spans: the first stop to the last.
    pub(crate) fn range(&self) -> (f64, f64) {
        match (self.stops.first(), self.stops.last()) {
            (Some(first), Some(last)) if last.0 > first.0 => (first.0, last.0),
            (Some(first), _) => (first.0, first.0 + 1.0),
            _ => (0.0, 1.0),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub fn scale() -> Scale {
        Scale {
            label: "ratio".to_string(),
            stops: vec![
                (1.0, RGBColor(0, 100, 0)),
                (1.3, RGBColor(200, 255, 200)),
                (1.3, RGBColor(255, 200, 0)),
                (3.0, RGBColor(200, 0, 0)),
            ],
            ticks: vec![(1.0, "1".to_string()), (3.0, "3+".to_string())],
            missing: Some((RGBColor(60, 60, 60), "never".to_string())),
        }
    }

    #[test]
    fn colours_interpolate_step_at_a_repeated_stop_and_clamp() {
        let scale = scale();
        assert_eq!(scale.colour(Some(0.5)), RGBColor(0, 100, 0));
        assert_eq!(scale.colour(Some(1.3)), RGBColor(200, 255, 200));
        assert_eq!(scale.colour(Some(1.3001)).0, 254);
        assert_eq!(scale.colour(Some(99.0)), RGBColor(200, 0, 0));
        assert_eq!(scale.colour(None), RGBColor(60, 60, 60));
        assert_eq!(scale.colour(Some(f64::NAN)), RGBColor(60, 60, 60));
    }
}
