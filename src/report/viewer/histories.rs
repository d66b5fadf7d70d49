//! The sensor histories under the viewer's drawing: one chart per sensor
//! and unit, grouped as `flexmb plot` groups them
//! ([`super::super::sensors::figures`]), each decimated to at most
//! [`POINTS`] samples on one time axis
//! ([`super::super::sensors::kept_samples`]: every bucket keeps each
//! series' extremes).

use serde_json::{Value, json};

use super::super::sensors::{figures, kept_samples};
use super::encode::{quantised, quantum, significant};
use crate::output::Trajectory;
use crate::scene::Scene;

/// Significant digits of each sensor value, relative to the largest
/// magnitude of its series: far finer than a chart's pixels.
pub(super) const VALUE_DIGITS: i32 = 6;

/// The quantum of the times `times` (s): seven significant digits of the
/// last, and finer than a hundredth of the smallest spacing, so that no
/// two samples share a time.
pub(super) fn time_quantum(times: &[f64]) -> f64 {
    let end = times.last().copied().unwrap_or(0.0).abs();
    let spacing = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let q = quantum(end, 7);
    if spacing.is_finite() {
        q.min(quantum(spacing, 3))
    } else {
        q
    }
}

/// The charts of `trajectory`'s sensors: `{"title", "unit", "labels",
/// "samples", "t", "series"}` with the times and each series as
/// [`super::encode::quantised`] numbers, and `samples` the recorded count
/// (before decimation).
pub(super) fn charts(scene: &Scene, trajectory: &Trajectory) -> Vec<Value> {
    let columns = trajectory.columns();
    let header: Vec<&str> = columns.iter().map(String::as_str).collect();
    let len = trajectory.times.len();
    let tq = time_quantum(&trajectory.times);
    figures(&header, Some(scene))
        .into_iter()
        .map(|f| {
            let series: Vec<Vec<f64>> = f
                .columns
                .iter()
                .map(|(_, k)| trajectory.column(*k).expect("a column of the header"))
                .collect();
            let kept = kept_samples(len, series.len(), |j, i| series[j][i]);
            let pick = |h: &[f64]| kept.iter().map(|&i| h[i]).collect::<Vec<_>>();
            json!({
                "title": f.sensor,
                "unit": f.unit,
                "labels": f.columns.iter().map(|(l, _)| l).collect::<Vec<_>>(),
                "samples": len,
                "t": quantised(pick(&trajectory.times), tq),
                "series": series.iter().map(|h| significant(&pick(h), VALUE_DIGITS)).collect::<Vec<_>>(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::super::sensors::POINTS;
    use super::*;

    #[test]
    fn columns_read_back_the_csv() {
        let mut scene = crate::samples::pendulum(2);
        scene.solver.end_time = 0.01;
        scene.sensors.insert(
            "e".into(),
            crate::scene::SensorDef::Energy(crate::scene::EnergyKind::Total),
        );
        let run = crate::simulation::run(&scene).unwrap();
        let t = &run.trajectory;
        let csv = t.to_csv();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next().unwrap().split(',').collect::<Vec<_>>(),
            t.columns()
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        for k in 0..t.columns().len() {
            let c = t.column(k).unwrap();
            assert!(rows.iter().zip(&c).all(|(r, x)| r[k] == *x), "column {k}");
        }
        assert_eq!(t.column(t.columns().len()), None);
    }

    #[test]
    fn charts_share_a_decimated_time_axis_that_keeps_every_peak() {
        // 0.9 s at 1e-4 s: 9001 samples, two position components.
        let mut scene = crate::samples::pendulum(2);
        scene.solver.end_time = 0.9;
        scene.solver.step = 1e-4;
        scene.solver.step_policy = crate::scene::StepPolicy::Physical;
        scene.solver.scales = crate::scene::ScalesDef::None;
        let run = crate::simulation::run(&scene).unwrap();
        let charts = charts(&scene, &run.trajectory);
        let tip = charts.iter().find(|c| c["title"] == "tip").unwrap();
        assert_eq!(tip["unit"], "m");
        assert_eq!(tip["labels"], json!(["x", "y"]));
        assert_eq!(tip["samples"], 9001);
        let decode = |v: &Value| -> Vec<f64> {
            let q = v["q"].as_f64().unwrap();
            v["v"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap() * q)
                .collect()
        };
        let t = decode(&tip["t"]);
        // At least one sample per bucket of 19 (500 buckets for two series).
        assert!(t.len() <= POINTS && t.len() >= 9001 / 19, "{}", t.len());
        assert!(t.windows(2).all(|w| w[0] < w[1]));
        let history = run.trajectory.sensor("tip").unwrap();
        for (c, s) in tip["series"].as_array().unwrap().iter().enumerate() {
            let v = decode(s);
            assert_eq!(v.len(), t.len());
            let q = s["q"].as_f64().unwrap();
            // The extremes survive, to the rounding of half a quantum.
            let (lo, hi) = history
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[c]), b.max(p[c])));
            let (dlo, dhi) = v
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            assert!(
                (dlo - lo).abs() <= 0.5 * q && (dhi - hi).abs() <= 0.5 * q,
                "component {c}"
            );
        }
    }
}
