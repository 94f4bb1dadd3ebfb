//! Plots (PNG and SVG of each figure) with plotters. The font is embedded (DejaVu Sans), so
//! plotting needs no system fonts. Files are written under a temporary name and renamed.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../../resources/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A line of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// legend entry
    pub name: String,
    /// x values
    pub x: Vec<f64>,
    /// y values
    pub y: Vec<f64>,
}

/// One panel (its own y axis) of a stacked chart.
#[derive(Debug, Clone)]
pub struct Panel {
    /// y-axis label with unit
    pub y_label: String,
    /// lines
    pub series: Vec<Series>,
}

/// A plotting failure.
#[derive(Debug, thiserror::Error)]
#[error("plot {path}: {message}")]
pub struct PlotError {
    /// file being written
    pub path: String,
    /// what failed
    pub message: String,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// The color of series `i`.
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Reduces a dense series to at most `2 * buckets` points, keeping each bucket's minimum and
/// maximum in time order, so peaks survive and lines draw cleanly.
pub fn decimate(x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= 2 * buckets {
        return x.iter().copied().zip(y.iter().copied()).take(n).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, ((b + 1) * n / buckets).max(b * n / buckets + 1));
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, c) = if imin <= imax { (imin, imax) } else { (imax, imin) };
        out.push((x[a], y[a]));
        if c != a {
            out.push((x[c], y[c]));
        }
    }
    out
}

/// Tick label without needless decimals.
fn tick(v: &f64) -> String {
    let a = v.abs();
    if a >= 100.0 || (v.fract() == 0.0 && a < 1e6) {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 1.0, hi + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Something that can draw itself on any plotters backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

fn both(stem: &Path, size: (u32, u32), fig: &impl Figure) -> Result<Vec<PathBuf>, PlotError> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let tmp_png = stem.with_extension("partial.png");
    let tmp_svg = stem.with_extension("partial.svg");
    let err = |p: &Path, m: String| PlotError { path: p.display().to_string(), message: m };
    {
        let root = BitMapBackend::new(&tmp_png, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&png, e.to_string()))?;
        fig.draw(&root).map_err(|m| err(&png, m))?;
        root.present().map_err(|e| err(&png, e.to_string()))?;
    }
    {
        let root = SVGBackend::new(&tmp_svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&svg, e.to_string()))?;
        fig.draw(&root).map_err(|m| err(&svg, m))?;
        root.present().map_err(|e| err(&svg, e.to_string()))?;
    }
    std::fs::rename(&tmp_png, &png).map_err(|e| err(&png, e.to_string()))?;
    std::fs::rename(&tmp_svg, &svg).map_err(|e| err(&svg, e.to_string()))?;
    Ok(vec![png, svg])
}

fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    panels: &[Panel],
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let root = root.titled(title, ("sans-serif", 22)).map_err(e)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    let (x0, x1) = range(panels.iter().flat_map(|p| p.series.iter().flat_map(|s| s.x.iter().copied())));
    for (k, (area, panel)) in areas.iter().zip(panels).enumerate() {
        let (y0, y1) = range(panel.series.iter().flat_map(|s| s.y.iter().copied()));
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(if k + 1 == panels.len() { 36 } else { 18 })
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 13))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick);
        if k + 1 == panels.len() {
            mesh.x_desc(x_label);
        }
        mesh.draw().map_err(e)?;
        for (i, s) in panel.series.iter().enumerate() {
            let c = color(i);
            chart
                // wide strokes have mitred joins that overshoot at sharp reversals: dense series get 1 px
                .draw_series(LineSeries::new(
                    decimate(&s.x, &s.y, 1000),
                    c.stroke_width(if s.x.len() > 400 { 1 } else { 2 }),
                ))
                .map_err(e)?
                .label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
        }
        if panel.series.len() > 1 || panel.series.first().is_some_and(|s| !s.name.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK.mix(0.3))
                .label_font(("sans-serif", 12))
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(e)?;
        }
    }
    Ok(())
}

/// Stacked line panels sharing the x axis; writes `stem.png` and `stem.svg`.
pub fn line_panels(stem: &Path, title: &str, x_label: &str, panels: &[Panel]) -> Result<Vec<PathBuf>, PlotError> {
    let h = 240 * panels.len().max(1) as u32 + 60;
    struct F<'a>(&'a str, &'a str, &'a [Panel]);
    impl Figure for F<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            draw_panels(root, self.0, self.1, self.2)
        }
    }
    both(stem, (1100, h), &F(title, x_label, panels))
}

/// A map z(x, y) to draw as a heat map.
pub struct HeatMap<'a> {
    /// title
    pub title: &'a str,
    /// x-axis label
    pub x_label: &'a str,
    /// y-axis label
    pub y_label: &'a str,
    /// colour-bar label
    pub z_label: &'a str,
    /// x range
    pub x: (f64, f64),
    /// y range
    pub y: (f64, f64),
    /// colour range (values outside are clamped)
    pub z: (f64, f64),
    /// cells per axis
    pub cells: (usize, usize),
    /// value at (x, y), `None` outside the domain (left blank)
    pub f: &'a dyn Fn(f64, f64) -> Option<f64>,
    /// lines to draw on top (envelope)
    pub overlay: Vec<Series>,
}

fn heat_color(u: f64) -> RGBColor {
    // perceptual-ish blue → green → yellow → red ramp
    let u = u.clamp(0.0, 1.0);
    let stops = [
        (0.0, (48, 18, 59)),
        (0.25, (40, 140, 230)),
        (0.5, (40, 200, 120)),
        (0.75, (240, 200, 40)),
        (1.0, (190, 30, 20)),
    ];
    for w in stops.windows(2) {
        let (a, ca) = w[0];
        let (b, cb) = w[1];
        if u <= b {
            let f = (u - a) / (b - a);
            let l = |x: u8, y: u8| (x as f64 + f * (y as f64 - x as f64)) as u8;
            return RGBColor(l(ca.0, cb.0), l(ca.1, cb.1), l(ca.2, cb.2));
        }
    }
    RGBColor(190, 30, 20)
}

fn draw_heat<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, m: &HeatMap) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let root = root.titled(m.title, ("sans-serif", 20)).map_err(e)?;
    let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 as i32 - 110);
    let mut chart = ChartBuilder::on(&main)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(m.x.0..m.x.1, m.y.0..m.y.1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(m.x_label)
        .y_desc(m.y_label)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let (nx, ny) = m.cells;
    let dx = (m.x.1 - m.x.0) / nx as f64;
    let dy = (m.y.1 - m.y.0) / ny as f64;
    let mut cells = Vec::with_capacity(nx * ny);
    for i in 0..nx {
        for j in 0..ny {
            let (xc, yc) = (m.x.0 + (i as f64 + 0.5) * dx, m.y.0 + (j as f64 + 0.5) * dy);
            if let Some(z) = (m.f)(xc, yc) {
                let u = (z - m.z.0) / (m.z.1 - m.z.0);
                let x0 = m.x.0 + i as f64 * dx;
                let y0 = m.y.0 + j as f64 * dy;
                cells.push(Rectangle::new([(x0, y0), (x0 + dx, y0 + dy)], heat_color(u).filled()));
            }
        }
    }
    chart.draw_series(cells).map_err(e)?;
    for s in &m.overlay {
        chart
            .draw_series(LineSeries::new(s.x.iter().copied().zip(s.y.iter().copied()), BLACK.stroke_width(2)))
            .map_err(e)?;
    }
    // colour bar
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(10)
        .margin_bottom(50)
        .margin_right(10)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..1.0, m.z.0..m.z.1)
        .map_err(e)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(m.z_label)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    let n = 100;
    cb.draw_series((0..n).map(|k| {
        let z0 = m.z.0 + (m.z.1 - m.z.0) * k as f64 / n as f64;
        let z1 = m.z.0 + (m.z.1 - m.z.0) * (k + 1) as f64 / n as f64;
        Rectangle::new([(0.0, z0), (1.0, z1)], heat_color((k as f64 + 0.5) / n as f64).filled())
    }))
    .map_err(e)?;
    Ok(())
}

/// A heat map with a colour bar; writes `stem.png` and `stem.svg`.
pub fn heat_map(stem: &Path, m: &HeatMap) -> Result<Vec<PathBuf>, PlotError> {
    struct F<'a, 'b>(&'a HeatMap<'b>);
    impl Figure for F<'_, '_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            draw_heat(root, self.0)
        }
    }
    both(stem, (900, 650), &F(m))
}

fn draw_bars<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    y_label: &str,
    groups: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let ymax =
        series.iter().flat_map(|(_, v)| v.iter().copied()).filter(|v| v.is_finite()).fold(0.0, f64::max) * 1.15 + 1e-9;
    let ng = groups.len().max(1);
    let ns = series.len().max(1);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..ng as f64, 0.0..ymax)
        .map_err(e)?;
    let labels = groups.to_vec();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(ng * 2 + 1)
        .x_label_formatter(&|x| {
            let k = x.floor() as usize;
            if (x - k as f64 - 0.5).abs() < 0.01 { labels.get(k).cloned().unwrap_or_default() } else { String::new() }
        })
        .y_desc(y_label)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let w = 0.8 / ns as f64;
    for (s, (name, vals)) in series.iter().enumerate() {
        let c = color(s);
        chart
            .draw_series(vals.iter().enumerate().filter(|(_, v)| v.is_finite()).map(|(g, &v)| {
                let x0 = g as f64 + 0.1 + s as f64 * w;
                Rectangle::new([(x0, 0.0), (x0 + w * 0.95, v)], c.filled())
            }))
            .map_err(e)?
            .label(name.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.3))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(e)?;
    Ok(())
}

/// Grouped bars (one group per category, one bar per series); writes `stem.png`, `stem.svg`.
pub fn bars(
    stem: &Path,
    title: &str,
    y_label: &str,
    groups: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<Vec<PathBuf>, PlotError> {
    struct F<'a>(&'a str, &'a str, &'a [String], &'a [(String, Vec<f64>)]);
    impl Figure for F<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            draw_bars(root, self.0, self.1, self.2, self.3)
        }
    }
    both(stem, (900, 520), &F(title, y_label, groups, series))
}

#[cfg(test)]
mod tests {
    #[test]
    fn decimation_keeps_the_extremes() {
        let x: Vec<f64> = (0..10_000).map(|i| i as f64).collect();
        let mut y = vec![0.0; 10_000];
        y[1234] = 5.0;
        y[7777] = -3.0;
        let d = super::decimate(&x, &y, 100);
        assert!(d.len() <= 200);
        assert!(d.contains(&(1234.0, 5.0)) && d.contains(&(7777.0, -3.0)));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
    }
}

/// A [`evtms_solve::Sink`] that keeps, for plots, the columns a filter selects, at most
/// `cap` rows of them: when full, every second kept row is dropped and only every second
/// further row is kept, so a series of any length ends with between `cap / 2` and `cap`
/// evenly spaced samples. Memory: `cap` × selected columns × 8 bytes.
pub struct PlotSink {
    keep: Box<dyn Fn(&str) -> bool>,
    cap: usize,
    idx: Vec<usize>,
    /// names of the kept columns
    pub columns: Vec<String>,
    /// kept rows (of the kept columns)
    pub rows: Vec<Vec<f64>>,
    stride: usize,
    seen: usize,
}

impl PlotSink {
    /// Keeps the columns for which `keep(name)` holds, at most `cap` rows (≥ 2).
    pub fn new(cap: usize, keep: impl Fn(&str) -> bool + 'static) -> Self {
        Self {
            keep: Box::new(keep),
            cap: cap.max(2),
            idx: Vec::new(),
            columns: Vec::new(),
            rows: Vec::new(),
            stride: 1,
            seen: 0,
        }
    }

    /// A kept column by name.
    pub fn series(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

impl evtms_solve::Sink for PlotSink {
    fn begin(&mut self, columns: &[String]) -> std::io::Result<()> {
        self.idx = columns.iter().enumerate().filter(|(_, c)| (self.keep)(c)).map(|(i, _)| i).collect();
        self.columns = self.idx.iter().map(|&i| columns[i].clone()).collect();
        self.rows.clear();
        (self.stride, self.seen) = (1, 0);
        Ok(())
    }
    fn record(&mut self, row: &[f64]) -> std::io::Result<()> {
        let take = self.seen.is_multiple_of(self.stride);
        self.seen += 1;
        if !take {
            return Ok(());
        }
        if self.rows.len() == self.cap {
            let mut k = 0;
            self.rows.retain(|_| {
                k += 1;
                k % 2 == 1
            });
            self.stride *= 2;
            if !(self.seen - 1).is_multiple_of(self.stride) {
                return Ok(());
            }
        }
        self.rows.push(self.idx.iter().map(|&i| row.get(i).copied().unwrap_or(f64::NAN)).collect());
        Ok(())
    }
}

#[cfg(test)]
mod plot_sink_tests {
    use super::PlotSink;
    use evtms_solve::Sink;

    #[test]
    fn a_long_series_keeps_at_most_cap_evenly_spaced_rows() {
        let mut s = PlotSink::new(100, |c| c != "skip");
        s.begin(&["time_s".into(), "skip".into(), "y".into()]).unwrap();
        for k in 0..1_000_003 {
            s.record(&[k as f64, -1.0, 2.0 * k as f64]).unwrap();
        }
        assert_eq!(s.columns, ["time_s", "y"]);
        assert!(s.rows.len() <= 100 && s.rows.len() >= 50, "{}", s.rows.len());
        let t = s.series("time_s").unwrap();
        let d = t[1] - t[0];
        assert!(t.windows(2).all(|w| w[1] - w[0] == d), "evenly spaced");
        assert_eq!(t[0], 0.0);
        assert!(t.last().unwrap() + d > 1_000_002.0 - d, "covers the whole run");
        assert!(s.rows.iter().all(|r| r[1] == 2.0 * r[0]));
    }

    #[test]
    fn a_short_series_is_kept_whole() {
        let mut s = PlotSink::new(100, |_| true);
        s.begin(&["t".into()]).unwrap();
        for k in 0..100 {
            s.record(&[k as f64]).unwrap();
        }
        assert_eq!(s.series("t").unwrap(), (0..100).map(|k| k as f64).collect::<Vec<_>>());
    }
}
