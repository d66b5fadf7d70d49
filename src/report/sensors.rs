//! Plots of a run's sensors against time: one SVG per sensor (per sensor
//! and unit when a reaction mixes forces and moments), its components in
//! one legend, the unit in the axis label. `flexmb plot RUN.csv` and
//! `flexmb run SCENE.json --plot DIR`.

use std::path::{Path, PathBuf};

use super::plot::line_chart;
use crate::error::{Error, Result};
use crate::scene::{ForceDef, Quantity, Scene, SensorDef};

/// A CSV column's component suffix and the unit it carries, as
/// `Trajectory::to_csv` names them: positions, velocities, reaction forces
/// and moments.
const COMPONENTS: [(&str, &str); 10] = [
    ("x", "m"),
    ("y", "m"),
    ("vx", "m/s"),
    ("vy", "m/s"),
    ("fx", "N"),
    ("fy", "N"),
    ("fn", "N"),
    ("m", "N m"),
    ("sx", "N m"),
    ("sy", "N m"),
];

/// The unit of a scalar sensor's column (`None` when the scene does not
/// say: a CSV plotted without its scene).
fn scalar_unit(def: &SensorDef, scene: &Scene) -> Option<&'static str> {
    match def {
        SensorDef::Energy(_) => Some("J"),
        SensorDef::Force(i) => match scene.forces.get(*i) {
            Some(ForceDef::RotationalSpringDamper(_)) => Some("N m"),
            Some(_) => Some("N"),
            None => None,
        },
        SensorDef::Quantity { quantity, .. } => Some(match quantity {
            Quantity::Position => "m",
            Quantity::Velocity => "m/s",
            Quantity::Angle => "rad",
            Quantity::AngularVelocity => "rad/s",
            Quantity::Strain => "-",
            Quantity::Curvature => "1/m",
            Quantity::AxialForce => "N",
            Quantity::BendingMoment => "N m",
        }),
        SensorDef::Node(_) | SensorDef::Reaction(_) => None,
    }
}

/// One figure: a sensor's columns of one unit.
pub(super) struct Figure {
    /// The sensor's name.
    pub sensor: String,
    /// The unit of its columns, when known.
    pub unit: Option<&'static str>,
    /// `(legend label, column index)`.
    pub columns: Vec<(String, usize)>,
}

/// The sensor and component of a CSV column: with the scene, the sensor
/// whose name the column is or starts with (and a dot); without it, the
/// text before a known component suffix, or the whole name.
fn split<'a>(column: &'a str, scene: Option<&Scene>) -> (&'a str, Option<&'a str>) {
    if let Some(scene) = scene {
        if scene.sensors.contains_key(column) {
            return (column, None);
        }
        let found = scene.sensors.keys().find(|n| {
            column.len() > n.len() + 1
                && column.starts_with(n.as_str())
                && column.as_bytes()[n.len()] == b'.'
        });
        if let Some(n) = found {
            return (&column[..n.len()], Some(&column[n.len() + 1..]));
        }
    }
    match column.rsplit_once('.') {
        Some((name, c)) if COMPONENTS.iter().any(|(s, _)| *s == c) => (name, Some(c)),
        _ => (column, None),
    }
}

/// The figures of a CSV header (after `t`), in column order.
pub(super) fn figures(header: &[&str], scene: Option<&Scene>) -> Vec<Figure> {
    let mut out: Vec<Figure> = Vec::new();
    for (k, column) in header.iter().enumerate().skip(1) {
        let (sensor, component) = split(column, scene);
        let unit = match component {
            Some(c) => COMPONENTS.iter().find(|(s, _)| *s == c).map(|(_, u)| *u),
            None => scene
                .and_then(|s| s.sensors.get(sensor).map(|d| (d, s)))
                .and_then(|(d, s)| scalar_unit(d, s)),
        };
        let label = component.unwrap_or(sensor).to_string();
        match out
            .iter_mut()
            .find(|f| f.sensor == sensor && f.unit == unit)
        {
            Some(f) => f.columns.push((label, k)),
            None => out.push(Figure {
                sensor: sensor.to_string(),
                unit,
                columns: vec![(label, k)],
            }),
        }
    }
    out
}

/// A file name for `sensor` (letters, digits, `-` and `_` kept, the rest
/// `_`), with the unit when the sensor has several.
fn file_name(sensor: &str, unit: Option<&str>, split_units: bool) -> String {
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    match (split_units, unit) {
        (true, Some(u)) => format!("{}_{}.svg", clean(sensor), clean(u)),
        _ => format!("{}.svg", clean(sensor)),
    }
}

/// The points a figure draws of a series (at most about [`POINTS`]): a
/// long history is cut into buckets, each drawn by its smallest and
/// largest value in time order, so peaks survive (a screen shows no more).
pub(super) const POINTS: usize = 2000;

/// The samples (indices, increasing) that a figure of `series` series of
/// `len` samples each keeps, `value(j, i)` being series `j` at sample `i`:
/// all of them when they are at most about [`POINTS`]; otherwise the
/// samples are cut into `POINTS / (2 series)` buckets, and each bucket
/// keeps, for every series, the samples of its smallest and its largest
/// value (at most [`POINTS`] in all, or two per series when there are
/// more than `POINTS / 2` series; shared by the series, so that they keep
/// one time axis).
pub(super) fn kept_samples(
    len: usize,
    series: usize,
    value: impl Fn(usize, usize) -> f64,
) -> Vec<usize> {
    let per_bucket = 2 * series.max(1);
    let bucket = len.div_ceil((POINTS / per_bucket).max(1)).max(1);
    if bucket <= per_bucket {
        return (0..len).collect();
    }
    let mut kept = Vec::with_capacity(POINTS);
    for start in (0..len).step_by(bucket) {
        let samples = start..(start + bucket).min(len);
        let first = kept.len();
        for j in 0..series {
            let by = |a: &usize, b: &usize| value(j, *a).total_cmp(&value(j, *b));
            kept.extend(samples.clone().min_by(by));
            kept.extend(samples.clone().max_by(by));
        }
        kept[first..].sort_unstable();
    }
    // Buckets follow each other in time: sorted, with repeats side by side.
    kept.dedup();
    kept
}

/// Column `k` of `rows` against time, decimated to [`POINTS`].
fn decimated(rows: &[Vec<f64>], k: usize) -> Vec<(f64, f64)> {
    kept_samples(rows.len(), 1, |_, i| rows[i][k])
        .into_iter()
        .map(|i| (rows[i][0], rows[i][k]))
        .collect()
}

/// Writes one SVG per sensor of the CSV text `csv` (as `flexmb run --csv`
/// writes it) into the folder `out` (created if missing); `scene`, when
/// given, names the sensors and the units of their scalar columns (an
/// energy in J, an angle in rad, ...; without it only the component
/// columns carry units). Returns the files written.
///
/// Errors: a CSV that is not a sensor history (no `t` first, a row of the
/// wrong length, a value that is not a number: what and on which line),
/// and a folder or file that cannot be written.
pub fn sensor_plots(csv: &str, scene: Option<&Scene>, out: &Path) -> Result<Vec<PathBuf>> {
    let bad = |reason: String| Error::invalid("run CSV", reason);
    let mut lines = csv.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| bad("empty file".into()))?
        .split(',')
        .collect();
    if header.first() != Some(&"t") || header.len() < 2 {
        return Err(bad(
            "the first column must be t, followed by sensor columns".into(),
        ));
    }
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (n, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let row = line
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<std::result::Result<Vec<f64>, _>>()
            .map_err(|e| bad(format!("line {}: {e}", n + 2)))?;
        if row.len() != header.len() {
            return Err(bad(format!(
                "line {}: {} values for {} columns",
                n + 2,
                row.len(),
                header.len()
            )));
        }
        rows.push(row);
    }
    std::fs::create_dir_all(out).map_err(|e| Error::Io {
        path: out.display().to_string(),
        message: e.to_string(),
    })?;
    let figures = figures(&header, scene);
    let mut files = Vec::new();
    for f in &figures {
        let split_units = figures.iter().filter(|g| g.sensor == f.sensor).count() > 1;
        let path = out.join(file_name(&f.sensor, f.unit, split_units));
        let series: Vec<(&str, Vec<(f64, f64)>)> = f
            .columns
            .iter()
            .map(|(label, k)| (label.as_str(), decimated(&rows, *k)))
            .collect();
        let y_label = match f.unit {
            Some(u) => format!("{} ({u})", f.sensor),
            None => f.sensor.clone(),
        };
        line_chart(&path, &f.sensor, ("t (s)", &y_label), &series)?;
        files.push(path);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_group_by_sensor_and_unit() {
        let scene = Scene::from_json(
            r#"{"bodies": {"b": {"type": "point_mass", "position": [0, 0], "mass": 1}},
                "joints": [{"type": "revolute", "body": "b", "ground": [0, 0]}],
                "sensors": {"p": {"body": "b"}, "v.dot": {"body": "b", "quantity": "velocity"},
                            "e": {"energy": "kinetic"}, "r": {"reaction": 0}}}"#,
        )
        .unwrap();
        let header = [
            "t", "p.x", "p.y", "v.dot.vx", "v.dot.vy", "e", "r.fx", "r.fy",
        ];
        let with: Vec<_> = figures(&header, Some(&scene))
            .into_iter()
            .map(|f| (f.sensor, f.unit, f.columns.len()))
            .collect();
        assert_eq!(
            with,
            [
                ("p".into(), Some("m"), 2),
                ("v.dot".into(), Some("m/s"), 2),
                ("e".into(), Some("J"), 1),
                ("r".into(), Some("N"), 2)
            ]
        );
        // Without the scene the energy has no unit; the rest is the same.
        let without: Vec<_> = figures(&header, None)
            .into_iter()
            .map(|f| (f.sensor, f.unit))
            .collect();
        assert_eq!(without[2], ("e".into(), None));
        assert_eq!(without[1], ("v.dot".into(), Some("m/s")));
        // A clamp's reaction mixes forces and moments: two figures.
        let clamp = figures(&["t", "c.fx", "c.fy", "c.sx", "c.sy"], None);
        assert_eq!(clamp.len(), 2);
        assert_eq!(file_name("c", clamp[1].unit, true), "c_N_m.svg");
        assert_eq!(file_name("a/b c", None, false), "a_b_c.svg");
    }

    #[test]
    fn long_histories_are_decimated_keeping_their_extremes() {
        let rows: Vec<Vec<f64>> = (0..30_001)
            .map(|i| {
                let t = i as f64 * 1e-3;
                vec![t, (t * 7.0).sin() + if i == 12_345 { 5.0 } else { 0.0 }]
            })
            .collect();
        let d = decimated(&rows, 1);
        assert!(d.len() <= POINTS + 2, "{}", d.len());
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0), "time order");
        let peak = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert_eq!(peak, rows[12_345][1]);
        let low = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        let exact = rows.iter().map(|r| r[1]).fold(f64::MAX, f64::min);
        assert_eq!(low, exact);
        // A short history is drawn as it is.
        assert_eq!(decimated(&rows[..100], 1).len(), 100);
    }

    #[test]
    fn series_sharing_a_time_axis_keep_each_ones_extremes() {
        // Two series with their peaks at different samples.
        let n = 50_001;
        let a = |i: usize| {
            if i == 777 {
                9.0
            } else {
                (i as f64 * 1e-3).sin()
            }
        };
        let b = |i: usize| {
            if i == 40_000 {
                -9.0
            } else {
                (i as f64 * 3e-3).cos()
            }
        };
        let kept = kept_samples(n, 2, |j, i| if j == 0 { a(i) } else { b(i) });
        assert!(kept.len() <= POINTS, "{}", kept.len());
        assert!(
            kept.windows(2).all(|w| w[0] < w[1]),
            "increasing, no repeats"
        );
        assert!(kept.contains(&777) && kept.contains(&40_000));
        assert_eq!((kept[0], *kept.last().unwrap() < n), (0, true));
        // More series than POINTS / 2: one bucket, two samples per series.
        let wide = kept_samples(n, 1500, |j, i| ((i * (j + 1)) % 97) as f64);
        assert!(wide.len() <= 2 * 1500 && wide.len() > 2, "{}", wide.len());
    }
}
