//! A four-bar linkage with a flexible coupler, built in Rust: ground
//! pivots A = (0, 0) and D = (1, 0) m, a rigid steel crank AB of 0.2 m
//! driven at 2 pi rad/s, a steel ANCF coupler BC of 1 m (solid circle of
//! 20 mm, 8 elements) and a rigid steel rocker DC of 0.6 m, under
//! gravity, for 1 s (one turn of the crank).
//! Run: `cargo run --release --example four_bar`
//!
//! The starting pose is chosen so that the loop closes exactly: the crank
//! along +x (B = (0.2, 0)) and the rocker upright (C = (1, 0.6)), so
//! |BC| = sqrt(0.8^2 + 0.6^2) = 1. Grashof: 0.2 + 1 < 0.6 + 1, the
//! crank is the shortest link, so it turns fully and the rocker rocks.
//!
//! Checked against the rigid four-bar's closed form: at crank angle
//! `theta`, C is where the circles of radius b about B and c about D
//! meet, on the branch of the start. The coupler is stiff (EA = 66 MN),
//! so the flexible rocker angle differs from the rigid one by what its
//! chord's stretch `delta` allows, `delta / (c sin mu)` with the
//! transmission angle `mu` (the angle between coupler and rocker). The
//! stretch is at most `F L / (E A)` for the largest pin force `F`
//! (measured by the coupler-rocker pin's reaction sensor; the bending
//! sag's shortening `~ (pi w)^2 / (4 L)` for a sag `w` of 0.2 mm is
//! 1e-7 m, of the same order); the example asserts the error below 10
//! times that bound (the sag's estimate is static; the coupler's
//! inertia bends it too), plus 1e-9 rad for the joints' tolerance.
//! Measured: the largest difference over the run is 0.10 of the
//! asserted bound (6.3e-7 rad at t = 0.75 s among the printed times);
//! with a coupler 100 times stiffer it falls 100-fold (5e-9 rad at
//! t = 0.5-1 s), so it is the coupler's compliance, as estimated. The
//! closed form's other branch is off by more than 1 rad.

use std::f64::consts::PI;

use flexmb::prelude::*;

const CRANK: f64 = 0.2;
const COUPLER: f64 = 1.0;
const ROCKER: f64 = 0.6;
const SPEED: f64 = 2.0 * PI;
/// The ground pivots A and D, the crank pin B and the rocker pin C at the
/// start (m).
const A: [f64; 2] = [0.0, 0.0];
const B: [f64; 2] = [CRANK, 0.0];
const C: [f64; 2] = [1.0, ROCKER];
const D: [f64; 2] = [1.0, 0.0];

fn four_bar() -> Result<Scene> {
    let mut b = SceneBuilder::new();
    let (link, rod) = (SectionDef::rectangle(0.01, 0.03), SectionDef::circle(0.02));
    let crank = b.add(BarBuilder::solid(A, B, STEEL.density, link.clone()).name("crank"));
    let coupler = b.add(BeamBuilder::new(B, C, 8, STEEL, rod).name("coupler"));
    let rocker = b.add(BarBuilder::solid(D, C, STEEL.density, link).name("rocker"));
    b.revolute(crank.start(), Ground.at(A));
    b.drive_angle(&crank, Motion::Speed(SPEED));
    b.revolute(coupler.start(), crank.end());
    let pin = b.revolute(coupler.end(), rocker.end());
    b.revolute(rocker.start(), Ground.at(D));
    b.sensor_of("rocker", rocker.centre(), Quantity::Angle);
    b.sensor_of("crank", crank.centre(), Quantity::Angle);
    b.reaction_sensor("pin", pin);
    b.gravity([0.0, -9.81]).end_time(1.0).step(1e-3).hht(-0.1);
    b.build()
}

/// The rigid four-bar's rocker angle (rad) at crank angle `theta` (rad),
/// and the transmission angle (rad): C where the circles about B (radius
/// b) and D (radius c) meet, on the side of the start (C above BD).
fn rigid_rocker(theta: f64) -> (f64, f64) {
    let (bx, by) = (CRANK * theta.cos(), CRANK * theta.sin());
    let (ux, uy) = (bx - 1.0, by); // D -> B
    let d = ux.hypot(uy);
    let (ux, uy) = (ux / d, uy / d);
    let x = (ROCKER * ROCKER - COUPLER * COUPLER + d * d) / (2.0 * d);
    let h = (ROCKER * ROCKER - x * x).sqrt();
    // C = D + x u - h n with n = (-uy, ux): the branch of C = (1, 0.6).
    let (cx, cy) = (1.0 + x * ux + h * uy, x * uy - h * ux);
    let rocker = cy.atan2(cx - 1.0);
    let (ex, ey) = (cx - bx, cy - by); // the coupler, B -> C
    let mu = ((ex * (cx - 1.0) + ey * cy) / (COUPLER * ROCKER)).acos();
    (rocker, mu)
}

fn main() -> Result<()> {
    let scene = four_bar()?;
    let run = simulation::run(&scene)?;
    let t = &run.trajectory;
    let (rocker, crank) = (t.channel("rocker").unwrap(), t.channel("crank").unwrap());
    let (fx, fy) = (t.channel("pin.fx").unwrap(), t.channel("pin.fy").unwrap());
    let force = fx
        .iter()
        .zip(fy)
        .map(|(x, y)| x.hypot(*y))
        .fold(0.0, f64::max);
    let (a, i) = SectionDef::circle(0.02).constants("coupler")?;
    let sag = 5.0 * STEEL.density * a * 9.81 * COUPLER.powi(4) / (384.0 * STEEL.youngs_modulus * i);
    let stretch =
        force * COUPLER / (STEEL.youngs_modulus * a) + (PI * sag).powi(2) / (4.0 * COUPLER);
    println!(
        "{} steps, {:.2} Newton iterations per step; largest pin force {force:.2} N, coupler stretch bound {stretch:.2e} m",
        run.stats.steps,
        run.stats.newton_iterations as f64 / run.stats.steps as f64
    );
    println!("   t (s)   crank (rad)   rocker (rad)   rigid (rad)   difference   bound");
    let mut worst: f64 = 0.0;
    for (k, &time) in t.times.iter().enumerate() {
        let theta = crank[k];
        assert!(
            (theta - SPEED * time).abs() < 1e-9,
            "the crank follows its driver"
        );
        let (exact, mu) = rigid_rocker(theta);
        let error = (rocker[k] - exact).abs();
        let bound = 10.0 * stretch / (ROCKER * mu.sin()) + 1e-9;
        assert!(
            error < bound,
            "t = {time}: rocker off the rigid closed form by {error:e} rad (bound {bound:e})"
        );
        worst = worst.max(error / bound);
        if k % 250 == 0 {
            println!(
                "{time:8.3} {theta:13.6} {:14.8} {exact:13.8} {error:12.2e} {bound:9.2e}",
                rocker[k]
            );
        }
    }
    println!("largest difference / bound over the run: {worst:.3}");
    Ok(())
}
