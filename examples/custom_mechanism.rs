//! A custom mechanism built in Rust: a rigid link swinging from the ground,
//! carrying a flexible steel beam on its free end (a flexible double
//! pendulum). Run: `cargo run --release --example custom_mechanism`

use flexmb::prelude::*;

fn main() -> flexmb::Result<()> {
    let mut b = SceneBuilder::new();
    // A 0.5 m uniform link of 1 kg along +x (J = m l^2 / 12), pinned at the origin.
    let link = b.add(BarBuilder::with_mass([0.0, 0.0], [0.5, 0.0], 1.0).name("link"));
    // A 1 m beam of 8 elements on its free end: density 7850 kg/m^3, E = 2.1 GPa.
    let (soft_steel, rod) = (Material::new(7850.0, 2.1e9), SectionDef::circle(0.02));
    let beam = b.add(BeamBuilder::new([0.5, 0.0], [1.5, 0.0], 8, soft_steel, rod).name("beam"));
    b.revolute(link.start(), Ground.at([0.0, 0.0]));
    b.revolute(beam.start(), link.end());
    b.sensor("elbow", link.end()).sensor("tip", beam.end());
    b.gravity([0.0, -9.81]).end_time(1.0).step(1e-3).hht(-0.1);
    let scene = b.build()?;
    let run = simulation::run(&scene)?;
    let (elbow, tip) = (
        run.trajectory.sensor("elbow").unwrap(),
        run.trajectory.sensor("tip").unwrap(),
    );
    println!(
        "{} steps, {:.2} Newton iterations per step, {:.3} s wall; pins hold to {:.1e} m",
        run.stats.steps,
        run.stats.newton_iterations as f64 / run.stats.steps as f64,
        run.wall_time_s,
        run.max_constraint_violation
    );
    println!(
        "at t = 1 s: elbow {:?}, beam tip {:?}, largest strain {:.1e}",
        elbow.last().unwrap(),
        tip.last().unwrap(),
        run.max_strain
    );
    // The elbow stays on its circle of radius 0.5 m about the pivot.
    let radius = elbow
        .iter()
        .map(|p| (p[0].hypot(p[1]) - 0.5).abs())
        .fold(0.0, f64::max);
    assert!(radius < 1e-9, "elbow off its circle by {radius:e} m");
    assert!(run.max_constraint_violation < 1e-9);
    Ok(())
}
