//! Learning curves as text: CSV tables and an SVG plot (mean line and shaded band per
//! curve, as in the paper's Figs. 7, 9 and 11), written to `String`s; the caller decides
//! where they go.
//!
//! The SVG uses only plain `<text>` with the generic `sans-serif` family, so any viewer's
//! default font renders it. Numbers are printed with fixed precision, so the same curve gives
//! the same bytes.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::curve::{Band, BandConfig, LearningCurve, Runs};
use super::env::CostKind;
use super::metrics::GreedyCurve;

/// A quantile as a percentile label: 0.15 → `p15`, 0.025 → `p2.5`.
fn percentile_name(q: f64) -> String {
    let s = format!("{:.6}", q * 100.0);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("p{s}")
}

/// The learning curve as CSV, one row per episode:
/// `episode, edges_mean, edges_p15, edges_p85, length_m_mean, …, robot_time_s_p85,
/// success_rate` (percentile names follow the curve's [`BandConfig`](super::BandConfig)).
pub fn curve_csv(curve: &LearningCurve) -> String {
    let lo = percentile_name(curve.band.lower);
    let hi = percentile_name(curve.band.upper);
    let mut out = String::from("episode");
    for kind in CostKind::ALL {
        let n = kind.name();
        let _ = write!(out, ",{n}_mean,{n}_{lo},{n}_{hi}");
    }
    out.push_str(",success_rate\n");
    for e in &curve.episodes {
        let _ = write!(out, "{}", e.episode);
        for kind in CostKind::ALL {
            let b = e.band(kind);
            let _ = write!(out, ",{},{},{}", b.mean, b.lower, b.upper);
        }
        let _ = writeln!(out, ",{}", e.success_rate);
    }
    out
}

/// [`curve_csv`] with the greedy walk's cost beside the executed one, per episode:
/// `…, success_rate, greedy_edges_mean, greedy_edges_p15, greedy_edges_p85,
/// greedy_success_rate` (empty where no oracle costed that episode's greedy policy).
pub fn curve_with_greedy_csv(curve: &LearningCurve, greedy: Option<&GreedyCurve>) -> String {
    let lo = percentile_name(curve.band.lower);
    let hi = percentile_name(curve.band.upper);
    let csv = curve_csv(curve);
    let mut lines = csv.lines();
    let mut out = String::new();
    if let Some(header) = lines.next() {
        let _ = writeln!(
            out,
            "{header},greedy_edges_mean,greedy_edges_{lo},greedy_edges_{hi},greedy_success_rate"
        );
    }
    // One line per entry of `curve.episodes`, in order.
    for (line, e) in lines.zip(&curve.episodes) {
        out.push_str(line);
        let g = greedy.and_then(|g| g.episodes.iter().find(|x| x.episode == e.episode));
        match g {
            Some(g) => {
                let _ = writeln!(
                    out,
                    ",{},{},{},{}",
                    g.cost.mean, g.cost.lower, g.cost.upper, g.success_rate
                );
            }
            None => out.push_str(",,,,\n"),
        }
    }
    out
}

/// Every episode of every run as CSV: `run, seed, episode, steps, edges, length_m,
/// robot_time_s, goal_reached, greedy_optimal, greedy_edges` — the episode as executed, and
/// the oracle's verdict on the greedy policy after it and that policy's cost in edges
/// ([`Verdict`](super::Verdict): `inf` if it may never complete the task; either is empty if
/// the oracle did not say). Enough to compute any measure of [`LearningMetrics`](super::LearningMetrics) anew.
pub fn runs_csv(runs: &Runs) -> String {
    let mut out = String::from(
        "run,seed,episode,steps,edges,length_m,robot_time_s,goal_reached,greedy_optimal,greedy_edges\n",
    );
    for r in &runs.runs {
        for (i, e) in r.episodes.iter().enumerate() {
            let verdict = match r.greedy_optimal.get(i).copied().flatten() {
                Some(v) => v.to_string(),
                None => String::new(),
            };
            let cost = match r.greedy_cost.get(i).copied().flatten() {
                Some(c) if c.is_finite() => c.to_string(),
                Some(_) => "inf".to_string(),
                None => String::new(),
            };
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{cost}",
                r.run.0,
                r.seed,
                i + 1,
                e.steps,
                e.cost.edges,
                e.cost.length_m,
                e.cost.robot_time_s,
                e.goal_reached(),
                verdict
            );
        }
    }
    out
}

/// Title, axes and size of an SVG plot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlotConfig {
    /// Title above the plot. Default `Learning curve`.
    pub title: String,
    /// The cost component on the y axis. Default [`CostKind::Edges`].
    pub cost: CostKind,
    /// x-axis label. Default `episode`.
    pub x_label: String,
    /// y-axis label; `None` uses the cost's [`CostKind::label`]. Default `None`.
    pub y_label: Option<String>,
    /// Width in px. Default 720.
    pub width_px: u32,
    /// Height in px. Default 450.
    pub height_px: u32,
}

impl Default for PlotConfig {
    fn default() -> Self {
        PlotConfig {
            title: "Learning curve".to_string(),
            cost: CostKind::Edges,
            x_label: "episode".to_string(),
            y_label: None,
            width_px: 720,
            height_px: 450,
        }
    }
}

/// One curve of a plot.
#[derive(Clone, Copy, Debug)]
pub struct PlotSeries<'a> {
    /// Legend entry.
    pub label: &'a str,
    /// The curve.
    pub curve: &'a LearningCurve,
}

/// A horizontal dashed line, e.g. the optimal cost or a baseline's cost.
#[derive(Clone, Copy, Debug)]
pub struct ReferenceLine<'a> {
    /// Legend entry.
    pub label: &'a str,
    /// Height, in the unit of the plotted cost.
    pub value: f64,
}

const PALETTE: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
];

fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            c => s.push(c),
        }
    }
    s
}

/// A "nice" number near `x` > 0: 1, 2, 5 or 10 times a power of ten (Heckbert 1990,
/// Graphics Gems, "Nice numbers for graph labels").
fn nice_number(x: f64, round: bool) -> f64 {
    let exp = x.log10().floor();
    let base = 10f64.powf(exp);
    let f = x / base;
    let nice = if round {
        if f < 1.5 {
            1.0
        } else if f < 3.0 {
            2.0
        } else if f < 7.0 {
            5.0
        } else {
            10.0
        }
    } else if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * base
}

/// Axis range widened to nice ticks: (lo, hi, step), about `n` ticks.
fn nice_axis(min: f64, max: f64, n: u32) -> (f64, f64, f64) {
    let (min, max) = if max > min {
        (min, max)
    } else {
        (min, min + 1.0)
    };
    let range = nice_number(max - min, false);
    let step = nice_number(range / f64::from(n.max(2) - 1), true);
    (
        (min / step).floor() * step,
        (max / step).ceil() * step,
        step,
    )
}

fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string() // no "-0"
    } else {
        s
    }
}

/// An SVG plot of `series` (mean line and shaded band each) and `references` (dashed lines)
/// against episode number, with axes, ticks, labels, title and legend.
pub fn plot_svg(
    series: &[PlotSeries<'_>],
    references: &[ReferenceLine<'_>],
    config: &PlotConfig,
) -> String {
    let points: Vec<Vec<(u32, Band)>> = series
        .iter()
        .map(|s| {
            s.curve
                .episodes
                .iter()
                .map(|e| (e.episode, *e.band(config.cost)))
                .collect()
        })
        .collect();
    let bands: Vec<BandSeries<'_>> = series
        .iter()
        .zip(&points)
        .map(|(s, p)| BandSeries {
            label: s.label,
            band: s.curve.band,
            points: p,
        })
        .collect();
    plot_bands_svg(&bands, references, config)
}

/// One curve of a plot as (episode, band) points: a cost that is not an
/// [`EpisodeStats`](super::EpisodeStats) component, such as the greedy walk's
/// ([`GreedyCurve`](super::GreedyCurve)).
#[derive(Clone, Copy, Debug)]
pub struct BandSeries<'a> {
    /// Legend entry.
    pub label: &'a str,
    /// The percentiles of the band, for the legend.
    pub band: BandConfig,
    /// (episode from 1, mean and band) in episode order.
    pub points: &'a [(u32, Band)],
}

/// [`plot_svg`] of (episode, band) series; [`PlotConfig::cost`] serves only as the default
/// y-axis label.
pub fn plot_bands_svg(
    series: &[BandSeries<'_>],
    references: &[ReferenceLine<'_>],
    config: &PlotConfig,
) -> String {
    let kind = config.cost;
    let w = f64::from(config.width_px.max(200));
    let h = f64::from(config.height_px.max(150));
    let (left, right, top, bottom) = (72.0, 24.0, 44.0, 56.0);
    let (pw, ph) = (w - left - right, h - top - bottom);

    let finite = |v: f64| v.is_finite().then_some(v);
    let ys = series
        .iter()
        .flat_map(|s| s.points.iter())
        .flat_map(|(_, b)| [b.lower, b.upper, b.mean])
        .chain(references.iter().map(|r| r.value))
        .filter_map(finite);
    let (y_min, y_max) = ys.fold((0.0f64, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let y_max = if y_max.is_finite() { y_max } else { 1.0 };
    // Head room for the legend in the top right corner, so it never hides data.
    let entries = series.len() + references.len();
    let legend_h = if entries > 0 {
        8.0 + 18.0 * entries as f64
    } else {
        0.0
    };
    let free = ((ph - legend_h - 16.0) / ph).clamp(0.3, 1.0);
    let y_max = y_min + (y_max - y_min) / free;
    let (y0, y1, y_step) = nice_axis(y_min, y_max, 6);
    let n_ep = series
        .iter()
        .filter_map(|s| s.points.last().map(|p| p.0))
        .max()
        .unwrap_or(1);
    let (x0, x1, x_step) = nice_axis(0.0, f64::from(n_ep.max(2)), 8);
    let x_step = x_step.max(1.0);
    let px = |x: f64| left + (x - x0) / (x1 - x0) * pw;
    let py = |y: f64| top + ph - (y - y0) / (y1 - y0) * ph;

    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.2}" y="26" text-anchor="middle" font-size="16">{}</text>"#,
        left + pw / 2.0,
        escape(&config.title)
    );

    // Grid and y ticks.
    let y_ticks = ((y1 - y0) / y_step).round() as u32;
    for i in 0..=y_ticks {
        let y = y0 + f64::from(i) * y_step;
        let yy = py(y);
        let _ = writeln!(
            s,
            r##"<line x1="{left:.2}" y1="{yy:.2}" x2="{:.2}" y2="{yy:.2}" stroke="#e0e0e0"/>"##,
            left + pw
        );
        let _ = writeln!(
            s,
            r##"<line x1="{:.2}" y1="{yy:.2}" x2="{left:.2}" y2="{yy:.2}" stroke="black"/>"##,
            left - 5.0
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.2}" y="{:.2}" text-anchor="end">{}</text>"#,
            left - 8.0,
            yy + 4.0,
            tick_label(y, y_step)
        );
    }
    // x ticks.
    let x_ticks = ((x1 - x0) / x_step).round() as u32;
    for i in 0..=x_ticks {
        let x = x0 + f64::from(i) * x_step;
        let xx = px(x);
        let _ = writeln!(
            s,
            r##"<line x1="{xx:.2}" y1="{:.2}" x2="{xx:.2}" y2="{:.2}" stroke="black"/>"##,
            top + ph,
            top + ph + 5.0
        );
        let _ = writeln!(
            s,
            r#"<text x="{xx:.2}" y="{:.2}" text-anchor="middle">{}</text>"#,
            top + ph + 19.0,
            tick_label(x, x_step)
        );
    }
    // Axes.
    let _ = writeln!(
        s,
        r#"<rect x="{left:.2}" y="{top:.2}" width="{pw:.2}" height="{ph:.2}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.2}" y="{:.2}" text-anchor="middle">{}</text>"#,
        left + pw / 2.0,
        h - 14.0,
        escape(&config.x_label)
    );
    let y_label = config.y_label.as_deref().unwrap_or(kind.label());
    let (lx, ly) = (18.0, top + ph / 2.0);
    let _ = writeln!(
        s,
        r#"<text x="{lx:.2}" y="{ly:.2}" text-anchor="middle" transform="rotate(-90 {lx:.2} {ly:.2})">{}</text>"#,
        escape(y_label)
    );

    // Curves: bands first, so every mean line lies on top of every band.
    let clip = |v: f64| v.clamp(y0, y1);
    for (i, ser) in series.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let eps = ser.points;
        if eps.is_empty() {
            continue;
        }
        let mut pts = String::new();
        for (episode, b) in eps {
            let _ = write!(
                pts,
                "{:.2},{:.2} ",
                px(f64::from(*episode)),
                py(clip(b.upper))
            );
        }
        for (episode, b) in eps.iter().rev() {
            let _ = write!(
                pts,
                "{:.2},{:.2} ",
                px(f64::from(*episode)),
                py(clip(b.lower))
            );
        }
        let _ = writeln!(
            s,
            r#"<polygon points="{}" fill="{colour}" fill-opacity="0.2" stroke="none"/>"#,
            pts.trim_end()
        );
    }
    for (i, r) in references.iter().enumerate() {
        if !r.value.is_finite() {
            continue;
        }
        let yy = py(clip(r.value));
        let _ = writeln!(
            s,
            r##"<line x1="{left:.2}" y1="{yy:.2}" x2="{:.2}" y2="{yy:.2}" stroke="{}" stroke-width="1.5" stroke-dasharray="6 4"/>"##,
            left + pw,
            reference_colour(i)
        );
    }
    for (i, ser) in series.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let eps = ser.points;
        let mut pts = String::new();
        for (episode, b) in eps {
            let _ = write!(
                pts,
                "{:.2},{:.2} ",
                px(f64::from(*episode)),
                py(clip(b.mean))
            );
        }
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"/>"#,
            pts.trim_end()
        );
        if eps.len() <= 60 {
            for (episode, b) in eps {
                let _ = writeln!(
                    s,
                    r#"<circle cx="{:.2}" cy="{:.2}" r="2.5" fill="{colour}"/>"#,
                    px(f64::from(*episode)),
                    py(clip(b.mean))
                );
            }
        }
    }

    // Legend, top right inside the plot area.
    if entries > 0 {
        let pct = |q: f64| percentile_name(q)[1..].to_string();
        let band_note = series
            .first()
            .map(|s| format!(" (mean, {}–{} %)", pct(s.band.lower), pct(s.band.upper)));
        let longest = series
            .iter()
            .map(|s| s.label.chars().count() + band_note.as_ref().map_or(0, |n| n.chars().count()))
            .chain(references.iter().map(|r| r.label.chars().count()))
            .max()
            .unwrap_or(0);
        let lw = 44.0 + 6.8 * longest as f64;
        let lh = legend_h;
        let lx = left + pw - lw - 8.0;
        let ly = top + 8.0;
        let _ = writeln!(
            s,
            r##"<rect x="{lx:.2}" y="{ly:.2}" width="{lw:.2}" height="{lh:.2}" fill="white" fill-opacity="0.85" stroke="#999999"/>"##
        );
        let mut row = ly + 4.0;
        for (i, ser) in series.iter().enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            let cy = row + 9.0;
            let _ = writeln!(
                s,
                r#"<rect x="{:.2}" y="{:.2}" width="24" height="10" fill="{colour}" fill-opacity="0.2"/>"#,
                lx + 8.0,
                cy - 5.0
            );
            let _ = writeln!(
                s,
                r#"<line x1="{:.2}" y1="{cy:.2}" x2="{:.2}" y2="{cy:.2}" stroke="{colour}" stroke-width="2"/>"#,
                lx + 8.0,
                lx + 32.0
            );
            let _ = writeln!(
                s,
                r#"<text x="{:.2}" y="{:.2}">{}{}</text>"#,
                lx + 38.0,
                cy + 4.0,
                escape(ser.label),
                escape(band_note.as_deref().unwrap_or(""))
            );
            row += 18.0;
        }
        for (i, r) in references.iter().enumerate() {
            let cy = row + 9.0;
            let _ = writeln!(
                s,
                r##"<line x1="{:.2}" y1="{cy:.2}" x2="{:.2}" y2="{cy:.2}" stroke="{}" stroke-width="1.5" stroke-dasharray="6 4"/>"##,
                lx + 8.0,
                lx + 32.0,
                reference_colour(i)
            );
            let _ = writeln!(
                s,
                r#"<text x="{:.2}" y="{:.2}">{}</text>"#,
                lx + 38.0,
                cy + 4.0,
                escape(r.label)
            );
            row += 18.0;
        }
    }
    s.push_str("</svg>\n");
    s
}

fn reference_colour(i: usize) -> &'static str {
    ["#444444", "#888888", "#000000"][i % 3]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_axis_rounds_outwards_to_nice_steps() {
        assert_eq!(nice_axis(0.0, 37.0, 6), (0.0, 40.0, 10.0));
        assert_eq!(nice_axis(0.0, 1.0, 6), (0.0, 1.0, 0.2));
        assert_eq!(nice_axis(0.0, 0.0, 6), (0.0, 1.0, 0.2));
    }

    #[test]
    fn percentile_names_and_tick_labels() {
        assert_eq!(percentile_name(0.15), "p15");
        assert_eq!(percentile_name(0.85), "p85");
        assert_eq!(percentile_name(0.025), "p2.5");
        assert_eq!(tick_label(0.4, 0.2), "0.4");
        assert_eq!(tick_label(30.0, 10.0), "30");
        assert_eq!(tick_label(-0.0, 0.5), "0.0");
    }

    #[test]
    fn escape_covers_markup() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
