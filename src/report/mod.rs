//! Work-precision report of the paper's two cases (`flexmb report`).
//!
//! [`generate`] sweeps the cantilever and the flexible pendulum over mesh
//! sizes `n` and steps `h`, for the three paths of [`samples::PATHS`]:
//! dimensional (DIM), non-dimensional at the same physical step (ND
//! physical) and non-dimensional at the same number `h* = h` (ND scaled,
//! the paper's practice: a physical step `T_ND h`). Every run's error is
//! measured against an exact value or a converged reference that the
//! engine computes itself, beside its cost (median wall time, steps, Newton
//! iterations, factorisations). It writes into one folder:
//!
//! - `work_precision.csv`: one row per run and error kind;
//! - `error_vs_time_cantilever.svg`, `error_vs_time_pendulum.svg`,
//!   `time_vs_elements.svg`, `tip_history_cantilever.svg`,
//!   `tip_history_pendulum.svg`;
//! - `report.md`: the finding, computed from this run's numbers.
//!
//! A run that fails (the one-element pendulum leaves the strain limit)
//! becomes a row with an empty error and `status = failed: <error>`; the
//! sweep goes on.
//!
//! Besides the sweep: [`sensor_plots`] (`flexmb plot`) and [`viewer`],
//! the self-contained HTML page of a run or of the modes (`--html`).

mod analysis;
mod plot;
mod sensors;
pub mod viewer;

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::error::{Error, Result};
use crate::output::Trajectory;
use crate::samples;
use crate::scene::{NewmarkDef, ScalesDef, Scene, StepPolicy};
use crate::simulation::{self, Run};

pub use analysis::{cost_at, error_levels, pareto_front};
pub use plot::line_chart;
pub use sensors::sensor_plots;

/// The CSV's header line.
pub const CSV_HEADER: &str = "case,path,step_policy,elements,step_s,error,error_kind,\
wall_time_s,steps,newton_iterations,factorizations,reference,status";

/// Name of the sensor every error is measured at.
const TIP: &str = "tip";

/// What to run and where to write.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The quick subset (a few mesh sizes and steps, one repeat).
    pub quick: bool,
    /// Output folder, created if missing.
    pub out: PathBuf,
    /// Show a progress bar on stderr (drawn only when stderr is a terminal).
    pub progress: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            quick: false,
            out: PathBuf::from("report"),
            progress: false,
        }
    }
}

/// The sweep's grid and references.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Element counts `n`.
    pub elements: Vec<usize>,
    /// Steps: `h` (s) on the physical policy, `h*` on the scaled one.
    pub steps: Vec<f64>,
    /// Runs per point; the median wall time is kept.
    pub repeats: usize,
    /// Simulated time of every run (s).
    pub end_time: f64,
    /// `(n, h)` of the references (trapezoidal Newmark, dimensional).
    pub reference: (usize, f64),
    /// `(n, h)` of the coarser run that estimates the references' error.
    pub check: (usize, f64),
    /// `(n, h)` of the tip-history plots; its `n` is the error-vs-time
    /// curves' mesh, its `h` the time-vs-elements step.
    pub focus: (usize, f64),
    /// Whether this is the quick subset (said in report.md).
    pub quick: bool,
}

impl Plan {
    /// The full sweep: n in {1, ..., 120}, h in {4e-3, ..., 1.25e-4}, 5
    /// repeats (this machine is shared: medians of 5 are steadier), reference
    /// n = 120, h = 1.25e-4 s.
    pub fn full() -> Self {
        Self {
            elements: vec![1, 2, 4, 10, 20, 30, 60, 120],
            steps: vec![4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4],
            repeats: 5,
            end_time: 2.0,
            reference: (120, 1.25e-4),
            check: (60, 2.5e-4),
            focus: (30, 1e-3),
            quick: false,
        }
    }

    /// The quick subset: n in {2, 10, 30}, h in {2e-3, 1e-3, 5e-4}, 3
    /// repeats, reference n = 60, h = 2.5e-4 s (a few seconds).
    pub fn quick() -> Self {
        Self {
            elements: vec![2, 10, 30],
            steps: vec![2e-3, 1e-3, 5e-4],
            repeats: 3,
            end_time: 2.0,
            reference: (60, 2.5e-4),
            check: (30, 5e-4),
            focus: (30, 1e-3),
            quick: true,
        }
    }

    /// Number of sweep runs (each repeated `repeats` times).
    pub fn run_count(&self) -> usize {
        Case::ALL.len() * self.elements.len() * self.steps.len() * samples::PATHS.len()
    }
}

/// What [`generate`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Output folder.
    pub out: PathBuf,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Sweep runs (points of the grid, references excluded).
    pub runs: usize,
    /// Sweep runs that failed.
    pub failed: usize,
    /// Wall time of the whole report (s).
    pub wall_time_s: f64,
    /// Whether it was the quick subset.
    pub quick: bool,
    /// The headline findings, as in report.md.
    pub findings: Vec<String>,
}

/// The paper's two cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Case {
    /// Section 3.1: steel cantilever under its weight.
    Cantilever,
    /// Section 3.2: soft pendulum released horizontal.
    Pendulum,
}

impl Case {
    /// Both cases, in report order.
    pub const ALL: [Case; 2] = [Case::Cantilever, Case::Pendulum];

    /// The CSV's `case` value.
    pub fn name(self) -> &'static str {
        match self {
            Case::Cantilever => "cantilever",
            Case::Pendulum => "pendulum",
        }
    }

    /// The case's scene with `n` elements (2 s from rest, default solver).
    pub fn scene(self, n: usize) -> Scene {
        match self {
            Case::Cantilever => samples::cantilever(n),
            Case::Pendulum => samples::pendulum(n),
        }
    }

    /// The error kinds measured on this case.
    pub fn kinds(self) -> &'static [ErrorKind] {
        match self {
            Case::Cantilever => &[ErrorKind::MeanVsStatic, ErrorKind::HistoryVsReference],
            Case::Pendulum => &[ErrorKind::Tip1s, ErrorKind::Tip2s, ErrorKind::HistoryMax],
        }
    }

    /// The kind plotted against wall time and used for the headline.
    pub fn primary(self) -> ErrorKind {
        match self {
            Case::Cantilever => ErrorKind::HistoryVsReference,
            Case::Pendulum => ErrorKind::HistoryMax,
        }
    }
}

/// How an error is measured (all in m).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// |mean tip y over all samples (t = 0 included) - exact static tip|.
    MeanVsStatic,
    /// max over samples t <= end time of |tip(t) - tip_ref(t)| (cantilever).
    HistoryVsReference,
    /// |tip(1 s) - tip_ref(1 s)|.
    Tip1s,
    /// |tip(2 s) - tip_ref(2 s)|.
    Tip2s,
    /// max over samples t <= end time of |tip(t) - tip_ref(t)| (pendulum).
    HistoryMax,
}

impl ErrorKind {
    /// The CSV's `error_kind` value.
    pub fn name(self) -> &'static str {
        match self {
            ErrorKind::MeanVsStatic => "mean_vs_static",
            ErrorKind::HistoryVsReference => "history_vs_reference",
            ErrorKind::Tip1s => "tip_1s",
            ErrorKind::Tip2s => "tip_2s",
            ErrorKind::HistoryMax => "history_max",
        }
    }
}

/// One of the paper's three paths ([`samples::PATHS`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variant {
    /// `DIM` or `ND`.
    pub label: &'static str,
    /// Scales of the run.
    pub scales: ScalesDef,
    /// How the sweep's step is read.
    pub policy: StepPolicy,
}

impl Variant {
    /// The three paths, in [`samples::PATHS`] order.
    pub fn all() -> [Variant; 3] {
        samples::PATHS.map(|(label, scales, policy)| Variant {
            label,
            scales,
            policy,
        })
    }

    /// The CSV's `path` value.
    pub fn path_name(&self) -> &'static str {
        match self.scales {
            ScalesDef::None => "dimensional",
            _ => "non-dimensional",
        }
    }

    /// The CSV's `step_policy` value.
    pub fn policy_name(&self) -> &'static str {
        match self.policy {
            StepPolicy::Physical => "physical",
            StepPolicy::Scaled => "scaled",
        }
    }

    /// Short name for tables and legends: `DIM`, `ND physical`, `ND scaled`.
    pub fn short(&self) -> String {
        match self.scales {
            ScalesDef::None => self.label.to_string(),
            _ => format!("{} {}", self.label, self.policy_name()),
        }
    }

    /// The physical step (s) that the sweep value `h` gives with `n`
    /// elements: `h`, or `T_ND h` with the paper's `T_ND = sqrt(n L / g)`.
    pub fn physical_step(&self, n: usize, h: f64) -> f64 {
        match self.policy {
            StepPolicy::Physical => h,
            StepPolicy::Scaled => t_nd(n) * h,
        }
    }
}

/// The paper's time scale `T_ND = L sqrt(rho A / F) = sqrt(n L / g)` (s).
pub fn t_nd(n: usize) -> f64 {
    (n as f64 * samples::LENGTH / samples::GRAVITY).sqrt()
}

/// Cost and errors of a finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// Median wall time (s).
    pub wall_time_s: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// LU factorisations.
    pub factorizations: usize,
    /// One entry per [`Case::kinds`]; `None` where it cannot be measured
    /// (e.g. a 1 s tip error of a shorter run).
    pub errors: Vec<(ErrorKind, Option<f64>)>,
    /// `(t, tip y)` samples, kept for the tip-history plots only.
    pub tip_history: Option<Vec<(f64, f64)>>,
}

impl Measured {
    /// The error of kind `kind`, if measured.
    pub fn error(&self, kind: ErrorKind) -> Option<f64> {
        self.errors
            .iter()
            .find(|(k, _)| *k == kind)
            .and_then(|(_, e)| *e)
    }
}

/// One point of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The case.
    pub case: Case,
    /// The path.
    pub variant: Variant,
    /// Elements `n`.
    pub elements: usize,
    /// The sweep's step value: `h` (s) or `h*`.
    pub step_input: f64,
    /// Physical step (s).
    pub step_s: f64,
    /// The measurements, or `failed: <error text>`.
    pub outcome: std::result::Result<Measured, String>,
}

impl Record {
    /// The run's `status` column: `ok` or `failed: ...`.
    pub fn status(&self) -> &str {
        match &self.outcome {
            Ok(_) => "ok",
            Err(s) => s,
        }
    }

    pub(crate) fn ok(&self) -> Option<&Measured> {
        self.outcome.as_ref().ok()
    }
}

// ------------------------------------------------------------- errors

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The tip at `t`, with `t` pulled onto the run's ends when it misses them
/// by rounding only (1e-9 s).
fn tip_at(traj: &Trajectory, t: f64) -> Option<[f64; 2]> {
    let (first, last) = (*traj.times.first()?, *traj.times.last()?);
    let t = if t > last && t - last <= 1e-9 {
        last
    } else if t < first && first - t <= 1e-9 {
        first
    } else {
        t
    };
    traj.position_at(TIP, t)
}

/// Mean tip y over all samples, t = 0 included (m).
pub fn mean_tip_y(traj: &Trajectory) -> Option<f64> {
    let tip = traj.sensor(TIP)?;
    (!tip.is_empty()).then(|| tip.iter().map(|p| p[1]).sum::<f64>() / tip.len() as f64)
}

/// The largest tip distance (m) between `traj` and `reference` over the
/// run's own samples at `t <= end_time`, the reference linearly
/// interpolated at each sample time.
pub fn history_error(traj: &Trajectory, reference: &Trajectory, end_time: f64) -> Option<f64> {
    let tip = traj.sensor(TIP)?;
    let mut worst: Option<f64> = None;
    for (&t, &p) in traj.times.iter().zip(tip) {
        if t > end_time + 1e-9 {
            break;
        }
        let d = distance(p, tip_at(reference, t)?);
        worst = Some(worst.map_or(d, |w| w.max(d)));
    }
    worst
}

/// Tip distance (m) between `traj` and `reference` at `t`, both
/// interpolated linearly between samples.
pub fn tip_error_at(traj: &Trajectory, reference: &Trajectory, t: f64) -> Option<f64> {
    Some(distance(tip_at(traj, t)?, tip_at(reference, t)?))
}

/// Every error of `case` for the trajectory `traj`.
pub fn errors(
    case: Case,
    traj: &Trajectory,
    reference: &Trajectory,
    end_time: f64,
) -> Vec<(ErrorKind, Option<f64>)> {
    let exact = samples::cantilever_exact_tip();
    case.kinds()
        .iter()
        .map(|&k| {
            let e = match k {
                ErrorKind::MeanVsStatic => mean_tip_y(traj).map(|m| (m - exact).abs()),
                ErrorKind::HistoryVsReference | ErrorKind::HistoryMax => {
                    history_error(traj, reference, end_time)
                }
                ErrorKind::Tip1s => tip_error_at(traj, reference, 1.0),
                ErrorKind::Tip2s => tip_error_at(traj, reference, 2.0),
            };
            (k, e)
        })
        .collect()
}

// --------------------------------------------------------- references

/// A case's converged reference, computed by the engine.
#[derive(Debug, Clone)]
pub struct CaseReference {
    /// The case.
    pub case: Case,
    /// `(n, h)` of the reference.
    pub at: (usize, f64),
    /// `(n, h)` of the coarser check run.
    pub check: (usize, f64),
    /// The check run's errors against the reference: the reference's own
    /// estimated error; for `mean_vs_static`, the reference's own
    /// |mean - static| (the floor of that measure).
    pub estimate: Vec<(ErrorKind, Option<f64>)>,
    /// Wall time of the reference run (s).
    pub wall_time_s: f64,
    /// Newton iterations of the reference run.
    pub newton_iterations: usize,
    pub(crate) trajectory: Trajectory,
}

/// The trapezoidal rule (beta = 1/4, gamma = 1/2): second order and
/// undamped, so a fine step converges far faster than the first-order
/// damped default it measures.
fn reference_scene(case: Case, n: usize, h: f64, end_time: f64) -> Scene {
    let mut s = case.scene(n);
    s.solver.end_time = end_time;
    s.solver.step = h;
    s.solver.scales = ScalesDef::None;
    s.solver.step_policy = StepPolicy::Physical;
    s.solver.hht = None;
    s.solver.newmark = Some(NewmarkDef {
        beta: 0.25,
        gamma: 0.5,
    });
    s
}

impl CaseReference {
    /// Runs the reference and the check of `case` for `plan`.
    pub fn compute(case: Case, plan: &Plan, bar: &ProgressBar) -> Result<Self> {
        let (n, h) = plan.reference;
        bar.set_message(format!("{} reference n={n} h={h:e}", case.name()));
        let run = simulation::run(&reference_scene(case, n, h, plan.end_time))?;
        bar.inc(1);
        let (cn, ch) = plan.check;
        bar.set_message(format!("{} reference check n={cn} h={ch:e}", case.name()));
        let check = simulation::run(&reference_scene(case, cn, ch, plan.end_time))?;
        bar.inc(1);
        let mut estimate = errors(case, &check.trajectory, &run.trajectory, plan.end_time);
        for (k, e) in &mut estimate {
            if *k == ErrorKind::MeanVsStatic {
                *e = mean_tip_y(&run.trajectory)
                    .map(|m| (m - samples::cantilever_exact_tip()).abs());
            }
        }
        Ok(Self {
            case,
            at: plan.reference,
            check: plan.check,
            estimate,
            wall_time_s: run.wall_time_s,
            newton_iterations: run.stats.newton_iterations,
            trajectory: run.trajectory,
        })
    }

    /// The reference's estimated error for `kind` (m).
    pub fn estimate(&self, kind: ErrorKind) -> Option<f64> {
        self.estimate
            .iter()
            .find(|(k, _)| *k == kind)
            .and_then(|(_, e)| *e)
    }

    /// "trapezoidal Newmark n = .., h = .. s".
    pub fn label(&self) -> String {
        format!(
            "trapezoidal Newmark n = {}, h = {:e} s",
            self.at.0, self.at.1
        )
    }

    /// The CSV's `reference` text for `kind`.
    pub fn text(&self, kind: ErrorKind) -> String {
        if kind == ErrorKind::MeanVsStatic {
            return format!(
                "exact static tip q L^4/(8 E I) = {:.6e} m",
                samples::cantilever_exact_tip()
            );
        }
        let est = self
            .estimate(kind)
            .map_or("n/a".to_string(), |e| format!("{e:.1e} m"));
        format!(
            "{}; est. error {est} vs n = {}, h = {:e} s",
            self.label(),
            self.check.0,
            self.check.1
        )
    }
}

// ------------------------------------------------------------- sweep

/// Runs one point of the sweep; a failed run becomes a failed record.
pub fn run_point(
    case: Case,
    variant: Variant,
    n: usize,
    h: f64,
    plan: &Plan,
    reference: &Trajectory,
) -> Record {
    let mut scene = case.scene(n);
    scene.solver.end_time = plan.end_time;
    scene.solver.step = h;
    scene.solver.scales = variant.scales;
    scene.solver.step_policy = variant.policy;
    let result = simulation::median_run(&scene, plan.repeats);
    to_record(case, variant, n, h, plan, reference, result)
}

/// The record of a finished or failed run of one point.
pub fn to_record(
    case: Case,
    variant: Variant,
    n: usize,
    h: f64,
    plan: &Plan,
    reference: &Trajectory,
    result: Result<Run>,
) -> Record {
    let mut step_s = variant.physical_step(n, h);
    let outcome = match result {
        Ok(run) => {
            step_s = run.step;
            let keep = (n, h) == plan.focus
                && (variant.policy == StepPolicy::Scaled
                    || matches!(variant.scales, ScalesDef::None));
            let tip_history = keep.then(|| {
                let tip = run.trajectory.sensor(TIP).unwrap_or(&[]);
                run.trajectory
                    .times
                    .iter()
                    .zip(tip)
                    .map(|(&t, p)| (t, p[1]))
                    .collect()
            });
            Ok(Measured {
                wall_time_s: run.wall_time_s,
                steps: run.stats.steps,
                newton_iterations: run.stats.newton_iterations,
                factorizations: run.stats.factorizations,
                errors: errors(case, &run.trajectory, reference, plan.end_time),
                tip_history,
            })
        }
        Err(e) => Err(format!("failed: {e}")),
    };
    Record {
        case,
        variant,
        elements: n,
        step_input: h,
        step_s,
        outcome,
    }
}

fn progress_bar(len: u64, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed:>4} [{bar:24}] {pos}/{len} eta {eta:>3} {wide_msg}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The report of [`Options`]: the full sweep or the quick subset.
pub fn generate(opts: &Options) -> Result<Summary> {
    let plan = if opts.quick {
        Plan::quick()
    } else {
        Plan::full()
    };
    generate_with(&plan, &opts.out, opts.progress)
}

/// The report of any `plan` into the folder `out`.
pub fn generate_with(plan: &Plan, out: &Path, progress: bool) -> Result<Summary> {
    let start = Instant::now();
    std::fs::create_dir_all(out).map_err(|e| io_error(out, e))?;
    let bar = progress_bar((plan.run_count() + 2 * Case::ALL.len()) as u64, progress);
    let mut references = Vec::new();
    let mut records = Vec::new();
    for case in Case::ALL {
        let reference = CaseReference::compute(case, plan, &bar)?;
        for &n in &plan.elements {
            for &h in &plan.steps {
                for variant in Variant::all() {
                    bar.set_message(format!("{} n={n} h={h:e} {}", case.name(), variant.short()));
                    records.push(run_point(case, variant, n, h, plan, &reference.trajectory));
                    bar.inc(1);
                }
            }
        }
        references.push(reference);
    }
    bar.finish_and_clear();
    let sweep_s = start.elapsed().as_secs_f64();

    let mut files = Vec::new();
    let mut write = |name: &str, text: &str| -> Result<()> {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|e| io_error(&path, e))?;
        files.push(path);
        Ok(())
    };
    write("work_precision.csv", &to_csv(&records, &references))?;
    let analysis = analysis::Analysis::of(plan, &records);
    let md = analysis::report_md(plan, &records, &references, &analysis, sweep_s);
    write("report.md", &md)?;
    files.extend(plot::figures(plan, &records, &references, out)?);
    Ok(Summary {
        out: out.to_path_buf(),
        files,
        runs: records.len(),
        failed: records.iter().filter(|r| r.outcome.is_err()).count(),
        wall_time_s: start.elapsed().as_secs_f64(),
        quick: plan.quick,
        findings: std::iter::once(analysis.conclusion)
            .chain(analysis.findings)
            .collect(),
    })
}

// --------------------------------------------------------------- CSV

/// A CSV field, quoted when it holds a comma, quote or line break.
pub fn csv_field(s: &str) -> Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        Cow::Owned(format!("\"{}\"", s.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(s)
    }
}

/// The CSV rows of one record, one per error kind of its case;
/// `reference` gives the reference text of each kind.
pub fn csv_rows(record: &Record, reference: impl Fn(ErrorKind) -> String) -> Vec<String> {
    let opt = |x: Option<String>| x.unwrap_or_default();
    record
        .case
        .kinds()
        .iter()
        .map(|&kind| {
            let m = record.ok();
            let fields = [
                record.case.name().to_string(),
                record.variant.path_name().to_string(),
                record.variant.policy_name().to_string(),
                record.elements.to_string(),
                format!("{:e}", record.step_s),
                opt(m.and_then(|m| m.error(kind)).map(|e| format!("{e:e}"))),
                kind.name().to_string(),
                opt(m.map(|m| format!("{:e}", m.wall_time_s))),
                opt(m.map(|m| m.steps.to_string())),
                opt(m.map(|m| m.newton_iterations.to_string())),
                opt(m.map(|m| m.factorizations.to_string())),
                reference(kind),
                record.status().to_string(),
            ];
            fields
                .iter()
                .map(|f| csv_field(f))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

fn to_csv(records: &[Record], references: &[CaseReference]) -> String {
    let mut out = format!("{CSV_HEADER}\n");
    for r in records {
        let reference = references.iter().find(|x| x.case == r.case);
        let text = |k| reference.map(|x| x.text(k)).unwrap_or_default();
        for row in csv_rows(r, text) {
            out += &row;
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic one-sensor trajectory `tip(t) = f(t)`.
    fn synthetic(times: &[f64], f: impl Fn(f64) -> [f64; 2]) -> Trajectory {
        Trajectory {
            names: vec![TIP.to_string()],
            times: times.to_vec(),
            positions: vec![times.iter().map(|&t| f(t)).collect()],
            ..Trajectory::default()
        }
    }

    fn grid(h: f64, end: f64) -> Vec<f64> {
        let n = (end / h).round() as usize;
        (0..=n).map(|k| k as f64 * h).collect()
    }

    #[test]
    fn csv_header_has_the_documented_columns() {
        let cols: Vec<&str> = CSV_HEADER.split(',').collect();
        assert_eq!(
            cols,
            [
                "case",
                "path",
                "step_policy",
                "elements",
                "step_s",
                "error",
                "error_kind",
                "wall_time_s",
                "steps",
                "newton_iterations",
                "factorizations",
                "reference",
                "status"
            ]
        );
    }

    #[test]
    fn csv_rows_of_an_ok_and_a_failed_run() {
        let variant = Variant::all()[2];
        let ok = Record {
            case: Case::Cantilever,
            variant,
            elements: 10,
            step_input: 1e-3,
            step_s: 1.01e-3,
            outcome: Ok(Measured {
                wall_time_s: 0.25,
                steps: 1980,
                newton_iterations: 4000,
                factorizations: 7,
                errors: vec![
                    (ErrorKind::MeanVsStatic, Some(3.3e-6)),
                    (ErrorKind::HistoryVsReference, None),
                ],
                tip_history: None,
            }),
        };
        let rows = csv_rows(&ok, |k| format!("ref, {}", k.name()));
        assert_eq!(
            rows,
            [
                "cantilever,non-dimensional,scaled,10,1.01e-3,3.3e-6,mean_vs_static,2.5e-1,1980,4000,7,\"ref, mean_vs_static\",ok",
                "cantilever,non-dimensional,scaled,10,1.01e-3,,history_vs_reference,2.5e-1,1980,4000,7,\"ref, history_vs_reference\",ok",
            ]
        );
        for r in &rows {
            // 13 columns once the quoted field is taken as one.
            let unquoted = r.replace("\"ref, ", "\"ref_");
            assert_eq!(unquoted.split(',').count(), 13, "{r}");
        }
        let failed = Record {
            case: Case::Pendulum,
            variant: Variant::all()[0],
            elements: 1,
            step_input: 1e-3,
            step_s: 1e-3,
            outcome: Err("failed: strain \"x\", y".into()),
        };
        let rows = csv_rows(&failed, |_| "r".into());
        assert_eq!(rows.len(), 3);
        assert_eq!(
            rows[0],
            "pendulum,dimensional,physical,1,1e-3,,tip_1s,,,,,r,\"failed: strain \"\"x\"\", y\""
        );
    }

    #[test]
    fn csv_field_quoting() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    }

    #[test]
    fn error_measures_on_synthetic_trajectories() {
        // Reference tip y = sin t, x = 1; run offset by 0.01 t in y, on a
        // coarser grid that overshoots the end time by a partial step.
        let reference = synthetic(&grid(1e-3, 2.0), |t| [1.0, t.sin()]);
        let mut times = grid(0.03, 2.01);
        assert!(*times.last().unwrap() > 2.0);
        times.retain(|&t| t <= 2.0 + 0.03);
        let run = synthetic(&times, |t| [1.0, t.sin() + 0.01 * t]);
        let e = history_error(&run, &reference, 2.0).unwrap();
        // The worst sample at t <= 2 is t = 1.98; the interpolated
        // reference differs from sin t by at most h^2 / 8 = 1.25e-7.
        assert!((e - 0.0198).abs() < 2e-7, "{e}");
        let e1 = tip_error_at(&run, &reference, 1.0).unwrap();
        assert!((e1 - 0.01).abs() < 1e-3, "{e1}");
        // Outside the run: not measurable.
        assert_eq!(tip_error_at(&run, &reference, 3.0), None);
        // Rounding at the ends is forgiven.
        assert!(tip_error_at(&reference, &reference, 2.0 + 1e-12).is_some());

        let flat = synthetic(&[0.0, 1.0, 2.0], |t| [0.0, -t]);
        assert_eq!(mean_tip_y(&flat), Some(-1.0));
        let errs = errors(Case::Cantilever, &flat, &flat, 2.0);
        let exact = samples::cantilever_exact_tip();
        assert_eq!(errs[0].0, ErrorKind::MeanVsStatic);
        assert!((errs[0].1.unwrap() - (-1.0 - exact).abs()).abs() < 1e-15);
        assert_eq!(errs[1], (ErrorKind::HistoryVsReference, Some(0.0)));
        let kinds: Vec<_> = errors(Case::Pendulum, &flat, &flat, 2.0)
            .into_iter()
            .map(|(k, e)| (k.name(), e))
            .collect();
        assert_eq!(
            kinds,
            [
                ("tip_1s", Some(0.0)),
                ("tip_2s", Some(0.0)),
                ("history_max", Some(0.0))
            ]
        );
    }

    #[test]
    fn physical_steps_of_the_paths() {
        let [dim, nd, scaled] = Variant::all();
        assert_eq!(
            (dim.path_name(), dim.policy_name()),
            ("dimensional", "physical")
        );
        assert_eq!(
            (nd.path_name(), nd.policy_name()),
            ("non-dimensional", "physical")
        );
        assert_eq!(scaled.policy_name(), "scaled");
        assert_eq!(nd.physical_step(30, 1e-3), 1e-3);
        // Table 2: T_ND(30) = 1.75 s.
        assert!((scaled.physical_step(30, 1e-3) - 1.75e-3).abs() < 5e-6);
        for (n, t) in samples::TABLE_2 {
            assert!((t_nd(n) - t).abs() <= 0.005, "n = {n}");
        }
    }

    fn tiny_plan() -> Plan {
        Plan {
            elements: vec![1, 2],
            steps: vec![2e-3, 1e-3],
            repeats: 1,
            end_time: 0.6,
            reference: (4, 5e-4),
            check: (2, 1e-3),
            focus: (2, 1e-3),
            quick: true,
        }
    }

    #[test]
    fn a_failed_run_becomes_a_row() {
        let plan = tiny_plan();
        let reference = simulation::run(&reference_scene(Case::Pendulum, 2, 1e-3, 0.6)).unwrap();
        let failure = Error::StrainLimit {
            at: crate::error::At::step(0.755, 755),
            body: "beam".into(),
            element: 0,
            strain: 0.111,
            limit: 0.1,
        };
        let text = failure.to_string();
        let r = to_record(
            Case::Pendulum,
            Variant::all()[0],
            1,
            1e-3,
            &plan,
            &reference.trajectory,
            Err(failure),
        );
        assert_eq!(r.status(), format!("failed: {text}"));
        let rows = csv_rows(&r, |_| "ref".into());
        assert_eq!(rows.len(), 3);
        for row in rows {
            assert!(
                row.starts_with("pendulum,dimensional,physical,1,1e-3,,"),
                "{row}"
            );
            assert!(
                row.ends_with(&csv_field(&format!("failed: {text}")).to_string()),
                "{row}"
            );
        }
        // A short successful run of the same case measures its errors.
        let ok = run_point(
            Case::Pendulum,
            Variant::all()[2],
            2,
            1e-3,
            &plan,
            &reference.trajectory,
        );
        let m = ok.outcome.as_ref().unwrap();
        assert_eq!(ok.status(), "ok");
        assert!((ok.step_s - t_nd(2) * 1e-3).abs() < 1e-15);
        assert!(m.error(ErrorKind::HistoryMax).unwrap() > 0.0);
        // 1 s and 2 s lie beyond a 0.6 s run.
        assert_eq!(m.error(ErrorKind::Tip1s), None);
        assert!(m.tip_history.is_some());
    }

    #[test]
    fn tiny_report_writes_every_file() {
        let dir = std::env::temp_dir().join(format!("flexmb-report-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let summary = generate_with(&tiny_plan(), &dir, false).unwrap();
        assert_eq!(summary.runs, 2 * 2 * 2 * 3);
        assert!(summary.failed <= summary.runs);
        let names = [
            "work_precision.csv",
            "report.md",
            "error_vs_time_cantilever.svg",
            "error_vs_time_pendulum.svg",
            "time_vs_elements.svg",
            "tip_history_cantilever.svg",
            "tip_history_pendulum.svg",
        ];
        for n in names {
            assert!(dir.join(n).is_file(), "{n}");
        }
        let csv = std::fs::read_to_string(dir.join("work_precision.csv")).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some(CSV_HEADER));
        // Cantilever: 2 kinds per run, pendulum 3.
        assert_eq!(lines.count(), 12 * 2 + 12 * 3);
        let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
        assert!(md.contains("quick subset"));
        assert!(md.contains("## Finding"));
        let svg = std::fs::read_to_string(dir.join("time_vs_elements.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("wall time (s)"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
