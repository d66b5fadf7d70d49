//! The assembled iteration matrix against central finite differences of the
//! assembled residual, in both the dimensional and the scaled system: this
//! checks the global scatter, the constraint blocks and the scaling layer's
//! congruence together.

mod common;

use common::{dense_matrix, residual};
use flexmb::integrator::Dae;
use flexmb::scene::{ScalesDef, Scene};
use flexmb::system::System;
use flexmb::{Model, Scales, samples};

/// `c_mass` weights the mass block against the stiffness: chosen per case so
/// that both are visible at the row-wise tolerance.
fn check(scene: &Scene, scales_def: ScalesDef, c_mass: f64) {
    let model = Model::from_scene(scene).unwrap();
    let scales = match scales_def {
        ScalesDef::None => Scales::identity(),
        _ => Scales::from_def(&model, scales_def).unwrap(),
    };
    let mut sys = System::new(model, scales);
    let (nq, n) = (sys.n_q(), sys.pattern().n());
    let q0 = sys.initial_coordinates();
    // A deformed state: displacements of a few per cent of the beam length
    // (slopes: of its element length), and non-zero multipliers.
    let w = sys.increment_weights().to_vec();
    let mut x: Vec<f64> = q0.clone();
    for (i, xi) in x.iter_mut().enumerate() {
        *xi += 0.03 * (i as f64 * 1.7).sin() / w[i];
    }
    x.extend((0..n - nq).map(|k| 0.5 + k as f64));
    let analytic = dense_matrix(&mut sys, 0.0, &x[..nq], &x[nq..], c_mass);
    // Row-wise scale: FD round-off is ~1e-16 of the row's largest term
    // divided by the step, truncation ~h^2; 1e-6 of the row's largest entry
    // is far above both and far below any wrong entry that matters.
    let row_scale: Vec<f64> = analytic
        .iter()
        .map(|r| r.iter().fold(0.0_f64, |a, v| a.max(v.abs())))
        .collect();
    for j in 0..n {
        // Step relative to the coordinate's size; multipliers enter linearly.
        let h = 1e-6 * x[j].abs().max(1e-3 / w.get(j).copied().unwrap_or(1.0));
        let (mut p, mut m) = (x.clone(), x.clone());
        p[j] += h;
        m[j] -= h;
        let rp = residual(&mut sys, &p, &q0, c_mass);
        let rm = residual(&mut sys, &m, &q0, c_mass);
        for i in 0..n {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            assert!(
                (fd - analytic[i][j]).abs() <= 1e-6 * row_scale[i],
                "{scales_def:?}: entry ({i}, {j}): analytic {} vs FD {fd}",
                analytic[i][j]
            );
        }
    }
}

#[test]
fn cantilever_tangent_matches_finite_differences() {
    for s in [
        ScalesDef::None,
        ScalesDef::Paper,
        ScalesDef::Custom {
            length: 0.3,
            force: 7.0,
        },
    ] {
        // 1/(beta h^2) at h = 1e-3 s, the cantilever's usual step.
        check(&samples::cantilever(3), s, 3.3e6);
    }
}

#[test]
fn pendulum_tangent_matches_finite_differences() {
    for s in [ScalesDef::None, ScalesDef::Paper] {
        check(&samples::pendulum(4), s, 1e5);
    }
}

#[test]
fn rigid_link_with_beam_tangent_matches_finite_differences() {
    // A rigid link pinned to ground at a local point, carrying a beam on a
    // second local point: pin Jacobians, the rigid mass and the
    // Phi_qq lambda term of the angles.
    let phi: f64 = -1.2;
    let (c, s) = (phi.cos(), phi.sin());
    let end = [0.6 * c, 0.6 * s];
    let text = serde_json::json!({
        "gravity": [0.0, -9.8],
        "bodies": {
            "link": {"type": "rigid", "position": [0.3 * c, 0.3 * s], "angle": phi, "mass": 1.5, "inertia": 0.05},
            "beam": {"type": "ancf_beam", "start": end, "end": [end[0] + 0.5, end[1]], "elements": 2,
                     "density": 8030.0, "youngs_modulus": 193e7, "section": {"circle": 0.02}}
        },
        "joints": [
            {"type": "revolute", "body": "link", "point": [-0.3, 0.0], "ground": [0.0, 0.0]},
            {"type": "revolute", "body": "beam", "node": 0, "to": {"body": "link", "point": [0.3, 0.0]}}
        ]
    })
    .to_string();
    let scene = Scene::from_json(&text).unwrap();
    for s in [
        ScalesDef::None,
        ScalesDef::Custom {
            length: 0.4,
            force: 3.0,
        },
    ] {
        check(&scene, s, 1e5);
    }
}
