//! The paper's cantilever (Kim et al. 2017, section 3.1, Tables 2, 4, 5).
//!
//! For n = 1, 10, 20, 30 elements: T_ND, the mean tip deflection over 0-2 s
//! and the static deflection against the exact `q L^4 / (8 E I)`, and the
//! run time, for the dimensional path (DIM) and the non-dimensional path
//! (ND) under both step policies:
//! - `physical`: the same physical step h = 1e-3 s in both paths;
//! - `scaled`: the same number h* = 1e-3 in both paths, as the paper did,
//!   so the ND run takes a physical step T_ND times larger.
//!
//! Tolerance against Table 4. The 2 s mean of a decaying oscillation is not
//! the static value. For the first mode, `y(t) - y_s ~ -y_s e^{-sigma t} cos(omega t)`,
//! so `|mean - y_s| <= |y_s| |int_0^T e^{-sigma t} cos(omega t) dt| / T <= 2 |y_s| / (omega T)`
//! = 0.024 mm for omega = 86.2 rad/s (13.7 Hz) and T = 2 s, whatever the
//! (unpublished) damping and step of the paper. Each computed mean must lie
//! within that bound plus Table 4's rounding (0.0005 mm) of the paper's value.
//!
//! Run: `cargo run --release --example cantilever`

use flexmb::samples::{self, DENSITY, E_CANTILEVER, LENGTH};
use flexmb::scene::StepPolicy;
use flexmb::simulation::{self, median_run};
use flexmb::{Model, Scales};

/// Table 4: mean tip deflection over 0-2 s (mm), DIM and non-DIM.
const TABLE_4: [[f64; 4]; 2] = [
    [-2.040, -2.038, -2.038, -2.038],
    [-2.043, -2.038, -2.038, -2.038],
];
/// Table 5: run time (s) in MATLAB R2013a on an i7-4930K, DIM and non-DIM.
const TABLE_5: [[f64; 4]; 2] = [[1.83, 3.96, 7.33, 11.11], [5.72, 3.94, 5.20, 6.48]];
const REPEATS: usize = 3;

fn main() -> flexmb::Result<()> {
    let exact = samples::cantilever_exact_tip();
    let (a, i) = samples::section_constants();
    let omega = 1.875_104_f64.powi(2) / LENGTH.powi(2) * (E_CANTILEVER * i / (DENSITY * a)).sqrt();
    let bound = 2.0 * exact.abs() / (omega * 2.0);
    println!(
        "Cantilever, exact static tip q L^4/(8 E I) = {:.5} mm; mean-vs-static bound 2|y_s|/(omega T) = {:.4} mm",
        exact * 1e3,
        bound * 1e3
    );
    println!(
        "wall times: median of {REPEATS} runs, this machine; paper: MATLAB R2013a, i7-4930K\n"
    );
    println!(
        "{:>3} {:>6} {:>6} | {:<4} {:<8} {:>9} {:>5} {:>6} | {:>9} {:>7} {:>9} | {:>9} {:>9} | {:>8} {:>7}",
        "n",
        "T_ND",
        "Tab.2",
        "path",
        "policy",
        "h [s]",
        "steps",
        "it/st",
        "mean [mm]",
        "Tab.4",
        "|mean-ys|",
        "static",
        "rel.err",
        "wall [s]",
        "Tab.5"
    );
    for (k, &(n, table_2)) in samples::TABLE_2.iter().enumerate() {
        let base = samples::cantilever(n);
        let t_nd = Scales::paper(&Model::from_scene(&base)?)?.time;
        assert!(
            (t_nd - table_2).abs() <= 0.005,
            "T_ND {t_nd} vs Table 2 {}",
            table_2
        );
        let static_tip = simulation::solve_static(&base)?
            .sensor("tip")
            .expect("tip sensor")[1];
        let static_err = ((static_tip - exact) / exact).abs();
        assert!(static_err < 1e-5, "static error {static_err:e}");
        let mut dim_mean = f64::NAN;
        for (path, scales, policy) in samples::PATHS {
            let mut scene = base.clone();
            scene.solver.scales = scales;
            scene.solver.step_policy = policy;
            let run = median_run(&scene, REPEATS)?;
            let tip = run.trajectory.sensor("tip").expect("tip sensor");
            let mean = tip.iter().map(|p| p[1]).sum::<f64>() / tip.len() as f64;
            let table = usize::from(path == "ND");
            let paper = TABLE_4[table][k];
            assert!(
                (mean * 1e3 - paper).abs() <= 5e-4 + bound * 1e3,
                "n = {n} {path}: mean {mean:e} vs Table 4 {paper} mm"
            );
            match (path, policy) {
                ("DIM", _) => dim_mean = mean,
                // Same physical step: the exact transform reproduces DIM.
                (_, StepPolicy::Physical) => {
                    assert!((mean - dim_mean).abs() < 1e-12, "{mean} vs {dim_mean}")
                }
                _ => {}
            }
            let policy_name = if policy == StepPolicy::Physical {
                "physical"
            } else {
                "scaled"
            };
            println!(
                "{n:>3} {t_nd:>6.3} {:>6.2} | {path:<4} {policy_name:<8} {:>9.3e} {:>5} {:>6.2} | {:>9.5} {paper:>7.3} {:>9.2e} | {:>9.5} {static_err:>9.1e} | {:>8.4} {:>7.2}",
                table_2,
                run.step,
                run.stats.steps,
                run.stats.newton_iterations as f64 / run.stats.steps as f64,
                mean * 1e3,
                (mean - exact).abs() * 1e3,
                static_tip * 1e3,
                run.wall_time_s,
                TABLE_5[table][k],
            );
        }
    }
    println!("\nAll rows reproduce Tables 2 and 4 within the stated tolerances.");
    Ok(())
}
