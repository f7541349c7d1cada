//! The 3D view's geometry, built on the CPU from the model and the selected mode: the shaft as
//! a tube following the real diameters, disks, bearing and stator glyphs, the orbit of every
//! rotor node coloured by its whirl sense with a trail, the undeformed shape ghosted.
//!
//! The deflected shape at phase θ is q = Re(φ·e^{iθ}) (SPEC §4), drawn magnified so that the
//! largest translation is `amplitude` × the model's length.

use std::f32::consts::TAU;

use glam::Vec3;
use whirl_solver::analysis::Mode;
use whirl_solver::c64;
use whirl_solver::model::FeModel;

/// One vertex: position, normal (zero for unlit lines) and colour (sRGB, straight alpha).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Position, m.
    pub pos: [f32; 3],
    /// Unit normal; zero for lines.
    pub normal: [f32; 3],
    /// Colour.
    pub color: [f32; 4],
}

/// Colours the views share (the legend uses them too).
pub mod palette {
    /// Forward whirl.
    pub const FORWARD: [f32; 4] = [0.16, 0.47, 0.90, 1.0];
    /// Backward whirl.
    pub const BACKWARD: [f32; 4] = [0.90, 0.33, 0.10, 1.0];
    /// Straight-line orbit: no sense of whirl (or a mixed mode's turning node).
    pub const LINEAR: [f32; 4] = [0.20, 0.65, 0.30, 1.0];
    /// Shaft.
    pub const SHAFT: [f32; 4] = [0.72, 0.74, 0.78, 1.0];
    /// Disks.
    pub const DISK: [f32; 4] = [0.45, 0.52, 0.62, 1.0];
    /// Bearings.
    pub const BEARING: [f32; 4] = [0.95, 0.65, 0.10, 1.0];
    /// Stator.
    pub const STATOR: [f32; 4] = [0.55, 0.45, 0.40, 1.0];
    /// Undeformed ghost, spin axis, node markers.
    pub const GHOST: [f32; 4] = [0.55, 0.55, 0.60, 1.0];
    /// The twist spokes of a torsional mode.
    pub const TWIST: [f32; 4] = [0.15, 0.15, 0.20, 1.0];

    /// As an egui colour.
    pub fn egui(c: [f32; 4]) -> egui::Color32 {
        egui::Color32::from_rgb(
            (c[0] * 255.0) as u8,
            (c[1] * 255.0) as u8,
            (c[2] * 255.0) as u8,
        )
    }
}

/// Whirl sense of one node's orbit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    /// Turns with the spin.
    Forward,
    /// Turns against it.
    Backward,
    /// A straight line (|w| < 0.02: the two radii within 4 %): no sense.
    Linear,
}

impl Sense {
    /// From the whirl ratio w = (r_b − r_f)/(r_b + r_f).
    pub fn from_ratio(w: f64) -> Self {
        if w.abs() < 0.02 {
            Sense::Linear
        } else if w < 0.0 {
            Sense::Forward
        } else {
            Sense::Backward
        }
    }

    /// Its colour.
    pub fn color(self) -> [f32; 4] {
        match self {
            Sense::Forward => palette::FORWARD,
            Sense::Backward => palette::BACKWARD,
            Sense::Linear => palette::LINEAR,
        }
    }
}

/// What to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneOptions {
    /// Phase θ of the animation, rad.
    pub phase: f64,
    /// Largest deflection drawn, as a fraction of the model's length.
    pub amplitude: f64,
    /// Orbit ellipses and trails.
    pub orbits: bool,
    /// The undeformed shape.
    pub ghost: bool,
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self {
            phase: 0.0,
            amplitude: 0.12,
            orbits: true,
            ghost: true,
        }
    }
}

/// Triangles and lines of one frame, with the bounding sphere for the camera.
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    /// Triangle list.
    pub triangles: Vec<Vertex>,
    /// Line list.
    pub lines: Vec<Vertex>,
    /// Centre of the undeformed model.
    pub center: Vec3,
    /// Radius of a sphere holding it.
    pub radius: f32,
}

const RING: usize = 20;

fn v3(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

fn re_at(z: &[c64], phase: f64) -> [f64; 3] {
    let (s, c) = phase.sin_cos();
    [
        z[0].re * c - z[0].im * s,
        z[1].re * c - z[1].im * s,
        z[2].re * c - z[2].im * s,
    ]
}

fn perpendicular(d: Vec3) -> (Vec3, Vec3) {
    let a = if d.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let u = d.cross(a).normalize_or_zero();
    let w = d.cross(u).normalize_or_zero();
    (u, w)
}

impl Mesh {
    fn line(&mut self, a: Vec3, b: Vec3, color: [f32; 4]) {
        for p in [a, b] {
            self.lines.push(Vertex {
                pos: p.into(),
                normal: [0.0; 3],
                color,
            });
        }
    }

    fn tri(&mut self, p: [Vec3; 3], n: [Vec3; 3], color: [f32; 4]) {
        for k in 0..3 {
            self.triangles.push(Vertex {
                pos: p[k].into(),
                normal: n[k].into(),
                color,
            });
        }
    }

    /// A (possibly tapered) tube from `a` to `b` with radii `ra`, `rb`, and its end caps.
    fn tube(&mut self, a: Vec3, b: Vec3, ra: f32, rb: f32, color: [f32; 4]) {
        let d = (b - a).normalize_or_zero();
        if d == Vec3::ZERO {
            return;
        }
        let (u, w) = perpendicular(d);
        let dir = |k: usize| {
            let t = TAU * k as f32 / RING as f32;
            u * t.cos() + w * t.sin()
        };
        for k in 0..RING {
            let (n0, n1) = (dir(k), dir(k + 1));
            let (p0, p1) = (a + n0 * ra, a + n1 * ra);
            let (q0, q1) = (b + n0 * rb, b + n1 * rb);
            self.tri([p0, q0, q1], [n0, n0, n1], color);
            self.tri([p0, q1, p1], [n0, n1, n1], color);
            self.tri([a, p1, p0], [-d; 3], color);
            self.tri([b, q0, q1], [d; 3], color);
        }
    }

    fn circle(&mut self, c: Vec3, axis: Vec3, r: f32, color: [f32; 4]) {
        let (u, w) = perpendicular(axis.normalize_or_zero());
        for k in 0..32 {
            let t0 = TAU * k as f32 / 32.0;
            let t1 = TAU * (k + 1) as f32 / 32.0;
            self.line(
                c + (u * t0.cos() + w * t0.sin()) * r,
                c + (u * t1.cos() + w * t1.sin()) * r,
                color,
            );
        }
    }
}

/// Builds the frame: the model deflected in `mode` (when given) at `opts.phase`.
pub fn build(model: &FeModel, mode: Option<&Mode>, opts: &SceneOptions) -> Mesh {
    let mut mesh = Mesh::default();
    let pos: Vec<Vec3> = model.nodes.iter().map(|n| v3(n.pos)).collect();
    let (lo, hi) = pos.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    if pos.is_empty() {
        return mesh;
    }
    let mut rmax = 0.0f32;
    for s in &model.shafts {
        rmax = rmax.max(s.od[0].max(s.od[1]) as f32 / 2.0);
    }
    for d in &model.disks {
        rmax = rmax.max(disk_radius(d.m, d.ip));
    }
    // A model with no size of its own (a one-node Jeffcott rotor whose disk has no polar
    // inertia) is drawn at a nominal 0.1 m: its disk a puck of 5 mm radius, in a view 0.06 m
    // high, so that the orbit (12 mm at the default amplitude scale) shows around the puck.
    // A disk without polar inertia on a shaft is a puck of 6 % of the shaft's length.
    let extent = (hi - lo).length();
    let (length, puck, least) = if extent.max(2.0 * rmax) > 1e-6 {
        let l = extent.max(2.0 * rmax).max(1e-3);
        (l, 0.06 * l, 0.0)
    } else {
        let l = NOMINAL_LENGTH;
        (l, 0.05 * l, 0.3 * l)
    };
    mesh.center = (lo + hi) / 2.0;
    let outline = outline_points(model, &pos, puck);
    mesh.radius = fit_radius(&outline, mesh.center, (extent / 2.0 + rmax).max(least));
    let amp = (opts.amplitude * length as f64) as f32;

    // Deflection of every node at this phase, and its rotation (for tilted disks).
    let n = model.nodes.len();
    let mut disp = vec![Vec3::ZERO; n];
    let mut rot = vec![Vec3::ZERO; n];
    if let Some(m) = mode
        && m.shape.len() == n
    {
        for (i, s) in m.shape.iter().enumerate() {
            disp[i] = v3(re_at(&s[0..3], opts.phase)) * amp;
            rot[i] = v3(re_at(&s[3..6], opts.phase)) * amp;
        }
    }
    let at = |i: usize| pos[i] + disp[i];

    // Spin axes (extended a little past the ends) and node markers.
    for r in &model.rotors {
        let e = v3(r.frame.e).normalize_or_zero();
        let (first, last) = match (r.nodes.first(), r.nodes.last()) {
            (Some(&f), Some(&l)) => (pos[f], pos[l]),
            _ => continue,
        };
        let ext = 0.08 * length;
        let (a, b) = (first - e * ext, last + e * ext);
        mesh.line(a, b, palette::GHOST);
        // Arrow head showing the positive spin direction along the axis.
        let (u, _) = perpendicular(e);
        mesh.line(b, b - e * ext * 0.4 + u * ext * 0.2, palette::GHOST);
        mesh.line(b, b - e * ext * 0.4 - u * ext * 0.2, palette::GHOST);
        for &i in &r.nodes {
            let t = 0.01 * length;
            mesh.line(at(i) - u * t, at(i) + u * t, palette::GHOST);
        }
    }

    // Shaft elements.
    for s in &model.shafts {
        let [a, b] = s.nodes;
        let (ra, rb) = (s.od[0] as f32 / 2.0, s.od[1] as f32 / 2.0);
        mesh.tube(at(a), at(b), ra, rb, palette::SHAFT);
        if opts.ghost && mode.is_some() {
            let d = (pos[b] - pos[a]).normalize_or_zero();
            let (u, w) = perpendicular(d);
            for off in [u * ra, -u * ra, w * ra, -w * ra] {
                mesh.line(
                    pos[a] + off,
                    pos[b] + off * (rb / ra.max(1e-9)),
                    palette::GHOST,
                );
            }
        }
    }

    // Disks: a short cylinder of the radius that gives their polar inertia, tilted with the node.
    for d in &model.disks {
        let r = drawn_disk_radius(d.m, d.ip, puck);
        let e = v3(model.rotors[d.rotor].frame.e).normalize_or_zero();
        let axis = (e + rot[d.node].cross(e)).normalize_or_zero();
        let half = (0.025 * length).min(0.2 * r).max(1e-4);
        let c = at(d.node);
        mesh.tube(c - axis * half, c + axis * half, r, r, palette::DISK);
        if opts.ghost && mode.is_some() {
            mesh.circle(pos[d.node], e, r, palette::GHOST);
        }
    }

    // A torsional mode moves nothing sideways: its twist is drawn as a spoke at every rotor
    // node, turned about the spin axis by the node's angle (the largest, 1 in the mode's
    // scaling, as π times the amplitude scale: 22° at the default 0.12), beside its ghost.
    if let Some(m) = mode
        && m.whirl == whirl_solver::analysis::Whirl::Tr
        && m.shape.len() == n
    {
        let scale = std::f32::consts::PI / length;
        for r in &model.rotors {
            let e = v3(r.frame.e).normalize_or_zero();
            let (u, w) = perpendicular(e);
            for &i in &r.nodes {
                let reach = journal_radius(model, i).max(0.01 * length) * 2.5;
                let theta = rot[i].dot(e) * scale;
                let dir = u * theta.cos() + w * theta.sin();
                mesh.line(pos[i], pos[i] + dir * reach, palette::TWIST);
                if opts.ghost {
                    mesh.line(pos[i], pos[i] + u * reach, palette::GHOST);
                }
            }
        }
    }

    // Bearings: a ring around the journal and a pedestal down to ground (or a link to the
    // node they connect to).
    for b in &model.bearings {
        let i = b.node;
        let e = v3(model.rotors[b.rotor].frame.e).normalize_or_zero();
        let r = journal_radius(model, i).max(0.01 * length);
        let c = at(i);
        mesh.circle(pos[i], e, r * 1.6, palette::BEARING);
        match b.to {
            Some(j) => mesh.line(c, at(j), palette::BEARING),
            None => {
                let down = Vec3::new(0.0, -1.0, 0.0);
                let down = (down - e * down.dot(e)).normalize_or_zero();
                let side = e.cross(down).normalize_or_zero();
                let foot = pos[i] + down * r * 3.5;
                let top = pos[i] + down * r * 1.6;
                mesh.line(top, foot + side * r * 1.4, palette::BEARING);
                mesh.line(top, foot - side * r * 1.4, palette::BEARING);
                mesh.line(
                    foot + side * r * 1.8,
                    foot - side * r * 1.8,
                    palette::BEARING,
                );
            }
        }
    }

    // Stator frame elements and springs.
    for f in &model.frames {
        let [a, b] = f.nodes;
        mesh.line(at(a), at(b), palette::STATOR);
    }
    for s in &model.springs {
        if let Some(t) = s.to {
            mesh.line(at(s.from), at(t), palette::STATOR);
        }
    }

    // Orbits of the rotor nodes, coloured by their sense, with a trail behind the current
    // position that shows the sense of travel.
    if opts.orbits
        && let Some(m) = mode
        && m.shape.len() == n
    {
        for o in &m.orbits {
            let i = o.node;
            let color = Sense::from_ratio(o.ratio()).color();
            let phi = &m.shape[i][0..3];
            let pt = |t: f64| pos[i] + v3(re_at(phi, t)) * amp;
            const SEG: usize = 48;
            for k in 0..SEG {
                let (t0, t1) = (
                    TAU as f64 * k as f64 / SEG as f64,
                    TAU as f64 * (k + 1) as f64 / SEG as f64,
                );
                mesh.line(pt(t0), pt(t1), color);
            }
            // Trail: the last quarter period, fading towards its tail.
            const TRAIL: usize = 12;
            for k in 0..TRAIL {
                let t0 = opts.phase - 0.25 * TAU as f64 * (k + 1) as f64 / TRAIL as f64;
                let t1 = opts.phase - 0.25 * TAU as f64 * k as f64 / TRAIL as f64;
                let fade = 1.0 - k as f32 / TRAIL as f32;
                let c = [
                    color[0] * fade + (1.0 - fade),
                    color[1] * fade + (1.0 - fade),
                    color[2] * fade + (1.0 - fade),
                    1.0,
                ];
                let (a, b) = (pt(t0), pt(t1));
                let lift = (b - a).cross(Vec3::Z).normalize_or_zero() * 0.002 * length;
                mesh.line(a, b, c);
                mesh.line(a + lift, b + lift, c);
            }
        }
    }
    mesh
}

/// Radius of a uniform solid disk with mass `m` and polar inertia `ip` (Ip = m r²/2).
pub fn disk_radius(m: f64, ip: f64) -> f32 {
    if m > 0.0 && ip > 0.0 {
        (2.0 * ip / m).sqrt() as f32
    } else {
        0.0
    }
}

/// The length a model with no size of its own is drawn at, m.
const NOMINAL_LENGTH: f32 = 0.1;

/// The radius a disk is drawn with: that of its polar inertia, or `puck` for a disk without
/// one (the point mass of a Jeffcott rotor).
fn drawn_disk_radius(m: f64, ip: f64, puck: f32) -> f32 {
    match disk_radius(m, ip) {
        r if r > 0.0 => r,
        _ => puck,
    }
}

/// Points on the outline of the undeformed model: every node, and the rim of the shaft or disk
/// there in four directions across its spin axis.
fn outline_points(model: &FeModel, pos: &[Vec3], puck: f32) -> Vec<Vec3> {
    let mut rim = vec![0.0f32; pos.len()];
    let mut axis = vec![Vec3::Z; pos.len()];
    for s in &model.shafts {
        for (k, &i) in s.nodes.iter().enumerate() {
            rim[i] = rim[i].max(s.od[k] as f32 / 2.0);
            axis[i] = v3(model.rotors[s.rotor].frame.e).normalize_or_zero();
        }
    }
    for d in &model.disks {
        rim[d.node] = rim[d.node].max(drawn_disk_radius(d.m, d.ip, puck));
        axis[d.node] = v3(model.rotors[d.rotor].frame.e).normalize_or_zero();
    }
    let mut out = Vec::with_capacity(pos.len() * 5);
    for (i, &p) in pos.iter().enumerate() {
        out.push(p);
        let (u, w) = perpendicular(axis[i]);
        for d in [u, -u, w, -w] {
            out.push(p + d * rim[i]);
        }
    }
    out
}

/// The bounding radius the camera is placed by: at least `r0` (half the model's extent and its
/// largest rim), grown until every point of `outline` lies inside 90 % of a 16:9 frame seen
/// from the default camera. A long slender rotor keeps `r0`; a large disk near the end of a
/// short shaft (Zu–Ji) is no longer cut by the frame.
fn fit_radius(outline: &[Vec3], center: Vec3, r0: f32) -> f32 {
    let camera = crate::gpu::Camera::default();
    let mut r = r0.max(1e-6);
    for _ in 0..12 {
        let (_, vp) = camera.matrices(center, r, 16.0 / 9.0);
        let worst = outline
            .iter()
            .map(|p| {
                let c = vp * p.extend(1.0);
                if c.w <= 1e-9 * r {
                    f32::INFINITY
                } else {
                    (c.x / c.w).abs().max((c.y / c.w).abs())
                }
            })
            .fold(0.0f32, f32::max);
        if worst <= 0.9 {
            break;
        }
        r *= (worst / 0.9).clamp(1.02, 2.0);
    }
    r
}

fn journal_radius(model: &FeModel, node: usize) -> f32 {
    model
        .shafts
        .iter()
        .filter(|s| s.nodes.contains(&node))
        .map(|s| s.od[0].max(s.od[1]) as f32 / 2.0)
        .fold(0.0, f32::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use whirl_solver::analysis::{ModeOptions, Whirl, modes};
    use whirl_solver::assembly::System;

    /// A torsional mode draws one twist spoke per rotor node, turned about the spin axis by
    /// π × amplitude at the node of largest twist (the mode's scaling makes that twist 1);
    /// a lateral mode draws none.
    #[test]
    fn a_torsional_mode_draws_its_twist() {
        let doc = whirl_solver::model::parse_document(crate::cli::DEFAULT_MODEL, "built-in")
            .expect("parses");
        let model = FeModel::from_document(&doc).expect("builds");
        let system = System::assemble(&model);
        let ms = modes(&model, &system, 400.0, &ModeOptions::default()).expect("modes");
        let tr = ms
            .modes
            .iter()
            .find(|m| m.whirl == Whirl::Tr && !m.rigid_body && m.wd > 1.0)
            .expect("an elastic torsional mode");
        let fw = ms
            .modes
            .iter()
            .find(|m| m.whirl == Whirl::Fw)
            .expect("a forward mode");
        let opts = SceneOptions {
            ghost: false,
            ..SceneOptions::default()
        };
        let spokes = |mesh: &Mesh| -> Vec<(Vec3, Vec3)> {
            mesh.lines
                .chunks(2)
                .filter(|l| l[0].color == palette::TWIST)
                .map(|l| (Vec3::from(l[0].pos), Vec3::from(l[1].pos)))
                .collect()
        };
        assert!(spokes(&build(&model, Some(fw), &opts)).is_empty());
        let twisted = spokes(&build(&model, Some(tr), &opts));
        let nodes = model.rotors[0].nodes.len();
        assert_eq!(twisted.len(), nodes);
        // At phase 0 each spoke is turned by π·amplitude·Re(twist) from the first
        // perpendicular of the spin axis; the largest turn is that of the unit twist.
        let e = v3(model.rotors[0].frame.e).normalize();
        let (u, w) = perpendicular(e);
        let largest = twisted
            .iter()
            .map(|(a, b)| {
                let d = (*b - *a).normalize();
                d.dot(w).atan2(d.dot(u)).abs()
            })
            .fold(0.0f32, f32::max);
        let want = std::f32::consts::PI * opts.amplitude as f32;
        assert!((largest - want).abs() < 1e-3, "{largest} rad, want {want}");
    }

    /// Every shipped model, undeformed, fits the default camera's 16:9 frame (the Zu–Ji disk
    /// was cut by it), and fills a good part of it: the one-node Jeffcott rotor was a speck
    /// of 1 % of the frame's height.
    #[test]
    fn every_shipped_model_fits_the_default_view_and_fills_it() {
        let camera = crate::gpu::Camera::default();
        let size = [1280.0, 720.0];
        for (name, text) in crate::cli::SHIPPED_MODELS {
            let doc = whirl_solver::model::parse_document(text, name).expect("parses");
            let model = FeModel::from_document(&doc).expect("builds");
            let mesh = build(&model, None, &SceneOptions::default());
            let (mut lo, mut hi) = ([f32::MAX; 2], [f32::MIN; 2]);
            for v in mesh.triangles.iter().chain(&mesh.lines) {
                let p = camera.project(Vec3::from(v.pos), mesh.center, mesh.radius, size);
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            assert!(
                lo[0] >= 0.0 && lo[1] >= 0.0 && hi[0] <= size[0] && hi[1] <= size[1],
                "{name}: drawn over {lo:?}..{hi:?}"
            );
            let fill = ((hi[0] - lo[0]) / size[0]).max((hi[1] - lo[1]) / size[1]);
            assert!(fill > 0.2, "{name}: fills {fill} of the frame");
        }
    }
}
