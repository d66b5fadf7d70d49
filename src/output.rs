//! Recorded output in SI units: sensor histories, their CSV form and the
//! JSON summaries printed by the command line. Physical values come from
//! the scaled state through [`crate::scaling::Scaling`]'s conversions.

mod frames;

pub use frames::{FrameRecorder, Frames};

use std::fmt::Write as _;

use serde::Serialize;

use crate::error::At;
use crate::integrator::{State, Stats};
use crate::linalg::nan_max;
use crate::model::joint::position_violation;
use crate::model::{Point, SectionQuantity, SensorKind};
use crate::scaling::{Scales, Scaling};
use crate::scene::{EnergyKind, ReferenceDef};
use crate::system::System;

/// Time history of every sensor (physical units: s, m, m/s, J, rad, N).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// Position sensor names, in column order.
    pub names: Vec<String>,
    /// Sample times (s), starting at 0.
    pub times: Vec<f64>,
    /// `positions[s][k]`: position of sensor `s` at `times[k]` (m).
    pub positions: Vec<Vec<[f64; 2]>>,
    /// Velocity sensor names, in column order after the positions.
    pub velocity_names: Vec<String>,
    /// `velocities[s][k]`: velocity of sensor `s` at `times[k]` (m/s).
    pub velocities: Vec<Vec<[f64; 2]>>,
    /// Scalar sensor names (energies, angles, forces, reaction
    /// components), in column order after the vectors.
    pub channels: Vec<String>,
    /// `values[c][k]`: scalar sensor `c` at `times[k]`.
    pub values: Vec<Vec<f64>>,
}

/// `n` empty histories with room for `samples` samples each.
fn histories<T>(n: usize, samples: usize) -> Vec<Vec<T>> {
    (0..n).map(|_| Vec::with_capacity(samples)).collect()
}

impl Trajectory {
    /// An empty trajectory of position sensors `names`, velocity sensors
    /// `velocity_names` and scalar `channels` with room for `samples`
    /// samples of each.
    pub fn with_capacity(
        names: Vec<String>,
        velocity_names: Vec<String>,
        channels: Vec<String>,
        samples: usize,
    ) -> Self {
        Self {
            positions: histories(names.len(), samples),
            velocities: histories(velocity_names.len(), samples),
            values: histories(channels.len(), samples),
            names,
            velocity_names,
            channels,
            times: Vec::with_capacity(samples),
        }
    }

    /// The history of the position sensor called `name`.
    pub fn sensor(&self, name: &str) -> Option<&[[f64; 2]]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.positions[k].as_slice())
    }

    /// The history of the velocity sensor called `name`.
    pub fn velocity(&self, name: &str) -> Option<&[[f64; 2]]> {
        self.velocity_names
            .iter()
            .position(|n| n == name)
            .map(|k| self.velocities[k].as_slice())
    }

    /// The history of the scalar sensor called `name`.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels
            .iter()
            .position(|n| n == name)
            .map(|k| self.values[k].as_slice())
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
        Some([0, 1].map(|c| {
            let (a, b) = (p[k - 1][c], p[k][c]);
            // The weighted sum when the difference overflows (samples
            // near f64's range on both sides of zero).
            if (b - a).is_finite() {
                a + w * (b - a)
            } else {
                a * (1.0 - w) + b * w
            }
        }))
    }

    /// Mean period (s) of a position sensor's oscillation: the mean time
    /// between its upward crossings of `level` in coordinate `axis` (0 = x,
    /// 1 = y), linearly interpolated; `None` for an unknown sensor or fewer
    /// than two crossings.
    pub fn period(&self, name: &str, axis: usize, level: f64) -> Option<f64> {
        let p = self.sensor(name)?;
        let t = &self.times;
        let crossings: Vec<f64> = (1..p.len())
            .filter(|&k| p[k - 1][axis] < level && p[k][axis] >= level)
            .map(|k| {
                let (a, b) = (p[k - 1][axis] - level, p[k][axis] - level);
                t[k - 1] + (t[k] - t[k - 1]) * (-a / (b - a))
            })
            .collect();
        let n = crossings.len();
        (n >= 2).then(|| (crossings[n - 1] - crossings[0]) / (n - 1) as f64)
    }

    /// Parses the position columns of CSV text as [`Trajectory::to_csv`]
    /// writes it (columns `t`, `<name>.x`, `<name>.y`; other columns are
    /// ignored); `Err` says what is wrong and on which line.
    pub fn from_csv(text: &str) -> std::result::Result<Self, String> {
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().ok_or("empty file")?.split(',').collect();
        if header.first() != Some(&"t") {
            return Err("the first column must be t".into());
        }
        let pairs: Vec<(String, usize, usize)> = header
            .iter()
            .enumerate()
            .filter_map(|(k, h)| {
                let name = h.strip_suffix(".x")?;
                let ky = header.iter().position(|c| *c == format!("{name}.y"))?;
                Some((name.to_string(), k, ky))
            })
            .collect();
        if pairs.is_empty() {
            return Err("no <sensor>.x, <sensor>.y column pair".into());
        }
        let names = pairs.iter().map(|p| p.0.clone()).collect();
        let mut traj = Self::with_capacity(names, vec![], vec![], 0);
        for (n, line) in lines.enumerate() {
            let row = line
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<std::result::Result<Vec<f64>, _>>()
                .map_err(|e| format!("line {}: {e}", n + 2))?;
            if row.len() != header.len() {
                return Err(format!(
                    "line {}: {} values for {} columns",
                    n + 2,
                    row.len(),
                    header.len()
                ));
            }
            // Rust reads "inf", "NaN" and "1e400" as numbers: a
            // reference must be finite to measure a distance from.
            for k in std::iter::once(0).chain(pairs.iter().flat_map(|p| [p.1, p.2])) {
                if !row[k].is_finite() {
                    return Err(format!(
                        "line {}: column '{}' is {}: a reference must be finite",
                        n + 2,
                        header[k],
                        row[k]
                    ));
                }
            }
            if traj.times.last().is_some_and(|&t| row[0] <= t) {
                return Err(format!("line {}: times must increase", n + 2));
            }
            traj.times.push(row[0]);
            for (p, (_, kx, ky)) in traj.positions.iter_mut().zip(&pairs) {
                p.push([row[*kx], row[*ky]]);
            }
        }
        if traj.times.is_empty() {
            return Err("no data rows".into());
        }
        Ok(traj)
    }

    /// The largest of [`Trajectory::max_distance`] over all sensors (m):
    /// how far two runs of one scene are apart.
    pub fn largest_distance(&self, reference: &Trajectory) -> f64 {
        self.max_distance(reference)
            .into_iter()
            .map(|(_, d)| d)
            .fold(0.0, nan_max)
    }

    /// Per position sensor present in both, the largest distance (m)
    /// between this history and `reference` (interpolated at this run's
    /// sample times within the reference's time span).
    pub fn max_distance(&self, reference: &Trajectory) -> Vec<(String, f64)> {
        self.names
            .iter()
            .zip(&self.positions)
            .filter(|(n, _)| reference.sensor(n).is_some())
            .map(|(n, p)| {
                let d = self
                    .times
                    .iter()
                    .zip(p)
                    .filter_map(|(&t, x)| {
                        reference
                            .position_at(n, t)
                            .map(|r| (x[0] - r[0]).hypot(x[1] - r[1]))
                    })
                    .fold(0.0, nan_max);
                (n.clone(), d)
            })
            .collect()
    }

    /// The column names of [`Trajectory::to_csv`]: `t`, then
    /// `<sensor>.x`, `<sensor>.y` per position sensor, `<sensor>.vx`,
    /// `<sensor>.vy` per velocity sensor, and the scalar channels.
    pub fn columns(&self) -> Vec<String> {
        let vectors = |names: &[String], [a, b]: [&str; 2]| {
            names
                .iter()
                .flat_map(move |n| [format!("{n}.{a}"), format!("{n}.{b}")])
                .collect::<Vec<_>>()
        };
        std::iter::once("t".to_string())
            .chain(vectors(&self.names, ["x", "y"]))
            .chain(vectors(&self.velocity_names, ["vx", "vy"]))
            .chain(self.channels.iter().cloned())
            .collect()
    }

    /// The history of column `k` of [`Trajectory::columns`] (0 = `t`, in
    /// s; then m, m/s and the channels' units); `None` past the last.
    pub fn column(&self, k: usize) -> Option<Vec<f64>> {
        if k == 0 {
            return Some(self.times.clone());
        }
        let (c, n) = (k - 1, 2 * (self.positions.len() + self.velocities.len()));
        if c < n {
            let h = self.positions.iter().chain(&self.velocities).nth(c / 2)?;
            Some(h.iter().map(|p| p[c % 2]).collect())
        } else {
            self.values.get(c - n).cloned()
        }
    }

    /// CSV text: a header
    /// `t,<sensor>.x,<sensor>.y,...,<sensor>.vx,<sensor>.vy,...,<channel>,...`
    /// and one row per sample.
    pub fn to_csv(&self) -> String {
        let mut out = self.columns().join(",");
        out.push('\n');
        for (k, t) in self.times.iter().enumerate() {
            write!(out, "{t}").expect("writing to a String");
            for p in self.positions.iter().chain(&self.velocities) {
                write!(out, ",{},{}", p[k][0], p[k][1]).expect("writing to a String");
            }
            for v in &self.values {
                write!(out, ",{}", v[k]).expect("writing to a String");
            }
            out.push('\n');
        }
        out
    }

    /// Per-sensor summaries (final, mean over all samples including t = 0,
    /// min, max): 2-arrays for positions and velocities, numbers for
    /// scalars.
    pub fn summaries(&self) -> serde_json::Map<String, serde_json::Value> {
        let names = self.names.iter().chain(&self.velocity_names);
        let positions = names
            .zip(self.positions.iter().chain(&self.velocities))
            .map(|(n, p)| {
                let s = [0, 1].map(|c| Summary::of(p.iter().map(|x| x[c])));
                (
                    n.clone(),
                    serde_json::json!({
                        "final": [s[0].last, s[1].last],
                        "mean": [s[0].mean, s[1].mean],
                        "min": [s[0].min, s[1].min],
                        "max": [s[0].max, s[1].max],
                    }),
                )
            });
        let channels = self.channels.iter().zip(&self.values).map(|(n, v)| {
            let s = Summary::of(v.iter().copied());
            (
                n.clone(),
                serde_json::json!({"final": s.last, "mean": s.mean, "min": s.min, "max": s.max}),
            )
        });
        positions.chain(channels).collect()
    }
}

/// A scalar channel's source.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    Energy(EnergyKind),
    Angle(usize),
    AngularVelocity(usize),
    Force(usize),
    /// `-lambda_r` of a constraint row (N or N m).
    Reaction(usize),
    /// A beam's section quantity at `xi` of an element.
    Section {
        beam: usize,
        element: usize,
        xi: f64,
        quantity: SectionQuantity,
    },
}

/// A physical state seen through the scaling (the one place output
/// unscales: [`Scaling`]'s conversions), read lazily coordinate by
/// coordinate, with full physical vectors when energies or forces need
/// them.
struct Physical<'a> {
    system: &'a System,
    /// Physical time (s).
    time: f64,
    q: &'a [f64],
    v: &'a [f64],
    lambda: &'a [f64],
}

impl Physical<'_> {
    fn scaling(&self) -> &Scaling {
        self.system.scaling()
    }

    /// Absolute coordinate `i` (m, slope, rad).
    fn q(&self, i: usize) -> f64 {
        self.system.absolute_coordinate(i, self.q[i])
    }

    /// Velocity `i` (m/s, 1/s, rad/s).
    fn v(&self, i: usize) -> f64 {
        self.scaling().velocity(i, self.v[i])
    }

    /// A vector sensor's value.
    fn vector(&self, source: &(Point, bool)) -> [f64; 2] {
        let (point, velocity) = source;
        if *velocity {
            point.velocity(|i| self.q(i), |i| self.v(i))
        } else {
            point.position(|i| self.q(i))
        }
    }

    /// A scalar sensor's value; `u`, `v` hold the physical displacements
    /// and velocities when energies or forces are recorded.
    fn scalar(
        &self,
        source: Scalar,
        energies: Option<&crate::element::Energies>,
        u: &[f64],
        v: &[f64],
    ) -> f64 {
        match source {
            Scalar::Energy(k) => energies.map_or(f64::NAN, |e| e.get(k)),
            Scalar::Angle(i) => self.q(i),
            Scalar::AngularVelocity(i) => self.v(i),
            Scalar::Force(f) => self
                .system
                .assembly()
                .force_output(f, self.time, u, v)
                .unwrap_or(f64::NAN),
            Scalar::Reaction(r) => -self.scaling().multiplier(r, self.lambda[r]),
            Scalar::Section {
                beam,
                element,
                xi,
                quantity,
            } => {
                let b = &self.system.model().beams[beam];
                let section = b.section(u, v, element, xi);
                match quantity {
                    SectionQuantity::Strain => section.strain,
                    SectionQuantity::Curvature => section.curvature,
                    SectionQuantity::AxialForce => section.axial_force,
                    SectionQuantity::BendingMoment => section.bending_moment,
                }
            }
        }
    }
}

/// The sensors of a model split by kind: vectors (a point and whether it
/// is its velocity), scalars with their names (reactions last), in the
/// order of [`Trajectory`]'s columns.
struct Sources {
    positions: Vec<(String, (Point, bool))>,
    velocities: Vec<(String, (Point, bool))>,
    scalars: Vec<(String, Scalar)>,
}

impl Sources {
    fn of(system: &System) -> Self {
        let mut s = Sources {
            positions: vec![],
            velocities: vec![],
            scalars: vec![],
        };
        let mut reactions = vec![];
        for sensor in &system.model().sensors {
            let name = sensor.name.clone();
            match &sensor.kind {
                SensorKind::Position(p) => s.positions.push((name, (*p, false))),
                SensorKind::Velocity(p) => s.velocities.push((name, (*p, true))),
                SensorKind::Energy(k) => s.scalars.push((name, Scalar::Energy(*k))),
                SensorKind::Angle(i) => s.scalars.push((name, Scalar::Angle(*i))),
                SensorKind::AngularVelocity(i) => {
                    s.scalars.push((name, Scalar::AngularVelocity(*i)));
                }
                SensorKind::Force(f) => s.scalars.push((name, Scalar::Force(*f))),
                &SensorKind::Section {
                    beam,
                    element,
                    xi,
                    quantity,
                } => s.scalars.push((
                    name,
                    Scalar::Section {
                        beam,
                        element,
                        xi,
                        quantity,
                    },
                )),
                SensorKind::Reaction(rows) => reactions.extend(
                    rows.iter()
                        .map(|&(r, label)| (format!("{name}.{label}"), Scalar::Reaction(r))),
                ),
            }
        }
        s.scalars.extend(reactions);
        s
    }

    /// True when a scalar needs the whole physical state.
    fn needs_state(&self) -> bool {
        self.scalars.iter().any(|(_, s)| {
            matches!(
                s,
                Scalar::Energy(_) | Scalar::Force(_) | Scalar::Section { .. }
            )
        })
    }

    fn energies(&self) -> bool {
        self.scalars
            .iter()
            .any(|(_, s)| matches!(s, Scalar::Energy(_)))
    }
}

/// Physical buffers of a whole state, and the energies at it.
struct Buffers {
    u: Vec<f64>,
    v: Vec<f64>,
}

impl Buffers {
    /// The physical `u`, `v` of `p` (empty buffers: nothing to do), and
    /// its energies when `energies`.
    fn load(&mut self, p: &Physical, energies: bool) -> Option<crate::element::Energies> {
        if self.u.is_empty() {
            return None;
        }
        p.scaling().coordinates(p.q, &mut self.u);
        p.scaling().velocities(p.v, &mut self.v);
        energies.then(|| p.system.assembly().energies(p.time, &self.u, &self.v))
    }
}

/// Records sensors and the position-constraint drift of a run, converting
/// the integrator's scaled state to SI. Storage is reserved up front.
pub struct Recorder {
    trajectory: Trajectory,
    sources: Sources,
    buffers: Buffers,
    energies: bool,
    max_violation: f64,
    /// The first sample that is not finite: what it is and when.
    non_finite: Option<(String, At)>,
}

impl Recorder {
    /// A recorder for `samples` samples of `system`'s sensors.
    pub fn new(system: &System, samples: usize) -> Self {
        let sources = Sources::of(system);
        let n = if sources.needs_state() {
            system.model().n_q()
        } else {
            0
        };
        let names =
            |v: &[(String, (Point, bool))]| v.iter().map(|s| s.0.clone()).collect::<Vec<_>>();
        let trajectory = Trajectory::with_capacity(
            names(&sources.positions),
            names(&sources.velocities),
            sources.scalars.iter().map(|s| s.0.clone()).collect(),
            samples,
        );
        Self {
            trajectory,
            energies: sources.energies(),
            sources,
            buffers: Buffers {
                u: vec![0.0; n],
                v: vec![0.0; n],
            },
            max_violation: 0.0,
            non_finite: None,
        }
    }

    /// Records `system`'s scaled state `s` (displacements from the
    /// reference configuration, velocities and multipliers).
    pub fn record(&mut self, system: &System, s: &State) {
        let p = Physical {
            system,
            time: system.scaling().time(s.t),
            q: s.q,
            v: s.v,
            lambda: s.lambda,
        };
        self.trajectory.times.push(p.time);
        let vectors = self
            .sources
            .positions
            .iter()
            .chain(&self.sources.velocities);
        let histories = self
            .trajectory
            .positions
            .iter_mut()
            .chain(&mut self.trajectory.velocities);
        for (h, (_, source)) in histories.zip(vectors) {
            h.push(p.vector(source));
        }
        let model = system.model();
        let drift = position_violation(&model.rows, &model.nonlinear, |i| p.q(i), p.time);
        self.max_violation = self.max_violation.max(drift);
        let e = self.buffers.load(&p, self.energies);
        let (u, v) = (&self.buffers.u, &self.buffers.v);
        for (h, (_, source)) in self.trajectory.values.iter_mut().zip(&self.sources.scalars) {
            h.push(p.scalar(*source, e.as_ref(), u, v));
        }
        if self.non_finite.is_none() {
            let what = if drift.is_finite() {
                self.last_non_finite()
            } else {
                Some("position constraint violation".to_string())
            };
            self.non_finite = what.map(|w| {
                let at = At::step(p.time, self.trajectory.times.len() - 1);
                (w, at)
            });
        }
    }

    /// The sensor whose last sample is not finite (a state of finite
    /// coordinates can still overflow a sensor: the kinetic energy of a
    /// velocity of 1e160 m/s, a point far out on a body at 1e308 m).
    fn last_non_finite(&self) -> Option<String> {
        let t = &self.trajectory;
        let vectors = t
            .names
            .iter()
            .zip(&t.positions)
            .chain(t.velocity_names.iter().zip(&t.velocities))
            .find(|(_, h)| {
                h.last()
                    .is_some_and(|x| !(x[0].is_finite() && x[1].is_finite()))
            });
        let scalars = || {
            t.channels
                .iter()
                .zip(&t.values)
                .find(|(_, h)| h.last().is_some_and(|x| !x.is_finite()))
        };
        vectors
            .map(|(n, h)| format!("value {:?} of sensor '{n}'", h[h.len() - 1]))
            .or_else(|| scalars().map(|(n, h)| format!("value {} of sensor '{n}'", h[h.len() - 1])))
    }

    /// The first sensor sample (or constraint violation) that was not
    /// finite, with when it was recorded: such a run has no report.
    pub fn first_non_finite(&self) -> Option<&(String, At)> {
        self.non_finite.as_ref()
    }

    /// The trajectory and the largest position-constraint violation (m).
    pub fn finish(self) -> (Trajectory, f64) {
        (self.trajectory, self.max_violation)
    }
}

/// The sensors of `system` at a static equilibrium (scaled `q`,
/// multipliers `lambda`, at rest, t = 0): positions, velocities (zero) and
/// scalars, each by name in [`Trajectory`]'s column order.
pub fn static_sensors(system: &System, q: &[f64], lambda: &[f64]) -> StaticSensors {
    let sources = Sources::of(system);
    let rest = vec![0.0; q.len()];
    let p = Physical {
        system,
        time: 0.0,
        q,
        v: &rest,
        lambda,
    };
    let n = if sources.needs_state() { q.len() } else { 0 };
    let mut buffers = Buffers {
        u: vec![0.0; n],
        v: vec![0.0; n],
    };
    let e = buffers.load(&p, sources.energies());
    StaticSensors {
        positions: sources
            .positions
            .iter()
            .map(|(n, s)| (n.clone(), p.vector(s)))
            .collect(),
        velocities: sources.velocities.iter().map(|(n, _)| n.clone()).collect(),
        values: sources
            .scalars
            .iter()
            .map(|(n, s)| (n.clone(), p.scalar(*s, e.as_ref(), &buffers.u, &buffers.v)))
            .collect(),
    }
}

/// Sensor values at a static equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticSensors {
    /// Position sensors (m).
    pub positions: Vec<(String, [f64; 2])>,
    /// Velocity sensors (all zero at rest).
    pub velocities: Vec<String>,
    /// Scalar sensors: energies (J; kinetic energy is zero), angles (rad),
    /// angular velocities (0), forces (N, N m) and reactions
    /// (`<sensor>.<component>`, N or N m).
    pub values: Vec<(String, f64)>,
}

/// Linear-interpolated quantile `q` of sorted values (NaN when empty).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + f * (sorted[j] - sorted[i])
}

/// Median (the mean of the middle two for an even count; NaN when empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    quantile(&v, 0.5)
}

/// Statistics of one scalar history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Last sample.
    pub last: f64,
    /// Mean of all samples, t = 0 included.
    pub mean: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

impl Summary {
    /// Summary of a non-empty history. The mean is the sum over the
    /// count, or, when that sum overflows (samples near f64's range, such
    /// as positions of 1e308 m), the running mean, which stays within the
    /// samples' range.
    pub fn of(values: impl Iterator<Item = f64>) -> Self {
        let (mut n, mut sum, mut running) = (0usize, 0.0, 0.0_f64);
        let mut s = Summary {
            last: f64::NAN,
            mean: f64::NAN,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        };
        for x in values {
            n += 1;
            sum += x;
            running += x / n as f64 - running / n as f64;
            s.last = x;
            s.min = s.min.min(x);
            s.max = s.max.max(x);
        }
        s.mean = sum / n as f64;
        if !s.mean.is_finite() && running.is_finite() {
            s.mean = running;
        }
        s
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
    /// The LU that factorised them: `"band"` or `"sparse"`.
    pub linear_solver: &'static str,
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
    /// Largest |chord strain| of any element over the run.
    pub max_strain: f64,
    /// Per sensor: `final`, `mean`, `min`, `max` positions (m).
    pub sensors: serde_json::Map<String, serde_json::Value>,
    /// Errors against the scene's `reference` (m), when it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<serde_json::Map<String, serde_json::Value>>,
    /// What the run changed in the initial state (e.g. a projection onto
    /// the constraints); omitted when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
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
    /// Per sensor: `{"position": [x, y]}` (m), `{"velocity": [0, 0]}` or
    /// `{"value": v}`.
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
        max_strain: f64,
        traj: &Trajectory,
    ) -> Self {
        Self {
            status: "ok",
            steps: stats.steps,
            newton_iterations: stats.newton_iterations,
            iterations_per_step: stats.newton_iterations as f64 / stats.steps.max(1) as f64,
            factorizations: stats.factorizations,
            linear_solver: stats.linear_solver,
            wall_time_s,
            end_time: traj.times.last().copied().unwrap_or(0.0),
            step,
            scales: (!scales.is_identity()).then_some(scales),
            max_constraint_violation: max_violation,
            max_strain,
            sensors: traj.summaries(),
            error: None,
            warnings: Vec::new(),
        }
    }

    /// The report with the run's warnings.
    pub fn with_warnings(mut self, warnings: &[String]) -> Self {
        self.warnings = warnings.to_vec();
        self
    }
}

/// Errors of a run against a scene's reference (m): for the reference
/// sensor, `mean` and `final` distances to the exact values; with a
/// reference trajectory, `history_max` for every sensor present in both.
/// A distance beyond f64's range (a reference near 1e308 m on the other
/// side of the sensor) is an input error naming the reference's field.
pub fn reference_errors(
    traj: &Trajectory,
    reference: &ReferenceDef,
    reference_traj: Option<&Trajectory>,
) -> crate::error::Result<serde_json::Map<String, serde_json::Value>> {
    let dist = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let finite = |field: &str, name: &str, d: f64| {
        if d.is_finite() {
            Ok(serde_json::Value::from(d))
        } else {
            Err(crate::error::Error::invalid(
                format!("reference.{field}"),
                format!(
                    "the distance from sensor '{name}' to the reference is {d} m, beyond f64's range: give reference positions near the model's"
                ),
            ))
        }
    };
    let mut out = serde_json::Map::new();
    if let Some(p) = reference.sensor.as_deref().and_then(|n| traj.sensor(n)) {
        let name = reference.sensor.clone().unwrap_or_default();
        let s = [0, 1].map(|c| Summary::of(p.iter().map(|x| x[c])));
        let mut e = serde_json::Map::new();
        if let Some(m) = reference.mean {
            let d = dist([s[0].mean, s[1].mean], m);
            e.insert("mean".into(), finite("mean", &name, d)?);
        }
        if let Some(f) = reference.final_ {
            let d = dist([s[0].last, s[1].last], f);
            e.insert("final".into(), finite("final", &name, d)?);
        }
        out.insert(name, e.into());
    }
    if let Some(r) = reference_traj {
        for (name, d) in traj.max_distance(r) {
            let d = finite("trajectory", &name, d)?;
            let entry = out
                .entry(name)
                .or_insert_with(|| serde_json::Map::new().into());
            if let Some(m) = entry.as_object_mut() {
                m.insert("history_max".into(), d);
            }
        }
    }
    Ok(out)
}

/// Reads the reference trajectory file of `reference`, if it names one;
/// `dir` is the scene file's folder, against which the path is resolved.
pub fn load_reference_trajectory(
    reference: &ReferenceDef,
    dir: &std::path::Path,
) -> crate::error::Result<Option<Trajectory>> {
    let Some(file) = &reference.trajectory else {
        return Ok(None);
    };
    let path = dir.join(file);
    let io = |message: String| crate::error::Error::Io {
        path: path.display().to_string(),
        message,
    };
    // A FIFO or a device would block or read without end.
    if !std::fs::metadata(&path)
        .map_err(|e| io(e.to_string()))?
        .is_file()
    {
        return Err(io("not a regular file".into()));
    }
    let text = std::fs::read_to_string(&path).map_err(|e| io(e.to_string()))?;
    Trajectory::from_csv(&text).map(Some).map_err(|m| {
        crate::error::Error::invalid("reference.trajectory", format!("{}: {m}", path.display()))
    })
}
