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
    let run = simulation::run(&b.build()?)?;
    let tip = run.trajectory.sensor("tip").unwrap().last().unwrap();
    println!(
        "{} steps in {:.3} s; beam tip at 1 s: {tip:?}",
        run.stats.steps, run.wall_time_s
    );
    // The elbow stays on its circle of radius 0.5 m about the pivot.
    for p in run.trajectory.sensor("elbow").unwrap() {
        assert!(
            (p[0].hypot(p[1]) - 0.5).abs() < 1e-9,
            "elbow off its circle at {p:?}"
        );
    }
    Ok(())
}
