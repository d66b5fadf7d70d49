//! A slider-crank with a flexible connecting rod: a rigid crank of radius
//! r = 0.15 m pinned to the ground and driven at 2 pi rad/s, an ANCF rod of
//! length l = 0.5 m (8 elements) pinned to the crank pin and to a rigid
//! slider on a horizontal prismatic joint. Scene:
//! `examples/scenes/slider_crank.json` (2 s, HHT alpha = -0.1, h = 1e-3 s).
//!
//! 1. With the shipped steel rod (E = 200 GPa) the mechanism is rigid to
//!    within the rod's strain (< 1e-6): the slider follows the closed form
//!    `x(theta) = r cos(theta) + sqrt(l^2 - r^2 sin^2(theta))`, asserted within
//!    1e-4 relative at every step.
//! 2. The non-dimensional path (paper scales, h* = h / T) gives the same
//!    history to round-off (asserted below 1e-9 m).
//! 3. A soft rod (E = 2 GPa) bends under its own inertia and weight: the
//!    transverse deflection of its midpoint from the pin-to-pin chord is
//!    plotted over time to `target/examples/slider_crank_midpoint.svg`,
//!    against the steel rod's.
//!
//! Run: `cargo run --release --example slider_crank`

use std::path::PathBuf;

use flexmb::output::Trajectory;
use flexmb::scene::{BodyDef, ScalesDef, Scene};
use flexmb::{report, simulation};

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/scenes/slider_crank.json"
);
/// Crank radius, rod length (m) and drive speed (rad/s) of the scene.
const R: f64 = 0.15;
const L: f64 = 0.5;
const OMEGA: f64 = 2.0 * std::f64::consts::PI;

/// The rigid slider-crank's slider position at crank angle `theta`.
fn closed_form(theta: f64) -> f64 {
    R * theta.cos() + (L * L - (R * theta.sin()).powi(2)).sqrt()
}

/// Transverse deflection (m) of the rod's midpoint from the chord between
/// the crank pin and the slider, at every sample.
fn midpoint_deflection(t: &Trajectory) -> Vec<(f64, f64)> {
    let (a, b, m) = (
        t.sensor("crank_pin").expect("sensor crank_pin"),
        t.sensor("slider").expect("sensor slider"),
        t.sensor("rod_mid").expect("sensor rod_mid"),
    );
    t.times
        .iter()
        .enumerate()
        .map(|(k, &time)| {
            let chord = [b[k][0] - a[k][0], b[k][1] - a[k][1]];
            let off = [m[k][0] - a[k][0], m[k][1] - a[k][1]];
            let cross = chord[0] * off[1] - chord[1] * off[0];
            (time, cross / chord[0].hypot(chord[1]))
        })
        .collect()
}

fn main() -> flexmb::Result<()> {
    let scene = Scene::from_file(SCENE)?;
    let run = simulation::run(&scene)?;
    for w in &run.warnings {
        println!("note: {w}");
    }
    let slider = run.trajectory.sensor("slider").expect("sensor slider");
    let error = run
        .trajectory
        .times
        .iter()
        .zip(slider)
        .map(|(&t, p)| {
            let x = closed_form(OMEGA * t);
            ((p[0] - x) / x).abs()
        })
        .fold(0.0, f64::max);
    let stiff = midpoint_deflection(&run.trajectory);
    let peak = |d: &[(f64, f64)]| d.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    println!(
        "steel rod: slider vs closed form max rel error {error:.2e} (bound 1e-4); \
         max rod strain {:.2e}; midpoint deflection <= {:.2e} m; {} steps, {:.2} Newton iterations/step, {:.3} s wall",
        run.max_strain,
        peak(&stiff),
        run.stats.steps,
        run.stats.newton_iterations as f64 / run.stats.steps as f64,
        run.wall_time_s
    );
    assert!(
        error < 1e-4,
        "slider off the rigid closed form by {error:e}"
    );
    assert!(run.max_constraint_violation < 1e-9);

    // The same run through the non-dimensional layer at h* = h / T.
    let nd = simulation::non_dimensional(&scene, ScalesDef::Paper)?;
    let nd_run = simulation::run(&nd)?;
    let t_nd = nd_run.scales.time;
    let difference = nd_run.trajectory.largest_distance(&run.trajectory);
    println!(
        "non-dimensional path (T = {t_nd:.4} s, h* = {:.4e}): max sensor difference {difference:.2e} m (bound 1e-9), {:.3} s wall",
        nd.solver.step, nd_run.wall_time_s
    );
    assert!(difference < 1e-9, "ND and DIM differ by {difference:e} m");

    // A soft rod: visible bending.
    let mut soft = scene.clone();
    if let Some(BodyDef::AncfBeam { youngs_modulus, .. }) = soft.bodies.get_mut("rod") {
        *youngs_modulus = 2e9;
    }
    let soft_run = simulation::run(&soft)?;
    let bent = midpoint_deflection(&soft_run.trajectory);
    println!(
        "soft rod (E = 2 GPa): midpoint deflection up to {:.2e} m, max strain {:.2e}, {:.3} s wall",
        peak(&bent),
        soft_run.max_strain,
        soft_run.wall_time_s
    );
    assert!(
        peak(&bent) > 10.0 * peak(&stiff),
        "the soft rod must bend visibly"
    );
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/examples");
    std::fs::create_dir_all(&out).map_err(|e| flexmb::Error::Io {
        path: out.display().to_string(),
        message: e.to_string(),
    })?;
    let path = out.join("slider_crank_midpoint.svg");
    let mm = |d: Vec<(f64, f64)>| d.into_iter().map(|(t, y)| (t, 1e3 * y)).collect();
    report::line_chart(
        &path,
        "Slider-crank: connecting-rod midpoint deflection from the pin-to-pin chord",
        ("time t (s)", "deflection (mm)"),
        &[("E = 2 GPa", mm(bent)), ("E = 200 GPa", mm(stiff))],
    )?;
    println!("plot: {}", path.display());
    Ok(())
}
