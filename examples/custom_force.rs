//! A force law the built-ins lack, written in Rust: quadratic air drag
//! `f = -c |v| v` on a falling ball (a point mass), against its closed form.
//! Run: `cargo run --release --example custom_force`
//!
//! Released from rest under gravity `g`, the ball's downward speed is
//! `w(t) = v_t tanh(g t / v_t)` with the terminal speed `v_t = sqrt(m g / c)`,
//! and its drop `(v_t^2 / g) ln cosh(g t / v_t)`. The law gives its
//! Jacobian `df/dv = -c (|v| I + v v^T / |v|)` in one run and leaves it to
//! the engine's finite differences in the other: the trajectories agree
//! to the Newton tolerance, and both follow the closed form to the
//! integrator's O(h^2) error.

use flexmb::element::user::{Attach, ForceLaw};
use flexmb::prelude::*;
use flexmb::simulation::Simulation;

/// Quadratic drag on one point, with or without its analytic Jacobian.
struct Drag {
    /// Drag constant `c = rho_air C_d A / 2` (kg/m).
    c: f64,
    analytic: bool,
}

impl ForceLaw for Drag {
    fn name(&self) -> &str {
        "air drag"
    }

    fn attachments(&self) -> Vec<Attach> {
        vec![Attach::Point(NodeRef::new("ball"))]
    }

    fn forces(&self, _t: f64, _y: &[f64], v: &[f64], f: &mut [f64]) {
        let speed = v[0].hypot(v[1]);
        f[0] = -self.c * speed * v[0];
        f[1] = -self.c * speed * v[1];
    }

    fn jacobians(
        &self,
        _t: f64,
        _y: &[f64],
        v: &[f64],
        df_dy: &mut [f64],
        df_dv: &mut [f64],
    ) -> bool {
        if !self.analytic {
            return false;
        }
        df_dy.fill(0.0);
        let speed = v[0].hypot(v[1]);
        for i in 0..2 {
            for j in 0..2 {
                let outer = if speed > 0.0 {
                    v[i] * v[j] / speed
                } else {
                    0.0
                };
                let identity = if i == j { speed } else { 0.0 };
                df_dv[2 * i + j] = -self.c * (identity + outer);
            }
        }
        true
    }
}

const MASS: f64 = 1.0;
const G: f64 = 9.81;
const C: f64 = 0.05;

fn scene() -> Result<Scene> {
    let mut b = SceneBuilder::new();
    let ball = b.add(PointMassBuilder::new([0.0, 0.0], MASS).name("ball"));
    b.sensor("ball", ball.point());
    b.sensor_of("speed", ball.point(), Quantity::Velocity);
    b.gravity([0.0, -G])
        .end_time(3.0)
        .step(1e-3)
        .generalized_alpha(0.9);
    b.build()
}

/// The largest drop and speed errors (m, m/s) against the closed form.
fn errors(run: &Run) -> (f64, f64) {
    let vt = (MASS * G / C).sqrt();
    let traj = &run.trajectory;
    let (y, v) = (
        traj.sensor("ball").unwrap(),
        traj.velocity("speed").unwrap(),
    );
    let mut worst = (0.0_f64, 0.0_f64);
    for (k, &t) in traj.times.iter().enumerate() {
        let drop = vt * vt / G * (G * t / vt).cosh().ln();
        let speed = vt * (G * t / vt).tanh();
        worst.0 = worst.0.max((y[k][1] + drop).abs());
        worst.1 = worst.1.max((v[k][1] + speed).abs());
    }
    worst
}

fn main() -> flexmb::Result<()> {
    let mut last = None;
    for analytic in [true, false] {
        let law = Box::new(Drag { c: C, analytic });
        let run = Simulation::with_force_laws(&scene()?, vec![law])?.run()?;
        let (drop, speed) = errors(&run);
        let final_speed = -run.trajectory.velocity("speed").unwrap().last().unwrap()[1];
        println!(
            "{} Jacobian: speed at 3 s {final_speed:.6} m/s (terminal {:.6}); errors against the closed form: drop {drop:.2e} m, speed {speed:.2e} m/s; {} steps, {:.2} Newton iterations/step, {} LUs, {:.4} s wall",
            if analytic {
                "analytic"
            } else {
                "finite-difference"
            },
            (MASS * G / C).sqrt(),
            run.stats.steps,
            run.stats.newton_iterations as f64 / run.stats.steps as f64,
            run.stats.factorizations,
            run.wall_time_s
        );
        // h = 1e-3 s and g h / v_t = 7e-4: the O(h^2) error of a 30 m
        // drop is of order 1e-6 m.
        assert!(
            drop < 1e-5 && speed < 1e-5,
            "drop {drop:e} m, speed {speed:e} m/s"
        );
        if let Some(previous) = last.replace(run.trajectory.sensor("ball").unwrap().to_vec()) {
            // The Jacobian changes Newton's path, not its solution: the
            // runs agree to the Newton tolerance (1e-10 of 1 m) per step.
            let gap = previous
                .iter()
                .zip(run.trajectory.sensor("ball").unwrap())
                .map(|(a, b)| (a[1] - b[1]).abs())
                .fold(0.0, f64::max);
            println!("the two runs differ by at most {gap:.1e} m");
            assert!(gap < 1e-7, "{gap:e}");
        }
    }
    Ok(())
}
