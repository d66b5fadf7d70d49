//! A run, or the modes of a scene, as one self-contained HTML page:
//! `flexmb run SCENE.json --html FILE` and `flexmb modes SCENE.json
//! --html FILE`.
//!
//! The page works offline (also from `file://`): its script, its style,
//! the plotting library [uPlot](https://github.com/leeoniya/uPlot) 1.6.32
//! (MIT, vendored in `src/report/viewer/vendor/` with its licence) and the
//! data are all inside it; it loads nothing. It shows:
//!
//! - the mechanism on a canvas, drawn by the page's own script from the
//!   coordinates: beams through their cubic Hermite shape functions
//!   (positions and slopes of both nodes, [`curve_points`] points per
//!   element), rigid bodies by their [`crate::scene::ShapeDef`] (a
//!   centre-of-mass marker with bars to the points its joints, springs,
//!   loads and sensors name where the scene gives only a mass and
//!   inertia), point masses, joints (revolute:
//!   a ring; weld, clamp: a square; prismatic: a square on its guide;
//!   driver: an arrow round the driven point), springs as zigzags, the
//!   ground as hatching at every ground point;
//! - equal axes fitted to the whole motion (recomputed when the
//!   magnification changes);
//! - play, pause, a time slider and a speed (simulated seconds per wall
//!   second; by default a run of up to 10 s plays in about ten seconds, a
//!   longer one in real time);
//! - a deformation magnification for beams (see "Deformation" below), by
//!   default the largest deformation drawn as [`DEFORMATION_SHARE`] of the
//!   view, never below 1, shown and editable;
//! - for a run, every sensor's history below (uPlot), one chart per sensor
//!   and unit, with a line at the current time (a click on a chart moves
//!   there); for modes, a mode selector with each frequency, each mode
//!   animated as `q0 + a sin(omega t) phi` (one period per two seconds at
//!   speed 1), `a` the drawn amplitude of the largest displacement.
//!
//! # Limits (the page states them too)
//!
//! - At most [`MAX_FRAMES`] frames of a run, evenly spaced in steps ([`Frames`]),
//!   fewer for large models ([`frame_count`]: about [`FRAME_NUMBERS`]
//!   numbers in all, at least [`MIN_FRAMES`] frames). The slider and the
//!   playback step through these frames; no frame is interpolated.
//! - At most 2000 samples per sensor chart (each bucket of the history
//!   keeps every series' smallest and largest value, so peaks survive).
//! - Numbers are stored as integers times a power-of-ten quantum, so that
//!   each costs its significant digits and its rounding error is known
//!   (half a quantum), stated in the page's data as `quanta`: positions
//!   with 7 significant digits of the view's size, angles to 1e-7 rad,
//!   beam deformations with 5 digits of the largest (and no coarser than
//!   positions), sensor values with 6 of their series' largest magnitude.
//!
//! # Deformation
//!
//! A beam's deformation is its displacement from a rigid motion of its
//! straight reference configuration, chosen from where its joints hold
//! it, so that a magnified drawing keeps it on its joints: where a joint
//! holds a point's slope too (a clamp, a weld, a prismatic joint locking
//! rotation), the frame attached there (the beam drawn as a cantilever
//! from it); else with two or more held points, the least-squares fit to
//! them (a pinned-pinned link: its chord); with one, the rotation about it
//! that fits all nodes best; a free beam, the fit to all nodes (its mean
//! axis, the Buckens frame of floating-frame formulations). Magnified by
//! `M`, a node is drawn at `r_rigid + M (r - r_rigid)`, its slope
//! likewise. The closed forms and their tests are in
//! `src/report/viewer/deformation.rs`.
//!
//! Sizes measured, of which uPlot is 53 kB and the page's own script
//! and style 27 kB: `examples/scenes/flexible_slider_crank.json` 349 kB
//! (frames 149 kB, 5 charts 119 kB), `slider_crank.json` 353 kB (frames
//! 161 kB, 6 charts 112 kB), `pendulum.json` 342 kB (frames 179 kB, 2
//! charts 85 kB); the modes of the flexible slider-crank 82 kB.
//!
//! # Self-test
//!
//! Opened with `#selftest=T1,T2`, the page pauses, sets the magnification
//! to 1, draws the frames nearest the times `T1` and `T2` (s), and writes
//! into `<pre id="selftest">` a JSON object: per time the frame's time,
//! every beam's nodes as the drawing placed them (m), a hash of the
//! canvas' pixels, and the errors and `console.error` messages seen since
//! the page began, and the quanta. `tests/viewer.rs` reads it from a
//! headless Chromium's `--dump-dom`. `#t=T` opens the page paused at the
//! frame nearest `T` (for screenshots), `&mag=M` sets the magnification.
//!
//! [`Frames`]: crate::output::Frames

mod deformation;
mod encode;
mod geometry;
mod histories;

use std::path::Path;

use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::model::Model;
use crate::modes::{FIGURE_AMPLITUDE, Modes};
use crate::output::Frames;
use crate::scene::Scene;
use crate::simulation::Run;
use encode::{quantised, quantum, script_safe};

/// The most frames a page holds: a screen shows no more in a few seconds
/// of playback.
pub const MAX_FRAMES: usize = 600;
/// About how many stored numbers the frames of a page may hold in all
/// (a few hundred kB); large models get fewer frames.
pub const FRAME_NUMBERS: usize = 40_000;
/// The fewest frames a page holds, however large the model.
pub const MIN_FRAMES: usize = 60;
/// The share of the view's size (its larger side, m) that the largest
/// beam deformation is drawn as by default.
pub const DEFORMATION_SHARE: f64 = 0.05;

/// Significant digits of a position (m), relative to the view's size.
const POSITION_DIGITS: i32 = 7;
/// The quantum of a stored angle (rad).
const ANGLE_QUANTUM: f64 = 1e-7;
/// Significant digits of a beam deformation, relative to the largest.
const DEFORMATION_DIGITS: i32 = 5;
/// Significant digits of a mode shape, relative to its largest entry.
const SHAPE_DIGITS: i32 = 6;

/// The page, with `{{NAME}}` where [`fill`] puts each part.
const TEMPLATE: &str = include_str!("page.html");
/// The drawing, the controls and the self-test.
const SCRIPT: &str = include_str!("viewer.js");
/// The page's style.
const STYLE: &str = include_str!("viewer.css");
/// uPlot 1.6.32, `dist/uPlot.iife.min.js` of its npm package.
const UPLOT_JS: &str = include_str!("vendor/uPlot.iife.min.js");
/// uPlot 1.6.32, `dist/uPlot.min.css`.
const UPLOT_CSS: &str = include_str!("vendor/uPlot.min.css");

/// Points drawn per beam element: the curve of a beam with `elements`
/// elements gets at least about 160 points, each element between 4 and 16
/// (the page draws straight segments between them).
pub fn curve_points(elements: usize) -> usize {
    160usize.div_ceil(elements.max(1)).clamp(4, 16)
}

/// How many frames to record of a run of `model` for its page: at most
/// [`MAX_FRAMES`], at least [`MIN_FRAMES`], and about [`FRAME_NUMBERS`]
/// stored numbers in all (a frame stores each rigid body's and point
/// mass's coordinates, and per beam its fit and nodal deformations, `3 +
/// 4 (n + 1)` numbers).
pub fn frame_count(model: &Model) -> usize {
    let per_frame = model.n_q() + 3 * model.beams.len();
    (FRAME_NUMBERS / per_frame.max(1)).clamp(MIN_FRAMES, MAX_FRAMES)
}

/// The page of a run, titled `title` (the scene file's name, say):
/// `frames` from [`crate::Simulation::run_with_frames`] of `scene` (with
/// [`frame_count`] frames, or any other count), `run` its result.
///
/// # Errors
///
/// [`Error::InvalidScene`] when the scene's joints and springs do not
/// resolve on the frames' model (it is not the scene that was run).
pub fn run_html(title: &str, scene: &Scene, run: &Run, frames: &Frames) -> Result<String> {
    let model = frames.model();
    let geometry = geometry::geometry(scene, model)?;
    let states = (0..frames.len()).map(|k| frames.coordinates(k));
    let view = view_size(model, states, &geometry);
    let pq = quantum(view, POSITION_DIGITS);
    // Per beam and frame: the rigid motion and the deformations.
    let held: Vec<deformation::Held> = model
        .beams
        .iter()
        .map(|b| deformation::Held::of(scene, b))
        .collect();
    let fits: Vec<Vec<deformation::RigidFit>> = (0..frames.len())
        .map(|k| {
            let q = frames.coordinates(k);
            let beams = model.beams.iter().zip(&held);
            beams.map(|(b, h)| deformation::best_fit(b, q, h)).collect()
        })
        .collect();
    let mut largest: f64 = 0.0;
    for (k, fit) in fits.iter().enumerate() {
        for (b, f) in model.beams.iter().zip(fit) {
            for i in 0..=b.elements {
                let d = deformation::node_deformation(b, frames.coordinates(k), f, i);
                largest = largest.max(d[0].hypot(d[1]));
            }
        }
    }
    let dq = if largest > 0.0 {
        quantum(largest, DEFORMATION_DIGITS).min(pq)
    } else {
        pq
    };
    let data: Vec<Vec<i64>> = (0..frames.len())
        .map(|k| frame_numbers(model, frames.coordinates(k), &fits[k], pq, dq))
        .collect();
    let magnification = deformation::default_magnification(largest, view);
    let end_time = frames.times().last().copied().unwrap_or(0.0);
    let page = json!({
        "kind": "run",
        "title": title,
        "n_q": model.n_q(),
        "view": view,
        "curve_points": model.beams.iter().map(|b| curve_points(b.elements)).collect::<Vec<_>>(),
        "quanta": { "position": pq, "angle": ANGLE_QUANTUM, "deformation": dq },
        "deformation": { "largest": largest, "magnification": magnification, "share": DEFORMATION_SHARE },
        "limits": {
            "frames": frames.len(),
            "max_frames": MAX_FRAMES,
            "steps": run.stats.steps,
            "chart_points": super::sensors::POINTS,
        },
        "run": { "end_time": end_time, "step": run.step, "wall_time_s": run.wall_time_s },
        "frames": {
            "t": quantised(frames.times().iter().copied(), histories::time_quantum(frames.times())),
            "data": data,
        },
        "geometry": geometry,
        "charts": histories::charts(scene, &run.trajectory),
    });
    Ok(page_text(title, &page))
}

/// Writes [`run_html`] to `path`; an [`Error::Io`] when it cannot.
pub fn write_run_html(
    path: &Path,
    title: &str,
    scene: &Scene,
    run: &Run,
    frames: &Frames,
) -> Result<()> {
    write(path, &run_html(title, scene, run, frames)?)
}

/// The page of `modes`, the modal analysis of `scene`, titled `title`:
/// each mode animated about the state the modes are about, with the
/// amplitude `a` of its largest position displacement (the shapes are
/// normalised to 1 there, see [`Modes`]) [`FIGURE_AMPLITUDE`] times the
/// model's size by default, as in `flexmb modes --svg`.
///
/// # Errors
///
/// [`Error::InvalidScene`] when `modes` holds no mode, or when the
/// scene's joints and springs do not resolve on the modes' model.
pub fn modes_html(title: &str, scene: &Scene, modes: &Modes) -> Result<String> {
    if modes.modes.is_empty() {
        return Err(Error::invalid("viewer modes", "there is no mode to draw"));
    }
    let model = modes.model();
    let geometry = geometry::geometry(scene, model)?;
    let view = view_size(model, std::iter::once(modes.q.as_slice()), &geometry);
    let amplitude = FIGURE_AMPLITUDE * model.characteristic_length();
    let list: Vec<Value> = modes
        .modes
        .iter()
        .map(|m| {
            let largest = m.shape.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
            json!({
                "frequency_hz": m.frequency_hz,
                "rigid": m.rigid_body,
                "shape": quantised(m.shape.iter().copied(), quantum(largest, SHAPE_DIGITS)),
            })
        })
        .collect();
    let page = json!({
        "kind": "modes",
        "title": title,
        "about": modes.about.name(),
        "n_q": model.n_q(),
        "view": view,
        "curve_points": model.beams.iter().map(|b| curve_points(b.elements)).collect::<Vec<_>>(),
        "q0": modes.q,
        "amplitude": amplitude,
        "modes": list,
        "geometry": geometry,
    });
    Ok(page_text(title, &page))
}

/// Writes [`modes_html`] to `path`; an [`Error::Io`] when it cannot.
pub fn write_modes_html(path: &Path, title: &str, scene: &Scene, modes: &Modes) -> Result<()> {
    write(path, &modes_html(title, scene, modes)?)
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// One frame's stored integers: per beam its rigid motion `[c_x, c_y]` (in
/// position quanta `pq`), `theta` (in [`ANGLE_QUANTUM`]) and per node the
/// deformation `[d_x, d_y, l d'_x, l d'_y]` (in deformation quanta `dq`,
/// the slope's times the element length `l`, so all four are lengths);
/// then per rigid body `[x, y]` (`pq`), `theta`; then per point mass `[x,
/// y]` (`pq`). Bodies in [`Model`] order.
fn frame_numbers(
    model: &Model,
    q: &[f64],
    fits: &[deformation::RigidFit],
    pq: f64,
    dq: f64,
) -> Vec<i64> {
    let per_frame = model.n_q() + 3 * model.beams.len();
    let mut out = Vec::with_capacity(per_frame);
    for (b, f) in model.beams.iter().zip(fits) {
        out.extend(encode::ints(f.centre, pq));
        out.extend(encode::ints([f.angle], ANGLE_QUANTUM));
        let l = b.element.length;
        for i in 0..=b.elements {
            let d = deformation::node_deformation(b, q, f, i);
            out.extend(encode::ints([d[0], d[1], l * d[2], l * d[3]], dq));
        }
    }
    for r in &model.rigids {
        out.extend(encode::ints([q[r.offset], q[r.offset + 1]], pq));
        out.extend(encode::ints([q[r.offset + 2]], ANGLE_QUANTUM));
    }
    for m in &model.point_masses {
        out.extend(encode::ints([q[m.offset], q[m.offset + 1]], pq));
    }
    out
}

/// The larger side (m) of the box round every beam node, rigid body
/// centre and point mass in `states` and every ground point of
/// `geometry`; the model's size when that box is a point.
fn view_size<'a>(model: &Model, states: impl Iterator<Item = &'a [f64]>, geometry: &Value) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut add = |p: [f64; 2]| {
        for c in 0..2 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    };
    let xs: Vec<usize> = model.position_coordinates().step_by(2).collect();
    for q in states {
        for &i in &xs {
            add([q[i], q[i + 1]]);
        }
    }
    for g in geometry["ground"].as_array().into_iter().flatten() {
        if let (Some(x), Some(y)) = (g[0].as_f64(), g[1].as_f64()) {
            add([x, y]);
        }
    }
    let size = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    if size.is_finite() && size > 0.0 {
        size
    } else {
        model.characteristic_length()
    }
}

/// The page: the template with its title, style, libraries and `data`.
fn page_text(title: &str, data: &Value) -> String {
    let title = html_escape(title);
    let data = script_safe(data);
    fill(
        TEMPLATE,
        &[
            ("TITLE", &title),
            ("UPLOT_CSS", UPLOT_CSS),
            ("STYLE", STYLE),
            ("DATA", &data),
            ("UPLOT_JS", UPLOT_JS),
            ("SCRIPT", SCRIPT),
        ],
    )
}

/// `template` with every `{{NAME}}` replaced by its part, in one pass
/// (a part is never searched for placeholders). Panics on a placeholder
/// without a part: the template is a constant, and a test fills it.
fn fill(template: &str, parts: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + parts.iter().map(|p| p.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        out.push_str(&rest[..start]);
        let end = rest[start..].find("}}").expect("a closed placeholder") + start;
        let name = &rest[start + 2..end];
        let part = parts
            .iter()
            .find(|p| p.0 == name)
            .expect("a known placeholder");
        out.push_str(part.1);
        rest = &rest[end + 2..];
    }
    out.push_str(rest);
    out
}

/// `text` with `&`, `<`, `>` and `"` escaped for HTML.
fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_gets_every_part_once_and_parts_are_not_searched() {
        let page = page_text("a <b> & \"c\"", &json!({ "x": "{{DATA}}" }));
        for name in ["TITLE", "UPLOT_CSS", "STYLE", "UPLOT_JS", "SCRIPT"] {
            assert!(!page.contains(&format!("{{{{{name}}}}}")), "{name} is left");
        }
        // Once, from the data: the template's own was filled.
        assert_eq!(page.matches("{{DATA}}").count(), 1);
        assert_eq!(page.matches(UPLOT_JS).count(), 1);
        assert_eq!(page.matches(SCRIPT).count(), 1);
        assert!(page.contains("<title>a &lt;b&gt; &amp; &quot;c&quot; · flexmb viewer</title>"));
        // The data's own braces stay as they are.
        assert!(page.contains(r#"{"x":"{{DATA}}"}"#));
        // Nothing embedded can end its element early.
        for part in [UPLOT_JS, SCRIPT] {
            assert!(!part.to_lowercase().contains("</script"));
        }
        for part in [UPLOT_CSS, STYLE] {
            assert!(!part.to_lowercase().contains("</style"));
        }
    }

    #[test]
    fn frame_counts_stay_within_their_limits() {
        let small = Model::from_scene(&crate::samples::pendulum(10)).unwrap();
        assert_eq!(frame_count(&small), MAX_FRAMES);
        let large = Model::from_scene(&crate::samples::pendulum(2000)).unwrap();
        assert_eq!(frame_count(&large), MIN_FRAMES);
        let mid = Model::from_scene(&crate::samples::pendulum(100)).unwrap();
        // 404 coordinates and 3 for the beam's fit: 40 000 / 407 frames.
        assert_eq!(frame_count(&mid), 98);
        assert_eq!(
            (curve_points(1), curve_points(10), curve_points(100)),
            (16, 16, 4)
        );
    }
}
