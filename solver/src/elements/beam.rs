//! Two-node beam matrices in local coordinates (element along local z).
//!
//! DOF order per node: ux, uy, uz, rx, ry, rz; node a then node b (12 DOFs).
//! Bending is written per plane with DOFs (u₁, ψ₁, u₂, ψ₂), where ψ is the slope of the plane
//! deflection: in the x–z plane u = ux and ψ = ry; in the y–z plane u = uy and ψ = −rx
//! (a positive rotation about x tilts the section so that uy decreases along z). The plane
//! matrices are the consistent Timoshenko matrices of Friswell et al. (2010), app. 1, with
//! Φ = 12EI/(κGAL²); Φ = 0 gives Euler–Bernoulli.

use faer::Mat;

/// A plane bending matrix on (u₁, ψ₁, u₂, ψ₂).
pub type Plane = [[f64; 4]; 4];

/// Local indices of the x–z plane DOFs (ux_a, ry_a, ux_b, ry_b) and their signs.
const X_PLANE: ([usize; 4], [f64; 4]) = ([0, 4, 6, 10], [1.0, 1.0, 1.0, 1.0]);
/// Local indices of the y–z plane DOFs (uy_a, rx_a, uy_b, rx_b) and their signs (ψ = −rx).
const Y_PLANE: ([usize; 4], [f64; 4]) = ([1, 3, 7, 9], [1.0, -1.0, 1.0, -1.0]);

/// Bending stiffness of one plane: EI/((1+Φ)L³)·[...].
pub fn plane_stiffness(ei: f64, l: f64, phi: f64) -> Plane {
    let f = ei / ((1.0 + phi) * l.powi(3));
    let (l2, a, b) = (l * l, 4.0 + phi, 2.0 - phi);
    scale(
        [
            [12.0, 6.0 * l, -12.0, 6.0 * l],
            [6.0 * l, a * l2, -6.0 * l, b * l2],
            [-12.0, -6.0 * l, 12.0, -6.0 * l],
            [6.0 * l, b * l2, -6.0 * l, a * l2],
        ],
        f,
    )
}

/// Translational consistent mass of one plane; `rho_a` is mass per unit length (kg/m).
pub fn plane_mass_translational(rho_a: f64, l: f64, phi: f64) -> Plane {
    let p2 = phi * phi;
    let m1 = 312.0 + 588.0 * phi + 280.0 * p2;
    let m2 = (44.0 + 77.0 * phi + 35.0 * p2) * l;
    let m3 = 108.0 + 252.0 * phi + 140.0 * p2;
    let m4 = (26.0 + 63.0 * phi + 35.0 * p2) * l;
    let m5 = (8.0 + 14.0 * phi + 7.0 * p2) * l * l;
    let m6 = (6.0 + 14.0 * phi + 7.0 * p2) * l * l;
    scale(
        [
            [m1, m2, m3, -m4],
            [m2, m5, m4, -m6],
            [m3, m4, m1, -m2],
            [-m4, -m6, -m2, m5],
        ],
        rho_a * l / (840.0 * (1.0 + phi).powi(2)),
    )
}

/// Rotary-inertia mass of one plane; `rho_i` is ρ·I (kg·m). The gyroscopic plane matrix is
/// the same expression with ρ·Ip.
pub fn plane_mass_rotary(rho_i: f64, l: f64, phi: f64) -> Plane {
    let m7 = 36.0;
    let m8 = (3.0 - 15.0 * phi) * l;
    let m9 = (4.0 + 5.0 * phi + 10.0 * phi * phi) * l * l;
    let m10 = (-1.0 - 5.0 * phi + 5.0 * phi * phi) * l * l;
    scale(
        [
            [m7, m8, -m7, m8],
            [m8, m9, -m8, m10],
            [-m7, -m8, m7, -m8],
            [m8, m10, -m8, m9],
        ],
        rho_i / (30.0 * l * (1.0 + phi).powi(2)),
    )
}

fn scale(mut p: Plane, f: f64) -> Plane {
    for row in &mut p {
        for v in row {
            *v *= f;
        }
    }
    p
}

/// Adds a plane matrix into a local 12×12 matrix; `x_plane` picks the x–z or y–z plane.
fn add_plane(target: &mut Mat<f64>, p: &Plane, x_plane: bool) {
    let (idx, sign) = if x_plane { X_PLANE } else { Y_PLANE };
    for i in 0..4 {
        for j in 0..4 {
            target[(idx[i], idx[j])] += sign[i] * sign[j] * p[i][j];
        }
    }
}

/// Adds a two-DOF bar matrix `v·[[d, o], [o, d]]` on local DOF `dof` of both nodes.
fn add_bar(target: &mut Mat<f64>, dof: usize, d: f64, o: f64) {
    let (a, b) = (dof, dof + 6);
    target[(a, a)] += d;
    target[(b, b)] += d;
    target[(a, b)] += o;
    target[(b, a)] += o;
}

/// Section and material of a straight two-node beam, in local axes.
#[derive(Debug, Clone, Copy)]
pub struct BeamProps {
    /// Length, m.
    pub length: f64,
    /// Young's modulus, Pa.
    pub e: f64,
    /// Shear modulus, Pa.
    pub g: f64,
    /// Density, kg/m³.
    pub rho: f64,
    /// Area, m².
    pub area: f64,
    /// Second moment about local x (bending in the y–z plane), m⁴.
    pub ix: f64,
    /// Second moment about local y (bending in the x–z plane), m⁴.
    pub iy: f64,
    /// Torsion constant (stiffness), m⁴. The torsional inertia uses Ix + Iy.
    pub j: f64,
    /// Timoshenko shear parameter of the x–z plane (0: Euler–Bernoulli).
    pub phi_x: f64,
    /// Timoshenko shear parameter of the y–z plane.
    pub phi_y: f64,
    /// Whether the rotary inertia of the sections is included.
    pub rotary_inertia: bool,
}

/// Local stiffness, mass and (for spinning shafts) unit-speed gyroscopic matrices.
pub struct BeamMatrices {
    /// Stiffness, 12×12.
    pub k: Mat<f64>,
    /// Mass, 12×12.
    pub m: Mat<f64>,
    /// Gyroscopic matrix per rad/s of spin about local +z, 12×12 (skew-symmetric).
    pub g: Mat<f64>,
}

/// The full local matrices of a beam element.
pub fn beam_matrices(p: &BeamProps) -> BeamMatrices {
    let l = p.length;
    let mut k = Mat::zeros(12, 12);
    let mut m = Mat::zeros(12, 12);
    let mut g = Mat::zeros(12, 12);

    add_plane(&mut k, &plane_stiffness(p.e * p.iy, l, p.phi_x), true);
    add_plane(&mut k, &plane_stiffness(p.e * p.ix, l, p.phi_y), false);
    let ea = p.e * p.area / l;
    add_bar(&mut k, 2, ea, -ea);
    let gj = p.g * p.j / l;
    add_bar(&mut k, 5, gj, -gj);

    let rho_a = p.rho * p.area;
    add_plane(&mut m, &plane_mass_translational(rho_a, l, p.phi_x), true);
    add_plane(&mut m, &plane_mass_translational(rho_a, l, p.phi_y), false);
    if p.rotary_inertia {
        add_plane(&mut m, &plane_mass_rotary(p.rho * p.iy, l, p.phi_x), true);
        add_plane(&mut m, &plane_mass_rotary(p.rho * p.ix, l, p.phi_y), false);
    }
    add_bar(&mut m, 2, rho_a * l / 3.0, rho_a * l / 6.0);
    // Torsional inertia uses the polar moment Ix + Iy (for a circle, equal to J).
    let rho_j = p.rho * (p.ix + p.iy);
    add_bar(&mut m, 5, rho_j * l / 3.0, rho_j * l / 6.0);

    // Gyroscopic coupling from the distributed polar inertia ρ·Ip (Ip = Ix + Iy). In plane
    // coordinates the spin couples ψ_x and ψ_y as [[0, P], [−P, 0]], which for a disk gives
    // the (rx, ry) block [[0, Ip], [−Ip, 0]] of SPEC §2.
    let phi = 0.5 * (p.phi_x + p.phi_y);
    let pm = plane_mass_rotary(p.rho * (p.ix + p.iy), l, phi);
    let (xi, xs) = X_PLANE;
    let (yi, ys) = Y_PLANE;
    for i in 0..4 {
        for j in 0..4 {
            g[(xi[i], yi[j])] += xs[i] * ys[j] * pm[i][j];
            g[(yi[i], xi[j])] -= ys[i] * xs[j] * pm[i][j];
        }
    }
    BeamMatrices { k, m, g }
}

/// Shear coefficient of a hollow circular section (SPEC §1), ξ = ID/OD.
pub fn hollow_circle_shear_coefficient(nu: f64, xi: f64) -> f64 {
    let s = (1.0 + xi * xi).powi(2);
    6.0 * (1.0 + nu) * s / ((7.0 + 6.0 * nu) * s + (20.0 + 12.0 * nu) * xi * xi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn props(phi: f64) -> BeamProps {
        BeamProps {
            length: 0.5,
            e: 2e11,
            g: 8e10,
            rho: 7800.0,
            area: 1e-3,
            ix: 1e-7,
            iy: 1e-7,
            j: 2e-7,
            phi_x: phi,
            phi_y: phi,
            rotary_inertia: true,
        }
    }

    #[test]
    fn rigid_translation_carries_element_mass() {
        let p = props(0.3);
        let mats = beam_matrices(&p);
        for dof in 0..3 {
            let mut v = Mat::<f64>::zeros(12, 1);
            v[(dof, 0)] = 1.0;
            v[(dof + 6, 0)] = 1.0;
            let mass = (v.transpose() * &mats.m * &v)[(0, 0)];
            let expected = p.rho * p.area * p.length;
            assert!(
                (mass - expected).abs() < 1e-12 * expected,
                "dof {dof}: {mass}"
            );
        }
    }

    #[test]
    fn rigid_rotation_has_no_strain_energy() {
        // Rotation θ about x: uy = −θ·z, rx = θ; about y: ux = θ·z, ry = θ.
        let p = props(0.7);
        let mats = beam_matrices(&p);
        let mut v = Mat::<f64>::zeros(12, 1);
        v[(3, 0)] = 1.0;
        v[(9, 0)] = 1.0;
        v[(7, 0)] = -p.length;
        assert!((&mats.k * &v).norm_max() < 1e-6);
        let mut w = Mat::<f64>::zeros(12, 1);
        w[(4, 0)] = 1.0;
        w[(10, 0)] = 1.0;
        w[(6, 0)] = p.length;
        assert!((&mats.k * &w).norm_max() < 1e-6);
    }

    #[test]
    fn gyroscopic_matrix_is_skew() {
        let mats = beam_matrices(&props(0.2));
        let s = &mats.g + mats.g.transpose();
        assert!(s.norm_max() < 1e-15);
        assert!(mats.g.norm_max() > 0.0);
    }

    #[test]
    fn solid_circle_shear_coefficient() {
        // ξ = 0: κ = 6(1+ν)/(7+6ν), Cowper's value for a solid circle.
        let nu = 0.3;
        let k = hollow_circle_shear_coefficient(nu, 0.0);
        assert!((k - 6.0 * 1.3 / (7.0 + 1.8)).abs() < 1e-15);
    }
}
