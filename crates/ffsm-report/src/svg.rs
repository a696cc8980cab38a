//! The project's one SVG line-plot writer (no plotting dependency): linear axes with 1-2-5 ticks or log10 axes with ticks at decades, per axis; labels, title, legend, solid or dashed series, optional point markers; with a [`Decor`], dashed labelled limit lines, per-series colours, dotted or marker-only series, hollow markers, point labels and extra legend rows. Used by the report figures, `ffsm capacity` and `cargo xtask bench`.

use std::fmt::Write as _;

/// One series of a line plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values (same length as x).
    pub y: Vec<f64>,
    /// Dashed line (e.g. the desired path next to the actual one).
    pub dashed: bool,
}

/// A line plot.
#[derive(Debug, Clone)]
pub struct LinePlot {
    /// Title.
    pub title: String,
    /// x-axis label (with unit).
    pub x_label: String,
    /// y-axis label (with unit).
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
}

/// The scale of one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear, ticks at 1-2-5 steps ([`ticks`]); the y range padded by 5 %.
    #[default]
    Linear,
    /// Base-10 logarithmic, ticks from [`log_ticks`], the range from [`log_range`]; points
    /// with a non-positive coordinate on this axis are skipped.
    Log10,
}

/// How a plot is drawn beyond its data: the scale of each axis and whether every point gets a
/// marker. The default (linear axes, no markers) is what [`LinePlot::to_svg`] draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Style {
    /// Scale of the x axis.
    pub x: Scale,
    /// Scale of the y axis.
    pub y: Scale,
    /// A dot at every drawn point (for sparse measured series, e.g. benchmark sizes).
    pub markers: bool,
}

impl Style {
    /// Log10 on both axes with point markers (the benchmark scaling plots).
    pub fn log_log() -> Style {
        Style {
            x: Scale::Log10,
            y: Scale::Log10,
            markers: true,
        }
    }
}

/// How a series' line is drawn ([`SeriesLook::stroke`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stroke {
    /// A solid line.
    #[default]
    Solid,
    /// Dashes (`stroke-dasharray="6,4"`, what [`Series::dashed`] draws).
    Dashed,
    /// Dots (`stroke-dasharray="1.5,3"`), drawn wider (2.5 px) to show over a solid line.
    Dotted,
    /// No line: the points' markers only.
    None,
}

/// A point marker ([`SeriesLook::marker`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Marker {
    /// No marker.
    #[default]
    None,
    /// A filled dot (what [`Style::markers`] draws).
    Dot,
    /// A hollow ring (`<circle class="ring" …>`), e.g. for the infeasible points of a search.
    Ring,
}

/// How one series is drawn, overriding the plot's defaults ([`Decor::looks`]); the default
/// changes nothing.
#[derive(Debug, Clone, Default)]
pub struct SeriesLook {
    /// Colour (CSS), instead of the palette's colour for the series' index.
    pub color: Option<&'static str>,
    /// Line, instead of solid or [`Series::dashed`].
    pub stroke: Option<Stroke>,
    /// Marker, instead of [`Style::markers`]' dot or none.
    pub marker: Option<Marker>,
    /// Leave the series out of the legend (e.g. when [`Decor::legend`] explains the styles).
    pub hide_in_legend: bool,
    /// A text beside each point (by index into x and y; an empty string or a missing entry: no
    /// label), drawn as `<text class="point-label">`.
    pub point_labels: Vec<String>,
    /// Point labels below their points instead of above (e.g. for the lower of two series).
    pub labels_below: bool,
}

/// A horizontal reference line, a limit or a tolerance: dashed, grey, labelled at its right end
/// (`<line class="limit">` and `<text class="limit-label">`).
#[derive(Debug, Clone)]
pub struct RefLine {
    /// The y value (plot units).
    pub y: f64,
    /// The label, e.g. "tolerance 0.01 m".
    pub label: String,
}

/// A legend row that is not a series, e.g. what a line style means.
#[derive(Debug, Clone)]
pub struct LegendEntry {
    /// The text.
    pub name: String,
    /// Colour (CSS).
    pub color: &'static str,
    /// Line sample.
    pub stroke: Stroke,
    /// Marker sample.
    pub marker: Marker,
}

/// What is drawn beside the series ([`LinePlot::to_svg_decorated`]); the default adds nothing.
///
/// The linear y range is widened to show every reference line unless that would make it more
/// than [`REF_SPAN_MAX`] times the data's span (a limit far above the data would flatten it); a
/// line left out is named at the plot's top or bottom edge, "… (above the plot)" or "… (below
/// the plot)". On a log y axis a line outside the data's range is named the same way.
#[derive(Debug, Clone, Default)]
pub struct Decor {
    /// Limit and tolerance lines.
    pub ref_lines: Vec<RefLine>,
    /// Per series, by index (missing: the default look).
    pub looks: Vec<SeriesLook>,
    /// Rows added to the legend after the series'.
    pub legend: Vec<LegendEntry>,
}

/// The largest factor by which reference lines may widen a linear y range ([`Decor`]).
pub const REF_SPAN_MAX: f64 = 4.0;

/// The palette, by series index.
pub const COLORS: [&str; 10] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// The colour of reference lines and of style-only legend rows.
const GREY: &str = "#444444";

/// The `stroke-dasharray` attribute of a stroke (empty for a solid line).
fn dash_attr(stroke: Stroke) -> &'static str {
    match stroke {
        Stroke::Dashed => r#" stroke-dasharray="6,4""#,
        Stroke::Dotted => r#" stroke-dasharray="1.5,3""#,
        Stroke::Solid | Stroke::None => "",
    }
}

/// A marker at (px, py), or nothing.
fn marker_svg(marker: Marker, px: f64, py: f64, color: &str) -> String {
    match marker {
        Marker::None => String::new(),
        Marker::Dot => {
            format!(r#"<circle cx="{px:.2}" cy="{py:.2}" r="2.5" fill="{color}"/>"#) + "\n"
        }
        Marker::Ring => {
            format!(
                r#"<circle class="ring" cx="{px:.2}" cy="{py:.2}" r="3.5" fill="white" stroke="{color}" stroke-width="1.5"/>"#
            ) + "\n"
        }
    }
}

const W: f64 = 760.0;
const H: f64 = 440.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 180.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;
/// A log axis spanning more than this many decades is labelled at decades only (and its range
/// widened to whole decades); a narrower one also at 2 and 5 × 10ᵏ.
const LOG_LABEL_125_MAX_DECADES: f64 = 3.0;

/// Tick positions covering [lo, hi] with a 1-2-5 step giving about `target` ticks.
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    (start..=end).map(|i| i as f64 * step).collect()
}

/// `⌊log10 x⌋` for `x > 0`, exact at powers of ten.
fn decade(x: f64) -> i32 {
    // `log10` rounds; nudge by comparing against the powers themselves.
    let mut e = x.log10().floor() as i32;
    if 10f64.powi(e) > x {
        e -= 1;
    } else if 10f64.powi(e + 1) <= x {
        e += 1;
    }
    e
}

/// `m × 10ᵉ` computed from an exact decimal literal, so that e.g. `2 × 10⁻²` is the `f64`
/// nearest 0.02.
fn mantissa_times_decade(m: u8, e: i32) -> f64 {
    format!("{m}e{e}").parse().unwrap_or(f64::NAN)
}

/// The 1-2-5 values `m × 10ᵉ` (`m` ∈ {1, 2, 5}) in ascending order, from the decade of `lo`
/// through that of `hi`.
fn one_two_five(lo: f64, hi: f64) -> impl Iterator<Item = f64> {
    (decade(lo)..=decade(hi)).flat_map(|e| [1, 2, 5].map(|m| mantissa_times_decade(m, e)))
}

/// The plotted range of a log10 axis whose positive data span `[min, max]`: widened to whole
/// decades when the data span more than three decades, else to the enclosing 1-2-5 values
/// (`m × 10ᵏ`, `m` ∈ {1, 2, 5}), so both ends carry a tick; a single value gets the decade
/// above it. Non-positive or non-finite input gives `[1, 10]`.
pub fn log_range(min: f64, max: f64) -> (f64, f64) {
    if !(min.is_finite() && max.is_finite() && min > 0.0 && max >= min) {
        return (1.0, 10.0);
    }
    let (lo, hi) = if (max / min).log10() > LOG_LABEL_125_MAX_DECADES {
        let hi_e = decade(max);
        let hi_e = if 10f64.powi(hi_e) < max {
            hi_e + 1
        } else {
            hi_e
        };
        (
            mantissa_times_decade(1, decade(min)),
            mantissa_times_decade(1, hi_e),
        )
    } else {
        let lo = one_two_five(min, min)
            .filter(|t| *t <= min)
            .last()
            .unwrap_or(min);
        let hi = one_two_five(max, max * 10.0)
            .find(|t| *t >= max)
            .unwrap_or(max);
        (lo, hi)
    };
    if hi > lo { (lo, hi) } else { (lo, lo * 10.0) }
}

/// The ticks of a log10 axis over `[lo, hi]` (`0 < lo < hi`) as (value, labelled): every
/// decade `10ᵏ` inside, labelled; `2` and `5 × 10ᵏ` inside too, labelled when the axis spans at
/// most three decades and drawn as unlabelled minor grid lines otherwise.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<(f64, bool)> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Vec::new();
    }
    let label_minor = (hi / lo).log10() <= LOG_LABEL_125_MAX_DECADES;
    // Relative slack so a range end computed in floating point still counts as inside.
    let (a, b) = (lo * (1.0 - 1e-9), hi * (1.0 + 1e-9));
    (decade(lo)..=decade(hi))
        .flat_map(|e| [1, 2, 5].map(|m| (m, mantissa_times_decade(m, e))))
        .filter(|(_, t)| *t >= a && *t <= b)
        .map(|(m, t)| (t, m == 1 || label_minor))
        .collect()
}

/// The label of a log-axis tick: plain decimal in [0.01, 1e5), else `2e5` form.
fn log_label(v: f64) -> String {
    if (1e-2..1e5).contains(&v) {
        let decimals = (-decade(v)).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.0e}")
    }
}

fn fmt_tick(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// One axis: its scale and plotted range.
#[derive(Debug, Clone, Copy)]
struct Axis {
    scale: Scale,
    lo: f64,
    hi: f64,
}

impl Axis {
    /// Whether `v` can be drawn on this axis.
    fn accepts(&self, v: f64) -> bool {
        v.is_finite() && (self.scale == Scale::Linear || v > 0.0)
    }

    /// The fraction of the axis length from `lo` to `v`.
    fn frac_above_lo(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => (v - self.lo) / (self.hi - self.lo),
            Scale::Log10 => (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10()),
        }
    }

    /// The fraction of the axis length from `v` to `hi` (the y axis is drawn downwards).
    fn frac_below_hi(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => (self.hi - v) / (self.hi - self.lo),
            Scale::Log10 => (self.hi.log10() - v.log10()) / (self.hi.log10() - self.lo.log10()),
        }
    }

    /// The ticks as (value, label or `None` for an unlabelled minor line), about `target` of
    /// them on a linear axis.
    fn ticks(&self, target: usize) -> Vec<(f64, Option<String>)> {
        match self.scale {
            Scale::Linear => {
                let t = ticks(self.lo, self.hi, target);
                let step = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
                t.into_iter()
                    .map(|v| (v, Some(fmt_tick(v, step))))
                    .collect()
            }
            Scale::Log10 => log_ticks(self.lo, self.hi)
                .into_iter()
                .map(|(v, labelled)| (v, labelled.then(|| log_label(v))))
                .collect(),
        }
    }
}

impl LinePlot {
    /// The plot as an SVG document with linear axes and no markers ([`Style::default`]).
    /// Non-finite points are skipped; long series are decimated to at most 1500 points by
    /// keeping every k-th (plus the last).
    pub fn to_svg(&self) -> String {
        self.to_svg_styled(&Style::default())
    }

    /// The plot as an SVG document drawn in `style`: points that cannot be drawn on an axis
    /// (non-finite, or non-positive on a log axis) are skipped; long series are decimated to
    /// at most 1500 points by keeping every k-th (plus the last).
    pub fn to_svg_styled(&self, style: &Style) -> String {
        self.to_svg_decorated(style, &Decor::default())
    }

    /// The plot drawn in `style` with `decor`'s limit lines, series looks and legend rows
    /// ([`Decor`]); with the default decor, the document of [`LinePlot::to_svg_styled`].
    pub fn to_svg_decorated(&self, style: &Style, decor: &Decor) -> String {
        let probe = |scale| Axis {
            scale,
            lo: 0.0,
            hi: 1.0,
        };
        let (ax, ay) = (probe(style.x), probe(style.y));
        let drawable = |x: f64, y: f64| ax.accepts(x) && ay.accepts(y);
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for s in &self.series {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if drawable(x, y) {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        let empty = !x0.is_finite();
        let (x0, x1) = match style.x {
            Scale::Log10 if empty => (1.0, 10.0),
            Scale::Log10 => log_range(x0, x1),
            Scale::Linear if empty => (0.0, 1.0),
            Scale::Linear => (x0, if x1 <= x0 { x0 + 1.0 } else { x1 }),
        };
        let (y0, y1) = match style.y {
            Scale::Log10 if empty => (1.0, 10.0),
            Scale::Log10 => log_range(y0, y1),
            Scale::Linear => {
                let (mut y0, mut y1) = if empty { (0.0, 1.0) } else { (y0, y1) };
                // widen to the reference lines nearest the data first, up to REF_SPAN_MAX × the
                // data's span (any span when the data are flat or absent)
                let span = if y1 > y0 && !empty {
                    y1 - y0
                } else {
                    f64::INFINITY
                };
                let mut refs: Vec<f64> = decor
                    .ref_lines
                    .iter()
                    .map(|r| r.y)
                    .filter(|y| y.is_finite())
                    .collect();
                let dist = |y: f64| (y0 - y).max(y - y1).max(0.0);
                refs.sort_by(|a, b| dist(*a).total_cmp(&dist(*b)));
                for r in refs {
                    let (lo, hi) = (y0.min(r), y1.max(r));
                    if hi - lo <= REF_SPAN_MAX * span {
                        (y0, y1) = (lo, hi);
                    }
                }
                if y1 <= y0 {
                    let d = if y0 == 0.0 { 1.0 } else { y0.abs() * 0.1 };
                    y0 -= d;
                    y1 += d;
                }
                let pad = 0.05 * (y1 - y0);
                (y0 - pad, y1 + pad)
            }
        };
        let xa = Axis {
            scale: style.x,
            lo: x0,
            hi: x1,
        };
        let ya = Axis {
            scale: style.y,
            lo: y0,
            hi: y1,
        };
        let pw = W - LEFT - RIGHT;
        let ph = H - TOP - BOTTOM;
        let sx = |x: f64| LEFT + xa.frac_above_lo(x) * pw;
        let sy = |y: f64| TOP + ya.frac_below_hi(y) * ph;
        let mut o = String::new();
        let _ = writeln!(
            o,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(o, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
        let _ = writeln!(
            o,
            r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
            LEFT + pw / 2.0,
            esc(&self.title)
        );
        // grid and ticks
        for (t, label) in xa.ticks(8) {
            let px = sx(t);
            match label {
                Some(l) => {
                    let _ = writeln!(
                        o,
                        r##"<line x1="{px:.2}" y1="{TOP}" x2="{px:.2}" y2="{:.2}" stroke="#e0e0e0"/><text x="{px:.2}" y="{:.2}" text-anchor="middle">{l}</text>"##,
                        TOP + ph,
                        TOP + ph + 16.0,
                    );
                }
                None => {
                    let _ = writeln!(
                        o,
                        r##"<line x1="{px:.2}" y1="{TOP}" x2="{px:.2}" y2="{:.2}" stroke="#f2f2f2"/>"##,
                        TOP + ph,
                    );
                }
            }
        }
        for (t, label) in ya.ticks(6) {
            let py = sy(t);
            match label {
                Some(l) => {
                    let _ = writeln!(
                        o,
                        r##"<line x1="{LEFT}" y1="{py:.2}" x2="{:.2}" y2="{py:.2}" stroke="#e0e0e0"/><text x="{:.2}" y="{:.2}" text-anchor="end">{l}</text>"##,
                        LEFT + pw,
                        LEFT - 6.0,
                        py + 4.0,
                    );
                }
                None => {
                    let _ = writeln!(
                        o,
                        r##"<line x1="{LEFT}" y1="{py:.2}" x2="{:.2}" y2="{py:.2}" stroke="#f2f2f2"/>"##,
                        LEFT + pw,
                    );
                }
            }
        }
        let _ = writeln!(
            o,
            r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        let _ = writeln!(
            o,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            LEFT + pw / 2.0,
            H - 18.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            o,
            r#"<text x="18" y="{}" text-anchor="middle" transform="rotate(-90 18 {})">{}</text>"#,
            TOP + ph / 2.0,
            TOP + ph / 2.0,
            esc(&self.y_label)
        );
        // limit and tolerance lines, inside the plotted range; the others named at an edge
        let (mut above, mut below) = (0usize, 0usize);
        for r in decor.ref_lines.iter().filter(|r| r.y.is_finite()) {
            let inside = ya.accepts(r.y) && r.y >= ya.lo && r.y <= ya.hi;
            if inside {
                let py = sy(r.y);
                let _ = writeln!(
                    o,
                    r#"<line class="limit" x1="{LEFT}" y1="{py:.2}" x2="{:.2}" y2="{py:.2}" stroke="{GREY}" stroke-width="1" stroke-dasharray="8,4"/><text class="limit-label" x="{:.2}" y="{:.2}" text-anchor="end" font-size="11" fill="{GREY}">{}</text>"#,
                    LEFT + pw,
                    LEFT + pw - 4.0,
                    py - 4.0,
                    esc(&r.label)
                );
            } else {
                let (py, side) = if r.y > ya.hi {
                    above += 1;
                    (TOP + 14.0 * above as f64, "above")
                } else {
                    below += 1;
                    (TOP + ph - 6.0 - 14.0 * (below - 1) as f64, "below")
                };
                let _ = writeln!(
                    o,
                    r#"<text class="limit-label" x="{:.2}" y="{py:.2}" text-anchor="end" font-size="11" fill="{GREY}">{} ({side} the plot)</text>"#,
                    LEFT + pw - 4.0,
                    esc(&r.label)
                );
            }
        }
        // series
        let default_look = SeriesLook::default();
        let mut legend_row = 0usize;
        let lx = LEFT + pw + 12.0;
        let legend_sample = |o: &mut String,
                             row: usize,
                             name: &str,
                             color: &str,
                             stroke: Stroke,
                             marker: Marker,
                             plain: bool| {
            let ly = TOP + 10.0 + 18.0 * row as f64;
            if stroke != Stroke::None {
                let _ = write!(
                    o,
                    r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{color}" stroke-width="2"{}/>"#,
                    lx + 26.0,
                    dash_attr(stroke)
                );
            }
            if !plain {
                o.push_str(marker_svg(marker, lx + 13.0, ly, color).trim_end());
            }
            let _ = writeln!(
                o,
                r#"<text x="{}" y="{}">{}</text>"#,
                lx + 32.0,
                ly + 4.0,
                esc(name)
            );
        };
        for (i, s) in self.series.iter().enumerate() {
            let look = decor.looks.get(i).unwrap_or(&default_look);
            let color = look.color.unwrap_or(COLORS[i % COLORS.len()]);
            let stroke = look.stroke.unwrap_or(if s.dashed {
                Stroke::Dashed
            } else {
                Stroke::Solid
            });
            let marker = look.marker.unwrap_or(if style.markers {
                Marker::Dot
            } else {
                Marker::None
            });
            let len = s.x.len().min(s.y.len());
            let stride = len.div_ceil(1500).max(1);
            let mut pts = String::new();
            let mut dots = String::new();
            let mut prev = None;
            for k in (0..len)
                .step_by(stride)
                .chain(std::iter::once(len.saturating_sub(1)))
            {
                // The last point closes the line even when the stride skipped it; it may repeat
                // in the polyline (harmless) but gets one marker.
                let repeat = prev == Some(k);
                prev = Some(k);
                if k < len && drawable(s.x[k], s.y[k]) {
                    let (px, py) = (sx(s.x[k]), sy(s.y[k]));
                    let _ = write!(pts, "{px:.2},{py:.2} ");
                    if !repeat {
                        dots.push_str(&marker_svg(marker, px, py, color));
                        if let Some(l) = look.point_labels.get(k).filter(|l| !l.is_empty()) {
                            // right of the point, or left of it in the plot's right quarter
                            let (lx, anchor) = if px > LEFT + 0.75 * pw {
                                (px - 5.0, "end")
                            } else {
                                (px + 5.0, "start")
                            };
                            let ly = if look.labels_below {
                                py + 14.0
                            } else {
                                py - 6.0
                            };
                            let _ = writeln!(
                                dots,
                                r#"<text class="point-label" x="{lx:.2}" y="{ly:.2}" text-anchor="{anchor}" font-size="10" fill="{color}">{}</text>"#,
                                esc(l)
                            );
                        }
                    }
                }
            }
            if stroke != Stroke::None {
                let _ = writeln!(
                    o,
                    r#"<polyline fill="none" stroke="{color}" stroke-width="{}"{} points="{pts}"/>"#,
                    if stroke == Stroke::Dotted {
                        "2.5"
                    } else {
                        "1.5"
                    },
                    dash_attr(stroke)
                );
            }
            o.push_str(&dots);
            if !look.hide_in_legend {
                // the legend sample shows the marker only where it tells series apart: a
                // ring, or a series without a line
                let plain = marker != Marker::Ring && stroke != Stroke::None;
                legend_sample(&mut o, legend_row, &s.name, color, stroke, marker, plain);
                legend_row += 1;
            }
        }
        for e in &decor.legend {
            legend_sample(
                &mut o, legend_row, &e.name, e.color, e.stroke, e.marker, false,
            );
            legend_row += 1;
        }
        o.push_str("</svg>\n");
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn log_ticks_are_decades_with_one_two_five_on_short_axes() {
        // two decades: 1-2-5, all labelled
        let t: Vec<(f64, bool)> = log_ticks(2.0, 50.0);
        assert_eq!(
            t,
            vec![
                (2.0, true),
                (5.0, true),
                (10.0, true),
                (20.0, true),
                (50.0, true)
            ]
        );
        // five decades: labels at decades only, 2 and 5 as minor lines
        let t = log_ticks(1e3, 1e8);
        let labelled: Vec<f64> = t.iter().filter(|(_, l)| *l).map(|(v, _)| *v).collect();
        assert_eq!(labelled, vec![1e3, 1e4, 1e5, 1e6, 1e7, 1e8]);
        assert_eq!(t.len(), 6 + 5 * 2);
        assert!(t.contains(&(2e4, false)) && t.contains(&(5e7, false)));
        // below one
        let t = log_ticks(0.01, 1.0);
        assert_eq!(t.first(), Some(&(0.01, true)));
        assert!(t.contains(&(0.02, true)) && t.contains(&(0.5, true)));
        assert_eq!(log_label(0.02), "0.02");
        assert_eq!(log_label(2000.0), "2000");
        assert_eq!(log_label(2e5), "2e5");
        assert_eq!(log_label(5e-3), "5e-3");
    }

    #[test]
    fn log_range_snaps_to_ticks() {
        // the chain plot's data span (536 ns .. 24.6 µs): 1-2-5 ends
        assert_eq!(log_range(536.0, 24_600.0), (500.0, 50_000.0));
        assert_eq!(log_range(2.0, 30.0), (2.0, 50.0));
        // more than three decades: whole decades
        assert_eq!(log_range(5172.0, 6.643e7), (1e3, 1e8));
        assert_eq!(log_range(1e3, 1e7), (1e3, 1e7));
        // one value: the decade above it
        assert_eq!(log_range(3.0, 3.0), (2.0, 5.0));
        assert_eq!(log_range(1.0, 1.0), (1.0, 10.0));
        assert_eq!(log_range(-1.0, 3.0), (1.0, 10.0));
    }

    /// The pixel coordinates of the first polyline of an SVG.
    fn polyline(svg: &str) -> Vec<(f64, f64)> {
        let s = svg.split("<polyline").nth(1).unwrap_or_default();
        let p = s.split("points=\"").nth(1).unwrap_or_default();
        p.split('"')
            .next()
            .unwrap_or_default()
            .split_whitespace()
            .map(|xy| {
                let (x, y) = xy.split_once(',').unwrap_or_default();
                (x.parse().unwrap_or(f64::NAN), y.parse().unwrap_or(f64::NAN))
            })
            .collect()
    }

    #[test]
    fn log_axes_map_values_to_pixels_and_skip_non_positive_points() {
        let plot = LinePlot {
            title: "t".into(),
            x_label: "n".into(),
            y_label: "ns".into(),
            series: vec![Series {
                name: "a<b".into(),
                x: vec![1.0, 10.0, 100.0, 0.0, 50.0],
                y: vec![1.0, 100.0, 1e4, 7.0, -1.0],
                dashed: false,
            }],
        };
        let svg = plot.to_svg_styled(&Style::log_log());
        // x spans 1..100 (two decades, 1-2-5 ends), y 1..1e4 (four decades, whole decades)
        let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
        let p = polyline(&svg);
        assert_eq!(p.len(), 3, "{p:?}");
        for (k, (fx, fy)) in [(0.0, 1.0), (0.5, 0.5), (1.0, 0.0)].into_iter().enumerate() {
            assert_abs_diff_eq!(p[k].0, LEFT + fx * pw, epsilon = 0.006);
            assert_abs_diff_eq!(p[k].1, TOP + fy * ph, epsilon = 0.006);
        }
        // 50 on the x axis lies at log10(50) / 2 of its length
        assert!(svg.contains(&format!(
            r#"<text x="{:.2}" y="{:.2}" text-anchor="middle">50</text>"#,
            LEFT + 50f64.log10() / 2.0 * pw,
            TOP + ph + 16.0
        )));
        // y labels at decades only, the minor lines unlabelled
        for l in ["1", "10", "100", "1000", "10000"] {
            assert!(
                svg.contains(&format!(r#"text-anchor="end">{l}</text>"#)),
                "{l}"
            );
        }
        assert!(!svg.contains(r#"text-anchor="end">20</text>"#));
        assert_eq!(svg.matches(r##"stroke="#f2f2f2""##).count(), 8);
        // one marker per drawn point, the legend escaped
        assert_eq!(svg.matches("<circle").count(), 3);
        assert!(svg.contains("a&lt;b") && svg.ends_with("</svg>\n"));
        // linear style: no markers, no minor lines, and the same document as to_svg
        assert_eq!(plot.to_svg(), plot.to_svg_styled(&Style::default()));
        assert!(!plot.to_svg().contains("<circle") && !plot.to_svg().contains("#f2f2f2"));
    }

    #[test]
    fn log_axis_per_axis() {
        let plot = LinePlot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                name: "s".into(),
                x: vec![-1.0, 0.0, 1.0],
                y: vec![1.0, 10.0, 100.0],
                dashed: true,
            }],
        };
        let style = Style {
            x: Scale::Linear,
            y: Scale::Log10,
            markers: false,
        };
        let p = polyline(&plot.to_svg_styled(&style));
        // linear x keeps x = -1 and 0; log y spans 1..100 without padding; the last point closes
        // the line (repeated)
        assert_eq!(p.len(), 4);
        assert_eq!(p[3], p[2]);
        let pw = W - LEFT - RIGHT;
        let ph = H - TOP - BOTTOM;
        assert_abs_diff_eq!(p[1].0, LEFT + 0.5 * pw, epsilon = 0.006);
        assert_abs_diff_eq!(p[1].1, TOP + 0.5 * ph, epsilon = 0.006);
        assert_abs_diff_eq!(p[2].1, TOP, epsilon = 0.006);
    }

    fn decor_plot(y: Vec<f64>) -> LinePlot {
        LinePlot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series {
                    name: "a".into(),
                    x: (0..y.len()).map(|i| i as f64).collect(),
                    y: y.clone(),
                    dashed: false,
                },
                Series {
                    name: "b".into(),
                    x: (0..y.len()).map(|i| i as f64).collect(),
                    y: y.iter().map(|v| -v).collect(),
                    dashed: false,
                },
            ],
        }
    }

    #[test]
    fn reference_lines_widen_the_range_or_are_named_at_the_edge() {
        let plot = decor_plot(vec![0.0, 1.0, 2.0]);
        let decor = Decor {
            ref_lines: vec![
                RefLine {
                    y: 2.5,
                    label: "limit +2.5".into(),
                },
                RefLine {
                    y: -100.0,
                    label: "limit <far>".into(),
                },
            ],
            ..Decor::default()
        };
        let svg = plot.to_svg_decorated(&Style::default(), &decor);
        // 2.5 widens the data's span 4 → 4.5, drawn at its height; −100 would make it 102.5
        let ph = H - TOP - BOTTOM;
        let (lo, hi) = (-2.0 - 0.05 * 4.5, 2.5 + 0.05 * 4.5);
        let py = TOP + (hi - 2.5) / (hi - lo) * ph;
        assert!(
            svg.contains(&format!(r#"<line class="limit" x1="{LEFT}" y1="{py:.2}""#)),
            "{svg}"
        );
        assert!(svg.contains(">limit +2.5</text>"), "{svg}");
        assert_eq!(svg.matches(r#"<line class="limit""#).count(), 1);
        assert!(
            svg.contains(">limit &lt;far&gt; (below the plot)</text>"),
            "{svg}"
        );
        // the default decor draws what to_svg_styled draws
        assert_eq!(
            plot.to_svg_decorated(&Style::default(), &Decor::default()),
            plot.to_svg()
        );
        // flat data: every line is shown
        let flat = decor_plot(vec![0.0, 0.0]);
        let svg = flat.to_svg_decorated(&Style::default(), &decor);
        assert_eq!(svg.matches(r#"<line class="limit""#).count(), 2, "{svg}");
    }

    #[test]
    fn series_looks_set_colour_stroke_marker_labels_and_legend() {
        let plot = decor_plot(vec![1.0, 2.0]);
        let decor = Decor {
            looks: vec![
                SeriesLook {
                    color: Some("#123456"),
                    stroke: Some(Stroke::Dotted),
                    hide_in_legend: true,
                    point_labels: vec!["p0".into(), String::new()],
                    ..SeriesLook::default()
                },
                SeriesLook {
                    stroke: Some(Stroke::None),
                    marker: Some(Marker::Ring),
                    ..SeriesLook::default()
                },
            ],
            legend: vec![LegendEntry {
                name: "dotted: a".into(),
                color: GREY,
                stroke: Stroke::Dotted,
                marker: Marker::None,
            }],
            ..Decor::default()
        };
        let svg = plot.to_svg_decorated(&Style::default(), &decor);
        // a: dotted, own colour, one label, not in the legend; b: rings only, no line
        assert_eq!(svg.matches("<polyline").count(), 1, "{svg}");
        assert!(svg.contains(r##"<polyline fill="none" stroke="#123456" stroke-width="2.5" stroke-dasharray="1.5,3""##));
        assert_eq!(svg.matches(r#"class="point-label""#).count(), 1);
        assert!(svg.contains(">p0</text>") && !svg.contains(">a</text>"));
        // two rings and the legend's
        assert_eq!(svg.matches(r#"<circle class="ring""#).count(), 3, "{svg}");
        assert!(svg.contains(">b</text>") && svg.contains(">dotted: a</text>"));
        // b's legend row is the first, the extra row the second
        assert!(
            svg.contains(&format!(
                r#"<text x="{}" y="{}">dotted: a</text>"#,
                LEFT + (W - LEFT - RIGHT) + 44.0,
                TOP + 10.0 + 18.0 + 4.0
            )),
            "{svg}"
        );
    }
}
