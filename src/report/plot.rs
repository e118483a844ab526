//! One chart as an SVG string, drawn with plotters' SVG backend (text is left to the viewer,
//! so no font files are needed).
use crate::error::{input_error, Result};
use plotters::prelude::*;

/// A drawing backend's failure as the library's error.
fn plot_error(e: impl std::fmt::Display) -> crate::Error {
    crate::Error::Plot(e.to_string())
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A solid line.
    Line,
    /// A line with a marker at every point.
    LineMarkers,
    /// Markers only.
    Markers,
    /// A dashed line.
    Dashed,
    /// Vertical bars from zero, one per point, labelled.
    Bars,
}

/// One named set of points.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// (x, y) points; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Colour index into the palette.
    pub color: usize,
    /// How it is drawn.
    pub kind: Kind,
    /// Labels of bars (Kind::Bars).
    pub labels: Vec<String>,
}

impl Series {
    /// A series of `kind` in palette colour `color`.
    pub fn new(name: &str, points: Vec<(f64, f64)>, color: usize, kind: Kind) -> Self {
        Self {
            name: name.into(),
            points: points
                .into_iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect(),
            color,
            kind,
            labels: Vec::new(),
        }
    }
}

/// A chart: series, axis labels, shaded x ranges.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Element id in the report and file stem under plots/.
    pub id: String,
    /// Title above the chart.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// x ranges shaded behind the data, with a note each.
    pub shade: Vec<(f64, f64, String)>,
}

/// The data range a chart shows (before padding), as the report's `data-*` attributes give it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    /// Smallest and largest x of the data.
    pub x: (f64, f64),
    /// Smallest and largest y of the data (bars include zero).
    pub y: (f64, f64),
    /// Points drawn.
    pub points: usize,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
];

fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

impl Chart {
    /// A chart without series.
    pub fn new(id: &str, title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            id: id.into(),
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            shade: Vec::new(),
        }
    }

    /// Add a series (empty series are kept out).
    pub fn with(mut self, s: Series) -> Self {
        if !s.points.is_empty() {
            self.series.push(s);
        }
        self
    }

    /// Points in all series.
    pub fn points(&self) -> usize {
        self.series.iter().map(|s| s.points.len()).sum()
    }

    /// The data range, or `None` for a chart with no points.
    pub fn extent(&self) -> Option<Extent> {
        let mut x = (f64::INFINITY, f64::NEG_INFINITY);
        let mut y = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for p in &s.points {
                x = (x.0.min(p.0), x.1.max(p.0));
                y = (y.0.min(p.1), y.1.max(p.1));
            }
            if s.kind == Kind::Bars {
                y = (y.0.min(0.0), y.1.max(0.0));
            }
        }
        (x.0 <= x.1).then_some(Extent {
            x,
            y,
            points: self.points(),
        })
    }

    /// The upper corner with fewer points under the legend.
    fn legend_corner(&self, xr: (f64, f64), yr: (f64, f64)) -> SeriesLabelPosition {
        let (mut left, mut right) = (0usize, 0usize);
        for p in self.series.iter().flat_map(|s| s.points.iter()) {
            let fx = (p.0 - xr.0) / (xr.1 - xr.0);
            let fy = (p.1 - yr.0) / (yr.1 - yr.0);
            if fy > 0.65 {
                if fx < 0.4 {
                    left += 1;
                } else if fx > 0.6 {
                    right += 1;
                }
            }
        }
        if left <= right {
            SeriesLabelPosition::UpperLeft
        } else {
            SeriesLabelPosition::UpperRight
        }
    }

    /// Draw to an SVG string of `size` pixels.
    pub fn svg(&self, size: (u32, u32)) -> Result<String> {
        let e = self
            .extent()
            .ok_or_else(|| input_error!("chart {} has no data", self.id))?;
        let pad = |(a, b): (f64, f64), bars: bool| {
            let w = if b > a { b - a } else { a.abs().max(1.0) };
            if bars {
                (a - 0.6, b + 0.6)
            } else {
                (a - 0.04 * w, b + 0.04 * w)
            }
        };
        let bars = self.series.iter().any(|s| s.kind == Kind::Bars);
        let xr = pad(e.x, bars);
        let yr = pad(e.y, false);
        let mut out = String::new();
        {
            let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
            root.fill(&WHITE).map_err(plot_error)?;
            let mut c = ChartBuilder::on(&root)
                .caption(&self.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(42)
                .y_label_area_size(62)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(plot_error)?;
            let mut mesh = c.configure_mesh();
            mesh.x_desc(self.x_label.as_str())
                .y_desc(self.y_label.as_str())
                .light_line_style(WHITE.mix(0.0));
            if bars {
                mesh.disable_x_mesh().x_labels(0);
            }
            mesh.draw().map_err(plot_error)?;
            for (a, b, _) in &self.shade {
                c.draw_series(std::iter::once(Rectangle::new(
                    [(*a, yr.0), (*b, yr.1)],
                    RGBColor(255, 200, 0).mix(0.25).filled(),
                )))
                .map_err(plot_error)?;
            }
            for s in &self.series {
                let col = colour(s.color);
                let style = ShapeStyle::from(&col).stroke_width(2);
                let pts = s.points.clone();
                let anno = match s.kind {
                    Kind::Line => c
                        .draw_series(LineSeries::new(pts, style))
                        .map_err(plot_error)?,
                    Kind::Dashed => c
                        .draw_series(DashedLineSeries::new(pts, 6, 4, style))
                        .map_err(plot_error)?,
                    Kind::LineMarkers => {
                        c.draw_series(LineSeries::new(pts.clone(), style))
                            .map_err(plot_error)?;
                        c.draw_series(pts.into_iter().map(|p| Circle::new(p, 4, col.filled())))
                            .map_err(plot_error)?
                    }
                    Kind::Markers => c
                        .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, col.filled())))
                        .map_err(plot_error)?,
                    Kind::Bars => {
                        let labels = s.labels.clone();
                        c.draw_series(pts.iter().map(|p| {
                            Rectangle::new([(p.0 - 0.35, 0.0), (p.0 + 0.35, p.1)], col.filled())
                        }))
                        .map_err(plot_error)?;
                        c.draw_series(pts.iter().enumerate().map(|(k, p)| {
                            Text::new(
                                labels.get(k).cloned().unwrap_or_default(),
                                (p.0 - 0.35, p.1.max(0.0) + 0.02 * (yr.1 - yr.0)),
                                ("sans-serif", 12),
                            )
                        }))
                        .map_err(plot_error)?
                    }
                };
                if s.kind != Kind::Bars {
                    anno.label(s.name.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                    });
                }
            }
            if self.series.iter().any(|s| s.kind != Kind::Bars) {
                c.configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.3))
                    .position(self.legend_corner(xr, yr))
                    .draw()
                    .map_err(plot_error)?;
            }
            root.present().map_err(plot_error)?;
        }
        Ok(out)
    }
}
