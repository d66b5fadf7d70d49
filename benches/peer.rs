//! flexmb's side of the peer comparison with Exudyn 1.13.6
//! (benches/exudyn/, see its README): the paper's cantilever and pendulum,
//! n = 30 and 120, h = 1e-3 s, 2 s, median of 5 runs, each with its error
//! against flexmb's own converged reference (trapezoidal Newmark, n = 120,
//! h = 1.25e-4 s; its own error estimated against n = 240, h = 6.25e-5 s).
//!
//! `cargo bench --bench peer [-- --exudyn /tmp/exudyn_results.json]`: with
//! the file written by `benches/exudyn/compare.py`, also prints Exudyn's
//! times and errors beside flexmb's and the speed ratio.

use flexmb::samples;
use flexmb::scene::{HhtDef, NewmarkDef, Scene};
use flexmb::simulation::{self, Run, median_run};

/// HHT alpha matching generalized-alpha's spectral radius 0.9 at infinity:
/// `alpha = (rho - 1) / (rho + 1)`.
const ALPHA: f64 = (0.9 - 1.0) / (0.9 + 1.0);

fn scene(case: &str, n: usize) -> Scene {
    if case == "cantilever" {
        samples::cantilever(n)
    } else {
        samples::pendulum(n)
    }
}

/// Tip at 1 s and 2 s, and the mean tip y.
fn tips(run: &Run) -> ([f64; 2], [f64; 2], f64) {
    let t = &run.trajectory;
    let tip = t.sensor("tip").expect("tip sensor");
    let mean = tip.iter().map(|p| p[1]).sum::<f64>() / tip.len() as f64;
    (
        t.position_at("tip", 1.0).expect("1 s"),
        t.position_at("tip", 2.0).expect("2 s"),
        mean,
    )
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn reference(case: &str, n: usize, h: f64) -> flexmb::Result<([f64; 2], [f64; 2], f64)> {
    let mut s = scene(case, n);
    s.solver.step = h;
    s.solver.newmark = Some(NewmarkDef {
        beta: 0.25,
        gamma: 0.5,
    });
    Ok(tips(&simulation::run(&s)?))
}

fn exudyn(path: &str) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let v: serde_json::Value = serde_json::from_str(&text).expect("Exudyn results JSON");
    v["timed"].as_array().cloned().unwrap_or_default()
}

fn main() -> flexmb::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let peer = args
        .iter()
        .position(|a| a == "--exudyn")
        .map(|k| exudyn(&args[k + 1]));
    println!(
        "| case | n | flexmb settings | wall (s) | it/step | LU | err 1 s (m) | err 2 s (m) | err mean y (m) | Exudyn wall (s) | Exudyn err 1 s / 2 s (m) | speed-up |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for case in ["cantilever", "pendulum"] {
        let (r1, r2, rm) = reference(case, 120, 1.25e-4)?;
        let (f1, f2, fm) = reference(case, 240, 6.25e-5)?;
        eprintln!(
            "{case} reference: own estimated error {:.1e} m at 1 s, {:.1e} m at 2 s, {:.1e} m in mean y",
            dist(r1, f1),
            dist(r2, f2),
            (rm - fm).abs()
        );
        for n in [30, 120] {
            let theirs = peer.as_ref().and_then(|p| {
                p.iter()
                    .find(|r| r["case"] == case && r["n"] == n as u64)
                    .cloned()
            });
            for (label, hht, tol) in [
                ("HHT a=-0.053, tol 1e-10", Some(ALPHA), 1e-10),
                ("HHT a=-0.053, tol 1e-8", Some(ALPHA), 1e-8),
                ("Newmark 0.3025/0.6, tol 1e-10", None, 1e-10),
            ] {
                let mut s = scene(case, n);
                s.solver.hht = hht.map(|alpha| HhtDef { alpha });
                s.solver.tolerance = tol;
                let run = median_run(&s, 5)?;
                let (t1, t2, m) = tips(&run);
                let (peer_wall, peer_err, ratio) = match &theirs {
                    Some(r) => {
                        let w = r["wall_solve_s"].as_f64().unwrap_or(f64::NAN);
                        let e = &r["error_vs_ref"];
                        (
                            format!("{w:.3}"),
                            format!(
                                "{:.1e} / {:.1e}",
                                e["tip_t1"].as_f64().unwrap_or(f64::NAN),
                                e["tip_t2"].as_f64().unwrap_or(f64::NAN)
                            ),
                            format!("{:.1}x", w / run.wall_time_s),
                        )
                    }
                    None => ("-".into(), "-".into(), "-".into()),
                };
                println!(
                    "| {case} | {n} | {label} | {:.4} | {:.2} | {} | {:.1e} | {:.1e} | {:.1e} | {peer_wall} | {peer_err} | {ratio} |",
                    run.wall_time_s,
                    run.stats.newton_iterations as f64 / run.stats.steps as f64,
                    run.stats.factorizations,
                    dist(t1, r1),
                    dist(t2, r2),
                    (m - rm).abs(),
                );
            }
        }
    }
    Ok(())
}
