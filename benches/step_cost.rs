//! Step cost against element count, and peak memory of a large run.
//!
//! `cargo bench --bench step_cost`: the steel cantilever (paper 3.1) with
//! n = 10 ... 10 000 elements, 200 steps of 1e-3 s each, median of 3 runs:
//! cost per step and per element-step, Newton iterations per step, LU
//! factorisations, and the ratio t(10 000) / t(100) (linear growth: 100).
//!
//! `cargo bench --bench step_cost -- --memory`: one 2 s run at n = 10 000
//! with one sensor, then the process's peak resident memory (VmHWM).

use flexmb::samples;
use flexmb::simulation::{self, median_run};

const ELEMENTS: [usize; 8] = [10, 30, 100, 300, 1000, 3000, 10_000, 100];

fn peak_resident_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn memory() -> flexmb::Result<()> {
    let before = peak_resident_mb();
    let run = simulation::run(&samples::cantilever(10_000))?;
    println!(
        "n = 10000, 2 s at h = 1e-3 ({} steps, one sensor): {:.2} s wall, peak resident memory {:.1} MB (before the run {:.1} MB)",
        run.stats.steps,
        run.wall_time_s,
        peak_resident_mb().unwrap_or(f64::NAN),
        before.unwrap_or(f64::NAN)
    );
    Ok(())
}

fn main() -> flexmb::Result<()> {
    if std::env::args().any(|a| a == "--memory") {
        return memory();
    }
    println!(
        "cantilever, 200 steps of 1e-3 s, median of 3 runs (wall time includes model build and assembly)"
    );
    println!(
        "{:>6} {:>8} {:>12} {:>16} {:>8} {:>6}",
        "n", "unknowns", "us/step", "ns/element-step", "it/step", "LU"
    );
    let mut per_step = std::collections::BTreeMap::new();
    for n in ELEMENTS {
        if per_step.contains_key(&n) {
            continue;
        }
        let mut s = samples::cantilever(n);
        s.solver.end_time = 0.2;
        let run = median_run(&s, 3)?;
        let us = run.wall_time_s / run.stats.steps as f64 * 1e6;
        per_step.insert(n, us);
        println!(
            "{n:>6} {:>8} {us:>12.1} {:>16.1} {:>8.2} {:>6}",
            4 * (n + 1) + 4,
            us * 1e3 / n as f64,
            run.stats.newton_iterations as f64 / run.stats.steps as f64,
            run.stats.factorizations
        );
    }
    println!(
        "t(10000) / t(100) = {:.1} (linear growth: 100)",
        per_step[&10_000] / per_step[&100]
    );
    Ok(())
}
