//! Charts as PNG: points and lines on linear or logarithmic axes, with tick labels and a legend,
//! drawn on a [`Canvas`]. `gp-train bench` plots time against error; `gp-train evaluate` plots
//! error against the latent dimension.

use crate::picture::canvas::{Canvas, CHAR_WIDTH, LINE_HEIGHT};

/// One data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Colour of its points and line.
    pub colour: [u8; 3],
    /// (x, y) points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// A short label beside each point ("" for none).
    pub labels: Vec<String>,
    /// Join the points with a line.
    pub line: bool,
}

/// A chart.
#[derive(Clone, Debug)]
pub struct Chart {
    /// Title, drawn at the top.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Logarithmic x axis.
    pub x_log: bool,
    /// Logarithmic y axis.
    pub y_log: bool,
    /// The data.
    pub series: Vec<Series>,
}

/// Colours that stay apart on a dark background.
pub const PALETTE: [[u8; 3]; 8] = [
    [90, 170, 255],
    [255, 140, 60],
    [120, 220, 120],
    [230, 90, 200],
    [240, 220, 80],
    [200, 200, 200],
    [60, 220, 220],
    [255, 90, 90],
];

const BACKGROUND: [u8; 3] = [24, 24, 28];
const AXIS: [u8; 3] = [150, 150, 150];
const TEXT: [u8; 3] = [230, 230, 230];

/// A straight line (Bresenham).
fn line(c: &mut Canvas, (x0, y0): (i64, i64), (x1, y1): (i64, i64), colour: [u8; 3]) {
    let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
    let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
    let (mut x, mut y, mut err) = (x0, y0, dx + dy);
    loop {
        c.put(x, y, colour);
        if (x == x1 && y == y1) || (x - x0).abs() > 10_000 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

/// The axis range of some values: padded, and in log10 units on a log axis (non-positive
/// values are left out there).
fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let v: Vec<f64> = values
        .filter(|x| x.is_finite() && (!log || *x > 0.0))
        .map(|x| if log { x.log10() } else { x })
        .collect();
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if log {
        (lo.floor(), hi.ceil().max(lo.floor() + 1.0))
    } else {
        let pad = ((hi - lo) * 0.08).max(1e-9);
        (lo - pad, hi + pad)
    }
}

fn tick_text(v: f64, log: bool) -> String {
    if log {
        format!("1E{}", v.round() as i64)
    } else if v.abs() >= 100.0 || v == v.round() {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

impl Chart {
    /// Draws the chart, `width × height` pixels.
    pub fn draw(&self, width: usize, height: usize) -> Canvas {
        let mut c = Canvas::new(width, height, BACKGROUND);
        let (left, right, top, bottom) = (70i64, 20i64, 40i64, 50i64);
        let legend_h = (self.series.len() * LINE_HEIGHT) as i64;
        let (w, h) = (
            width as i64 - left - right,
            height as i64 - top - bottom - legend_h,
        );
        let xs = range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
            self.x_log,
        );
        let ys = range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
            self.y_log,
        );
        let to_px = |(x, y): (f64, f64)| -> Option<(i64, i64)> {
            let (x, y) = (
                if self.x_log { x.log10() } else { x },
                if self.y_log { y.log10() } else { y },
            );
            if !x.is_finite() || !y.is_finite() {
                return None;
            }
            Some((
                left + ((x - xs.0) / (xs.1 - xs.0) * w as f64).round() as i64,
                top + h - ((y - ys.0) / (ys.1 - ys.0) * h as f64).round() as i64,
            ))
        };
        // Axes and ticks.
        line(&mut c, (left, top), (left, top + h), AXIS);
        line(&mut c, (left, top + h), (left + w, top + h), AXIS);
        let ticks = |(lo, hi): (f64, f64), log: bool| -> Vec<f64> {
            if log {
                (lo as i64..=hi as i64).map(|k| k as f64).collect()
            } else {
                (0..=4).map(|k| lo + (hi - lo) * k as f64 / 4.0).collect()
            }
        };
        for t in ticks(xs, self.x_log) {
            let x = left + ((t - xs.0) / (xs.1 - xs.0) * w as f64).round() as i64;
            line(&mut c, (x, top + h), (x, top + h + 4), AXIS);
            let s = tick_text(t, self.x_log);
            c.text(
                x - (s.len() * CHAR_WIDTH / 2) as i64,
                top + h + 8,
                &s,
                1,
                TEXT,
            );
        }
        for t in ticks(ys, self.y_log) {
            let y = top + h - ((t - ys.0) / (ys.1 - ys.0) * h as f64).round() as i64;
            line(&mut c, (left - 4, y), (left, y), AXIS);
            let s = tick_text(t, self.y_log);
            c.text(left - 8 - (s.len() * CHAR_WIDTH) as i64, y - 3, &s, 1, TEXT);
        }
        c.text(4, 6, &self.title, 1, TEXT);
        c.text(
            left + w / 2 - (self.x_label.len() * CHAR_WIDTH / 2) as i64,
            top + h + 22,
            &self.x_label,
            1,
            TEXT,
        );
        c.text(4, top - 16, &self.y_label, 1, TEXT);
        // Series: lines, then points with their labels.
        for s in &self.series {
            let px: Vec<Option<(i64, i64)>> = s.points.iter().map(|p| to_px(*p)).collect();
            if s.line {
                for pair in px.windows(2) {
                    if let [Some(a), Some(b)] = pair {
                        line(&mut c, *a, *b, s.colour);
                    }
                }
            }
            for (k, p) in px.iter().enumerate() {
                let Some((x, y)) = *p else { continue };
                for dy in -2..=2 {
                    for dx in -2..=2 {
                        c.put(x + dx, y + dy, s.colour);
                    }
                }
                if let Some(label) = s.labels.get(k).filter(|l| !l.is_empty()) {
                    c.text(x + 4, y - 10, label, 1, s.colour);
                }
            }
        }
        for (k, s) in self.series.iter().enumerate() {
            let y = height as i64 - legend_h - 6 + (k * LINE_HEIGHT) as i64;
            for dy in 0..5 {
                for dx in 0..12 {
                    c.put(left + dx, y + dy + 1, s.colour);
                }
            }
            c.text(left + 18, y, &s.name, 1, TEXT);
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_land_where_their_values_put_them() {
        let chart = Chart {
            title: "T".into(),
            x_label: "X".into(),
            y_label: "Y".into(),
            x_log: true,
            y_log: false,
            series: vec![Series {
                name: "S".into(),
                colour: [255, 0, 0],
                points: vec![(10.0, 0.0), (1000.0, 1.0)],
                labels: vec![],
                line: true,
            }],
        };
        let c = chart.draw(300, 200);
        let red = |x: usize, y: usize| c.rgb[(y * c.width + x) * 3..][..3] == [255, 0, 0];
        // x: 1e1 and 1e3 are the axis ends; the line passes through the log-midpoint 1e2.
        let h = 200 - 40 - 50 - 9;
        let y_of = |v: f64| {
            let (lo, hi) = (-0.08, 1.08);
            (40.0 + h as f64 - (v - lo) / (hi - lo) * h as f64).round() as usize
        };
        assert!(red(70, y_of(0.0)));
        assert!(red(70 + 210, y_of(1.0)));
        let mid_y = y_of(0.5);
        assert!((mid_y - 1..=mid_y + 1).any(|y| red(70 + 105, y)));
    }
}
