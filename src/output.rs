//! Recorded output in SI units: sensor histories, their CSV form and the
//! JSON summaries printed by the command line.

use std::fmt::Write as _;

use serde::Serialize;

use crate::integrator::Stats;
use crate::model::{ConstraintRow, Model, RowKind};
use crate::scaling::{Scales, Scaling};

/// Time history of every sensor (physical units: s, m).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// Sensor names, in column order.
    pub names: Vec<String>,
    /// Sample times (s), starting at 0.
    pub times: Vec<f64>,
    /// `positions[s][k]`: position of sensor `s` at `times[k]` (m).
    pub positions: Vec<Vec<[f64; 2]>>,
}

impl Trajectory {
    /// An empty trajectory with room for `samples` samples of each sensor.
    pub fn with_capacity(names: Vec<String>, samples: usize) -> Self {
        let positions = names.iter().map(|_| Vec::with_capacity(samples)).collect();
        Self {
            names,
            times: Vec::with_capacity(samples),
            positions,
        }
    }

    /// The history of the sensor called `name`.
    pub fn sensor(&self, name: &str) -> Option<&[[f64; 2]]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.positions[k].as_slice())
    }

    /// Position of sensor `name` at time `t` (s), linearly interpolated
    /// between samples; `None` for an unknown sensor or `t` outside the run.
    pub fn position_at(&self, name: &str, t: f64) -> Option<[f64; 2]> {
        let p = self.sensor(name)?;
        let (first, last) = (*self.times.first()?, *self.times.last()?);
        if !(first..=last).contains(&t) {
            return None;
        }
        if self.times.len() == 1 {
            return Some(p[0]);
        }
        let k = self.times.partition_point(|&x| x < t).max(1);
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        let w = (t - t0) / (t1 - t0);
        Some([0, 1].map(|c| p[k - 1][c] + w * (p[k][c] - p[k - 1][c])))
    }

    /// CSV text: a header `t,<sensor>.x,<sensor>.y,...` and one row per sample.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("t");
        for n in &self.names {
            write!(out, ",{n}.x,{n}.y").expect("writing to a String");
        }
        out.push('\n');
        for (k, t) in self.times.iter().enumerate() {
            write!(out, "{t}").expect("writing to a String");
            for p in &self.positions {
                write!(out, ",{},{}", p[k][0], p[k][1]).expect("writing to a String");
            }
            out.push('\n');
        }
        out
    }

    /// Per-sensor summaries (final, mean over all samples including t = 0, min, max).
    pub fn summaries(&self) -> serde_json::Map<String, serde_json::Value> {
        self.names
            .iter()
            .zip(&self.positions)
            .map(|(n, p)| {
                (
                    n.clone(),
                    serde_json::to_value(Summary::of(p)).expect("plain numbers"),
                )
            })
            .collect()
    }
}

/// Records sensors and the position-constraint drift of a run, converting
/// the integrator's scaled state to SI. Storage is reserved up front.
pub struct Recorder {
    trajectory: Trajectory,
    dofs: Vec<usize>,
    d: Vec<f64>,
    time: f64,
    position_rows: Vec<ConstraintRow>,
    max_violation: f64,
}

impl Recorder {
    /// A recorder for `samples` samples of `model`'s sensors under `scaling`.
    pub fn new(model: &Model, scaling: &Scaling, samples: usize) -> Self {
        let names = model.sensors.iter().map(|s| s.name.clone()).collect();
        Self {
            trajectory: Trajectory::with_capacity(names, samples),
            dofs: model.sensors.iter().map(|s| s.dof).collect(),
            d: scaling.d.clone(),
            time: scaling.scales.time,
            position_rows: model
                .rows
                .iter()
                .filter(|r| r.kind == RowKind::Length)
                .cloned()
                .collect(),
            max_violation: 0.0,
        }
    }

    /// Records the scaled state `q` at scaled time `t`.
    pub fn record(&mut self, t: f64, q: &[f64]) {
        self.trajectory.times.push(t * self.time);
        for (p, &d) in self.trajectory.positions.iter_mut().zip(&self.dofs) {
            p.push([q[d] * self.d[d], q[d + 1] * self.d[d + 1]]);
        }
        for r in &self.position_rows {
            let phi = r
                .terms
                .iter()
                .map(|&(i, c)| c * q[i] * self.d[i])
                .sum::<f64>()
                - r.target;
            self.max_violation = self.max_violation.max(phi.abs());
        }
    }

    /// The trajectory and the largest position-constraint violation (m).
    pub fn finish(self) -> (Trajectory, f64) {
        (self.trajectory, self.max_violation)
    }
}

/// Statistics of one sensor's history (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Last sample.
    #[serde(rename = "final")]
    pub final_: [f64; 2],
    /// Mean of all samples, t = 0 included.
    pub mean: [f64; 2],
    /// Component-wise minimum.
    pub min: [f64; 2],
    /// Component-wise maximum.
    pub max: [f64; 2],
}

impl Summary {
    /// Summary of a non-empty history.
    pub fn of(p: &[[f64; 2]]) -> Self {
        let n = p.len() as f64;
        let fold =
            |f: fn(f64, f64) -> f64, init: f64, c: usize| p.iter().map(|x| x[c]).fold(init, f);
        Self {
            final_: *p.last().expect("a trajectory has its t = 0 sample"),
            mean: [0, 1].map(|c| p.iter().map(|x| x[c]).sum::<f64>() / n),
            min: [0, 1].map(|c| fold(f64::min, f64::INFINITY, c)),
            max: [0, 1].map(|c| fold(f64::max, f64::NEG_INFINITY, c)),
        }
    }
}

/// What `flexmb run --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// `"ok"`.
    pub status: &'static str,
    /// Accepted steps.
    pub steps: usize,
    /// Newton iterations in all steps.
    pub newton_iterations: usize,
    /// Mean Newton iterations per step.
    pub iterations_per_step: f64,
    /// Numeric LU factorisations.
    pub factorizations: usize,
    /// Wall time of the run: model, assembly and integration (s).
    pub wall_time_s: f64,
    /// Physical end time reached (s).
    pub end_time: f64,
    /// Physical step (s).
    pub step: f64,
    /// The scales, or `null` on the dimensional path.
    pub scales: Option<Scales>,
    /// Largest violation of a position constraint over the run (m).
    pub max_constraint_violation: f64,
    /// Per sensor: `final`, `mean`, `min`, `max` positions (m).
    pub sensors: serde_json::Map<String, serde_json::Value>,
}

/// What `flexmb static --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct StaticReport {
    /// `"ok"`.
    pub status: &'static str,
    /// Newton iterations over all load levels.
    pub newton_iterations: usize,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Per sensor: `{"position": [x, y]}` (m).
    pub sensors: serde_json::Map<String, serde_json::Value>,
}

impl RunReport {
    /// The report of a finished run.
    pub fn new(
        stats: &Stats,
        wall_time_s: f64,
        step: f64,
        scales: Scales,
        max_violation: f64,
        traj: &Trajectory,
    ) -> Self {
        Self {
            status: "ok",
            steps: stats.steps,
            newton_iterations: stats.newton_iterations,
            iterations_per_step: stats.newton_iterations as f64 / stats.steps.max(1) as f64,
            factorizations: stats.factorizations,
            wall_time_s,
            end_time: traj.times.last().copied().unwrap_or(0.0),
            step,
            scales: (!scales.is_identity()).then_some(scales),
            max_constraint_violation: max_violation,
            sensors: traj.summaries(),
        }
    }
}
