//! The `flexmb` command line, thin over the library:
//!
//! ```text
//! flexmb run SCENE.json [--csv FILE] [--json] [--plot DIR] [--html FILE]
//! flexmb static SCENE.json [--json]
//! flexmb modes SCENE.json [--count N] [--about static|initial] [--json] [--csv FILE] [--svg FILE] [--html FILE]
//! flexmb report [--quick] [--out DIR]
//! ```
//!
//! `run`, `static` and `modes` also take `--formulation
//! linear_stiffness|nonlinear`, which sets the beam model of every
//! `ancf_beam` body of the scene (a scene without beams runs unchanged,
//! with a warning).
//!
//! Exit codes: 0 success, 1 failed or unphysical solution, 2 invalid input
//! or usage. A reader that closes stdout early (`flexmb run ... | head -1`)
//! is not an error: the rest of the output is dropped quietly and the exit
//! code is the command's own (0 on success), not a panic's.

use std::io::Write as _;
use std::process::ExitCode;

use flexmb::scene::{BodyDef, FormulationDef};
use flexmb::{Error, Scene, Simulation, output};

const USAGE: &str = "usage:
  flexmb run SCENE.json [--csv FILE] [--json] [--plot DIR] [--html FILE]
                                                dynamic run; sensor history as CSV, summary as JSON,
                                                an SVG per sensor against time, a self-contained HTML
                                                viewer of the motion and the sensors (feature \"report\")
  flexmb static SCENE.json [--json]             static equilibrium
  flexmb modes SCENE.json [--count N] [--about static|initial] [--json] [--csv FILE] [--svg FILE] [--html FILE]
                                                the lowest N (default 6) vibration modes about the static
                                                equilibrium or the initial state; mode shapes at the sensors
                                                as CSV, the first four drawn as SVG, every mode animated in
                                                a self-contained HTML viewer (feature \"report\")
  flexmb plot RUN.csv [--out DIR] [--scene SCENE.json]
                                                an SVG per sensor of a run's CSV into DIR (default plots/);
                                                the scene gives the scalar sensors' units (feature \"report\")
  flexmb report [--quick] [--out DIR]           work-precision sweep of the paper's cases into DIR (default report/)
run, static and modes also take --formulation linear_stiffness|nonlinear: every ancf_beam body of the
scene uses that beam model instead of its own (a warning if the scene has no beam)";

/// Parsed command line.
struct Args {
    command: String,
    scene: String,
    csv: Option<String>,
    json: bool,
    /// `report`: the quick subset.
    quick: bool,
    /// `report`, `plot`: output folder; `run --plot`: the plots' folder.
    out: Option<String>,
    /// `modes`: the number of modes, if given.
    count: Option<usize>,
    /// `modes`: the state the modes are about.
    about: flexmb::modes::About,
    /// `modes`: the mode-shape figure.
    svg: Option<String>,
    /// `run`, `modes`: the viewer page.
    html: Option<String>,
    /// `run`, `static`, `modes`: the beam model for every beam, if given.
    formulation: Option<FormulationDef>,
}

impl Args {
    /// `command` with every option at its default.
    fn new(command: String) -> Self {
        Self {
            command,
            scene: String::new(),
            csv: None,
            json: false,
            quick: false,
            out: None,
            count: None,
            about: flexmb::modes::About::default(),
            svg: None,
            html: None,
            formulation: None,
        }
    }
}

fn parse_args(mut it: impl Iterator<Item = String>) -> Result<Args, String> {
    let command = it.next().ok_or("missing command")?;
    if command == "report" {
        return parse_report(it);
    }
    if command == "plot" {
        return parse_plot(it);
    }
    if command != "run" && command != "static" && command != "modes" {
        return Err(format!("unknown command '{command}'"));
    }
    let mut args = Args::new(command);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--json" => args.json = true,
            "--csv" if args.command != "static" => {
                args.csv = Some(it.next().ok_or("--csv needs a file name")?);
            }
            "--plot" if args.command == "run" => {
                args.out = Some(it.next().ok_or("--plot needs a folder name")?);
            }
            "--html" if args.command != "static" => {
                args.html = Some(it.next().ok_or("--html needs a file name")?);
            }
            "--svg" if args.command == "modes" => {
                args.svg = Some(it.next().ok_or("--svg needs a file name")?);
            }
            "--count" if args.command == "modes" => {
                let n = it.next().ok_or("--count needs a number of modes")?;
                args.count = Some(
                    n.parse::<usize>()
                        .ok()
                        .filter(|&c| c > 0)
                        .ok_or(format!("--count must be a whole number >= 1, got '{n}'"))?,
                );
            }
            "--about" if args.command == "modes" => {
                let a = it.next().ok_or("--about needs static or initial")?;
                args.about = flexmb::modes::About::from_name(&a)
                    .ok_or(format!("--about must be static or initial, got '{a}'"))?;
            }
            "--formulation" => {
                let f = it
                    .next()
                    .ok_or("--formulation needs linear_stiffness or nonlinear")?;
                // The scene file's own names, so the two always agree.
                args.formulation = Some(
                    serde_json::from_value(serde_json::Value::String(f))
                        .map_err(|e| format!("--formulation: {e}"))?,
                );
            }
            _ if a.starts_with('-') => return Err(format!("unknown option '{a}'")),
            _ if args.scene.is_empty() => args.scene = a,
            _ => return Err(format!("unexpected argument '{a}'")),
        }
    }
    if args.scene.is_empty() {
        return Err("missing scene file".into());
    }
    Ok(args)
}

/// `plot RUN.csv [--out DIR] [--scene SCENE.json]`: the CSV in `csv`, the
/// scene (optional) in `scene`.
fn parse_plot(mut it: impl Iterator<Item = String>) -> Result<Args, String> {
    let mut args = Args::new("plot".into());
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => args.out = Some(it.next().ok_or("--out needs a folder name")?),
            "--scene" => args.scene = it.next().ok_or("--scene needs a scene file")?,
            _ if a.starts_with('-') => return Err(format!("unknown option '{a}'")),
            _ if args.csv.is_none() => args.csv = Some(a),
            _ => return Err(format!("unexpected argument '{a}'")),
        }
    }
    if args.csv.is_none() {
        return Err("missing run CSV file".into());
    }
    Ok(args)
}

/// `report [--quick] [--out DIR]`.
fn parse_report(mut it: impl Iterator<Item = String>) -> Result<Args, String> {
    let mut args = Args::new("report".into());
    while let Some(a) = it.next() {
        match a.as_str() {
            "--quick" => args.quick = true,
            "--out" => args.out = Some(it.next().ok_or("--out needs a folder name")?),
            _ if a.starts_with('-') => return Err(format!("unknown option '{a}'")),
            _ => return Err(format!("unexpected argument '{a}'")),
        }
    }
    Ok(args)
}

/// Runs the report sweep; prints where it wrote and what it found.
#[cfg(feature = "report")]
fn report(args: &Args) -> Result<String, Error> {
    let opts = flexmb::report::Options {
        quick: args.quick,
        out: args.out.as_deref().unwrap_or("report").into(),
        progress: true,
    };
    let summary = flexmb::report::generate(&opts)?;
    let mut s = format!(
        "{} report: {} runs ({} failed) in {:.1} s, written to {}\n",
        if summary.quick { "quick" } else { "full" },
        summary.runs,
        summary.failed,
        summary.wall_time_s,
        summary.out.display()
    );
    for f in &summary.files {
        s += &format!("  {}\n", f.display());
    }
    for f in &summary.findings {
        s += &format!("- {f}\n");
    }
    Ok(s)
}

/// Without the `report` feature there is no sweep to run.
#[cfg(not(feature = "report"))]
fn report(_: &Args) -> Result<String, Error> {
    Err(Error::Unavailable {
        what: "flexmb report".into(),
        feature: "report",
    })
}

/// Sets the formulation of every `ancf_beam` body of `scene` to `f`;
/// returns how many beams there are.
fn set_formulation(scene: &mut Scene, f: FormulationDef) -> usize {
    let mut beams = 0;
    for body in scene.bodies.values_mut() {
        if let BodyDef::AncfBeam { formulation, .. } = body {
            *formulation = f;
            beams += 1;
        }
    }
    beams
}

/// Writes `text` and a newline to the locked stdout. A closed pipe (the
/// reader wanted no more, as `| head -1`) counts as written.
fn print(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r,
    }
}

/// Input errors exit with 2, solution failures with 1.
fn exit_code(e: &Error) -> u8 {
    match e {
        Error::SceneParse { .. }
        | Error::InvalidScene { .. }
        | Error::OverConstrained { .. }
        | Error::Inconsistent { .. }
        | Error::Unavailable { .. }
        | Error::Io { .. } => 2,
        _ => 1,
    }
}

/// Creates `path` for writing before a long computation, so that an
/// unwritable path fails at once.
fn create(path: &str) -> Result<std::fs::File, Error> {
    std::fs::File::create(path).map_err(|e| Error::Io {
        path: path.to_string(),
        message: e.to_string(),
    })
}

/// The output file of an optional flag, created before any computing (a
/// path that cannot be written fails at once), with its path.
fn create_optional(path: Option<&str>) -> Result<Option<(&str, std::fs::File)>, Error> {
    path.map(|p| create(p).map(|f| (p, f))).transpose()
}

/// Writes `text` to the open `file` at `path`.
fn write_all(path: &str, mut file: std::fs::File, text: &str) -> Result<(), Error> {
    file.write_all(text.as_bytes()).map_err(|e| Error::Io {
        path: path.to_string(),
        message: e.to_string(),
    })
}

/// `modes`: the modal analysis, its CSV and SVG; the JSON report or the
/// frequencies as text.
fn modes(args: &Args, scene: &Scene) -> Result<String, Error> {
    // The figure needs plotters: refuse before computing without it.
    if args.svg.is_some() && !cfg!(feature = "report") {
        return Err(Error::Unavailable {
            what: "flexmb modes --svg".into(),
            feature: "report",
        });
    }
    let csv = create_optional(args.csv.as_deref())?;
    let html = create_optional(args.html.as_deref())?;
    let options = flexmb::modes::ModeOptions {
        count: args.count,
        about: args.about,
    };
    let modes = flexmb::modes::modes(scene, &options)?;
    if let Some((path, file)) = csv {
        write_all(path, file, &modes.to_csv())?;
    }
    if let Some(path) = &args.svg {
        modes.write_svg(std::path::Path::new(path))?;
    }
    if let Some((path, file)) = html {
        write_all(path, file, &modes_page(&title(args), scene, &modes)?)?;
    }
    for w in &modes.warnings {
        eprintln!("flexmb: warning: {w}");
    }
    if args.json {
        return Ok(serde_json::to_string_pretty(&modes.report()).expect("plain data"));
    }
    let mut s = format!(
        "{} modes about the {} ({} subspace iterations, {} solves, {:.3} s; asymmetry of the tangent {:.1e})\n",
        modes.modes.len(),
        match modes.about {
            flexmb::modes::About::Static => "static equilibrium",
            flexmb::modes::About::Initial => "initial state",
        },
        modes.stats.iterations,
        modes.stats.solves,
        modes.stats.wall_time_s,
        modes.stats.asymmetry
    );
    for (k, m) in modes.modes.iter().enumerate() {
        let note = if m.rigid_body {
            " (rigid-body mode)"
        } else if m.frequency_hz < 0.0 {
            " (unstable: -sqrt(-omega^2) / (2 pi))"
        } else {
            ""
        };
        s += &format!("mode {}: {:.9e} Hz{note}\n", k + 1, m.frequency_hz);
    }
    Ok(s)
}

/// Writes the sensor plots of the CSV text `csv` into `out`; the files
/// written, one per line.
#[cfg(feature = "report")]
fn plots(csv: &str, scene: Option<&Scene>, out: &str) -> Result<String, Error> {
    let files = flexmb::report::sensor_plots(csv, scene, std::path::Path::new(out))?;
    Ok(files.iter().map(|f| format!("{}\n", f.display())).collect())
}

/// Without the `report` feature there is nothing to plot with.
#[cfg(not(feature = "report"))]
fn plots(_: &str, _: Option<&Scene>, _: &str) -> Result<String, Error> {
    Err(Error::Unavailable {
        what: "flexmb plot and run --plot".into(),
        feature: "report",
    })
}

/// The viewer's title: the scene file's name.
fn title(args: &Args) -> String {
    let path = std::path::Path::new(&args.scene);
    path.file_name()
        .map_or_else(|| args.scene.clone(), |n| n.to_string_lossy().into_owned())
}

/// `--html` needs the viewer: refuse before computing without it.
fn check_html(args: &Args) -> Result<(), Error> {
    if args.html.is_some() && !cfg!(feature = "report") {
        return Err(Error::Unavailable {
            what: format!("flexmb {} --html (the viewer)", args.command),
            feature: "report",
        });
    }
    Ok(())
}

/// Runs `sim` keeping the viewer's frames; the run and its page.
#[cfg(feature = "report")]
fn run_page(title: &str, scene: &Scene, sim: Simulation) -> Result<(flexmb::Run, String), Error> {
    use flexmb::report::viewer;
    let count = viewer::frame_count(sim.system().model());
    let (run, frames) = sim.run_with_frames(count)?;
    let page = viewer::run_html(title, scene, &run, &frames)?;
    Ok((run, page))
}

/// Without the `report` feature there is no viewer ([`check_html`]
/// refuses first).
#[cfg(not(feature = "report"))]
fn run_page(_: &str, _: &Scene, _: Simulation) -> Result<(flexmb::Run, String), Error> {
    Err(Error::Unavailable {
        what: "flexmb run --html (the viewer)".into(),
        feature: "report",
    })
}

/// The viewer page of `modes`.
#[cfg(feature = "report")]
fn modes_page(title: &str, scene: &Scene, modes: &flexmb::modes::Modes) -> Result<String, Error> {
    flexmb::report::viewer::modes_html(title, scene, modes)
}

/// Without the `report` feature there is no viewer.
#[cfg(not(feature = "report"))]
fn modes_page(_: &str, _: &Scene, _: &flexmb::modes::Modes) -> Result<String, Error> {
    Err(Error::Unavailable {
        what: "flexmb modes --html (the viewer)".into(),
        feature: "report",
    })
}

/// `plot`: the CSV file's sensor plots.
fn plot(args: &Args) -> Result<String, Error> {
    let path = args.csv.as_deref().expect("parse_plot requires it");
    let csv = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_string(),
        message: e.to_string(),
    })?;
    let scene = (!args.scene.is_empty())
        .then(|| Scene::from_file(&args.scene))
        .transpose()?;
    plots(&csv, scene.as_ref(), args.out.as_deref().unwrap_or("plots"))
}

fn execute(args: &Args) -> Result<String, Error> {
    if args.command == "report" {
        return report(args);
    }
    if args.command == "plot" {
        return plot(args);
    }
    let mut scene = Scene::from_file(&args.scene)?;
    if let Some(f) = args.formulation {
        if set_formulation(&mut scene, f) == 0 {
            eprintln!(
                "flexmb: warning: --formulation: the scene has no ancf_beam body, nothing to set"
            );
        }
    }
    check_html(args)?;
    if args.command == "modes" {
        return modes(args, &scene);
    }
    let sim = Simulation::new(&scene)?;
    if args.command == "static" {
        if let Some(w) = sim.system().model().assembly_warning() {
            eprintln!("flexmb: warning: {w}");
        }
        let eq = sim.solve_static()?;
        return Ok(if args.json {
            serde_json::to_string_pretty(&eq.report()).expect("plain data")
        } else {
            let mut s = format!(
                "static equilibrium in {} Newton iterations ({:.3} s)\n",
                eq.stats.newton_iterations, eq.wall_time_s
            );
            for (n, p) in &eq.sensors {
                s += &format!("{n}: x = {:.9e} m, y = {:.9e} m\n", p[0], p[1]);
            }
            for (n, e) in &eq.values {
                s += &format!("{n}: {e:.9e}\n");
            }
            s
        });
    }
    let dir = std::path::Path::new(&args.scene)
        .parent()
        .unwrap_or(std::path::Path::new("."));
    let reference = match &scene.reference {
        Some(r) => Some((r, output::load_reference_trajectory(r, dir)?)),
        None => None,
    };
    // Open the CSV before the run: an unwritable path fails at once.
    let csv = args
        .csv
        .as_ref()
        .map(|path| {
            std::fs::File::create(path)
                .map(|f| (path, f))
                .map_err(|e| Error::Io {
                    path: path.clone(),
                    message: e.to_string(),
                })
        })
        .transpose()?;
    let html = create_optional(args.html.as_deref())?;
    let run = match html {
        Some((path, file)) => {
            let (run, page) = run_page(&title(args), &scene, sim)?;
            write_all(path, file, &page)?;
            run
        }
        None => sim.run()?,
    };
    if let Some((path, mut file)) = csv {
        file.write_all(run.trajectory.to_csv().as_bytes())
            .map_err(|e| Error::Io {
                path: path.clone(),
                message: e.to_string(),
            })?;
    }
    for w in &run.warnings {
        eprintln!("flexmb: warning: {w}");
    }
    if let Some(dir) = &args.out {
        // The files written go to stderr: stdout keeps the summary.
        eprint!("{}", plots(&run.trajectory.to_csv(), Some(&scene), dir)?);
    }
    let mut report = run.report();
    report.error = reference
        .map(|(r, t)| output::reference_errors(&run.trajectory, r, t.as_ref()))
        .transpose()?;
    Ok(if args.json {
        serde_json::to_string_pretty(&report).expect("plain data")
    } else {
        let mut s = format!(
            "{} steps of {:.3e} s to t = {} s: {} Newton iterations ({:.2} per step), {:.3} s wall time\n",
            report.steps,
            report.step,
            report.end_time,
            report.newton_iterations,
            report.iterations_per_step,
            report.wall_time_s
        );
        for (n, v) in &report.sensors {
            s += &format!("{n}: final {}, mean {}\n", v["final"], v["mean"]);
        }
        for (n, v) in report.error.iter().flatten() {
            s += &format!("error of {n} against the reference (m): {v}\n");
        }
        s
    })
}

fn main() -> ExitCode {
    // Asking for help is not a usage error: the usage on stdout, exit 0.
    if let Some("help" | "--help" | "-h") = std::env::args().nth(1).as_deref() {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(
            out,
            "flexmb: flexible multibody dynamics with planar ANCF beams\n{USAGE}"
        );
        return ExitCode::SUCCESS;
    }
    let args = match parse_args(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(msg) => {
            eprintln!("flexmb: {msg}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let (out, code) = match execute(&args) {
        Ok(out) => (Some(out), 0),
        Err(e) => {
            eprintln!("flexmb: error: {e}\n  hint: {}", e.hint());
            let j = args.json.then(|| {
                serde_json::json!({"status": "error", "error": e.to_string(), "hint": e.hint()})
                    .to_string()
            });
            (j, exit_code(&e))
        }
    };
    match out.map_or(Ok(()), |o| print(o.trim_end())) {
        Ok(()) => ExitCode::from(code),
        // Any other write failure (a full disk) is an I/O error, as an
        // unwritable CSV file is, unless the command failed already.
        Err(e) => {
            eprintln!("flexmb: error: stdout: {e}");
            ExitCode::from(if code == 0 { 2 } else { code })
        }
    }
}
