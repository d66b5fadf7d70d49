//! The paper's flexible pendulum (Kim et al. 2017, section 3.2, Tables 2 and 6).
//!
//! Steel rod (E = 193e5 Pa), pinned at node 0, released horizontal, 2 s.
//! For n = 1, 10, 20, 30 elements: T_ND and, for the dimensional path (DIM)
//! and the non-dimensional path (ND) under both step policies (`physical`:
//! h = 1e-3 s in both; `scaled`: h* = 1e-3 in both, as the paper did), the
//! tip position at t = 1 s and 2 s with its error against a converged
//! reference (trapezoidal Newmark, n = 40, h = 2.5e-4 s, whose own error is
//! estimated against n = 20, h = 5e-4 s), the joint drift, and the run time.
//!
//! With one element the linear model cannot represent the swinging rod: the
//! paper reports divergence; flexmb stops with a strain-limit error.
//!
//! Run: `cargo run --release --example pendulum`

use flexmb::scene::{NewmarkDef, Scene, StepPolicy};
use flexmb::simulation::{self, median_run};
use flexmb::{Error, Model, Scales, samples};

/// Table 6: run time (s), DIM and non-DIM, n = 10, 20, 30 (n = 1 diverged).
const TABLE_6: [[f64; 3]; 2] = [[4.26, 7.77, 11.55], [4.17, 5.76, 7.46]];
const REPEATS: usize = 3;

/// The reference integrator: trapezoidal Newmark (beta = 1/4, gamma = 1/2),
/// second-order accurate, so a fine step converges far faster than the
/// first-order damped default whose error it measures.
fn reference_scene(n: usize, h: f64) -> Scene {
    let mut s = samples::pendulum(n);
    s.solver.step = h;
    s.solver.newmark = Some(NewmarkDef {
        beta: 0.25,
        gamma: 0.5,
    });
    s
}

fn tips(run: &simulation::Run) -> [[f64; 2]; 2] {
    [1.0, 2.0].map(|t| {
        run.trajectory
            .position_at("tip", t)
            .expect("t within the run")
    })
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn main() -> flexmb::Result<()> {
    let reference = tips(&simulation::run(&reference_scene(40, 2.5e-4))?);
    let coarser = tips(&simulation::run(&reference_scene(20, 5e-4))?);
    let ref_err = [0, 1].map(|k| distance(reference[k], coarser[k]));
    println!(
        "Flexible pendulum; reference tip at 1 s {:?}, 2 s {:?} (trapezoidal, n = 40, h = 2.5e-4 s; its estimated error {:.1e} / {:.1e} m)",
        reference[0], reference[1], ref_err[0], ref_err[1]
    );
    println!(
        "wall times: median of {REPEATS} runs, this machine; paper: MATLAB R2013a, i7-4930K\n"
    );
    println!(
        "{:>3} {:>6} {:>5} | {:<4} {:<8} {:>9} {:>5} {:>5} | {:>19} {:>8} | {:>19} {:>8} | {:>8} | {:>8} {:>6}",
        "n",
        "T_ND",
        "Tab.2",
        "path",
        "policy",
        "h [s]",
        "steps",
        "it/st",
        "tip at 1 s [m]",
        "error",
        "tip at 2 s [m]",
        "error",
        "drift",
        "wall [s]",
        "Tab.6"
    );
    for (k, &(n, table_2)) in samples::TABLE_2.iter().enumerate() {
        let base = samples::pendulum(n);
        let t_nd = Scales::paper(&Model::from_scene(&base)?)?.time;
        assert!(
            (t_nd - table_2).abs() <= 0.005,
            "T_ND {t_nd} vs Table 2 {}",
            table_2
        );
        let mut dim = None;
        for (path, scales, policy) in samples::PATHS {
            let mut scene = base.clone();
            scene.solver.scales = scales;
            scene.solver.step_policy = policy;
            let policy_name = if policy == StepPolicy::Physical {
                "physical"
            } else {
                "scaled"
            };
            let run = match median_run(&scene, REPEATS) {
                Ok(r) => r,
                Err(e @ Error::StrainLimit { .. }) if n == 1 => {
                    println!(
                        "{n:>3} {t_nd:>6.3} {:>5.2} | {path:<4} {policy_name:<8} fails as expected: {e}",
                        table_2
                    );
                    continue;
                }
                Err(e) => return Err(e),
            };
            assert!(n > 1, "the one-element pendulum must fail");
            let tip = tips(&run);
            let err = [0, 1].map(|j| distance(tip[j], reference[j]));
            assert!(
                run.max_constraint_violation < 1e-9,
                "joint drift {:e}",
                run.max_constraint_violation
            );
            // Same physical step: ND reproduces DIM to round-off.
            match (path, policy, dim) {
                ("DIM", _, _) => dim = Some(tip),
                (_, StepPolicy::Physical, Some(d)) => assert!(distance(tip[1], d[1]) < 1e-9),
                _ => {}
            }
            // At 1 s the reference is an order more accurate than these runs
            // (measured errors 2-5 mm): assert a 1 cm bound there. At 2 s the
            // reference's own estimated error is as large as the runs' errors,
            // so those are printed, not asserted.
            assert!(
                err[0] < 1e-2,
                "n = {n} {path} {policy_name}: error {:e} m",
                err[0]
            );
            let table = usize::from(path == "ND");
            println!(
                "{n:>3} {t_nd:>6.3} {:>5.2} | {path:<4} {policy_name:<8} {:>9.3e} {:>5} {:>5.2} | {:>9.5},{:>9.5} {:>8.1e} | {:>9.5},{:>9.5} {:>8.1e} | {:>8.1e} | {:>8.4} {:>6.2}",
                table_2,
                run.step,
                run.stats.steps,
                run.stats.newton_iterations as f64 / run.stats.steps as f64,
                tip[0][0],
                tip[0][1],
                err[0],
                tip[1][0],
                tip[1][1],
                err[1],
                run.max_constraint_violation,
                run.wall_time_s,
                TABLE_6[table][k - 1],
            );
        }
    }
    println!(
        "\nAll rows hold: T_ND as Table 2, n = 1 fails clearly, joint drift < 1e-9 m, ND = DIM at equal physical step."
    );
    Ok(())
}
