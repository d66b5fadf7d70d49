//! Element-level checks of the ANCF beam: closed forms, an independent
//! implementation's numbers, and every analytic tangent against central
//! finite differences.

use approx::assert_relative_eq;
use flexmb::model::beam::{AncfElement, Deformation, Mat8, Vec8};

// Cross-check data: one element of the linear stiffness model in SI,
// dimensional coordinates, from an independent numpy implementation
// (shared/data/element_vectors.json of the flexmb project, copied here).
const LENGTH: f64 = 0.25;
const DENSITY: f64 = 8030.0;
const YOUNGS: f64 = 193000000000.0;
const AREA: f64 = 0.00031415926535897936;
const SECOND_MOMENT: f64 = 7.853981633974483e-09;
const GRAVITY: [f64; 2] = [0.0, -9.81];
const STATE: [f64; 8] = [0.001, -0.002, 1.01, 0.05, 0.253, -0.01, 0.98, 0.08];
const CHORD_STRAIN: f64 = 0.008507808596443178;
const MASS: [[f64; 8]; 8] = [
    [
        0.2342506122201704,
        0.0,
        0.008258835687249597,
        0.0,
        0.08108675038390513,
        0.0,
        -0.004880221087920217,
        0.0,
    ],
    [
        0.0,
        0.2342506122201704,
        0.0,
        0.008258835687249597,
        0.0,
        0.08108675038390513,
        0.0,
        -0.004880221087920217,
    ],
    [
        0.008258835687249597,
        0.0,
        0.000375401622147709,
        0.0,
        0.004880221087920217,
        0.0,
        -0.0002815512166107817,
        0.0,
    ],
    [
        0.0,
        0.008258835687249597,
        0.0,
        0.000375401622147709,
        0.0,
        0.004880221087920217,
        0.0,
        -0.0002815512166107817,
    ],
    [
        0.08108675038390513,
        0.0,
        0.004880221087920217,
        0.0,
        0.2342506122201704,
        0.0,
        -0.008258835687249597,
        0.0,
    ],
    [
        0.0,
        0.08108675038390513,
        0.0,
        0.004880221087920217,
        0.0,
        0.2342506122201704,
        0.0,
        -0.008258835687249597,
    ],
    [
        -0.004880221087920217,
        0.0,
        -0.0002815512166107817,
        0.0,
        -0.008258835687249597,
        0.0,
        0.000375401622147709,
        0.0,
    ],
    [
        0.0,
        -0.004880221087920217,
        0.0,
        -0.0002815512166107817,
        0.0,
        -0.008258835687249597,
        0.0,
        0.000375401622147709,
    ],
];
const GRAVITY_FORCE: [f64; 8] = [
    0.0,
    -3.093459527145981,
    0.0,
    -0.12889414696441587,
    0.0,
    -3.093459527145981,
    0.0,
    0.12889414696441587,
];
const INTERNAL_FORCE: [f64; 8] = [
    -525103.2426228339,
    54745.381906805975,
    -136.28162400694646,
    4275.4602659580805,
    525103.2426228339,
    -54745.381906805975,
    -1144.8927175493523,
    5284.071359500486,
];
const INTERNAL_TANGENT: [[f64; 8]; 8] = [
    [
        248618603.04001614,
        -7777090.989065275,
        197103.7448548158,
        0.0,
        -248618603.04001614,
        7777090.989065275,
        197103.7448548158,
        0.0,
    ],
    [
        -12459813.992079545,
        4035786.535002197,
        0.0,
        197103.7448548158,
        12459813.992079545,
        -4035786.535002197,
        0.0,
        197103.7448548158,
    ],
    [
        124381.0950955971,
        2308.655547911704,
        41448.1529992254,
        0.0,
        -124381.0950955971,
        -2308.655547911704,
        7827.7832144785525,
        0.0,
    ],
    [
        -436335.8985553148,
        210955.6781422861,
        0.0,
        41448.1529992254,
        436335.8985553148,
        -210955.6781422861,
        0.0,
        7827.7832144785525,
    ],
    [
        -248618603.04001614,
        7777090.989065275,
        -197103.7448548158,
        0.0,
        248618603.04001614,
        -7777090.989065275,
        -197103.7448548158,
        0.0,
    ],
    [
        12459813.992079545,
        -4035786.535002197,
        0.0,
        -197103.7448548158,
        -12459813.992079545,
        4035786.535002197,
        0.0,
        -197103.7448548158,
    ],
    [
        427392.13575900963,
        -7310.742568387103,
        7827.7832144785525,
        0.0,
        -427392.13575900963,
        7310.742568387103,
        41448.1529992254,
        0.0,
    ],
    [
        -739346.9392187278,
        220575.07625858492,
        0.0,
        7827.7832144785525,
        739346.9392187278,
        -220575.07625858492,
        0.0,
        41448.1529992254,
    ],
];

fn element() -> AncfElement {
    AncfElement::new(
        LENGTH,
        DENSITY * AREA,
        YOUNGS * AREA,
        YOUNGS * SECOND_MOMENT,
    )
}

fn state() -> Vec8 {
    Vec8::from_column_slice(&STATE)
}

fn internal_force(el: &AncfElement, e: &Vec8) -> Vec8 {
    el.force(&Deformation::of_coordinates(e, LENGTH), &Vec8::zeros())
        .0
}

fn internal_tangent(el: &AncfElement, e: &Vec8) -> Mat8 {
    el.bending_stiffness()
        + el.axial_tangent(&el.axial_state(&Deformation::of_coordinates(e, LENGTH)))
}

fn mat8(rows: &[[f64; 8]; 8]) -> Mat8 {
    Mat8::from_fn(|i, j| rows[i][j])
}

/// Largest |entry| of a matrix, the scale for entry-wise tolerances.
fn max_abs(m: &Mat8) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(x.abs()))
}

#[test]
fn mass_matrix_matches_independent_implementation() {
    // Exact rational entries times rho A l: agreement to round-off.
    assert_relative_eq!(element().mass(), mat8(&MASS), max_relative = 1e-13);
}

#[test]
fn gravity_force_matches_independent_implementation() {
    let f = element().gravity(GRAVITY);
    assert_relative_eq!(
        f,
        Vec8::from_column_slice(&GRAVITY_FORCE),
        epsilon = 1e-13,
        max_relative = 1e-13
    );
}

#[test]
fn chord_strain_matches_independent_implementation() {
    let s = element().axial_state(&Deformation::of_coordinates(&state(), LENGTH));
    assert_relative_eq!(s.strain, CHORD_STRAIN, max_relative = 1e-12);
}

#[test]
fn internal_force_matches_independent_implementation() {
    let el = element();
    let f = internal_force(&el, &state());
    let reference = Vec8::from_column_slice(&INTERNAL_FORCE);
    // Relative to the force's size: entries of order 1e5 N computed from
    // a strain ~1e-2 carry ~1e-16 / 1e-2 relative round-off each.
    let scale = reference.amax();
    for i in 0..8 {
        assert!(
            (f[i] - reference[i]).abs() <= 1e-11 * scale,
            "entry {i}: {} vs {}",
            f[i],
            reference[i]
        );
    }
}

/// Asserts `|a_ij - b_ij| <= tol * max |b|` entry by entry.
fn assert_close(a: &Mat8, b: &Mat8, tol: f64, label: &str) {
    let scale = max_abs(b);
    for i in 0..8 {
        for j in 0..8 {
            let (x, y) = (a[(i, j)], b[(i, j)]);
            assert!(
                (x - y).abs() <= tol * scale,
                "{label}: ({i}, {j}): {x} vs {y}"
            );
        }
    }
}

#[test]
fn internal_tangent_matches_independent_implementation() {
    let el = element();
    let t = internal_tangent(&el, &state());
    assert_close(&t, &mat8(&INTERNAL_TANGENT), 1e-11, "tangent");
}

/// Central differences of `f` at `e`, column j = d f / d e_j.
fn central_difference(f: impl Fn(&Vec8) -> Vec8, e: &Vec8, h: f64) -> Mat8 {
    let mut out = Mat8::zeros();
    for j in 0..8 {
        let (mut p, mut m) = (*e, *e);
        p[j] += h;
        m[j] -= h;
        out.set_column(j, &((f(&p) - f(&m)) / (2.0 * h)));
    }
    out
}

#[test]
fn internal_tangent_matches_central_differences_at_several_states() {
    let el = element();
    let straight = Vec8::from_column_slice(&[0.0, 0.0, 1.0, 0.0, LENGTH, 0.0, 1.0, 0.0]);
    let (c, s) = (0.8_f64, 0.6_f64);
    let rotated_stretched = Vec8::from_column_slice(&[
        0.1,
        -0.2,
        1.02 * c,
        1.02 * s,
        0.1 + 1.02 * LENGTH * c,
        -0.2 + 1.02 * LENGTH * s,
        1.02 * c,
        1.02 * s,
    ]);
    let bent = Vec8::from_column_slice(&[0.0, 0.0, 0.9, 0.3, 0.24, 0.02, 0.95, -0.2]);
    for e in [state(), straight, rotated_stretched, bent] {
        let analytic = internal_tangent(&el, &e);
        // h = 1e-7 m on coordinates of size ~0.1-1: truncation ~h^2 |Q'''|,
        // round-off ~1e-16 |Q| / h; both below 1e-6 of the tangent's size.
        let fd = central_difference(|x| internal_force(&el, x), &e, 1e-7);
        assert_close(&fd, &analytic, 1e-6, &format!("state {e}"));
    }
}

#[test]
fn displacement_and_absolute_forms_agree() {
    // The same state written as absolute coordinates and as a displacement
    // from the straight reference along +x gives the same forces.
    let el = element();
    let reference = Vec8::from_column_slice(&[0.0, 0.0, 1.0, 0.0, LENGTH, 0.0, 1.0, 0.0]);
    let u = state() - reference;
    let a = Vec8::from_column_slice(&[0.1, -0.2, 0.3, 0.0, -0.1, 0.05, 0.0, 0.2]);
    let (fa, sa) = el.force(&Deformation::of_coordinates(&state(), LENGTH), &a);
    let (fd, sd) = el.force(&Deformation::of_displacement(&u, LENGTH, [1.0, 0.0]), &a);
    assert_relative_eq!(sa, sd, max_relative = 1e-12);
    assert_relative_eq!(fa, fd, epsilon = 1e-9 * fa.amax());
}

#[test]
fn displacement_form_keeps_fine_mesh_forces_exact() {
    // A 0.1 mm element 0.7 m from the origin, bent by a 1e-9 slope change:
    // the bending force from displacements matches the closed form
    // K_T u; from absolute coordinates the chord's 1e-16 m of round-off
    // dominates it.
    let l = 1e-4;
    let el = AncfElement::new(l, DENSITY * AREA, YOUNGS * AREA, YOUNGS * SECOND_MOMENT);
    let u = Vec8::from_column_slice(&[0.0, 0.0, 0.0, 1e-9, 0.0, 0.0, 0.0, -1e-9]);
    let exact = el.bending_stiffness() * u;
    let (fd, _) = el.force(
        &Deformation::of_displacement(&u, l, [1.0, 0.0]),
        &Vec8::zeros(),
    );
    assert_relative_eq!(fd, exact, epsilon = 1e-10 * exact.amax());
    let start = 0.7;
    let absolute = Vec8::from_column_slice(&[start, 0.0, 1.0, 1e-9, start + l, 0.0, 1.0, -1e-9]);
    let (fa, _) = el.force(&Deformation::of_coordinates(&absolute, l), &Vec8::zeros());
    assert!(
        (fa - exact).amax() > 1e-3 * exact.amax(),
        "absolute form unexpectedly exact"
    );
}

#[test]
fn bending_stiffness_is_symmetric_and_gravity_sums_to_weight() {
    let el = element();
    let k = el.bending_stiffness();
    assert_relative_eq!(k, k.transpose(), max_relative = 1e-15);
    let f = el.gravity([0.0, -9.81]);
    // Translational entries sum to the element's weight.
    assert_relative_eq!(f[1] + f[5], -el.rho_a * LENGTH * 9.81, max_relative = 1e-14);
}
