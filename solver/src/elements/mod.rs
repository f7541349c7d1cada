//! Element matrices in local coordinates.

mod beam;

pub use beam::{
    BeamMatrices, BeamProps, beam_matrices, hollow_circle_shear_coefficient, plane_mass_rotary,
    plane_mass_translational, plane_stiffness,
};

use crate::model::ShaftElement;

/// Section properties of a (possibly tapered) hollow circular shaft element.
///
/// A tapered element uses the length-averaged area and second moment of a linear diameter
/// variation with the uniform-element shape functions: its total mass is exact, but the mass
/// distribution (CG, diametral inertia) and the stiffness are approximate, so split a strong
/// taper into several elements (`n` in the station table). Uniform elements are exact.
pub fn shaft_props(e: &ShaftElement, length: f64, shear: bool, rotary_inertia: bool) -> BeamProps {
    let mean2 = |a: f64, b: f64| (a * a + a * b + b * b) / 3.0;
    let mean4 = |a: f64, b: f64| {
        (a.powi(4) + a.powi(3) * b + a * a * b * b + a * b.powi(3) + b.powi(4)) / 5.0
    };
    let pi = std::f64::consts::PI;
    let area = pi / 4.0 * (mean2(e.od[0], e.od[1]) - mean2(e.id[0], e.id[1]));
    let i = pi / 64.0 * (mean4(e.od[0], e.od[1]) - mean4(e.id[0], e.id[1]));
    let m = e.material;
    let phi = if shear {
        let xi = (e.id[0] + e.id[1]) / (e.od[0] + e.od[1]);
        let kappa = hollow_circle_shear_coefficient(m.nu, xi);
        12.0 * m.e * i / (kappa * m.g * area * length * length)
    } else {
        0.0
    };
    BeamProps {
        length,
        e: m.e,
        g: m.g,
        rho: m.rho,
        area,
        ix: i,
        iy: i,
        j: 2.0 * i,
        phi_x: phi,
        phi_y: phi,
        rotary_inertia,
    }
}
