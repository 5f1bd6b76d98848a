//! Figures in the style of the paper's Figs 4-7: signals against time, one panel per load,
//! written as PNG and SVG.
//!
//! Text in the PNG is rendered with a font compiled into the binary (Ubuntu Light from
//! `epaint_default_fonts`), so no system font library or font file is needed; the SVG names
//! `sans-serif` and lets the viewer pick. Long series are thinned to the minimum and maximum
//! of each pixel column, which keeps every peak of a 200 000-point error trace visible.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use fmi_cosim::error::Error;

/// Size of a figure in pixels.
const SIZE: (u32, u32) = (900, 700);
/// Head room for the legend, as a fraction of the data range.
const LEGEND_ROOM: f64 = 0.55;
/// Points kept per series: two per pixel column.
const BUCKETS: usize = 850;

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    /// Legend text.
    pub label: String,
    /// Times \[s\].
    pub time: &'a [f64],
    /// Values in display units.
    pub values: Vec<f64>,
    /// Line colour.
    pub color: RGBColor,
    /// Dashed (used for the reference).
    pub dashed: bool,
}

/// One panel of a figure.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// Panel caption.
    pub title: String,
    /// Y axis description with unit.
    pub y_label: String,
    /// Lines.
    pub series: Vec<Series<'a>>,
}

/// Colours for up to four lines, readable in print.
pub const COLORS: [RGBColor; 4] = [
    RGBColor(0, 0, 0),
    RGBColor(200, 40, 40),
    RGBColor(30, 90, 200),
    RGBColor(20, 150, 60),
];

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The embedded font is a valid TrueType file; should it not parse, text is dropped
        // from the PNG and the figure is still drawn.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// A figure that can be drawn on any plotters backend (PNG and SVG).
pub trait Figure {
    /// Draws the figure on `root`.
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// What drawing on backend `DB` gives.
pub type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Draws `figure`, `size` pixels, into `<stem>.png` and `<stem>.svg`; the font of the PNG is
/// the embedded one (registered once per process).
pub fn draw_both(stem: &Path, size: (u32, u32), figure: &impl Figure) -> Result<(), Error> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let fail = |path: &Path, e: String| {
        Error::io(path, std::io::Error::other(fmi_cosim::loader::one_line(&e)))
    };
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        figure
            .render(&root)
            .map_err(|e| fail(&png, e.to_string()))?;
        root.present().map_err(|e| fail(&png, e.to_string()))?;
    }
    let root = SVGBackend::new(&svg, size).into_drawing_area();
    figure
        .render(&root)
        .map_err(|e| fail(&svg, e.to_string()))?;
    root.present().map_err(|e| fail(&svg, e.to_string()))?;
    Ok(())
}

/// Panels stacked vertically under a title.
struct Stacked<'p, 'a> {
    title: &'p str,
    panels: &'p [Panel<'a>],
}

impl Figure for Stacked<'_, '_> {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        render(root, self.title, self.panels)
    }
}

/// Draws `panels` stacked vertically under `title` into `<stem>.png` and `<stem>.svg`.
pub fn draw(stem: &Path, title: &str, panels: &[Panel]) -> Result<(), Error> {
    draw_both(stem, SIZE, &Stacked { title, panels })
}

fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        render_panel(area, panel)?;
    }
    Ok(())
}

/// One panel: its series thinned, the reference dashed, the legend above the curves.
fn render_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> DrawResult<DB> {
    {
        let thinned: Vec<(Vec<(f64, f64)>, &Series)> = panel
            .series
            .iter()
            .map(|s| (thin(s.time, &s.values, BUCKETS), s))
            .collect();
        let (t0, t1) = thinned
            .iter()
            .flat_map(|(pts, _)| pts.iter().map(|p| p.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
                (a.min(t), b.max(t))
            });
        let (lo, hi) = thinned
            .iter()
            .flat_map(|(pts, _)| pts.iter().map(|p| p.1))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if !(t0.is_finite() && t1 > t0 && lo.is_finite() && hi.is_finite()) {
            return Ok(());
        }
        // Head room above the data keeps the legend off the curves.
        let span = (hi - lo).max(1e-9);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 17))
            .margin(8)
            .margin_right(24)
            .x_label_area_size(34)
            .y_label_area_size(62)
            .build_cartesian_2d(
                t0..t1,
                (lo - 0.06 * span)..(hi + 0.12 * span + LEGEND_ROOM * span),
            )?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 14))
            .x_labels(11)
            .y_labels(7)
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(TRANSPARENT)
            .draw()?;
        for (points, series) in &thinned {
            let style =
                ShapeStyle::from(&series.color).stroke_width(if series.dashed { 2 } else { 1 });
            let color = series.color;
            if series.dashed {
                chart
                    .draw_series(DashedLineSeries::new(points.iter().copied(), 6, 4, style))?
                    .label(series.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(2))
                    });
            } else {
                chart
                    .draw_series(LineSeries::new(points.iter().copied(), style))?
                    .label(series.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], color));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    Ok(())
}

/// Keeps the first and last point and, per bucket of equal time width, the minimum and the
/// maximum in time order.
pub fn thin(time: &[f64], values: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = time.len().min(values.len());
    if n <= 2 * buckets || buckets == 0 {
        return time
            .iter()
            .copied()
            .zip(values.iter().copied())
            .take(n)
            .collect();
    }
    let per = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let (mut imin, mut imax) = (start, start);
        for i in start..end {
            if values[i] < values[imin] {
                imin = i;
            }
            if values[i] > values[imax] {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((time[a], values[a]));
        if b != a {
            out.push((time[b], values[b]));
        }
    }
    if out.last().is_some_and(|last| last.0 != time[n - 1]) {
        out.push((time[n - 1], values[n - 1]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::thin;

    #[test]
    fn thinning_keeps_the_extremes() {
        let time: Vec<f64> = (0..10_000).map(|i| i as f64 * 1e-3).collect();
        let mut values: Vec<f64> = time.iter().map(|t| (t * 3.0).sin()).collect();
        values[4321] = 7.0;
        values[777] = -9.0;
        let kept = thin(&time, &values, 100);
        assert!(kept.len() <= 202);
        assert!(kept.contains(&(time[4321], 7.0)));
        assert!(kept.contains(&(time[777], -9.0)));
        assert!(kept.windows(2).all(|w| w[0].0 < w[1].0), "time order kept");
    }
}
