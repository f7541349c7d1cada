//! The 2D views, painted with egui shapes (which egui-wgpu renders): the Campbell diagram, the
//! stability diagram (log dec against speed) and the NC2O matrix of a step.

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Shape, Stroke, Ui, pos2, vec2};
use whirl_solver::analysis::response::{Harmonic, Response};
use whirl_solver::analysis::{CurvePoint, EventKind, Whirl};
use whirl_solver::model::FeModel;
use whirl_solver::units::SpeedUnit;

use crate::scene::palette;
use crate::worker::Sweep;

/// What is left of the visible part of `ui` below its cursor (a toolbar that overflows its
/// row must not push a plot past the edge).
pub fn fill_size(ui: &Ui) -> egui::Vec2 {
    let clip = ui.clip_rect().intersect(ui.max_rect());
    let at = ui.cursor().min;
    vec2(
        (clip.right() - at.x).max(10.0),
        (clip.bottom() - at.y).max(10.0),
    )
}

/// The plot area of a view of `rect` (room left for the axis labels).
pub fn plot_area(rect: Rect) -> Rect {
    Rect::from_min_max(
        pos2(rect.left() + 64.0, rect.top() + 28.0),
        pos2(rect.right() - 16.0, rect.bottom() - 40.0),
    )
}

/// A linear mapping from data to screen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    /// Plot area on screen.
    pub rect: Rect,
    /// Data range along x.
    pub x: (f64, f64),
    /// Data range along y.
    pub y: (f64, f64),
}

impl Axes {
    /// Screen position of a data point.
    pub fn to_screen(&self, x: f64, y: f64) -> Pos2 {
        let tx = (x - self.x.0) / (self.x.1 - self.x.0);
        let ty = (y - self.y.0) / (self.y.1 - self.y.0);
        pos2(
            self.rect.left() + tx as f32 * self.rect.width(),
            self.rect.bottom() - ty as f32 * self.rect.height(),
        )
    }

    /// Data point under a screen position.
    pub fn from_screen(&self, p: Pos2) -> (f64, f64) {
        let tx = ((p.x - self.rect.left()) / self.rect.width()) as f64;
        let ty = ((self.rect.bottom() - p.y) / self.rect.height()) as f64;
        (
            self.x.0 + tx * (self.x.1 - self.x.0),
            self.y.0 + ty * (self.y.1 - self.y.0),
        )
    }

    fn frame(&self, ui: &Ui, title: &str, x_label: &str, y_label: &str) {
        self.frame_with(ui, title, x_label, y_label, None, None);
    }

    /// [`Axes::frame`] with the y ticks given (a phase axis at multiples of 90°), or chosen,
    /// and the x ticks given with their labels (the decades of a log axis), or chosen.
    fn frame_with(
        &self,
        ui: &Ui,
        title: &str,
        x_label: &str,
        y_label: &str,
        y_ticks: Option<&[f64]>,
        x_ticks: Option<&[(f64, String)]>,
    ) {
        let p = ui.painter();
        let grid = Stroke::new(1.0, Color32::from_gray(225));
        let axis = Stroke::new(1.0, Color32::from_gray(90));
        let font = FontId::proportional(12.0);
        let text = Color32::from_gray(40);
        // About one tick per 70 px across and 28 px up (eight and six at most), so that a
        // narrow plot's numbers do not run together.
        let across = ((self.rect.width() / 70.0) as usize).clamp(2, 8);
        let up = ((self.rect.height() / 28.0) as usize).clamp(3, 6);
        let x_ticks: Vec<(f64, String)> = match x_ticks {
            Some(t) => t.to_vec(),
            None => nice_ticks(self.x.0, self.x.1, across)
                .into_iter()
                .map(|t| (t, fmt_tick(t)))
                .collect(),
        };
        for (t, label) in x_ticks {
            let s = self.to_screen(t, self.y.0);
            p.line_segment(
                [pos2(s.x, self.rect.top()), pos2(s.x, self.rect.bottom())],
                grid,
            );
            p.text(
                s + vec2(0.0, 4.0),
                Align2::CENTER_TOP,
                label,
                font.clone(),
                text,
            );
        }
        let y_ticks = match y_ticks {
            Some(t) => t.to_vec(),
            None => nice_ticks(self.y.0, self.y.1, up),
        };
        for t in y_ticks {
            let s = self.to_screen(self.x.0, t);
            p.line_segment(
                [pos2(self.rect.left(), s.y), pos2(self.rect.right(), s.y)],
                grid,
            );
            p.text(
                s - vec2(6.0, 0.0),
                Align2::RIGHT_CENTER,
                fmt_tick(t),
                font.clone(),
                text,
            );
        }
        p.rect_stroke(self.rect, 0.0, axis, egui::StrokeKind::Middle);
        p.text(
            pos2(self.rect.center().x, self.rect.bottom() + 22.0),
            Align2::CENTER_TOP,
            x_label,
            font.clone(),
            text,
        );
        let y_name = p.text(
            pos2(self.rect.left(), self.rect.top() - 6.0),
            Align2::LEFT_BOTTOM,
            y_label,
            font.clone(),
            text,
        );
        // The title centred over the plot, or just right of the axis name where a narrow plot
        // would put the two over each other.
        let heading = p.layout_no_wrap(title.to_owned(), FontId::proportional(14.0), text);
        let centred = self.rect.center().x - 0.5 * heading.size().x;
        let x = centred.max(y_name.right() + 12.0);
        p.galley(
            pos2(x, self.rect.top() - 6.0 - heading.size().y),
            heading,
            text,
        );
    }
}

/// About `n` round tick values covering [lo, hi].
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi <= lo || !lo.is_finite() || !hi.is_finite() {
        return Vec::new();
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

/// A tick or order value as short as it reads exactly enough: "2.5", "1000", "1.0e-4".
pub fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e6).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    }
}

/// `x` with `decimals` decimals, without the sign of a value that rounds to zero (the round-off
/// of an undamped mode's damping would read "-0.0000").
pub fn fixed(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_owned(),
        _ => s,
    }
}

/// Unit label of a speed unit.
pub fn unit_label(u: SpeedUnit) -> &'static str {
    match u {
        SpeedUnit::Rpm => "rpm",
        SpeedUnit::Hz => "Hz",
        SpeedUnit::RadPerS => "rad/s",
    }
}

/// Unit label of a frequency shown in unit `u`: cycles per minute where speeds are in rpm.
pub fn freq_label(u: SpeedUnit) -> &'static str {
    if u == SpeedUnit::Rpm {
        "cpm"
    } else {
        unit_label(u)
    }
}

/// The colour of a whirl label.
pub fn whirl_color(w: Whirl) -> Color32 {
    match w {
        Whirl::Fw | Whirl::Fp => palette::egui(palette::FORWARD),
        Whirl::Bw | Whirl::Bp => palette::egui(palette::BACKWARD),
        // Planar: every node's orbit a straight line, drawn as the 3D view draws such orbits.
        Whirl::Ln => palette::egui(palette::LINEAR),
        Whirl::Mx => Color32::from_rgb(120, 90, 160),
        Whirl::Ax | Whirl::Tr => Color32::from_gray(130),
    }
}

/// The whirl labels of the tracked curves of a sweep, each once.
fn whirls_present(sweep: &Sweep) -> Vec<Whirl> {
    let mut out: Vec<Whirl> = Vec::new();
    for w in sweep
        .campbell
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.whirl))
    {
        if !out.contains(&w) {
            out.push(w);
        }
    }
    out
}

/// A log dec mapped onto a blue (well damped) – red (unstable) scale.
pub fn logdec_color(d: f64) -> Color32 {
    let t = (d / 0.5).clamp(-1.0, 1.0) as f32;
    if t < 0.0 {
        Color32::from_rgb(220, (60.0 * (1.0 + t)) as u8, 30)
    } else {
        let u = 1.0 - t;
        Color32::from_rgb(
            (230.0 * u) as u8,
            (160.0 * u + 60.0) as u8,
            (80.0 + 150.0 * t) as u8,
        )
    }
}

/// What the Campbell view shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CampbellStyle {
    /// Display unit of speed and frequency (rpm means cycles per minute on the y axis).
    pub unit: SpeedUnit,
    /// Colour curves by log dec instead of whirl.
    pub by_log_dec: bool,
    /// Operating speed range, rad/s, shaded.
    pub operating: Option<(f64, f64)>,
    /// Selected (curve, point index).
    pub selected: Option<(usize, usize)>,
}

/// The Campbell axes for a sweep drawn in `rect` (public so that tests can find where a point
/// lands).
pub fn campbell_axes(rect: Rect, sweep: &Sweep, unit: SpeedUnit) -> Axes {
    let c = &sweep.campbell;
    let x1 = c.speeds.last().copied().unwrap_or(1.0).max(1e-9);
    let x0 = c.speeds.first().copied().unwrap_or(0.0).min(x1 - 1e-9);
    let ymax = c
        .curves
        .iter()
        .flat_map(|cv| cv.points.iter().map(|p| p.wd))
        .fold(0.0f64, f64::max)
        .max(1e-9)
        * 1.08;
    Axes {
        rect: plot_area(rect),
        x: (unit.from_rad_s(x0), unit.from_rad_s(x1)),
        y: (0.0, unit.from_rad_s(ymax)),
    }
}

/// Draws the Campbell diagram; returns the rect it took and the point clicked, as (curve,
/// point index).
pub fn campbell(
    ui: &mut Ui,
    sweep: &Sweep,
    style: &CampbellStyle,
) -> (Rect, Option<(usize, usize)>) {
    let (rect, response) = ui.allocate_exact_size(fill_size(ui), Sense::click());
    let u = style.unit;
    let ax = campbell_axes(rect, sweep, u);
    let p = ui.painter_at(rect);
    ax.frame(
        ui,
        "Campbell diagram",
        &format!("Speed ({})", unit_label(u)),
        &format!("Frequency ({})", freq_label(u)),
    );
    let clip = p.with_clip_rect(ax.rect);
    if let Some((a, b)) = style.operating {
        let r = Rect::from_two_pos(
            ax.to_screen(u.from_rad_s(a), ax.y.0),
            ax.to_screen(u.from_rad_s(b), ax.y.1),
        );
        clip.rect_filled(r, 0.0, Color32::from_rgba_unmultiplied(60, 160, 80, 28));
    }
    // Order lines ω = nΩ (their names once the markers have their places).
    let mut labels = Labels::new(ax.rect.shrink(2.0));
    let mut ink: Vec<Pos2> = Vec::new();
    for &n in &sweep.settings.orders {
        let (x0, x1) = ax.x;
        clip.line_segment(
            [ax.to_screen(x0, n * x0), ax.to_screen(x1, n * x1)],
            Stroke::new(1.2, Color32::from_gray(110)),
        );
        ink.extend((0..=40).map(|k| {
            let x = x0 + (x1 - x0) * k as f64 / 40.0;
            ax.to_screen(x, n * x)
        }));
    }
    // Curves, each segment in the colour of its end points' label.
    for cv in &sweep.campbell.curves {
        for w in cv.points.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let color = if style.by_log_dec {
                logdec_color(0.5 * (a.log_dec + b.log_dec))
            } else {
                whirl_color(b.whirl)
            };
            clip.line_segment(
                [
                    ax.to_screen(u.from_rad_s(a.speed), u.from_rad_s(a.wd)),
                    ax.to_screen(u.from_rad_s(b.speed), u.from_rad_s(b.wd)),
                ],
                Stroke::new(2.0, color),
            );
        }
        // Every 6 px along the curve, so that a segment crossing a corner between two speeds
        // counts there too.
        for w in cv.points.windows(2) {
            let a = ax.to_screen(u.from_rad_s(w[0].speed), u.from_rad_s(w[0].wd));
            let b = ax.to_screen(u.from_rad_s(w[1].speed), u.from_rad_s(w[1].wd));
            let n = ((b - a).length() / 6.0).ceil().clamp(1.0, 400.0) as usize;
            ink.extend((0..n).map(|k| a + (b - a) * (k as f32 / n as f32)));
        }
        ink.extend(
            cv.points
                .last()
                .map(|pt| ax.to_screen(u.from_rad_s(pt.speed), u.from_rad_s(pt.wd))),
        );
    }
    // Where the tracked curves cross the order lines (at the synchronous critical speed where
    // one lies within 1 %), and instability onsets.
    let markers: Vec<(Marker, Pos2)> = campbell_markers(sweep)
        .into_iter()
        .map(|m| {
            let (order, speed) = m.at(sweep);
            (
                m,
                ax.to_screen(u.from_rad_s(speed), u.from_rad_s(order * speed)),
            )
        })
        .filter(|(_, pt)| ax.rect.expand(2.0).contains(*pt))
        .collect();
    for &(_, pt) in &markers {
        // (Within the gap a label keeps from its own marker: touching rects count as overlap.)
        labels.marker(pt, 11.0, &mut ink);
    }
    let onsets: Vec<Pos2> = sweep
        .onsets
        .iter()
        .filter_map(|o| {
            let cv = sweep.campbell.curves.get(o.curve)?;
            let wd = interpolate_wd(cv, o.speed);
            Some(ax.to_screen(u.from_rad_s(o.speed), u.from_rad_s(wd)))
        })
        .collect();
    for &pt in &onsets {
        labels.marker(pt, 13.0, &mut ink);
    }
    // Each order line's name below its end, or further back along it where a marker sits at
    // the end.
    for &n in &sweep.settings.orders {
        let end = (ax.y.1 / n).min(ax.x.1);
        let name = p.layout_no_wrap(
            format!("{}X", fmt_tick(n)),
            FontId::proportional(12.0),
            Color32::from_gray(80),
        );
        let at = |t: f64| {
            let x = end * (1.0 - t);
            Align2::RIGHT_TOP.anchor_size(ax.to_screen(x, n * x) + vec2(-4.0, 4.0), name.size())
        };
        let r = (0..10)
            .map(|k| at(0.03 * k as f64))
            .find(|r| labels.free(*r))
            .unwrap_or_else(|| at(0.0));
        labels.take(r);
        clip.galley(r.min, name, Color32::from_gray(80));
    }
    let present = whirls_present(sweep);
    let legend_at = legend(
        ui,
        ax.rect,
        style.by_log_dec,
        Some(&present),
        &ink,
        &labels.taken,
    );
    labels.take(legend_at);
    // Right to left: of two markers a few pixels apart, the right one takes the place to the
    // right of it and the left one the place to its left, so the labels read in order.
    let mut by_x = markers.clone();
    by_x.sort_by(|a, b| b.1.x.total_cmp(&a.1.x));
    for &(m, pt) in &by_x {
        // An axial or torsional critical speed (which an unbalance does not excite) in grey;
        // a crossing with no synchronous root beside it (a heavily damped mode, no critical
        // speed at all) in grey too, but dashed and its speed marked approximate.
        let ink = match m {
            Marker::Critical(i) if !axial_or_torsional(sweep.criticals[i].whirl) => Color32::BLACK,
            _ => Color32::from_gray(110),
        };
        let approx = matches!(m, Marker::Crossing(_));
        if approx {
            dashed_circle(&clip, pt, 5.0, Stroke::new(1.5, ink));
        } else {
            clip.circle_stroke(pt, 5.0, Stroke::new(1.5, ink));
        }
        let text = p.layout_no_wrap(marker_label(m, sweep, u), FontId::proportional(11.0), ink);
        // Beside the marker, else a row or two further off with a leader line; a label with
        // no room left is shown on hover only.
        if let Some((r, off)) = labels.place_near(pt, text.size(), 3) {
            if off {
                let corner = pos2(
                    if r.center().x > pt.x {
                        r.left()
                    } else {
                        r.right()
                    },
                    if r.center().y < pt.y {
                        r.bottom()
                    } else {
                        r.top()
                    },
                );
                let from = pt + (corner - pt).normalized() * 6.0;
                clip.line_segment([from, corner], Stroke::new(0.8, Color32::from_gray(90)));
            }
            clip.galley(r.min, text, ink);
        }
    }
    for &pt in &onsets {
        onset_marker(&clip, pt);
    }
    if let Some((c, i)) = style.selected
        && let Some(pt) = sweep.campbell.curves.get(c).and_then(|cv| cv.points.get(i))
    {
        let s = ax.to_screen(u.from_rad_s(pt.speed), u.from_rad_s(pt.wd));
        clip.circle_stroke(s, 7.0, Stroke::new(2.5, Color32::from_rgb(20, 20, 20)));
    }

    // Hover: a critical-speed marker within 8 px tells its value; else the nearest curve point
    // within 10 px (a click selects that point either way).
    let mut picked = None;
    if let Some(h) = response.hover_pos() {
        let at = |pt: &CurvePoint| ax.to_screen(u.from_rad_s(pt.speed), u.from_rad_s(pt.wd));
        let best = nearest_point(sweep, h, at);
        let marker = markers
            .iter()
            .map(|&(m, pt)| (pt.distance_sq(h), m))
            .filter(|(d, _)| *d <= 64.0)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((c, i)) = best {
            p.circle_filled(at(&sweep.campbell.curves[c].points[i]), 4.0, Color32::BLACK);
            picked = Some((c, i));
        }
        let tip = match (marker, picked) {
            (Some((_, Marker::Critical(i))), _) => Some(critical_tooltip(sweep, i, u)),
            (Some((_, Marker::Crossing(k))), _) => Some(crossing_tooltip(sweep, k, u)),
            (None, Some((c, i))) => Some(point_tooltip(c, &sweep.campbell.curves[c].points[i], u)),
            (None, None) => None,
        };
        if let Some(tip) = tip {
            response.clone().on_hover_text_at_pointer(tip);
        }
    }
    (rect, if response.clicked() { picked } else { None })
}

/// The curve point drawn nearest `h` (within 10 px) where `at` puts each point on screen:
/// (curve id, point index).
fn nearest_point(
    sweep: &Sweep,
    h: Pos2,
    at: impl Fn(&CurvePoint) -> Pos2,
) -> Option<(usize, usize)> {
    let mut best = (100.0f32, None);
    for cv in &sweep.campbell.curves {
        for (i, pt) in cv.points.iter().enumerate() {
            let d = at(pt).distance_sq(h);
            if d < best.0 {
                best = (d, Some((cv.id, i)));
            }
        }
    }
    best.1
}

/// What hovering a curve point says: its curve and whirl, speed, frequency and damping.
fn point_tooltip(curve: usize, pt: &CurvePoint, u: SpeedUnit) -> String {
    format!(
        "curve {curve} · {}\nspeed {:.1} {}\nfrequency {:.2} {}\nζ = {}, log dec = {}",
        pt.whirl,
        u.from_rad_s(pt.speed),
        unit_label(u),
        u.from_rad_s(pt.wd),
        freq_label(u),
        fixed(pt.zeta, 4),
        fixed(pt.log_dec, 4)
    )
}

/// A Campbell marker's label: its speed, marked approximate (≈) where it is a crossing with no
/// synchronous critical speed beside it.
pub fn marker_label(m: Marker, sweep: &Sweep, u: SpeedUnit) -> String {
    let approx = if matches!(m, Marker::Crossing(_)) {
        "≈"
    } else {
        ""
    };
    format!(
        "{approx}{:.0} {}",
        u.from_rad_s(m.at(sweep).1),
        unit_label(u)
    )
}

/// A circle drawn as eight dashes.
fn dashed_circle(p: &egui::Painter, c: Pos2, r: f32, stroke: Stroke) {
    let at = |t: f32| c + vec2(t.cos(), t.sin()) * r;
    let step = std::f32::consts::TAU / 8.0;
    for k in 0..8 {
        let t0 = k as f32 * step;
        let pts: Vec<Pos2> = (0..=3)
            .map(|j| at(t0 + 0.55 * step * j as f32 / 3.0))
            .collect();
        p.add(Shape::line(pts, stroke));
    }
}

/// The red triangle of an instability onset at `pt`.
fn onset_marker(p: &egui::Painter, pt: Pos2) {
    let tri = vec![
        pt + vec2(0.0, -7.0),
        pt + vec2(6.0, 5.0),
        pt + vec2(-6.0, 5.0),
    ];
    p.add(Shape::convex_polygon(
        tri,
        Color32::from_rgb(220, 30, 30),
        Stroke::NONE,
    ));
}

/// A marker of the Campbell diagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// The synchronous critical speed `criticals[i]`, where a tracked curve crosses its order
    /// line (within [`ON_CURVE`]).
    Critical(usize),
    /// The order crossing `crossings[k]` of a tracked curve with no synchronous critical speed
    /// within [`ON_CURVE`]: a heavily damped mode, for which ω_d = nΩ and the root of
    /// λ = i·n·Ω lie apart (they part by O(ζ²)).
    Crossing(usize),
}

/// How near (relative speed) a synchronous critical speed must lie to a curve's crossing of
/// its order line to be marked there: ten times the 0.1 % the two agree to on lightly damped
/// modes, which ζ up to about 0.14 stays within (ζ²/2).
pub const ON_CURVE: f64 = 0.01;

impl Marker {
    /// (order, speed in rad/s) of the marker.
    pub fn at(self, sweep: &Sweep) -> (f64, f64) {
        match self {
            Marker::Critical(i) => (sweep.criticals[i].order, sweep.criticals[i].speed),
            Marker::Crossing(k) => (sweep.crossings[k].order, sweep.crossings[k].speed),
        }
    }
}

/// The markers of the Campbell diagram: one per crossing of a tracked curve with an order
/// line, placed at the synchronous critical speed of that order and whirl sense nearest it
/// where one lies within [`ON_CURVE`] (each root matched once, nearest pairs first), at the
/// crossing itself otherwise. A synchronous root that no curve crosses near has no marker: on
/// the order line it would sit where no curve is. On 5.9.5 (0–10 000 rpm) these are heavily
/// damped roots: 5095 rpm FW (ζ 0.85), 6497 rpm BW (ζ 0.28), 7160 rpm FW (ζ 0.70) and
/// 8986 rpm BW (ζ 0.60), while the curves cross 1X at 5943, 6531, 7760 and 9711 rpm.
pub fn campbell_markers(sweep: &Sweep) -> Vec<Marker> {
    let rel = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
    // Forward (FW, FP) and backward (BW, BP) whirl are never the same mode.
    let sense = |w: Whirl| match w {
        Whirl::Fw | Whirl::Fp => 1,
        Whirl::Bw | Whirl::Bp => -1,
        _ => 0,
    };
    let same_sense = |a: Whirl, b: Whirl| sense(a) * sense(b) >= 0;
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (k, x) in sweep.crossings.iter().enumerate() {
        for (i, cs) in sweep.criticals.iter().enumerate() {
            let gap = rel(x.speed, cs.speed);
            if cs.order == x.order && gap <= ON_CURVE && same_sense(cs.whirl, x.whirl) {
                pairs.push((gap, k, i));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut of_crossing = vec![None; sweep.crossings.len()];
    let mut used = vec![false; sweep.criticals.len()];
    for (_, k, i) in pairs {
        if of_crossing[k].is_none() && !used[i] {
            of_crossing[k] = Some(i);
            used[i] = true;
        }
    }
    of_crossing
        .iter()
        .enumerate()
        .map(|(k, i)| i.map_or(Marker::Crossing(k), Marker::Critical))
        .collect()
}

/// The synchronous critical speeds no marker shows ([`campbell_markers`]): heavily damped roots
/// away from every curve's crossing.
pub fn off_curve_criticals(sweep: &Sweep) -> Vec<usize> {
    let shown: Vec<usize> = campbell_markers(sweep)
        .into_iter()
        .filter_map(|m| match m {
            Marker::Critical(i) => Some(i),
            Marker::Crossing(_) => None,
        })
        .collect();
    (0..sweep.criticals.len())
        .filter(|i| !shown.contains(i))
        .collect()
}

/// The tooltip of a crossing with no synchronous critical speed beside it.
fn crossing_tooltip(sweep: &Sweep, k: usize, u: SpeedUnit) -> String {
    let x = &sweep.crossings[k];
    let zeta = sweep
        .campbell
        .curves
        .get(x.curve)
        .and_then(|cv| {
            cv.points.iter().min_by(|a, b| {
                (a.speed - x.speed)
                    .abs()
                    .total_cmp(&(b.speed - x.speed).abs())
            })
        })
        .map_or(f64::NAN, |p| p.zeta);
    // A lightly damped mode's root lies within O(ζ²) of its crossing: where none was found, it
    // was not among the critical speeds computed (the lowest of each order), not damped away.
    let why = if zeta.abs() > 0.1 {
        "heavily damped"
    } else {
        "not among the critical speeds computed"
    };
    format!(
        "curve {} · {} crosses {}X at {:.2} {}\nζ ≈ {} there: {why}, no synchronous critical \
         speed within {:.0} %",
        x.curve,
        x.whirl,
        fmt_tick(x.order),
        u.from_rad_s(x.speed),
        unit_label(u),
        fixed(zeta, 3),
        ON_CURVE * 100.0
    )
}

/// An axial or torsional mode: an unbalance, a lateral force, does not excite it.
pub fn axial_or_torsional(w: Whirl) -> bool {
    matches!(w, Whirl::Ax | Whirl::Tr)
}

/// What hovering a critical-speed marker says: its order, speed in every unit, whirl and
/// damping, and with several shafts the one whose mode it is and whose 1X the order is.
fn critical_tooltip(sweep: &Sweep, i: usize, u: SpeedUnit) -> String {
    let cs = &sweep.criticals[i];
    let units = [SpeedUnit::Rpm, SpeedUnit::Hz, SpeedUnit::RadPerS];
    let others: Vec<String> = units
        .iter()
        .filter(|&&v| v != u)
        .map(|&v| format!("{:.4} {}", v.from_rad_s(cs.speed), unit_label(v)))
        .collect();
    let note = if axial_or_torsional(cs.whirl) {
        "\nAn unbalance (a lateral force) does not excite an axial or torsional mode; an \
         excitation of that kind at this order would."
    } else {
        ""
    };
    let rotors = &sweep.model.rotors;
    let mut shaft = String::new();
    if rotors.len() > 1 {
        if let Some(r) = cs.rotor.and_then(|r| rotors.get(r)) {
            shaft = format!("\nA mode of {} (most of its energy)", r.name);
        }
        let own: Vec<&str> = shaft_groups(&sweep.model, &[cs.order])
            .iter()
            .flat_map(|g| g.rotors.iter().map(|&r| rotors[r].name.as_str()))
            .collect();
        if !own.is_empty() {
            shaft.push_str(&format!(
                "; order {}X is the 1X of {}",
                fmt_tick(cs.order),
                own.join(", ")
            ));
        }
    }
    format!(
        "{}X critical speed · {}\n{:.2} {} ({})\nζ = {}{shaft}{note}",
        fmt_tick(cs.order),
        cs.whirl,
        u.from_rad_s(cs.speed),
        unit_label(u),
        others.join(", "),
        fixed(cs.zeta, 4)
    )
}

/// The shafts that share one 1X order line: the rotors turning at that ratio to the reference
/// speed (and no offset), by name.
#[derive(Debug, Clone, PartialEq)]
pub struct ShaftGroup {
    /// The order, the shafts' speed ratio.
    pub order: f64,
    /// Their rotor indices.
    pub rotors: Vec<usize>,
    /// Their names, joined by "/".
    pub names: String,
}

/// The shaft groups of `model` whose order is among `orders`, in the order of `orders`.
pub fn shaft_groups(model: &FeModel, orders: &[f64]) -> Vec<ShaftGroup> {
    orders
        .iter()
        .filter_map(|&order| {
            let rotors: Vec<usize> = (model.rotors.iter().enumerate())
                .filter(|(_, r)| r.speed_offset == 0.0 && r.speed_ratio.abs() == order)
                .map(|(i, _)| i)
                .collect();
            let names: Vec<&str> = rotors
                .iter()
                .map(|&i| model.rotors[i].name.as_str())
                .collect();
            (!rotors.is_empty()).then(|| ShaftGroup {
                order,
                names: names.join("/"),
                rotors,
            })
        })
        .collect()
}

/// Room for labels on a plot: each label takes the first of its candidate places that lies
/// inside the plot and clears everything taken before it (other labels, markers, the legend).
struct Labels {
    area: Rect,
    taken: Vec<Rect>,
}

impl Labels {
    fn new(area: Rect) -> Self {
        Self {
            area,
            taken: Vec::new(),
        }
    }

    /// Marks `r` as taken, whether or not it is free.
    fn take(&mut self, r: Rect) {
        self.taken.push(r);
    }

    /// Takes a square of side `size` around a marker at `pt`, and counts the marker as ink
    /// (as much as four curve points) where the legend looks for room.
    fn marker(&mut self, pt: Pos2, size: f32, ink: &mut Vec<Pos2>) {
        ink.extend([pt; 4]);
        self.taken
            .push(Rect::from_center_size(pt, vec2(size, size)));
    }

    fn free(&self, r: Rect) -> bool {
        self.area.contains_rect(r) && !self.taken.iter().any(|t| t.intersects(r))
    }

    /// A place for a label of `size` at the right end of a group of horizontal lines ending
    /// at `top` and `bottom` (screen coordinates): right-aligned just above the top line, else
    /// just below the bottom one, else the same one or two label widths further left.
    fn place_line_label(&mut self, top: Pos2, bottom: Pos2, size: egui::Vec2) -> Option<Rect> {
        let at = (0..3)
            .flat_map(|k| {
                let right = top.x.max(bottom.x) - 4.0 - k as f32 * (size.x + 10.0);
                [
                    Rect::from_min_size(pos2(right - size.x, top.y - 2.0 - size.y), size),
                    Rect::from_min_size(pos2(right - size.x, bottom.y + 3.0), size),
                ]
            })
            .find(|&r| self.free(r))?;
        self.taken.push(at);
        Some(at)
    }

    /// A place for a label of `size` next to a marker at `pt`: above right, above left, below
    /// right or below left of it, else up to `rows − 1` rows further up or down. Returns the
    /// place taken and whether it lies off the marker (and so needs a leader line); None when
    /// no place is free.
    fn place_near(&mut self, pt: Pos2, size: egui::Vec2, rows: usize) -> Option<(Rect, bool)> {
        let gap = 6.0;
        let row = size.y + 2.0;
        let sides = [gap, -gap - size.x];
        for k in 0..rows {
            let lift = k as f32 * row;
            for (dy, side) in [(-gap - size.y - lift, 0), (-gap - size.y - lift, 1)]
                .into_iter()
                .chain([(gap + lift, 0), (gap + lift, 1)])
            {
                let r = Rect::from_min_size(pt + vec2(sides[side], dy), size);
                if self.free(r) {
                    self.taken.push(r);
                    return Some((r, k > 0));
                }
            }
        }
        None
    }
}

fn interpolate_wd(cv: &whirl_solver::analysis::Curve, speed: f64) -> f64 {
    for w in cv.points.windows(2) {
        if (w[0].speed..=w[1].speed).contains(&speed) && w[1].speed > w[0].speed {
            let t = (speed - w[0].speed) / (w[1].speed - w[0].speed);
            return w[0].wd + t * (w[1].wd - w[0].wd);
        }
    }
    cv.points.first().map_or(0.0, |p| p.wd)
}

/// Draws the curve legend in the corner of `plot` that covers the fewest `ink` points (curve
/// points, order lines, markers) and none of the `keep` rects (labels) where it can, top left
/// on a tie; returns the rect it took (none on a plot too small for it).
/// The whirl labels of `shown` (every one when None) go into the legend; by log dec its scale.
fn legend(
    ui: &Ui,
    plot: Rect,
    by_log_dec: bool,
    shown: Option<&[Whirl]>,
    ink: &[Pos2],
    keep: &[Rect],
) -> Rect {
    let p = ui.painter();
    // (full name, short name) of each entry.
    let items: Vec<((&str, &str), Color32)> = if by_log_dec {
        vec![
            (("log dec ≥ 0.5", "δ ≥ 0.5"), logdec_color(0.5)),
            (("log dec 0", "δ 0"), logdec_color(0.0)),
            (("unstable", "δ < 0"), logdec_color(-0.5)),
        ]
    } else {
        let has = |ws: &[Whirl]| shown.is_none_or(|s| s.iter().any(|w| ws.contains(w)));
        [
            (("forward", "FW"), &[Whirl::Fw, Whirl::Fp][..]),
            (("backward", "BW"), &[Whirl::Bw, Whirl::Bp][..]),
            (("mixed", "MX"), &[Whirl::Mx][..]),
            (("planar", "LN"), &[Whirl::Ln][..]),
            (("axial/torsional", "AX/TR"), &[Whirl::Ax, Whirl::Tr][..]),
        ]
        .into_iter()
        .filter(|(_, ws)| has(ws))
        .map(|(name, ws)| (name, whirl_color(ws[0])))
        .collect()
    };
    if items.is_empty() {
        return Rect::NOTHING;
    }
    // The full legend where the plot is three legends wide and high, else a compact one (short
    // names, smaller rows) where that fits three times across and 2.5 times down; a plot
    // smaller still goes without (its curves' hover tells their whirl).
    let fits = |size: egui::Vec2, high: f32| {
        plot.width() >= 3.0 * size.x && plot.height() >= high * size.y
    };
    let full = vec2(120.0, 16.0 * items.len() as f32 + 6.0);
    let short = vec2(62.0, 13.0 * items.len() as f32 + 6.0);
    let (size, row, font, compact) = if fits(full, 3.0) {
        (full, 16.0, 11.0, false)
    } else if fits(short, 2.5) {
        (short, 13.0, 10.0, true)
    } else {
        return Rect::NOTHING;
    };
    let inner = plot.shrink(4.0);
    // The four corners first, then places along the edges and across the middle, which are
    // taken only where they hide fewer points than any corner by more than a few.
    let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
    let others = (0..7)
        .flat_map(|j| (0..7).map(move |i| (i as f32 / 6.0, j as f32 / 6.0)))
        .filter(|f| !corners.contains(f));
    let room = inner.size() - size;
    let bg = corners
        .into_iter()
        .map(|f| (f, 0))
        .chain(others.map(|f| (f, 4)))
        .map(|((fx, fy), cost)| {
            let r = Rect::from_min_size(inner.min + vec2(fx * room.x, fy * room.y), size);
            (r, cost)
        })
        .min_by_key(|(r, cost)| {
            let cover = r.expand(4.0);
            let hidden = keep.iter().filter(|k| k.intersects(cover)).count();
            1000 * hidden + ink.iter().filter(|&&q| cover.contains(q)).count() + cost
        })
        .map(|(r, _)| r)
        .expect("candidate places");
    p.rect_filled(bg, 3.0, Color32::from_rgba_unmultiplied(255, 255, 255, 170));
    let x = bg.left() + 4.0;
    let mut y = bg.top() + 4.0;
    let stub = if compact { 12.0 } else { 18.0 };
    for ((name, short), c) in items {
        let mid = y + row / 2.0 - 2.0;
        p.line_segment([pos2(x, mid), pos2(x + stub, mid)], Stroke::new(3.0, c));
        p.text(
            pos2(x + stub + 6.0, mid),
            Align2::LEFT_CENTER,
            if compact { short } else { name },
            FontId::proportional(font),
            Color32::from_gray(30),
        );
        y += row;
    }
    bg
}

/// The stability axes for a sweep drawn in `rect`: speed against log dec, zero included (public
/// so that tests can find where a point lands).
pub fn stability_axes(rect: Rect, sweep: &Sweep, unit: SpeedUnit) -> Axes {
    let c = &sweep.campbell;
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for cv in &c.curves {
        for p in &cv.points {
            if p.log_dec.is_finite() {
                lo = lo.min(p.log_dec);
                hi = hi.max(p.log_dec);
            }
        }
    }
    let pad = 0.08 * (hi - lo).max(0.01);
    let x1 = c.speeds.last().copied().unwrap_or(1.0);
    let x0 = c.speeds.first().copied().unwrap_or(0.0).min(x1 - 1e-9);
    Axes {
        rect: plot_area(rect),
        x: (unit.from_rad_s(x0), unit.from_rad_s(x1)),
        y: (lo - pad, hi + pad),
    }
}

/// The stability diagram: log dec of every curve against speed, with the zero line, the
/// instability onsets and a legend; the `selected` (curve, point) stands out. Returns the rect
/// it took and the point clicked, as (curve, point index).
pub fn stability(
    ui: &mut Ui,
    sweep: &Sweep,
    unit: SpeedUnit,
    selected: Option<(usize, usize)>,
) -> (Rect, Option<(usize, usize)>) {
    let (rect, response) = ui.allocate_exact_size(fill_size(ui), Sense::click());
    let c = &sweep.campbell;
    let ax = stability_axes(rect, sweep, unit);
    ax.frame(
        ui,
        "Stability",
        &format!("Speed ({})", unit_label(unit)),
        "log dec",
    );
    let p = ui.painter_at(ax.rect);
    p.line_segment(
        [ax.to_screen(ax.x.0, 0.0), ax.to_screen(ax.x.1, 0.0)],
        Stroke::new(1.5, Color32::from_rgb(200, 40, 40)),
    );
    let at = |pt: &CurvePoint| ax.to_screen(unit.from_rad_s(pt.speed), pt.log_dec);
    let mut ink = Vec::new();
    for cv in &c.curves {
        // The selected mode's curve stands out.
        let width = if selected.is_some_and(|s| s.0 == cv.id) {
            3.2
        } else {
            1.8
        };
        // A growing real root (static divergence) has an infinite log dec: no point to draw.
        let drawn = |pt: &&CurvePoint| pt.log_dec.is_finite();
        for w in cv.points.windows(2).filter(|w| w.iter().all(|p| drawn(&p))) {
            p.line_segment(
                [at(&w[0]), at(&w[1])],
                Stroke::new(width, whirl_color(w[1].whirl)),
            );
        }
        ink.extend(cv.points.iter().filter(drawn).map(at));
    }
    // Instability onsets on the zero line, with their speeds.
    let mut labels = Labels::new(ax.rect.shrink(2.0));
    let onsets: Vec<(Pos2, f64)> = sweep
        .onsets
        .iter()
        .map(|o| (ax.to_screen(unit.from_rad_s(o.speed), 0.0), o.speed))
        .filter(|(pt, _)| ax.rect.expand(2.0).contains(*pt))
        .collect();
    for &(pt, _) in &onsets {
        // (Small enough for the onset's own label to sit beside it.)
        labels.marker(pt, 11.0, &mut ink);
    }
    let present = whirls_present(sweep);
    labels.take(legend(
        ui,
        ax.rect,
        false,
        Some(&present),
        &ink,
        &labels.taken,
    ));
    // Curves unstable at their first point: no onset in the range; said at that point.
    for o in whirl_solver::analysis::unstable_from_start(c) {
        let Some(first) = c.curves.get(o.curve).and_then(|cv| cv.points.first()) else {
            continue;
        };
        if !first.log_dec.is_finite() {
            continue;
        }
        let pt = at(first);
        let text = p.layout_no_wrap(
            format!(
                "unstable from {:.0} {}",
                unit.from_rad_s(o.speed),
                unit_label(unit)
            ),
            FontId::proportional(11.0),
            Color32::from_rgb(170, 20, 20),
        );
        if let Some((r, _)) = labels.place_near(pt, text.size(), 3) {
            p.galley(r.min, text, Color32::from_rgb(170, 20, 20));
        }
    }
    for &(pt, speed) in &onsets {
        onset_marker(&p, pt);
        let text = p.layout_no_wrap(
            format!("onset {:.0} {}", unit.from_rad_s(speed), unit_label(unit)),
            FontId::proportional(11.0),
            Color32::from_rgb(170, 20, 20),
        );
        if let Some((r, _)) = labels.place_near(pt, text.size(), 3) {
            p.galley(r.min, text, Color32::from_rgb(170, 20, 20));
        }
    }
    if let Some((cid, i)) = selected
        && let Some(pt) = c.curves.get(cid).and_then(|cv| cv.points.get(i))
    {
        p.circle_stroke(at(pt), 7.0, Stroke::new(2.5, Color32::from_rgb(20, 20, 20)));
    }
    // Hover: the nearest curve point within 10 px (a click selects it), else where the
    // pointer is.
    let mut picked = None;
    if let Some(h) = response.hover_pos()
        && ax.rect.contains(h)
    {
        picked = nearest_point(sweep, h, at);
        let tip = match picked {
            Some((cid, i)) => {
                let pt = &c.curves[cid].points[i];
                p.circle_filled(at(pt), 4.0, Color32::BLACK);
                point_tooltip(cid, pt, unit)
            }
            None => {
                let (x, y) = ax.from_screen(h);
                format!("speed {x:.1} {}, log dec {y:.4}", unit_label(unit))
            }
        };
        response.clone().on_hover_text_at_pointer(tip);
    }
    (rect, if response.clicked() { picked } else { None })
}

/// A perceptual-ish heat colour for N in [0, 1].
pub fn heat(v: f64) -> Color32 {
    let t = v.clamp(0.0, 1.0) as f32;
    let stops = [
        (0.0, [255.0, 255.0, 255.0]),
        (0.3, [198.0, 219.0, 239.0]),
        (0.6, [107.0, 174.0, 214.0]),
        (0.85, [33.0, 113.0, 181.0]),
        (1.0, [8.0, 48.0, 107.0]),
    ];
    for w in stops.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let s = (t - t0) / (t1 - t0);
            let m = |k: usize| (c0[k] + s * (c1[k] - c0[k])) as u8;
            return Color32::from_rgb(m(0), m(1), m(2));
        }
    }
    Color32::from_rgb(8, 48, 107)
}

/// The NC2O matrix of step `k` as a heat map; matched pairs outlined, failed and switched
/// curves flagged.
pub fn nc2o(ui: &mut Ui, sweep: &Sweep, k: usize, unit: SpeedUnit) {
    let (rect, response) = ui.allocate_exact_size(fill_size(ui), Sense::hover());
    let p = ui.painter_at(rect);
    let text = Color32::from_gray(40);
    let Some(step) = sweep.campbell.nc2o.get(k) else {
        p.text(
            rect.center(),
            Align2::CENTER_CENTER,
            "no NC2O step",
            FontId::proportional(14.0),
            text,
        );
        return;
    };
    let (rows, cols) = (step.matrix.len(), step.matrix.first().map_or(0, Vec::len));
    if rows == 0 || cols == 0 {
        return;
    }
    let speeds = &sweep.campbell.speeds;
    let s1 = speeds.get(step.step).copied().unwrap_or(0.0);
    let s0 = speeds
        .get(step.step.wrapping_sub(1))
        .copied()
        .unwrap_or(0.0);
    let area = Rect::from_min_max(rect.min + vec2(70.0, 40.0), rect.max - vec2(90.0, 16.0));
    let cell = (area.width() / cols as f32)
        .min(area.height() / rows as f32)
        .max(1.0);
    let grid = Rect::from_min_size(area.min, vec2(cell * cols as f32, cell * rows as f32));
    p.text(
        pos2(rect.center().x, rect.top() + 6.0),
        Align2::CENTER_TOP,
        format!(
            "NC2O, step {}: {:.0} to {:.0} {}",
            step.step,
            unit.from_rad_s(s0),
            unit.from_rad_s(s1),
            unit_label(unit)
        ),
        FontId::proportional(14.0),
        text,
    );
    let flagged = |c: Option<usize>, kind: EventKind| {
        c.is_some_and(|c| {
            sweep
                .campbell
                .events
                .iter()
                .any(|e| e.step == step.step && e.kind == kind && e.curves.contains(&c))
        })
    };
    let font = FontId::proportional((cell * 0.45).clamp(7.0, 12.0));
    for (i, row) in step.matrix.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let r = Rect::from_min_size(
                grid.min + vec2(j as f32 * cell, i as f32 * cell),
                vec2(cell, cell),
            );
            p.rect_filled(r.shrink(0.5), 0.0, heat(*v));
            let matched = step.row_curves[i].is_some()
                && step.row_curves[i] == step.col_curves.get(j).copied().flatten();
            if matched {
                p.rect_stroke(
                    r.shrink(1.0),
                    0.0,
                    Stroke::new(2.0, Color32::from_rgb(230, 120, 0)),
                    egui::StrokeKind::Inside,
                );
            }
        }
        let label = step.row_curves[i].map_or("–".to_owned(), |c| format!("c{c}"));
        let color = if flagged(step.row_curves[i], EventKind::Failed) {
            Color32::RED
        } else if flagged(step.row_curves[i], EventKind::Switched) {
            Color32::from_rgb(160, 0, 160)
        } else {
            text
        };
        p.text(
            pos2(grid.left() - 4.0, grid.top() + (i as f32 + 0.5) * cell),
            Align2::RIGHT_CENTER,
            label,
            font.clone(),
            color,
        );
    }
    for (j, c) in step.col_curves.iter().enumerate() {
        let label = c.map_or("–".to_owned(), |c| format!("c{c}"));
        p.text(
            pos2(grid.left() + (j as f32 + 0.5) * cell, grid.top() - 3.0),
            Align2::CENTER_BOTTOM,
            label,
            font.clone(),
            text,
        );
    }
    // Colour bar and flags legend.
    let bar = Rect::from_min_size(
        pos2(grid.right() + 20.0, grid.top()),
        vec2(14.0, grid.height().max(40.0)),
    );
    colour_bar(
        &p,
        bar,
        &[(1.0, "1".into()), (0.0, "0".into())],
        &font,
        text,
    );
    p.text(
        bar.left_bottom() + vec2(0.0, 4.0),
        Align2::LEFT_TOP,
        "outlined: matched",
        font.clone(),
        Color32::from_rgb(230, 120, 0),
    );
    if let Some(h) = response.hover_pos()
        && grid.contains(h)
    {
        let j = ((h.x - grid.left()) / cell) as usize;
        let i = ((h.y - grid.top()) / cell) as usize;
        if let Some(v) = step.matrix.get(i).and_then(|r| r.get(j)) {
            response.on_hover_text_at_pointer(format!("N[{i}][{j}] = {v:.4}"));
        }
    }
}

/// A vertical colour bar of [`heat`] over `bar` (0 at the bottom, 1 at the top), with each
/// tick (a position in [0, 1] and its label) written right of the bar.
fn colour_bar(p: &egui::Painter, bar: Rect, ticks: &[(f32, String)], font: &FontId, text: Color32) {
    for s in 0..32 {
        let t0 = s as f32 / 32.0;
        let r = Rect::from_min_max(
            pos2(bar.left(), bar.bottom() - (t0 + 1.0 / 32.0) * bar.height()),
            pos2(bar.right(), bar.bottom() - t0 * bar.height()),
        );
        p.rect_filled(r, 0.0, heat(t0 as f64 + 0.5 / 32.0));
    }
    for (t, label) in ticks {
        let align = if *t >= 1.0 {
            Align2::LEFT_TOP
        } else if *t <= 0.0 {
            Align2::LEFT_BOTTOM
        } else {
            Align2::LEFT_CENTER
        };
        p.text(
            pos2(bar.right() + 4.0, bar.bottom() - t * bar.height()),
            align,
            label,
            font.clone(),
            text,
        );
    }
}

/// Bode plot of the unbalance response at the sweep's probe: amplitude (top half of the rect
/// it returns) and phase (bottom half) against speed, with the API 684 peaks marked by their
/// amplification factor.
pub fn bode(
    ui: &mut Ui,
    sweep: &Sweep,
    unit: SpeedUnit,
    refined: Option<&[whirl_solver::analysis::response::Peak]>,
) -> Rect {
    let (rect, response) = ui.allocate_exact_size(fill_size(ui), Sense::hover());
    let (Some(resp), Some(probe)) = (&sweep.response, sweep.probe) else {
        no_unbalance(ui, rect);
        return rect;
    };
    let (amp, phase) = resp.probe(probe);
    let name = format!(
        "{}:{}",
        sweep.model.nodes[probe.node].name,
        probe.dir_name()
    );
    let x0 = unit.from_rad_s(resp.axis.first().copied().unwrap_or(0.0));
    let x1 = unit
        .from_rad_s(resp.axis.last().copied().unwrap_or(1.0))
        .max(x0 + 1e-9);
    let top = Rect::from_min_max(rect.min, pos2(rect.right(), rect.center().y));
    let bottom = Rect::from_min_max(pos2(rect.left(), rect.center().y), rect.max);
    let amax = amp.iter().copied().fold(0.0, f64::max).max(1e-30);
    let (k, lu) = length_unit(amax);
    let ax = Axes {
        rect: plot_area(top),
        x: (x0, x1),
        y: (0.0, 1.1 * amax * k),
    };
    ax.frame(
        ui,
        &format!("Unbalance response at {name}{}", linear_only(&sweep.model)),
        "",
        &format!("amplitude ({lu})"),
    );
    // A little beyond ±180°: a lag of half a turn is drawn inside the frame, not on its line.
    let px = Axes {
        rect: plot_area(bottom),
        x: (x0, x1),
        y: (-195.0, 195.0),
    };
    px.frame_with(
        ui,
        "",
        &format!("Speed ({})", unit_label(unit)),
        "phase (°)",
        Some(&[-180.0, -90.0, 0.0, 90.0, 180.0]),
        None,
    );
    let p = ui.painter_at(rect);
    // Where the rotor is unstable a steady response is not what it does: shaded, and said so.
    let unstable = whirl_solver::analysis::unstable_ranges(&sweep.campbell);
    for &(a, b) in &unstable {
        let (a, b) = (unit.from_rad_s(a).max(x0), unit.from_rad_s(b).min(x1));
        if b <= a {
            continue;
        }
        for axes in [&ax, &px] {
            let r = Rect::from_min_max(
                pos2(axes.to_screen(a, 0.0).x, axes.rect.top()),
                pos2(axes.to_screen(b, 0.0).x, axes.rect.bottom()),
            );
            p.rect_filled(r, 0.0, Color32::from_rgba_unmultiplied(220, 60, 40, 28));
        }
        p.text(
            pos2(ax.to_screen(a, 0.0).x + 4.0, ax.rect.top() + 4.0),
            Align2::LEFT_TOP,
            format!(
                "unstable from {:.0} {}: the steady response is not reached",
                a,
                unit_label(unit)
            ),
            FontId::proportional(11.0),
            Color32::from_rgb(170, 40, 30),
        );
    }
    let blue = palette::egui(palette::FORWARD);
    for i in 1..resp.axis.len() {
        let (s0, s1) = (
            unit.from_rad_s(resp.axis[i - 1]),
            unit.from_rad_s(resp.axis[i]),
        );
        p.line_segment(
            [
                ax.to_screen(s0, amp[i - 1] * k),
                ax.to_screen(s1, amp[i] * k),
            ],
            Stroke::new(2.0, blue),
        );
        let (d0, d1) = (lag_degrees(phase[i - 1]), lag_degrees(phase[i]));
        if (d1 - d0).abs() < 180.0 {
            p.line_segment(
                [px.to_screen(s0, d0), px.to_screen(s1, d1)],
                Stroke::new(2.0, blue),
            );
        }
    }
    let sampled;
    let list = match refined {
        Some(list) => list,
        None => {
            sampled = whirl_solver::analysis::response::peaks(&resp.axis, &amp, None);
            &sampled[..]
        }
    };
    for pk in list {
        // An undamped resonance has no finite peak: marked at the top of the plot, at its
        // speed, with neither an amplification factor nor a half-power band.
        let y_top = ax.y.1 - 0.04 * (ax.y.1 - ax.y.0);
        let shown = if pk.unbounded {
            y_top
        } else {
            pk.amplitude * k
        };
        let at = ax.to_screen(unit.from_rad_s(pk.speed), shown);
        p.circle_stroke(at, 5.0, Stroke::new(1.5, Color32::BLACK));
        let af = if pk.unbounded {
            "unbounded (undamped)".to_owned()
        } else {
            format!("AF {:.1}", pk.amplification_factor)
        };
        p.text(
            at + vec2(6.0, if pk.unbounded { 4.0 } else { -4.0 }),
            if pk.unbounded {
                Align2::LEFT_TOP
            } else {
                Align2::LEFT_BOTTOM
            },
            format!(
                "{:.0} {} · {af}",
                unit.from_rad_s(pk.speed),
                unit_label(unit),
            ),
            FontId::proportional(11.0),
            Color32::BLACK,
        );
        if pk.unbounded {
            continue;
        }
        let (a, b) = pk.half_power;
        let y = pk.amplitude * k / std::f64::consts::SQRT_2;
        p.line_segment(
            [
                ax.to_screen(unit.from_rad_s(a), y),
                ax.to_screen(unit.from_rad_s(b), y),
            ],
            Stroke::new(1.0, Color32::from_gray(90)),
        );
    }
    if let Some(h) = response.hover_pos()
        && ax.rect.contains(h)
    {
        let (x, _) = ax.from_screen(h);
        let i = nearest_index(&resp.axis, unit.to_rad_s(x));
        let w = resp.axis[i];
        let note = if unstable.iter().any(|&(a, b)| a <= w && w <= b) {
            " (unstable here)"
        } else {
            ""
        };
        response.on_hover_text_at_pointer(format!(
            "{:.1} {}: {} {lu}, {:.1}°{note}",
            unit.from_rad_s(w),
            unit_label(unit),
            significant(amp[i] * k, 4),
            lag_degrees(phase[i])
        ));
    }
    rect
}

fn nearest_index(xs: &[f64], x: f64) -> usize {
    xs.iter()
        .enumerate()
        .min_by(|a, b| (a.1 - x).abs().total_cmp(&(b.1 - x).abs()))
        .map_or(0, |(i, _)| i)
}

/// The unbalance response, the index of the speed nearest `speed` and its first harmonic; says
/// so in `rect` when the model has no unbalance.
fn response_at<'a>(
    ui: &Ui,
    rect: Rect,
    sweep: &'a Sweep,
    speed: f64,
) -> Option<(&'a Response, usize, &'a Harmonic)> {
    let Some(resp) = &sweep.response else {
        no_unbalance(ui, rect);
        return None;
    };
    let i = nearest_index(&resp.axis, speed);
    let h = resp.harmonics.get(i).and_then(|hs| hs.first())?;
    Some((resp, i, h))
}

fn no_unbalance(ui: &Ui, rect: Rect) {
    centred_message(
        ui,
        rect,
        "The model has no unbalance: add one in the editor (Unbalances).",
    );
}

/// Why a view has nothing to draw, in the middle of its rect.
fn centred_message(ui: &Ui, rect: Rect, text: &str) {
    ui.painter().text(
        rect.center(),
        Align2::CENTER_CENTER,
        text,
        FontId::proportional(13.0),
        Color32::from_gray(60),
    );
}

/// Polar plot of the unbalance response at the probe: the tip of the complex amplitude traced
/// over the speed range, with speed labels along it.
pub fn polar(ui: &mut Ui, sweep: &Sweep, unit: SpeedUnit) {
    let (rect, _) = ui.allocate_exact_size(fill_size(ui), Sense::hover());
    let (Some(resp), Some(probe)) = (&sweep.response, sweep.probe) else {
        no_unbalance(ui, rect);
        return;
    };
    let (amp, phase) = resp.probe(probe);
    let peak = amp.iter().copied().fold(0.0, f64::max).max(1e-30);
    let (k, lu) = length_unit(peak);
    let amax = peak * k * 1.1;
    let area = plot_area(rect);
    let side = area.width().min(area.height());
    let sq = Rect::from_center_size(area.center(), vec2(side, side));
    let ax = Axes {
        rect: sq,
        x: (-amax, amax),
        y: (-amax, amax),
    };
    let name = format!(
        "{}:{}",
        sweep.model.nodes[probe.node].name,
        probe.dir_name()
    );
    let p = ui.painter_at(rect);
    p.text(
        pos2(rect.center().x, rect.top() + 6.0),
        Align2::CENTER_TOP,
        format!(
            "Polar plot at {name} ({lu}; phase φ of a·cos(Ωt + φ); points labelled in {}){}",
            unit_label(unit),
            linear_only(&sweep.model)
        ),
        FontId::proportional(14.0),
        Color32::from_gray(40),
    );
    let mut labels = Labels::new(rect.shrink(2.0));
    // Rings at round amplitudes up to the largest.
    for v in nice_ticks(0.0, amax / 1.1, 4)
        .into_iter()
        .filter(|&v| v > 0.0 && v <= amax)
    {
        p.circle_stroke(
            ax.to_screen(0.0, 0.0),
            (v / amax) as f32 * side / 2.0,
            Stroke::new(1.0, Color32::from_gray(220)),
        );
        let tick = p.layout_no_wrap(
            fmt_tick(v),
            FontId::proportional(10.0),
            Color32::from_gray(110),
        );
        let r = Align2::LEFT_BOTTOM.anchor_size(ax.to_screen(0.0, v), tick.size());
        labels.take(r);
        p.galley(r.min, tick, Color32::from_gray(110));
    }
    p.line_segment(
        [ax.to_screen(-amax, 0.0), ax.to_screen(amax, 0.0)],
        Stroke::new(1.0, Color32::from_gray(160)),
    );
    p.line_segment(
        [ax.to_screen(0.0, -amax), ax.to_screen(0.0, amax)],
        Stroke::new(1.0, Color32::from_gray(160)),
    );
    // The phase φ of x = a·cos(Ωt + φ) at the axes' ends, anticlockwise from the right.
    for (text, (x, y), align) in [
        ("0°", (amax, 0.0), Align2::RIGHT_BOTTOM),
        ("90°", (0.0, amax), Align2::LEFT_TOP),
        ("±180°", (-amax, 0.0), Align2::LEFT_BOTTOM),
        ("−90°", (0.0, -amax), Align2::LEFT_BOTTOM),
    ] {
        let g = p.layout_no_wrap(
            text.to_owned(),
            FontId::proportional(11.0),
            Color32::from_gray(90),
        );
        let r = align.anchor_size(ax.to_screen(x, y) + vec2(3.0, -2.0), g.size());
        labels.take(r);
        p.galley(r.min, g, Color32::from_gray(90));
    }
    let pts: Vec<Pos2> = amp
        .iter()
        .zip(&phase)
        .map(|(a, ph)| ax.to_screen(a * k * ph.cos(), a * k * ph.sin()))
        .collect();
    // Blue at the first speed to red at the last, by speed (the samples crowd at the peaks).
    let (s0, s1) = (
        resp.axis.first().copied().unwrap_or(0.0),
        resp.axis.last().copied().unwrap_or(1.0),
    );
    for (i, w) in pts.windows(2).enumerate() {
        let t = ((resp.axis[i] - s0) / (s1 - s0).max(f64::MIN_POSITIVE)).clamp(0.0, 1.0) as f32;
        let c = Color32::from_rgb(
            (40.0 + 200.0 * t) as u8,
            (100.0 * (1.0 - t) + 40.0) as u8,
            (220.0 * (1.0 - t)) as u8,
        );
        p.line_segment([w[0], w[1]], Stroke::new(2.0, c));
    }
    // Speed labels beside their points, no two dots closer than 36 px and no label over
    // another or over a tick.
    let mut last: Option<Pos2> = None;
    for (&pt, &speed) in pts.iter().zip(&resp.axis) {
        if last.is_some_and(|q| q.distance(pt) < 36.0) {
            continue;
        }
        let text = p.layout_no_wrap(
            format!("{:.0}", unit.from_rad_s(speed)),
            FontId::proportional(10.0),
            Color32::from_gray(40),
        );
        let Some((r, _)) = labels.place_near(pt, text.size(), 1) else {
            continue;
        };
        last = Some(pt);
        labels.take(Rect::from_center_size(pt, vec2(6.0, 6.0)));
        p.circle_filled(pt, 2.5, Color32::BLACK);
        p.galley(r.min, text, Color32::from_gray(40));
    }
}

/// The orbits of every rotor node in the unbalance response at speed `speed` (rad/s): ellipses
/// in each rotor's (a, b) plane on a common scale, coloured by their sense, with the rotor's
/// position at animation phase `phase` (ωt, rad) and a fading trail behind it.
pub fn orbits(ui: &mut Ui, sweep: &Sweep, speed: f64, unit: SpeedUnit, phase: f64) {
    let (rect, _) = ui.allocate_exact_size(fill_size(ui), Sense::hover());
    let Some((resp, i, h)) = response_at(ui, rect, sweep, speed) else {
        return;
    };
    let model = &sweep.model;
    let nodes: Vec<(usize, usize)> = model
        .rotors
        .iter()
        .enumerate()
        .flat_map(|(r, rot)| rot.nodes.iter().map(move |&n| (r, n)))
        .collect();
    let p = ui.painter_at(rect);
    let major = |r: usize, n: usize| {
        whirl_solver::analysis::response::orbit(&h.q, n, &model.rotors[r].frame).0
    };
    let rmax = nodes
        .iter()
        .map(|&(r, n)| major(r, n))
        .fold(0.0, f64::max)
        .max(1e-30);
    let (ks, lu) = length_unit(rmax);
    p.text(
        pos2(rect.center().x, rect.top() + 6.0),
        Align2::CENTER_TOP,
        format!(
            "Unbalance orbits at {:.0} {} (common scale: the grey circle is {} {lu}){}",
            unit.from_rad_s(resp.axis[i]),
            unit_label(unit),
            significant(rmax * ks, 3),
            linear_only(model)
        ),
        FontId::proportional(14.0),
        Color32::from_gray(40),
    );
    if nodes.is_empty() {
        return;
    }
    let cols = (nodes.len() as f32).sqrt().ceil() as usize;
    let rows = nodes.len().div_ceil(cols);
    let area = Rect::from_min_max(rect.min + vec2(8.0, 28.0), rect.max - vec2(8.0, 8.0));
    let cw = area.width() / cols as f32;
    let ch = area.height() / rows as f32;
    let radius = 0.42 * cw.min(ch);
    for (k, &(r, n)) in nodes.iter().enumerate() {
        let c = area.min
            + vec2(
                (k % cols) as f32 * cw + cw / 2.0,
                (k / cols) as f32 * ch + ch / 2.0,
            );
        let frame = &model.rotors[r].frame;
        let at = |v: [f64; 3]| {
            (0..3).fold(whirl_solver::c64::new(0.0, 0.0), |s, d| {
                s + h.q[n * 6 + d] * v[d]
            })
        };
        let (za, zb) = (at(frame.a), at(frame.b));
        let (_, _, forward) = whirl_solver::analysis::response::orbit(&h.q, n, frame);
        let color = palette::egui(if forward {
            palette::FORWARD
        } else {
            palette::BACKWARD
        });
        let pt = |t: f64| {
            let (s, co) = t.sin_cos();
            let x = (za.re * co - za.im * s) / rmax;
            let y = (zb.re * co - zb.im * s) / rmax;
            c + vec2(x as f32 * radius, -y as f32 * radius)
        };
        p.circle_stroke(c, radius, Stroke::new(1.0, Color32::from_gray(225)));
        let pts: Vec<Pos2> = (0..=64)
            .map(|j| pt(std::f64::consts::TAU * j as f64 / 64.0))
            .collect();
        p.add(Shape::line(
            pts,
            Stroke::new(1.2, color.gamma_multiply(0.6)),
        ));
        // The rotor's position at this phase of the animation, with a fading trail behind it
        // that shows the sense of travel.
        let trail = 24;
        for j in 0..trail {
            let t0 = phase - 0.5 * std::f64::consts::PI * (j + 1) as f64 / trail as f64;
            let t1 = phase - 0.5 * std::f64::consts::PI * j as f64 / trail as f64;
            let fade = 1.0 - j as f32 / trail as f32;
            p.line_segment(
                [pt(t0), pt(t1)],
                Stroke::new(1.0 + 2.5 * fade, color.gamma_multiply(fade)),
            );
        }
        p.circle_filled(pt(phase), 4.0, color);
        p.text(
            c + vec2(0.0, radius + 2.0),
            Align2::CENTER_TOP,
            format!(
                "{} · {} {lu}",
                model.nodes[n].name,
                significant(major(r, n) * ks, 3)
            ),
            FontId::proportional(10.0),
            Color32::from_gray(40),
        );
    }
}

/// What the title of a linear response view adds on a model with nonlinear elements (cubic
/// or tabled bearing springs, rubs, squeeze films, cracks), which the synchronous response
/// leaves out: on `jeffcott_rub.toml` its peak is twice the rub clearance, where the harmonic
/// balance (the HB tab) stops at the contact.
fn linear_only(model: &whirl_solver::model::FeModel) -> &'static str {
    let nonlinear = model
        .bearings
        .iter()
        .any(|b| b.cubic.is_some() || b.force_table.is_some())
        || !model.rubs.is_empty()
        || !model.squeeze_films.is_empty()
        || !model.cracks.is_empty();
    if nonlinear {
        " — linear: nonlinear elements left out (HB tab has them)"
    } else {
        ""
    }
}

/// The factor from metres and the name of the unit a displacement of largest size `max` (m)
/// reads best in: µm below 1 mm, mm from there (a 60 000 µm axis reads as 60 mm).
pub fn length_unit(max: f64) -> (f64, &'static str) {
    if max < 1e-3 {
        (1e6, "µm")
    } else {
        (1e3, "mm")
    }
}

/// A phase in degrees in [−180°, 180°), so that a phase lag of exactly half a turn (an
/// undamped rotor above its critical speed) reads −180°, below the axis's zero like the lags of
/// damped rotors, not +180° on the top frame line.
fn lag_degrees(phase: f64) -> f64 {
    let d = phase.to_degrees();
    if d >= 180.0 - 1e-9 { d - 360.0 } else { d }
}

/// `x` with `digits` significant figures in fixed notation (no exponent), without a minus
/// sign on a value that rounds to zero.
pub fn significant(x: f64, digits: usize) -> String {
    if !x.is_finite() || x == 0.0 {
        return fixed(x, 0);
    }
    let magnitude = x.abs().log10().floor() as i64;
    let decimals = (digits as i64 - 1 - magnitude).clamp(0, 12) as usize;
    fixed(x, decimals)
}

/// The run-up waterfall: the spectrum of the probe in windows along the run-up, as a heat map
/// of speed against frequency, with the 0.5X, 1X, 2X and 3X lines.
pub fn waterfall(ui: &mut Ui, ex: &crate::worker::Extras, unit: SpeedUnit) {
    let (rect, response) = ui.allocate_exact_size(fill_size(ui), Sense::hover());
    let Some((speeds, freqs, amps)) = &ex.waterfall else {
        no_unbalance(ui, rect);
        return;
    };
    if speeds.len() < 2 || freqs.is_empty() {
        return;
    }
    let fu = freq_label(unit);
    let first = cell_edges(speeds, 0);
    let last = cell_edges(speeds, speeds.len() - 1);
    let ax = Axes {
        rect: plot_area(rect),
        x: (unit.from_rad_s(first.0), unit.from_rad_s(last.1)),
        y: (0.0, unit.from_rad_s(*freqs.last().expect("one"))),
    };
    let name = ex.probe.map_or(String::new(), |p| {
        format!("{}:{}", ex.model.nodes[p.node].name, p.dir_name())
    });
    ax.frame(
        ui,
        &format!("Run-up waterfall at {name}"),
        &format!("Speed ({})", unit_label(unit)),
        &format!("Frequency ({fu})"),
    );
    let p = ui.painter_at(ax.rect);
    let amax = amps
        .iter()
        .flatten()
        .copied()
        .fold(0.0, f64::max)
        .max(1e-300);
    let (k, lu) = length_unit(amax);
    for (i, row) in amps.iter().enumerate() {
        for (j, a) in row.iter().enumerate() {
            // Half a pixel more each way: no seams between cells.
            let r = waterfall_cell(&ax, unit, speeds, freqs, i, j).expand(0.25);
            // Square root: the weaker harmonics stay visible.
            p.rect_filled(r, 0.0, heat((a / amax).sqrt()));
        }
    }
    let order = Color32::from_rgb(230, 120, 0);
    // The frequency axis reaches 3X: sub-synchronous whirl (oil whirl near 0.5X) and the
    // harmonics of a nonlinear response (3X of cubic springs) have their lines too.
    for n in [0.5, 1.0, 2.0, 3.0] {
        p.line_segment(
            [
                ax.to_screen(ax.x.0, n * ax.x.0),
                ax.to_screen(ax.x.1, n * ax.x.1),
            ],
            Stroke::new(1.0, order),
        );
        let end = (ax.y.1 / n).min(ax.x.1);
        p.text(
            ax.to_screen(end, n * end) + vec2(-4.0, 4.0),
            Align2::RIGHT_TOP,
            format!("{}X", fmt_tick(n)),
            FontId::proportional(12.0),
            order,
        );
    }
    // The amplitude scale (the colours follow its square root), top left: high frequencies at
    // low speeds, above the order lines.
    let font = FontId::proportional(11.0);
    let bar = Rect::from_min_size(
        pos2(ax.rect.left() + 12.0, ax.rect.top() + 22.0),
        vec2(12.0, (0.4 * ax.rect.height()).clamp(30.0, 140.0)),
    );
    p.rect_filled(
        Rect::from_min_max(bar.min - vec2(6.0, 18.0), bar.max + vec2(62.0, 6.0)),
        3.0,
        Color32::from_rgba_unmultiplied(255, 255, 255, 220),
    );
    p.text(
        bar.left_top() - vec2(0.0, 4.0),
        Align2::LEFT_BOTTOM,
        lu,
        font.clone(),
        Color32::from_gray(40),
    );
    let ticks: Vec<(f32, String)> = [1.0f32, 0.5, 0.0]
        .iter()
        .map(|&t| (t, fmt_tick(amax * k * (t * t) as f64)))
        .collect();
    colour_bar(&p, bar, &ticks, &font, Color32::from_gray(40));
    if let Some(h) = response.hover_pos()
        && ax.rect.contains(h)
    {
        let (sx, fy) = ax.from_screen(h);
        let (i, j) = (
            nearest_index(speeds, unit.to_rad_s(sx)),
            nearest_index(freqs, unit.to_rad_s(fy)),
        );
        response.on_hover_text_at_pointer(format!(
            "{:.0} {} · {:.1} {fu}: {} {lu}",
            unit.from_rad_s(speeds[i]),
            unit_label(unit),
            unit.from_rad_s(freqs[j]),
            significant(amps[i][j] * k, 4)
        ));
    }
}

/// The lower and upper edges of cell `i` along sorted centres `c`: halfway to each neighbour,
/// as far beyond the first and last centres as their neighbours are.
fn cell_edges(c: &[f64], i: usize) -> (f64, f64) {
    let n = c.len();
    if n < 2 {
        return (c[i] - 0.5, c[i] + 0.5);
    }
    let lo = if i == 0 {
        c[0] - 0.5 * (c[1] - c[0])
    } else {
        0.5 * (c[i - 1] + c[i])
    };
    let hi = if i + 1 == n {
        c[n - 1] + 0.5 * (c[n - 1] - c[n - 2])
    } else {
        0.5 * (c[i] + c[i + 1])
    };
    (lo, hi)
}

/// The screen rectangle of the waterfall cell of window `i` and frequency `j` (rad/s values,
/// axes in `unit`): centred on the window's speed and the bin's frequency.
fn waterfall_cell(
    ax: &Axes,
    unit: SpeedUnit,
    speeds: &[f64],
    freqs: &[f64],
    i: usize,
    j: usize,
) -> Rect {
    let (s0, s1) = cell_edges(speeds, i);
    let (f0, f1) = cell_edges(freqs, j);
    Rect::from_two_pos(
        ax.to_screen(unit.from_rad_s(s0), unit.from_rad_s(f0)),
        ax.to_screen(unit.from_rad_s(s1), unit.from_rad_s(f1)),
    )
}

/// The run-up time history of the probe, with the speed on the right-hand scale.
pub fn history(ui: &mut Ui, ex: &crate::worker::Extras, unit: SpeedUnit) {
    let (rect, _) = ui.allocate_exact_size(fill_size(ui), Sense::hover());
    if ex.t.len() < 2 {
        no_unbalance(ui, rect);
        return;
    }
    let peak = ex
        .history
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-30);
    let (k, lu) = length_unit(peak);
    let amax = peak * k;
    let ax = Axes {
        rect: plot_area(rect),
        x: (0.0, *ex.t.last().expect("two")),
        y: (-1.1 * amax, 1.1 * amax),
    };
    let name = ex.probe.map_or(String::new(), |p| {
        format!("{}:{}", ex.model.nodes[p.node].name, p.dir_name())
    });
    ax.frame(
        ui,
        &format!("Run-up at {name}"),
        "time (s)",
        &format!("displacement ({lu})"),
    );
    let p = ui.painter_at(ax.rect);
    let cols = ax.rect.width().max(1.0) as usize;
    let per = ex.t.len().div_ceil(cols).max(1);
    let blue = palette::egui(palette::FORWARD);
    let trace: Vec<Pos2> = decimated(&ex.t, &ex.history, per)
        .into_iter()
        .map(|(t, x)| ax.to_screen(t, x * k))
        .collect();
    p.add(Shape::line(trace, Stroke::new(1.0, blue)));
    let smax = ex
        .speed
        .iter()
        .fold(0.0f64, |m, s| m.max(s.abs()))
        .max(1e-9);
    let pts: Vec<Pos2> =
        ex.t.iter()
            .zip(&ex.speed)
            .step_by(per)
            .map(|(t, s)| ax.to_screen(*t, -1.1 * amax + 2.2 * amax * s / smax))
            .collect();
    let orange = Color32::from_rgb(230, 120, 0);
    p.add(Shape::line(pts, Stroke::new(1.5, orange)));
    // The speed axis along the right edge: ticks at round speeds, in the trace's colour.
    let text = Color32::from_rgb(200, 100, 0);
    let top = unit.from_rad_s(smax);
    for v in nice_ticks(0.0, top, 5)
        .into_iter()
        .filter(|&v| v >= 0.0 && v <= top * (1.0 + 1e-9))
    {
        let y = ax.to_screen(0.0, -1.1 * amax + 2.2 * amax * v / top).y;
        let x = ax.rect.right();
        p.line_segment([pos2(x - 5.0, y), pos2(x, y)], Stroke::new(1.0, text));
        let align = if y < ax.rect.top() + 10.0 {
            Align2::RIGHT_TOP
        } else if y > ax.rect.bottom() - 10.0 {
            Align2::RIGHT_BOTTOM
        } else {
            Align2::RIGHT_CENTER
        };
        p.text(
            pos2(x - 7.0, y),
            align,
            fmt_tick(v),
            FontId::proportional(10.0),
            text,
        );
    }
    p.text(
        ax.rect.right_top() + vec2(-40.0, 4.0),
        Align2::RIGHT_TOP,
        format!("speed ({}, orange)", unit_label(unit)),
        FontId::proportional(11.0),
        text,
    );
}

/// A trace of (t, x) samples reduced to at most four points per run of `per` samples: the
/// run's first sample, its minimum and maximum in the order they occur, and its last, so that
/// one polyline through them keeps every excursion and stays connected from run to run (a
/// vertical min–max bar per run leaves gaps where the trace is steep, and draws nothing
/// where a run holds one sample).
fn decimated(t: &[f64], x: &[f64], per: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(x.len());
    if per <= 1 {
        return t[..n].iter().copied().zip(x[..n].iter().copied()).collect();
    }
    let mut out = Vec::with_capacity(4 * n.div_ceil(per));
    for start in (0..n).step_by(per) {
        let run = start..(start + per).min(n);
        let (mut lo, mut hi) = (run.start, run.start);
        for i in run.clone() {
            if x[i] < x[lo] {
                lo = i;
            }
            if x[i] > x[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        let mut last = usize::MAX;
        for i in [run.start, a, b, run.end - 1] {
            if i != last {
                out.push((t[i], x[i]));
                last = i;
            }
        }
    }
    out
}

/// Harmonic-balance sweeps up and down: the largest excursion of the probe over a period.
pub fn harmonic(ui: &mut Ui, ex: &crate::worker::Extras, unit: SpeedUnit) {
    let (rect, _) = ui.allocate_exact_size(fill_size(ui), Sense::hover());
    let Some([(su, au, ju), (sd, ad, jd)]) = &ex.harmonic else {
        ui.painter().text(
            rect.center(),
            Align2::CENTER_CENTER,
            "No cubic bearing springs (bearing field `cubic`): the response is linear.",
            FontId::proportional(13.0),
            Color32::from_gray(60),
        );
        return;
    };
    let x0 = su.first().or(sd.first()).copied().unwrap_or(0.0);
    let x1 = su
        .last()
        .or(sd.last())
        .copied()
        .unwrap_or(1.0)
        .max(x0 + 1e-9);
    let peak = au.iter().chain(ad).copied().fold(0.0, f64::max).max(1e-30);
    let (k, lu) = length_unit(peak);
    let amax = peak * k;
    let ax = Axes {
        rect: plot_area(rect),
        x: (unit.from_rad_s(x0), unit.from_rad_s(x1)),
        y: (0.0, 1.1 * amax),
    };
    let name = ex.probe.map_or(String::new(), |p| {
        format!("{}:{}", ex.model.nodes[p.node].name, p.dir_name())
    });
    ax.frame(
        ui,
        &format!("Harmonic balance at {name}: up (blue), down (orange)"),
        &format!("Speed ({})", unit_label(unit)),
        &format!("amplitude ({lu})"),
    );
    let p = ui.painter_at(ax.rect);
    for (s, a, jumps, c, w) in [
        (su, au, ju, palette::egui(palette::FORWARD), 3.0),
        (sd, ad, jd, palette::egui(palette::BACKWARD), 1.8),
    ] {
        // Each branch as a joined line; a jump between two speeds is drawn where it happens,
        // as a step: each side's branch continued along its own slope to the midpoint, and a
        // dashed drop between.
        let at = |i: usize| ax.to_screen(unit.from_rad_s(s[i]), a[i] * k);
        let n = s.len().min(a.len());
        let jumped = |i: usize| i > 0 && i < n && jumps.contains(&(s[i - 1], s[i]));
        // The branch through point `i` and its neighbour `j` (same branch) carried to `x`.
        let along = |i: usize, j: usize, x: f64| {
            let run = s[j] - s[i];
            if run == 0.0 {
                a[i] * k
            } else {
                (a[i] + (a[j] - a[i]) * (x - s[i]) / run) * k
            }
        };
        let mut run: Vec<Pos2> = Vec::new();
        for i in 0..n {
            if jumped(i) {
                let mid_rad = 0.5 * (s[i - 1] + s[i]);
                let mid = unit.from_rad_s(mid_rad);
                let (u, v) = (a[i - 1] * k, a[i] * k);
                let mut y0 = if i >= 2 && !jumped(i - 1) {
                    along(i - 1, i - 2, mid_rad)
                } else {
                    u
                };
                let mut y1 = if i + 1 < n && !jumped(i + 1) {
                    along(i, i + 1, mid_rad)
                } else {
                    v
                };
                // Continued slopes that would cross each other (or go below zero) give way to
                // the levels themselves.
                if (y0 - y1) * (u - v) <= 0.0 || y0 < 0.0 || y1 < 0.0 {
                    (y0, y1) = (u, v);
                }
                run.push(ax.to_screen(mid, y0));
                p.add(Shape::line(std::mem::take(&mut run), Stroke::new(w, c)));
                p.extend(Shape::dashed_line(
                    &[ax.to_screen(mid, y0), ax.to_screen(mid, y1)],
                    Stroke::new(1.5, c),
                    5.0,
                    4.0,
                ));
                run.push(ax.to_screen(mid, y1));
            }
            run.push(at(i));
        }
        p.add(Shape::line(run, Stroke::new(w, c)));
    }
}

/// One set of lines of the undamped critical speed map: a shaft's (or, with one shaft, the
/// model's) critical speeds at each stiffness, in its four shades by rank.
struct UcsSeries<'a> {
    name: Option<String>,
    rotor: Option<usize>,
    table: &'a [Vec<f64>],
    shade: [Color32; 4],
}

impl UcsSeries<'_> {
    fn ranks(&self) -> usize {
        self.table.iter().map(Vec::len).max().unwrap_or(0)
    }
}

/// "1st", "2nd", "3rd", "4th", …, "11th", "12th", "13th", …, "21st".
fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// Labels for the right ends `ends` of a series' critical-speed lines, given as (rank from 0,
/// end point): each line its rank ("3rd"), and lines whose ends lie less than `gap` apart
/// one label for all of them ("1st, 2nd": an isotropic shaft's pair, which the bearings split
/// by little), with the lowest rank's index and the topmost and bottommost of those ends.
fn rank_labels(ends: &[(usize, Pos2)], gap: f32) -> Vec<(String, usize, Pos2, Pos2)> {
    let mut sorted = ends.to_vec();
    sorted.sort_by(|a, b| b.1.y.total_cmp(&a.1.y).then(a.0.cmp(&b.0)));
    let mut groups: Vec<Vec<(usize, Pos2)>> = Vec::new();
    for e in sorted {
        match groups.last_mut() {
            Some(g) if g.last().is_some_and(|l| l.1.y - e.1.y < gap) => g.push(e),
            _ => groups.push(vec![e]),
        }
    }
    groups
        .into_iter()
        .map(|mut g| {
            g.sort_by_key(|e| e.0);
            let top = g.iter().map(|e| e.1).min_by(|a, b| a.y.total_cmp(&b.y));
            let bottom = g.iter().map(|e| e.1).max_by(|a, b| a.y.total_cmp(&b.y));
            let text: Vec<String> = g.iter().map(|e| ordinal(e.0 + 1)).collect();
            (
                text.join(", "),
                g[0].0,
                top.unwrap_or(g[0].1),
                bottom.unwrap_or(g[0].1),
            )
        })
        .collect()
}

/// The undamped critical speed map: the lowest lateral 1X critical speeds against a common
/// isotropic bearing stiffness (log axis, decades), with each bearing's direct stiffnesses
/// against speed laid over it (a constant bearing a vertical line, a tabled one its curve):
/// where a bearing's curve crosses a critical-speed line lies that critical speed of the real
/// machine, as far as the bearings are alike. Each line carries its rank at its right end.
/// Hover for values.
pub fn ucs(ui: &mut Ui, ex: &crate::worker::Extras, unit: SpeedUnit) {
    let (rect, response) = ui.allocate_exact_size(fill_size(ui), Sense::hover());
    let Some(map) = ex
        .ucs
        .as_ref()
        .filter(|m| m.stiffness.len() >= 2 && !m.shafts.is_empty())
    else {
        ui.painter().text(
            rect.center(),
            Align2::CENTER_CENTER,
            "No bearings, no rotor turning at a fixed speed ratio, or too large a model: no \
             undamped critical speed map.",
            FontId::proportional(13.0),
            Color32::from_gray(60),
        );
        return;
    };
    let lg = |k: f64| k.max(f64::MIN_POSITIVE).log10();
    let (k0, k1) = (
        lg(map.stiffness[0]),
        lg(*map.stiffness.last().expect("two")),
    );
    let top = map
        .critical_speeds
        .iter()
        .flatten()
        .copied()
        .fold(0.0, f64::max)
        .max(1e-9);
    // Headroom above the highest line for its rank label (20 px).
    let area = plot_area(rect);
    let headroom = (area.height() / (area.height() - 20.0).max(1.0)).clamp(1.05, 2.0) as f64;
    let ax = Axes {
        rect: area,
        x: (k0, k1.max(k0 + 1e-9)),
        y: (0.0, unit.from_rad_s(headroom * top)),
    };
    let decades: Vec<(f64, String)> = (k0.ceil() as i32..=k1.floor() as i32)
        .map(|e| (e as f64, format!("1e{e}")))
        .collect();
    ax.frame_with(
        ui,
        "Undamped critical speed map",
        "bearing stiffness (N/m)",
        &format!("critical speed ({})", unit_label(unit)),
        None,
        Some(&decades),
    );
    let p = ui.painter_at(ax.rect);
    // The sweep's top speed, for scale, where it lies inside.
    if let Some(&t) = ex.settings.speeds.last().filter(|&&t| t < headroom * top) {
        let y = ax.to_screen(k0, unit.from_rad_s(t)).y;
        p.extend(Shape::dashed_line(
            &[pos2(ax.rect.left(), y), pos2(ax.rect.right(), y)],
            Stroke::new(1.0, Color32::from_gray(150)),
            6.0,
            4.0,
        ));
    }
    // The critical speeds, one line per rank (1st, 2nd, …) where every stiffness has one; with
    // several shafts, each shaft's own (at its own 1X) in its own shades.
    let shades = [
        [
            (30, 60, 150),
            (40, 110, 190),
            (70, 150, 210),
            (110, 180, 225),
        ],
        [
            (110, 30, 30),
            (170, 60, 50),
            (205, 100, 80),
            (225, 145, 120),
        ],
        [(40, 40, 40), (90, 90, 90), (130, 130, 130), (165, 165, 165)],
    ];
    // Per shaft (a rotor with no 1X has no lines, and its bearings circle none).
    let series: Vec<UcsSeries> = if map.per_shaft() {
        map.shafts
            .iter()
            .enumerate()
            .map(|(i, s)| UcsSeries {
                name: Some(format!("{} shaft ({}X)", s.name, fmt_tick(s.order))),
                rotor: Some(s.rotor),
                table: &s.critical_speeds,
                shade: shades[i % shades.len()].map(|(r, g, b)| Color32::from_rgb(r, g, b)),
            })
            .collect()
    } else {
        vec![UcsSeries {
            name: None,
            rotor: None,
            table: &map.critical_speeds,
            shade: shades[0].map(|(r, g, b)| Color32::from_rgb(r, g, b)),
        }]
    };
    // Each line's rank at its right end (lines ending close together share a label), placed
    // clear of the others' labels.
    let mut rank_room = Labels::new(ax.rect.shrink(2.0));
    let font = FontId::proportional(11.0);
    for sr in &series {
        let mut ends = Vec::new();
        for r in 0..sr.ranks() {
            let pts: Vec<Pos2> = map
                .stiffness
                .iter()
                .zip(sr.table)
                .filter_map(|(&k, cs)| cs.get(r).map(|&w| ax.to_screen(lg(k), unit.from_rad_s(w))))
                .collect();
            if let Some(&end) = pts.last() {
                ends.push((r, end));
            }
            p.add(Shape::line(pts, Stroke::new(2.0, sr.shade[r % 4])));
        }
        // Lines closer than a label's height share it, so that a label never lies across
        // another line.
        for (text, r, top, bottom) in rank_labels(&ends, 16.0) {
            let color = sr.shade[r % 4];
            let galley = p.layout_no_wrap(text, font.clone(), color);
            if let Some(at) = rank_room.place_line_label(top, bottom, galley.size()) {
                p.galley(at.min, galley, color);
            }
        }
    }
    // Where a series' critical speed lies at stiffness k (log-linear between the map's
    // stiffnesses).
    let at_k = |table: &[Vec<f64>], r: usize, k: f64| -> Option<f64> {
        let x = lg(k);
        map.stiffness
            .windows(2)
            .zip(table.windows(2))
            .find_map(|(ks, cs)| {
                let (a, b) = (lg(ks[0]), lg(ks[1]));
                let (&wa, &wb) = (cs[0].get(r)?, cs[1].get(r)?);
                (a <= x && x <= b).then(|| wa + (wb - wa) * (x - a) / (b - a))
            })
    };
    // The bearings: k_xx solid, k_yy dashed where it differs.
    let palette_b = [
        Color32::from_rgb(220, 110, 20),
        Color32::from_rgb(40, 150, 60),
        Color32::from_rgb(170, 50, 150),
        Color32::from_rgb(150, 110, 40),
    ];
    // Constant bearings' vertical lines, by pixel column: where several bearings have the same
    // stiffness (both of 5.9.1's), their lines share one column and are drawn in turns of
    // their colours, so none hides another.
    let column = |b: &whirl_solver::analysis::BearingCurve, dashed: bool| {
        let ks = if dashed { &b.kyy } else { &b.kxx };
        (b.speeds.len() <= 1 && !(dashed && b.kyy == b.kxx))
            .then(|| {
                ks.first()
                    .map(|&k| ax.to_screen(lg(k), 0.0).x.round() as i64)
            })
            .flatten()
    };
    let columns: Vec<i64> = map
        .bearings
        .iter()
        .flat_map(|b| [column(b, false), column(b, true)])
        .flatten()
        .collect();
    let mut drawn: Vec<i64> = Vec::new();
    let mut names = Vec::new();
    for (i, b) in map.bearings.iter().enumerate() {
        let c = palette_b[i % palette_b.len()];
        for (ks, dashed) in [(&b.kxx, false), (&b.kyy, true)] {
            if dashed && b.kyy == b.kxx {
                continue;
            }
            let shared = column(b, dashed).map(|x| {
                let turn = drawn.iter().filter(|&&d| d == x).count();
                drawn.push(x);
                (turn, columns.iter().filter(|&&d| d == x).count())
            });
            let pts: Vec<Pos2> = if b.speeds.len() <= 1 {
                let k = lg(ks.first().copied().unwrap_or(0.0));
                vec![ax.to_screen(k, ax.y.0), ax.to_screen(k, ax.y.1)]
            } else {
                b.speeds
                    .iter()
                    .zip(ks.iter())
                    .map(|(&w, &k)| ax.to_screen(lg(k), unit.from_rad_s(w)))
                    .collect()
            };
            match shared {
                Some((turn, of)) if of > 1 => {
                    const DASH: f32 = 8.0;
                    p.extend(Shape::dashed_line_with_offset(
                        &pts,
                        Stroke::new(1.5, c),
                        &[DASH],
                        &[DASH * (of - 1) as f32],
                        DASH * ((of - turn) % of) as f32,
                    ));
                }
                _ if dashed => {
                    p.extend(Shape::dashed_line(&pts, Stroke::new(1.5, c), 6.0, 4.0));
                }
                _ => {
                    p.add(Shape::line(pts, Stroke::new(1.5, c)));
                }
            }
            // A constant bearing: its crossings of its own shaft's critical-speed lines,
            // circled.
            if b.speeds.len() <= 1
                && let Some(&k) = ks.first()
            {
                for sr in series
                    .iter()
                    .filter(|sr| sr.rotor.is_none_or(|r| r == b.rotor))
                {
                    for r in 0..sr.ranks() {
                        if let Some(w) = at_k(sr.table, r, k) {
                            let pt = ax.to_screen(lg(k), unit.from_rad_s(w));
                            p.circle_stroke(pt, 4.5, Stroke::new(1.5, Color32::from_gray(20)));
                        }
                    }
                }
            }
        }
        let what = if b.speeds.len() <= 1 {
            let (kx, ky) = (b.kxx.first().copied(), b.kyy.first().copied());
            match (kx, ky) {
                (Some(x), Some(y)) if x == y => format!("{} · k {x:.2e} N/m", b.name),
                (Some(x), Some(y)) => format!("{} · k_xx {x:.2e}, k_yy {y:.2e} N/m", b.name),
                _ => b.name.clone(),
            }
        } else {
            format!("{} · speed table", b.name)
        };
        names.push((what, c));
    }
    // Key: the shafts (where several) and the bearings in their colours, top left (k_yy dashed
    // where it differs from k_xx).
    let shafts_key = series
        .iter()
        .filter_map(|sr| sr.name.clone().map(|n| (n, sr.shade[0])));
    let names: Vec<(String, Color32)> = shafts_key.chain(names).collect();
    let mut y = ax.rect.top() + 6.0;
    for (name, c) in names.iter().take(8) {
        p.text(
            pos2(ax.rect.left() + 8.0, y),
            Align2::LEFT_TOP,
            name,
            FontId::proportional(11.0),
            *c,
        );
        y += 14.0;
    }
    if let Some(h) = response.hover_pos()
        && ax.rect.contains(h)
    {
        let (lk, w) = ax.from_screen(h);
        let k = 10f64.powf(lk);
        // The nearest stiffness of the map, and its critical speeds.
        let i = (0..map.stiffness.len())
            .min_by(|&a, &b| {
                (lg(map.stiffness[a]) - lk)
                    .abs()
                    .total_cmp(&(lg(map.stiffness[b]) - lk).abs())
            })
            .unwrap_or(0);
        let lists: Vec<String> = series
            .iter()
            .map(|sr| {
                let list: Vec<String> = sr.table[i]
                    .iter()
                    .map(|&c| format!("{:.0}", unit.from_rad_s(c)))
                    .collect();
                match &sr.name {
                    Some(n) => format!("{n}: {}", list.join(", ")),
                    None => list.join(", "),
                }
            })
            .collect();
        let tip = format!(
            "k = {k:.3e} N/m, {w:.0} {u}\nat k = {:.3e} N/m ({u}): {}",
            map.stiffness[i],
            lists.join("\n"),
            u = unit_label(unit)
        );
        response.on_hover_text_at_pointer(tip);
    }
}

/// The deflected shape of the unbalance response at a speed: along each rotor's axis, the
/// orbit's semi-major axis (the envelope, ±) and the a and b displacements at the instant the
/// reference rotor's angle is zero, with the bearings and disks marked. Hover for values.
pub fn shape(ui: &mut Ui, sweep: &Sweep, speed: f64, unit: SpeedUnit) {
    let (rect, response) = ui.allocate_exact_size(fill_size(ui), Sense::hover());
    let Some((resp, i, h)) = response_at(ui, rect, sweep, speed) else {
        return;
    };
    let model = &sweep.model;
    // Per rotor: (axial position, semi-major axis, Re a, Re b) at its nodes in axial order.
    let mut lines: Vec<Vec<(f64, f64, f64, f64)>> = Vec::new();
    for rot in &model.rotors {
        let f = &rot.frame;
        let mut pts: Vec<(f64, f64, f64, f64)> = rot
            .nodes
            .iter()
            .map(|&n| {
                let pos = model.nodes[n].pos;
                let z = (0..3).map(|d| pos[d] * f.e[d]).sum::<f64>();
                let at = |v: [f64; 3]| {
                    (0..3).fold(whirl_solver::c64::new(0.0, 0.0), |s, d| {
                        s + h.q[n * 6 + d] * v[d]
                    })
                };
                let major = whirl_solver::analysis::response::orbit(&h.q, n, f).0;
                (z, major, at(f.a).re, at(f.b).re)
            })
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        lines.push(pts);
    }
    let all = lines.iter().flatten();
    let (z0, z1) = all
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let amax = all.fold(0.0f64, |m, p| m.max(p.1));
    if !z0.is_finite() {
        return;
    }
    // A shape along the rotor needs two stations, and a response to draw: at rest the
    // unbalance force m·r·Ω² is zero (what is left is round-off).
    let message = if z1 - z0 <= 0.0 {
        Some("A single-station rotor has no deflected shape along it: see the Orbits tab.")
    } else if resp.axis[i] == 0.0 {
        Some("No response at rest: the unbalance force m·r·Ω² is zero there.")
    } else if amax.is_nan() || amax <= 0.0 {
        Some("No response at this speed.")
    } else {
        None
    };
    if let Some(text) = message {
        centred_message(ui, rect, text);
        return;
    }
    let (scale, label) = length_unit(amax);
    let pad = (z1 - z0).max(1e-6) * 0.03;
    let ax = Axes {
        rect: plot_area(rect),
        x: (z0 - pad, z1 + pad),
        y: (-1.15 * amax * scale, 1.15 * amax * scale),
    };
    ax.frame(
        ui,
        &format!(
            "Deflected shape at {:.0} {}{}",
            unit.from_rad_s(resp.axis[i]),
            unit_label(unit),
            linear_only(&sweep.model)
        ),
        "Axial position (m)",
        &format!("Displacement ({label})"),
    );
    let p = ui.painter_at(ax.rect);
    p.line_segment(
        [ax.to_screen(ax.x.0, 0.0), ax.to_screen(ax.x.1, 0.0)],
        Stroke::new(1.0, Color32::from_gray(150)),
    );
    let envelope = palette::egui(palette::FORWARD).gamma_multiply(0.25);
    for pts in &lines {
        for w in pts.windows(2) {
            let quad = vec![
                ax.to_screen(w[0].0, w[0].1 * scale),
                ax.to_screen(w[1].0, w[1].1 * scale),
                ax.to_screen(w[1].0, -w[1].1 * scale),
                ax.to_screen(w[0].0, -w[0].1 * scale),
            ];
            p.add(Shape::convex_polygon(quad, envelope, Stroke::NONE));
        }
        for (k, color) in [
            (2, Color32::from_rgb(30, 90, 200)),
            (3, Color32::from_rgb(200, 90, 30)),
        ] {
            let line: Vec<Pos2> = pts
                .iter()
                .map(|q| {
                    let v = if k == 2 { q.2 } else { q.3 };
                    ax.to_screen(q.0, v * scale)
                })
                .collect();
            p.add(Shape::line(line, Stroke::new(2.0, color)));
        }
    }
    // Bearings (triangles under the axis) and disks (bars).
    let axial = |n: usize| {
        let r = model.nodes[n].rotor.unwrap_or(0);
        let e = model.rotors.get(r).map_or([0.0, 0.0, 1.0], |r| r.frame.e);
        (0..3).map(|d| model.nodes[n].pos[d] * e[d]).sum::<f64>()
    };
    for b in &model.bearings {
        let s = ax.to_screen(axial(b.node), ax.y.0);
        p.add(Shape::convex_polygon(
            vec![
                s,
                s + vec2(-7.0, 0.0) - vec2(0.0, 12.0),
                s + vec2(7.0, -12.0),
            ],
            Color32::from_gray(90),
            Stroke::NONE,
        ));
    }
    for d in &model.disks {
        let x = axial(d.node);
        p.line_segment(
            [ax.to_screen(x, 0.8 * ax.y.0), ax.to_screen(x, 0.8 * ax.y.1)],
            Stroke::new(3.0, Color32::from_gray(120).gamma_multiply(0.5)),
        );
    }
    let legend = [
        ("semi-major axis (±)", envelope),
        ("a (phase 0)", Color32::from_rgb(30, 90, 200)),
        ("b (phase 0)", Color32::from_rgb(200, 90, 30)),
    ];
    for (k, (name, color)) in legend.iter().enumerate() {
        let at = ax.rect.right_top() + vec2(-150.0, 8.0 + 16.0 * k as f32);
        p.rect_filled(Rect::from_min_size(at, vec2(18.0, 8.0)), 0.0, *color);
        p.text(
            at + vec2(24.0, 4.0),
            Align2::LEFT_CENTER,
            *name,
            FontId::proportional(11.0),
            Color32::from_gray(40),
        );
    }
    if let Some(hp) = response.hover_pos()
        && ax.rect.contains(hp)
    {
        let (x, _) = ax.from_screen(hp);
        let near = lines
            .iter()
            .flatten()
            .min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()));
        if let Some(q) = near {
            response.on_hover_text_at_pointer(format!(
                "z {:.3} m: semi-major {:.3} {label}, a {:.3}, b {:.3}",
                q.0,
                q.1 * scale,
                q.2 * scale,
                q.3 * scale
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A decimated trace keeps each run's extremes in the order they occur and its ends, so
    /// that the polyline through it reaches every peak of the samples and joins the runs;
    /// with one sample per run it is the samples themselves.
    #[test]
    fn a_decimated_trace_keeps_every_peak_and_stays_joined() {
        let t: Vec<f64> = (0..10_000).map(|i| i as f64 * 1e-3).collect();
        let x: Vec<f64> = t
            .iter()
            .map(|t| (37.0 * t).sin() * (1.0 + t) + 0.3 * (400.0 * t).cos())
            .collect();
        assert_eq!(decimated(&t, &x, 1).len(), t.len());
        let per = 23;
        let d = decimated(&t, &x, per);
        assert!(d.len() <= 4 * t.len().div_ceil(per));
        assert_eq!(d.first(), Some(&(t[0], x[0])));
        assert_eq!(d.last(), Some(&(t[9999], x[9999])));
        // Time never runs backwards along the polyline.
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        for (k, run) in x.chunks(per).enumerate() {
            let t0 = t[k * per];
            let t1 = t[k * per + run.len() - 1];
            let inside: Vec<f64> = d
                .iter()
                .filter(|p| (t0..=t1).contains(&p.0))
                .map(|p| p.1)
                .collect();
            let lo = run.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = run.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert!(inside.contains(&lo) && inside.contains(&hi), "run {k}");
        }
    }

    /// A waterfall cell is centred on its window's speed and its bin's frequency (it was
    /// drawn half a bin below its frequency and spread over the plot by index), and the
    /// cells tile the plot without gaps or overlaps.
    #[test]
    fn waterfall_cells_sit_on_their_speed_and_frequency() {
        let speeds: Vec<f64> = (0..48).map(|i| 10.0 + 20.0 * i as f64).collect();
        let freqs: Vec<f64> = (1..=120).map(|k| 25.0 * k as f64).collect();
        let unit = SpeedUnit::Rpm;
        let (first, last) = (cell_edges(&speeds, 0), cell_edges(&speeds, 47));
        assert_eq!((first.0, last.1), (0.0, 960.0));
        let ax = Axes {
            rect: Rect::from_min_max(pos2(40.0, 20.0), pos2(760.0, 480.0)),
            x: (unit.from_rad_s(first.0), unit.from_rad_s(last.1)),
            y: (0.0, unit.from_rad_s(3000.0)),
        };
        for (i, j) in [(0, 0), (5, 17), (47, 119), (30, 60)] {
            let c = waterfall_cell(&ax, unit, &speeds, &freqs, i, j).center();
            let want = ax.to_screen(unit.from_rad_s(speeds[i]), unit.from_rad_s(freqs[j]));
            assert!(
                (c - want).length() < 1e-3,
                "cell ({i}, {j}) at {c:?}, want {want:?}"
            );
        }
        for i in 0..47 {
            let (a, b) = (
                waterfall_cell(&ax, unit, &speeds, &freqs, i, 3),
                waterfall_cell(&ax, unit, &speeds, &freqs, i + 1, 3),
            );
            assert!((a.right() - b.left()).abs() < 1e-3);
        }
        let bottom = waterfall_cell(&ax, unit, &speeds, &freqs, 0, 0);
        let next = waterfall_cell(&ax, unit, &speeds, &freqs, 0, 1);
        assert!((bottom.top() - next.bottom()).abs() < 1e-3);
    }

    /// Displacements switch from µm to mm at 1 mm; a half-turn lag reads −180°.
    #[test]
    fn length_units_and_phase_lags() {
        assert_eq!(length_unit(9.99e-4), (1e6, "µm"));
        assert_eq!(length_unit(0.06), (1e3, "mm"));
        assert_eq!(lag_degrees(std::f64::consts::PI), -180.0);
        assert_eq!(lag_degrees(-std::f64::consts::PI), -180.0);
        assert!((lag_degrees(-0.5) + 0.5f64.to_degrees()).abs() < 1e-12);
        assert!((lag_degrees(3.0) - 3.0f64.to_degrees()).abs() < 1e-12);
    }

    /// Significant figures in fixed notation.
    #[test]
    fn significant_figures() {
        assert_eq!(significant(18.541, 3), "18.5");
        assert_eq!(significant(2.0349, 3), "2.03");
        assert_eq!(significant(0.0012345, 3), "0.00123");
        assert_eq!(significant(60123.0, 3), "60123");
        assert_eq!(significant(-0.5, 2), "-0.50");
        assert_eq!(significant(0.0, 3), "0");
    }

    /// A value that rounds to zero prints without a minus sign.
    #[test]
    fn rounded_zero_has_no_sign() {
        assert_eq!(fixed(-3e-7, 5), "0.00000");
        assert_eq!(fixed(-0.0, 4), "0.0000");
        assert_eq!(fixed(-6e-5, 4), "-0.0001");
        assert_eq!(fixed(-0.25, 2), "-0.25");
        assert_eq!(fixed(1.5e-3, 3), "0.002");
    }

    /// Labels placed around a tight cluster of markers (two critical speeds almost at one
    /// point, others a few pixels apart, one at the plot's edge) never overlap each other, a
    /// marker or the plot's edge; a marker with room around it has its label beside it, above
    /// and to the right.
    #[test]
    fn critical_labels_never_overlap() {
        let area = Rect::from_min_max(pos2(0.0, 0.0), pos2(400.0, 300.0));
        let mut labels = Labels::new(area);
        let markers = [
            pos2(100.0, 200.0),
            pos2(101.0, 200.5),
            pos2(108.0, 195.0),
            pos2(115.0, 190.0),
            pos2(122.0, 184.0),
            pos2(395.0, 5.0),
            pos2(250.0, 150.0),
        ];
        let marker_rects: Vec<Rect> = markers
            .iter()
            .map(|&m| Rect::from_center_size(m, vec2(11.0, 11.0)))
            .collect();
        for &r in &marker_rects {
            labels.take(r);
        }
        let size = vec2(48.0, 13.0);
        let placed: Vec<Option<(Rect, bool)>> = markers
            .iter()
            .map(|&m| labels.place_near(m, size, 3))
            .collect();
        let (alone, off) = placed[6].expect("room beside the lone marker");
        assert!(!off, "the lone marker's label sits beside it");
        assert_eq!(alone.left_bottom(), markers[6] + vec2(6.0, -6.0));
        let rects: Vec<Rect> = placed.iter().flatten().map(|p| p.0).collect();
        assert!(rects.len() >= 5, "only {} of 7 labels placed", rects.len());
        for (i, a) in rects.iter().enumerate() {
            assert!(area.contains_rect(*a), "label {i} leaves the plot: {a:?}");
            for b in &rects[i + 1..] {
                assert!(!a.intersects(*b), "labels overlap: {a:?} and {b:?}");
            }
            for m in &marker_rects {
                assert!(!a.intersects(*m), "label {a:?} covers a marker {m:?}");
            }
        }
    }

    #[test]
    fn ordinals() {
        let got: Vec<String> = [1, 2, 3, 4, 11, 12, 13, 21, 22, 23, 101, 111]
            .into_iter()
            .map(ordinal)
            .collect();
        assert_eq!(
            got,
            [
                "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "23rd",
                "101st", "111th"
            ]
        );
    }

    /// The UCS lines' rank labels: lines ending closer than a label's height share one label,
    /// which sits just above the topmost of them; a label with no room above its line (under
    /// another shaft's label) goes just below it, and else further left.
    #[test]
    fn ucs_rank_labels_share_close_lines_and_clear_each_other() {
        let end = |r: usize, y: f32| (r, pos2(760.0, y));
        // 5.9.1's map: an isotropic pair 2 px apart, two lines 25 px apart near the top.
        let ends = [end(0, 352.0), end(1, 350.0), end(2, 80.0), end(3, 55.0)];
        let labels = rank_labels(&ends, 16.0);
        let texts: Vec<(&str, usize)> = labels.iter().map(|l| (l.0.as_str(), l.1)).collect();
        assert_eq!(texts, [("1st, 2nd", 0), ("3rd", 2), ("4th", 3)]);
        assert_eq!((labels[0].2.y, labels[0].3.y), (350.0, 352.0));
        let size = vec2(40.0, 13.0);
        let mut room = Labels::new(Rect::from_min_max(pos2(72.0, 38.0), pos2(772.0, 450.0)));
        let at: Vec<Rect> = labels
            .iter()
            .map(|l| room.place_line_label(l.2, l.3, size).expect("room"))
            .collect();
        for (a, l) in at.iter().zip(&labels) {
            assert_eq!(a.right(), 756.0, "{a:?}");
            assert_eq!(a.bottom(), l.2.y - 2.0, "above its line: {a:?}");
        }
        // Another shaft's line ending 4 px below the 1st's: its label goes below its line.
        let other = rank_labels(&[end(0, 354.0)], 16.0);
        let below = room.place_line_label(other[0].2, other[0].3, size).unwrap();
        assert_eq!(below.top(), 357.0, "{below:?}");
        assert!(at.iter().all(|a| !a.intersects(below)));
        // With no room left at the right end, one label width further left.
        let again = room.place_line_label(other[0].2, other[0].3, size).unwrap();
        assert_eq!(again.right(), 756.0 - 50.0, "{again:?}");
    }

    /// The legend goes to the corner with the fewest curve points, and keeps off labels and
    /// markers even where that costs it more curve points.
    #[test]
    fn the_legend_takes_the_emptiest_corner() {
        let ctx = egui::Context::default();
        let plot = Rect::from_min_max(pos2(50.0, 30.0), pos2(650.0, 430.0));
        let mut got = Vec::new();
        let mut corners: Vec<Pos2> = Vec::new();
        let mut out = ctx.run_ui(egui::RawInput::default(), |ui| {
            // Ink along the top and the right edge: the legend goes to the bottom left.
            let top: Vec<Pos2> = (0..60)
                .map(|k| pos2(55.0 + 10.0 * k as f32, 45.0))
                .chain((0..10).map(|k| pos2(640.0, 40.0 + 40.0 * k as f32)))
                .collect();
            got.push(legend(ui, plot, false, None, &top, &[]));
            // A label in the bottom left as well: the bottom right is free.
            let label = Rect::from_min_size(pos2(60.0, 400.0), vec2(40.0, 12.0));
            got.push(legend(ui, plot, false, None, &top, &[label]));
            // Nothing anywhere: top left.
            got.push(legend(ui, plot, false, None, &[], &[]));
            // A plot not three legends wide: the compact legend, and none on a plot not
            // three compact ones wide.
            let small = Rect::from_min_size(plot.min, vec2(300.0, 400.0));
            got.push(legend(ui, small, false, None, &[], &[]));
            let tiny = Rect::from_min_size(plot.min, vec2(160.0, 400.0));
            got.push(legend(ui, tiny, false, None, &[], &[]));
            // Curves through all four corners, none through the middle: the legend goes
            // where it hides none of them.
            corners = (0..40)
                .flat_map(|k| {
                    let t = k as f32 / 39.0;
                    [
                        pos2(50.0 + 200.0 * t, 40.0 + 100.0 * t),
                        pos2(650.0 - 200.0 * t, 40.0 + 100.0 * t),
                        pos2(50.0 + 200.0 * t, 425.0 - 100.0 * t),
                        pos2(650.0 - 200.0 * t, 425.0 - 100.0 * t),
                    ]
                })
                .collect();
            got.push(legend(ui, plot, false, None, &corners, &[]));
        });
        // (The font atlas this first pass made is not for any renderer.)
        out.textures_delta.clear();
        let inner = plot.shrink(4.0);
        assert_eq!(got[0].left_bottom(), inner.left_bottom(), "{:?}", got[0]);
        assert_eq!(got[1].right_bottom(), inner.right_bottom(), "{:?}", got[1]);
        assert_eq!(got[2].left_top(), inner.left_top(), "{:?}", got[2]);
        assert!(
            got[3].is_positive() && got[3].width() < got[2].width() / 1.5,
            "{:?} beside the full {:?}",
            got[3],
            got[2]
        );
        assert!(!got[4].is_positive(), "{:?}", got[4]);
        assert!(
            !corners.iter().any(|q| got[5].expand(4.0).contains(*q)),
            "{:?} hides curve points",
            got[5]
        );
    }
}
