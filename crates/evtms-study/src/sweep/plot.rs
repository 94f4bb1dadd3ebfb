//! Sweep figures (PNG + SVG): the scatter of two outputs with feasible and infeasible runs
//! marked and the Pareto front of the feasible ones (both minimised), and one response curve
//! per numeric varied key (the mean of each output at each value of the key).

use evtms_io::plot::{Panel, Series, line_panels};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Default x output of the scatter: mean pump power \[W\].
pub const DEFAULT_X: &str = "pump_power_mean_w";
/// Default y output of the scatter: warmest motor \[°C\].
pub const DEFAULT_Y: &str = "motor_temp_max_c";
/// Most points drawn (a larger table is thinned evenly).
pub const MAX_POINTS: usize = 200_000;

static FONT: &[u8] = include_bytes!("../../../../resources/fonts/DejaVuSans.ttf");

/// A whole drawing area of a backend.
pub(super) type Area<DB> = DrawingArea<DB, plotters::coord::Shift>;

/// Registers the embedded font as `sans-serif` (plots need no system fonts).
pub(super) fn register_font() {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
}

/// Draws `fig` on a PNG and an SVG of `size` (`stem.png`, `stem.svg`, each under a temporary
/// name first); returns the two paths.
pub(super) fn png_and_svg(
    stem: &Path,
    size: (u32, u32),
    fig: &dyn Fn(&Area<BitMapBackend>) -> Result<(), String>,
    fig_svg: &dyn Fn(&Area<SVGBackend>) -> Result<(), String>,
) -> Result<Vec<PathBuf>, String> {
    register_font();
    let name = stem.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let dir = stem.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for ext in ["png", "svg"] {
        let fin = dir.join(format!("{name}.{ext}"));
        let tmp = dir.join(format!("{name}.partial.{ext}"));
        if ext == "png" {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            fig(&root)?;
            root.present().map_err(|e| e.to_string())?;
        } else {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            fig_svg(&root)?;
            root.present().map_err(|e| e.to_string())?;
        }
        std::fs::rename(&tmp, &fin).map_err(|e| format!("{}: {e}", fin.display()))?;
        out.push(fin);
    }
    Ok(out)
}

/// The columns a plot reads of a results table.
struct Table {
    x: Vec<f64>,
    y: Vec<f64>,
    feasible: Vec<bool>,
    varied: Vec<(String, Vec<f64>)>,
}

fn read(path: &Path, x: &str, y: &str, varied: &[String]) -> Result<Table, String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let h: Vec<String> = r.headers().map_err(|e| e.to_string())?.iter().map(str::to_string).collect();
    let col = |n: &str| {
        h.iter()
            .position(|c| c == n)
            .ok_or_else(|| format!("{}: no column `{n}` (columns: {})", path.display(), h[1..].join(", ")))
    };
    let (ix, iy, ifz, ist) = (col(x)?, col(y)?, col("feasible")?, col("status")?);
    let iv = varied.iter().map(|k| col(&super::runner::vary_column(k))).collect::<Result<Vec<_>, _>>()?;
    let mut t = Table { x: vec![], y: vec![], feasible: vec![], varied: vec![] };
    t.varied = varied.iter().map(|k| (k.clone(), vec![])).collect();
    let mut numeric = vec![true; t.varied.len()];
    let n_rows = r.records().count();
    let mut r = csv::Reader::from_path(path).map_err(|e| e.to_string())?;
    let every = n_rows.div_ceil(MAX_POINTS).max(1);
    for (k, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| e.to_string())?;
        if k % every != 0 || rec.get(ist) != Some("ok") {
            continue;
        }
        let num = |i: usize| rec.get(i).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN);
        t.x.push(num(ix));
        t.y.push(num(iy));
        t.feasible.push(rec.get(ifz) == Some("true"));
        for (j, (_, v)) in t.varied.iter_mut().enumerate() {
            let x = num(iv[j]);
            numeric[j] &= !x.is_nan();
            v.push(x);
        }
    }
    let mut j = 0;
    t.varied.retain(|_| {
        j += 1;
        numeric[j - 1]
    });
    Ok(t)
}

/// The Pareto front of points (both coordinates minimised), sorted by x.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for q in p {
        if front.last().is_none_or(|l| q.1 < l.1) {
            front.push(q);
        }
    }
    front
}

fn span(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        v.filter(|x| x.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi - lo < 1e-9 { 1.0 } else { 0.05 * (hi - lo) };
    (lo - pad, hi + pad)
}

fn scatter<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    t: &Table,
    xl: &str,
    yl: &str,
    title: &str,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1) = span(t.x.iter().copied());
    let (y0, y1) = span(t.y.iter().copied());
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart.configure_mesh().x_desc(xl).y_desc(yl).label_style(("sans-serif", 13)).draw().map_err(e)?;
    let pts =
        |f: bool| t.x.iter().zip(&t.y).zip(&t.feasible).filter(move |(_, ok)| **ok == f).map(|((x, y), _)| (*x, *y));
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    chart
        .draw_series(pts(true).map(|p| Circle::new(p, 3, blue.filled())))
        .map_err(e)?
        .label("feasible")
        .legend(move |(x, y)| Circle::new((x + 6, y), 3, blue.filled()));
    chart
        .draw_series(pts(false).map(|p| Cross::new(p, 4, red.stroke_width(2))))
        .map_err(e)?
        .label("infeasible (minimum flow not kept)")
        .legend(move |(x, y)| Cross::new((x + 6, y), 4, red.stroke_width(2)));
    let front = pareto_front(&pts(true).collect::<Vec<_>>());
    chart
        .draw_series(LineSeries::new(front, BLACK.stroke_width(2)))
        .map_err(e)?
        .label("Pareto front (feasible)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.3))
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    Ok(())
}

/// Most points of a response curve: a key with more distinct values (a sampled one) is
/// shown as the means over this many equally wide bins of its range.
pub const RESPONSE_BINS: usize = 16;

/// The response of outputs `a` and `b` to key values `k`: at each distinct value (or bin of
/// values), the mean key value and the mean of each output.
pub fn response(k: &[f64], a: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut distinct: Vec<f64> = k.iter().copied().filter(|x| x.is_finite()).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    let (lo, hi) = (distinct.first().copied().unwrap_or(0.0), distinct.last().copied().unwrap_or(0.0));
    let binned = distinct.len() > RESPONSE_BINS;
    let slot = |x: f64| {
        if binned {
            (((x - lo) / (hi - lo) * RESPONSE_BINS as f64) as usize).min(RESPONSE_BINS - 1)
        } else {
            distinct.partition_point(|d| *d < x)
        }
    };
    let n = if binned { RESPONSE_BINS } else { distinct.len() };
    let mut sums = vec![(0.0, 0.0, 0.0, 0usize); n];
    for ((x, p), q) in k.iter().zip(a).zip(b) {
        if x.is_finite() {
            let s = &mut sums[slot(*x)];
            s.0 += x;
            s.1 += p;
            s.2 += q;
            s.3 += 1;
        }
    }
    let kept = sums.iter().filter(|s| s.3 > 0);
    let m = |f: fn(&(f64, f64, f64, usize)) -> f64| kept.clone().map(|s| f(s) / s.3 as f64).collect();
    (m(|s| s.0), m(|s| s.1), m(|s| s.2))
}

/// Writes the figures of the sweep in `dir` (from `dir/results.csv`): `pareto.{png,svg}` of
/// outputs `x` and `y`, and `response_KEY.{png,svg}` per numeric varied key. Returns the
/// files written.
pub fn plot_sweep(dir: &Path, x: &str, y: &str) -> Result<Vec<PathBuf>, String> {
    // the varied keys: the plan's, as the sweep stored it
    let plan_path = dir.join("plan.toml");
    let text = std::fs::read_to_string(&plan_path)
        .map_err(|e| format!("{}: {e} (not a sweep folder)", plan_path.display()))?;
    let plan = super::Plan::parse(&plan_path.display().to_string(), &text, dir).map_err(|e| e.to_string())?;
    let varied: Vec<String> = plan.vary.iter().map(|v| v.key.clone()).collect();
    let t = read(&dir.join("results.csv"), x, y, &varied)?;
    register_font();
    let title = format!("evtms sweep: {} runs", t.x.len());
    let mut out = png_and_svg(&dir.join("pareto"), (900, 640), &|root| scatter(root, &t, x, y, &title), &|root| {
        scatter(root, &t, x, y, &title)
    })?;
    for (key, values) in &t.varied {
        let (xs, mx, my) = response(values, &t.x, &t.y);
        let panels = [
            Panel { y_label: x.to_string(), series: vec![Series { name: String::new(), x: xs.clone(), y: mx }] },
            Panel { y_label: y.to_string(), series: vec![Series { name: String::new(), x: xs, y: my }] },
        ];
        let stem = dir.join(format!("response_{}", key.replace(['.', '/', ' '], "_")));
        let files = line_panels(&stem, &format!("response to {key} (means over the other keys)"), key, &panels)
            .map_err(|e| e.to_string())?;
        out.extend(files);
    }
    Ok(out)
}
