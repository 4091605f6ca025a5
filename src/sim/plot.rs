//! SVG figures (plotters): one file per thesis figure, one or more stacked panels of lines.

use std::path::Path;

use plotters::prelude::*;

/// One line of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, y) points; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series from parallel `x` and `y` slices.
    pub fn new(label: &str, x: &[f64], y: &[f64]) -> Self {
        Self {
            label: label.to_owned(),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
        }
    }

    /// The same series with `y` scaled by `k` (for example rad to degrees).
    pub fn scaled(mut self, k: f64) -> Self {
        for p in &mut self.points {
            p.1 *= k;
        }
        self
    }
}

/// One panel: title, axis labels and its lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Same scale on both axes (for x-y paths such as the circle).
    pub equal_axes: bool,
}

impl Panel {
    /// A time-series panel (x axis `t [s]`).
    pub fn time(title: &str, y_label: &str, series: Vec<Series>) -> Self {
        Self {
            title: title.to_owned(),
            x_label: "t [s]".to_owned(),
            y_label: y_label.to_owned(),
            series,
            equal_axes: false,
        }
    }
}

/// Why a figure could not be written.
#[derive(Debug)]
#[non_exhaustive]
pub enum PlotError {
    /// No panel, or a panel without any finite point.
    Empty(String),
    /// The drawing backend failed (file system or rendering).
    Backend(String),
}

impl core::fmt::Display for PlotError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Empty(what) => write!(f, "nothing to plot in {what}"),
            Self::Backend(e) => write!(f, "plot backend: {e}"),
        }
    }
}

impl core::error::Error for PlotError {}

fn backend<E: core::fmt::Debug>(e: E) -> PlotError {
    PlotError::Backend(format!("{e:?}"))
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn bounds(panel: &Panel) -> Option<((f64, f64), (f64, f64))> {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = x;
    for s in &panel.series {
        for &(a, b) in &s.points {
            if a.is_finite() && b.is_finite() {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
    }
    if !x.0.is_finite() {
        return None;
    }
    let pad = |r: (f64, f64)| {
        let span = (r.1 - r.0).max(1e-9);
        (r.0 - 0.05 * span, r.1 + 0.05 * span)
    };
    let (mut x, mut y) = (pad(x), pad(y));
    if panel.equal_axes {
        let half = 0.5 * (x.1 - x.0).max(y.1 - y.0);
        let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
        x = (cx - half, cx + half);
        y = (cy - half, cy + half);
    }
    Some((x, y))
}

/// The corner of the plot area where the legend hides the fewest points.
///
/// The legend box is taken as 30 % of the plot width (labels of up to about 35 characters)
/// and 20 px per series of the plot height (the panel's height less about 90 px of caption,
/// axis labels and margins); ties go to the upper right.
fn legend_corner(
    panel: &Panel,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    height_px: u32,
) -> SeriesLabelPosition {
    let plot_px = f64::from(height_px.saturating_sub(90).max(60));
    let h = (panel.series.len() as f64 * 20.0 / plot_px).min(1.0);
    let w = 0.3;
    let corners = [
        (
            SeriesLabelPosition::UpperRight,
            (1.0 - w, 1.0),
            (1.0 - h, 1.0),
        ),
        (SeriesLabelPosition::UpperLeft, (0.0, w), (1.0 - h, 1.0)),
        (SeriesLabelPosition::LowerRight, (1.0 - w, 1.0), (0.0, h)),
        (SeriesLabelPosition::LowerLeft, (0.0, w), (0.0, h)),
    ];
    let (sx, sy) = ((x1 - x0).max(1e-12), (y1 - y0).max(1e-12));
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, (fx0, fx1), (fy0, fy1)) in corners {
        let hidden = panel
            .series
            .iter()
            .flat_map(|s| &s.points)
            .filter(|(a, b)| {
                let (u, v) = ((a - x0) / sx, (b - y0) / sy);
                u >= fx0 && u <= fx1 && v >= fy0 && v <= fy1
            })
            .count();
        if hidden < best.0 {
            best = (hidden, pos);
        }
    }
    best.1
}

/// Write `panels` stacked vertically into one SVG file at `path` (parent directories are
/// created), 900 px wide and 300 px per panel (600 px for an equal-axes panel).
pub fn write_svg(path: &Path, title: &str, panels: &[Panel]) -> Result<(), PlotError> {
    if panels.is_empty() {
        return Err(PlotError::Empty(title.to_owned()));
    }
    let mut ranges = Vec::with_capacity(panels.len());
    for p in panels {
        ranges.push(bounds(p).ok_or_else(|| PlotError::Empty(format!("{title}: {}", p.title)))?);
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(backend)?;
    }
    let heights: Vec<u32> = panels
        .iter()
        .map(|p| if p.equal_axes { 600 } else { 300 })
        .collect();
    let total: u32 = heights.iter().sum::<u32>() + 40;
    let canvas = SVGBackend::new(path, (900, total)).into_drawing_area();
    canvas.fill(&WHITE).map_err(backend)?;
    let mut rest = canvas.titled(title, ("sans-serif", 22)).map_err(backend)?;
    for (i, (panel, ((x0, x1), (y0, y1)))) in panels.iter().zip(ranges).enumerate() {
        let (area, below) = rest.split_vertically(heights[i]);
        rest = below;
        let mut chart = ChartBuilder::on(&area)
            .caption(&panel.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(backend)?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(backend)?;
        for (k, s) in panel.series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(backend)?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(legend_corner(panel, ((x0, x1), (y0, y1)), heights[i]))
            .draw()
            .map_err(backend)?;
    }
    drop(rest);
    canvas.present().map_err(backend)?;
    match std::fs::metadata(path) {
        Ok(m) if m.len() > 0 => Ok(()),
        Ok(_) => Err(PlotError::Backend(format!("{} is empty", path.display()))),
        Err(e) => Err(backend(e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_an_svg_with_titles_and_legend() {
        let dir = std::env::temp_dir().join(format!("quad-plot-test-{}", std::process::id()));
        let path = dir.join("fig.svg");
        let t: Vec<f64> = (0..100).map(|k| f64::from(k) * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let mut circle = Panel::time("path", "y [m]", vec![Series::new("ref", &y, &t)]);
        circle.equal_axes = true;
        write_svg(
            &path,
            "Figure X",
            &[
                Panel::time("sine", "y [m]", vec![Series::new("sin t", &t, &y)]),
                circle,
            ],
        )
        .unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("Figure X") && svg.contains("sin t"));
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn legend_goes_where_it_hides_the_fewest_points() {
        // A line rising from lower left to upper right: both those corners are covered, the
        // upper left is free.
        let t: Vec<f64> = (0..=100).map(f64::from).collect();
        let p = Panel::time("rise", "y", vec![Series::new("y = t", &t, &t)]);
        let r = bounds(&p).unwrap();
        assert!(matches!(
            legend_corner(&p, r, 300),
            SeriesLabelPosition::UpperLeft
        ));
        // A falling line leaves the upper right free.
        let y: Vec<f64> = t.iter().map(|t| 100.0 - t).collect();
        let p = Panel::time("fall", "y", vec![Series::new("y = 100 - t", &t, &y)]);
        let r = bounds(&p).unwrap();
        assert!(matches!(
            legend_corner(&p, r, 300),
            SeriesLabelPosition::UpperRight
        ));
    }

    #[test]
    fn empty_panels_are_an_error() {
        let p = Panel::time(
            "nothing",
            "y",
            vec![Series::new("nan", &[f64::NAN], &[1.0])],
        );
        let e = write_svg(Path::new("/nonexistent/x.svg"), "T", &[p]).unwrap_err();
        assert!(matches!(e, PlotError::Empty(_)));
    }
}
