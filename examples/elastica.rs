//! The large-deflection cantilever: Mattiasson's elastica. A tip load `P`
//! fixed in direction, perpendicular to the beam at rest, with `P L^2 /
//! (E I)` in {1, 2, 3, 4, 5, 10}, in statics, for both beam formulations
//! and n = 5, 10, 20, 40 elements, against the inextensible elastica by
//! shooting (`samples::elastica_tip`, checked against Mattiasson's table).
//! The beams take a large EA (`E A L^2 / (E I)` = 1e7): their stretch is
//! 1e-6 at the largest load.
//! Run: `cargo run --release --example elastica`

use flexmb::prelude::*;
use flexmb::samples;

/// The clamped unit cantilever (EI = 1 N m^2) of `n` elements under the
/// tip load `load` (N), in `formulation`.
fn scene(n: usize, load: f64, formulation: FormulationDef) -> Result<Scene> {
    let mut b = SceneBuilder::new();
    let (material, section) = (Material::new(1000.0, 1e8), SectionDef::given(0.1, 1e-8));
    let beam = BeamBuilder::new([0.0, 0.0], [1.0, 0.0], n, material, section);
    let beam = b.add(beam.formulation(formulation).name("beam"));
    b.clamp(beam.start());
    b.point_load(beam.end(), [0.0, -load]);
    b.sensor("tip", beam.end());
    // The strain limit guards the small-strain linear model's dynamics;
    // these strains are 1e-6.
    b.solver(SolverDef {
        strain_limit: 1.0,
        ..SolverDef::default()
    });
    b.build()
}

fn main() -> flexmb::Result<()> {
    let loads = [1.0, 2.0, 3.0, 4.0, 5.0, 10.0];
    println!(
        "P L^2/EI  formulation        n     u/L       w/L      angle    error u/L  error w/L  Newton it."
    );
    let mut worst = [0.0_f64; 2];
    for load in loads {
        let exact = samples::elastica_tip(load);
        println!(
            "{load:>8}  elastica (shooting)     {:.5}   {:.5}   {:.5}",
            exact[0], exact[1], exact[2]
        );
        for (k, (formulation, name)) in [
            (FormulationDef::LinearStiffness, "linear stiffness"),
            (FormulationDef::Nonlinear, "nonlinear"),
        ]
        .into_iter()
        .enumerate()
        {
            let mut previous = f64::INFINITY;
            for n in [5, 10, 20, 40] {
                let eq = simulation::solve_static(&scene(n, load, formulation)?)?;
                let tip = eq.sensor("tip").unwrap();
                let q = &eq.q;
                // The tip slope's angle from the last node's slope.
                let d = 4 * n + 2;
                let angle = -q[d + 1].atan2(q[d]);
                let (u, w) = (1.0 - tip[0], -tip[1]);
                let error = (u - exact[0]).abs().max((w - exact[1]).abs());
                println!(
                    "{:>8}  {name:<18} {n:>3}   {u:.5}   {w:.5}   {angle:.5}   {:.2e}   {:.2e}   {}",
                    "",
                    (u - exact[0]).abs(),
                    (w - exact[1]).abs(),
                    eq.stats.newton_iterations
                );
                // Both converge to the elastica as the mesh is refined.
                assert!(
                    error < previous * 1.01,
                    "{name}, load {load}, n = {n}: {error:e}"
                );
                previous = error;
                if n == 40 {
                    worst[k] = worst[k].max(error);
                }
            }
        }
    }
    println!(
        "largest error at n = 40 (of L): linear stiffness {:.1e}, nonlinear {:.1e}",
        worst[0], worst[1]
    );
    // At n = 40 the cable is within 5e-5 of L of the elastica at every
    // load; the linear model, whose chord strain and K_T only approximate
    // the curvature's energy, within 5e-4.
    assert!(worst[1] < 5e-5 && worst[0] < 5e-4, "{worst:?}");
    Ok(())
}
