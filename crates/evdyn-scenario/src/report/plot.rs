//! The figures of `evdyn report` and of the validation report, drawn with `plotters` into
//! SVG text (its SVG backend; text stays `<text>` elements, so no font files are needed).
//! Time-series panels ([`panels_svg`]), one heatmap ([`heatmap_svg`]) and a colour
//! bar ([`colour_bar_svg`]).

use plotters::coord::ranged1d::SegmentValue;
use plotters::coord::Shift;
use plotters::prelude::*;

/// How a line is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineKind {
    /// The faulty run (solid, red).
    Fault,
    /// Its faultless twin (thinner, grey).
    Twin,
}

/// One line of a time-series panel.
#[derive(Clone, Copy, Debug)]
pub struct Line<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Times \[s\].
    pub t_s: &'a [f64],
    /// Values, as many as times (in the panel's unit).
    pub values: &'a [f64],
    /// Style.
    pub kind: LineKind,
}

/// Most points drawn per line: longer series are thinned by a stride (the panel is a few
/// hundred pixels wide), keeping the last point.
pub const MAX_POINTS: usize = 800;

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("plotting: {e:?}")
}

const FONT: &str = "sans-serif";

/// Value range of the finite values, padded by 5 % (1 either side when flat).
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
        return (lo - 1.0, hi + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn thinned<'a>(t: &'a [f64], v: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + 'a {
    let n = t.len().min(v.len());
    let stride = n.div_ceil(MAX_POINTS).max(1);
    (0..n)
        .filter(move |i| i % stride == 0 || i + 1 == n)
        .map(move |i| (t[i], v[i]))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
}

/// One time-series panel: lines against time under a title, with the y-axis description
/// (unit included).
#[derive(Clone, Debug)]
pub struct Panel<'a> {
    /// Title.
    pub title: &'a str,
    /// y-axis description, e.g. `yaw rate (deg/s)`.
    pub y_desc: &'a str,
    /// The lines.
    pub lines: Vec<Line<'a>>,
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel<'_>) -> Result<(), String> {
    let (t_lo, t_hi) = {
        let t = panel.lines.iter().flat_map(|l| l.t_s.iter().copied());
        let (a, b) = t
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if a.is_finite() && b > a {
            (a, b)
        } else {
            (0.0, 1.0)
        }
    };
    let (y_lo, y_hi) = padded_range(panel.lines.iter().flat_map(|l| l.values.iter().copied()));
    let mut chart = ChartBuilder::on(area)
        .caption(panel.title, (FONT, 15))
        .margin(6)
        .x_label_area_size(34)
        .y_label_area_size(58)
        .build_cartesian_2d(t_lo..t_hi, y_lo..y_hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(panel.y_desc)
        .x_labels(6)
        .y_labels(5)
        .light_line_style(WHITE)
        .label_style((FONT, 11))
        .draw()
        .map_err(err)?;
    for l in &panel.lines {
        let (colour, width) = match l.kind {
            LineKind::Fault => (RGBColor(200, 30, 30), 2),
            LineKind::Twin => (RGBColor(110, 110, 110), 1),
        };
        let style = ShapeStyle::from(&colour).stroke_width(width);
        chart
            .draw_series(LineSeries::new(thinned(l.t_s, l.values), style))
            .map_err(err)?
            .label(l.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(200, 200, 200))
        .label_font((FONT, 11))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Panels side by side in one SVG: `columns` per row, each `panel_size` pixels.
///
/// # Errors
/// A plotting error (as text).
pub fn panels_svg(panels: &[Panel<'_>], columns: usize, panel_size: (u32, u32)) -> Result<String, String> {
    let cols = columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let size = (panel_size.0 * cols as u32, panel_size.1 * rows as u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        for (area, panel) in root.split_evenly((rows, cols)).iter().zip(panels) {
            draw_panel(area, panel)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A heatmap's axes: tick labels of the cells (left to right, bottom to top) and the axis
/// descriptions (unit included).
#[derive(Clone, Debug)]
pub struct Grid<'a> {
    /// Labels of the x cells.
    pub x_ticks: &'a [String],
    /// Labels of the y cells.
    pub y_ticks: &'a [String],
    /// x-axis description.
    pub x_desc: &'a str,
    /// y-axis description.
    pub y_desc: &'a str,
}

/// Colour of `v` on the shared scale `lo..=hi` (viridis).
pub fn colour(v: f64, lo: f64, hi: f64) -> RGBColor {
    if hi > lo {
        ViridisRGB::get_color_normalized(v.clamp(lo, hi), lo, hi)
    } else {
        ViridisRGB::get_color(0.5)
    }
}

/// Colour of a cell without a value (no run of that cell is ok).
pub const EMPTY_CELL: RGBColor = RGBColor(225, 225, 225);

/// A heatmap: `cells[j][i]` is the value at x cell `i`, y cell `j` (`None`: drawn light
/// grey), coloured on the scale `lo..=hi` shared with its [`colour_bar_svg`].
///
/// # Errors
/// A plotting error (as text).
pub fn heatmap_svg(
    title: &str,
    grid: &Grid<'_>,
    cells: &[Vec<Option<f64>>],
    (lo, hi): (f64, f64),
    size: (u32, u32),
) -> Result<String, String> {
    let (nx, ny) = (grid.x_ticks.len().max(1), grid.y_ticks.len().max(1));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 15))
            .margin(6)
            .x_label_area_size(40)
            .y_label_area_size(58)
            // an integer range is inclusive here: 0..n-1 has n segments
            .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())
            .map_err(err)?;
        let label = |ticks: &[String], v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(i) => ticks.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        };
        let xf = |v: &SegmentValue<usize>| label(grid.x_ticks, v);
        let yf = |v: &SegmentValue<usize>| label(grid.y_ticks, v);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(grid.x_desc)
            .y_desc(grid.y_desc)
            .x_labels(nx.min(12))
            .y_labels(ny.min(12))
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .label_style((FONT, 11))
            .draw()
            .map_err(err)?;
        let rects = cells.iter().enumerate().flat_map(|(j, row)| {
            row.iter().enumerate().map(move |(i, v)| {
                let fill = v.map_or(EMPTY_CELL, |v| colour(v, lo, hi));
                Rectangle::new(
                    [
                        (SegmentValue::Exact(i), SegmentValue::Exact(j)),
                        (SegmentValue::Exact(i + 1), SegmentValue::Exact(j + 1)),
                    ],
                    fill.filled(),
                )
            })
        });
        chart.draw_series(rects).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// A vertical colour bar for the scale `lo..=hi`, labelled `desc` (unit included).
///
/// # Errors
/// A plotting error (as text).
pub fn colour_bar_svg(desc: &str, (lo, hi): (f64, f64), size: (u32, u32)) -> Result<String, String> {
    const STEPS: usize = 64;
    let (a, b) = if hi > lo { (lo, hi) } else { (lo - 1.0, lo + 1.0) };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .margin_top(30)
            .margin_bottom(46)
            .margin_left(6)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, a..b)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(desc)
            .y_labels(6)
            .label_style((FONT, 11))
            .draw()
            .map_err(err)?;
        let step = (b - a) / STEPS as f64;
        chart
            .draw_series((0..STEPS).map(|k| {
                let v0 = a + step * k as f64;
                let v1 = v0 + step;
                Rectangle::new([(0.0, v0), (1.0, v1)], colour(0.5 * (v0 + v1), lo, hi).filled())
            }))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panels_are_one_svg_with_both_lines_and_their_labels() {
        let t: Vec<f64> = (0..2000).map(|i| f64::from(i) * 1e-3).collect();
        let a: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let b: Vec<f64> = t.iter().map(|t| 0.5 * t).collect();
        let panel = Panel {
            title: "yaw rate",
            y_desc: "r (deg/s)",
            lines: vec![
                Line {
                    label: "fault",
                    t_s: &t,
                    values: &a,
                    kind: LineKind::Fault,
                },
                Line {
                    label: "twin",
                    t_s: &t,
                    values: &b,
                    kind: LineKind::Twin,
                },
            ],
        };
        let svg = panels_svg(std::slice::from_ref(&panel), 4, (320, 220)).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<svg").count(), 1);
        assert!(svg.contains("r (deg/s)") && svg.contains("t (s)") && svg.contains(">\ntwin\n</text>"));
        // each line and its legend mark in its colour; thinned to at most MAX_POINTS + 1 points
        let (red, grey) = ("stroke=\"#C81E1E\"", "stroke=\"#6E6E6E\"");
        assert_eq!((svg.matches(red).count(), svg.matches(grey).count()), (2, 2));
        let longest = svg
            .split(red)
            .skip(1)
            .map(|p| p.split("/>").next().unwrap().matches(' ').count())
            .max()
            .unwrap();
        assert!(longest <= MAX_POINTS + 20, "{longest}");
        let four = panels_svg(&[panel.clone(), panel.clone(), panel.clone(), panel], 2, (320, 220)).unwrap();
        assert_eq!(four.matches("<svg").count(), 1);
        assert_eq!(four.matches(red).count(), 8);
        assert!(four.contains("width=\"640\"") && four.contains("height=\"440\""));
    }

    #[test]
    fn a_heatmap_has_one_rectangle_per_cell_in_the_scale_colours() {
        let ticks_x: Vec<String> = ["0.3", "0.6", "1"].map(String::from).to_vec();
        let ticks_y: Vec<String> = ["10", "20"].map(String::from).to_vec();
        let cells = vec![vec![Some(0.0), Some(1.0), None], vec![Some(2.0), Some(3.0), Some(4.0)]];
        let grid = Grid {
            x_ticks: &ticks_x,
            y_ticks: &ticks_y,
            x_desc: "mu (-)",
            y_desc: "speed (m/s)",
        };
        let svg = heatmap_svg("brake RL", &grid, &cells, (0.0, 4.0), (360, 260)).unwrap();
        let fill = |c: RGBColor| format!("fill=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2);
        for c in [colour(0.0, 0.0, 4.0), colour(4.0, 0.0, 4.0), EMPTY_CELL] {
            assert!(svg.contains(&fill(c)), "{} missing", fill(c));
        }
        // plotters writes text content on its own line
        assert!(svg.contains(">\n0.6\n</text>") && svg.contains(">\n20\n</text>") && svg.contains("speed (m/s)"));
        let one = heatmap_svg(
            "one",
            &Grid {
                x_ticks: &ticks_x[..1],
                y_ticks: &ticks_y[..1],
                ..grid.clone()
            },
            &[vec![Some(1.0)]],
            (0.0, 4.0),
            (300, 200),
        )
        .unwrap();
        assert!(one.contains(&fill(colour(1.0, 0.0, 4.0))));
        let bar = colour_bar_svg("lat_dev_max_m (m)", (0.0, 4.0), (110, 260)).unwrap();
        assert!(bar.contains("lat_dev_max_m (m)"));
    }

    #[test]
    fn ranges_are_padded_and_never_empty() {
        assert_eq!(padded_range([1.0, 1.0].into_iter()), (0.0, 2.0));
        assert_eq!(padded_range([f64::NAN].into_iter()), (-1.0, 1.0));
        let (a, b) = padded_range([0.0, 10.0].into_iter());
        assert!((a + 0.5).abs() < 1e-12 && (b - 10.5).abs() < 1e-12);
    }
}
