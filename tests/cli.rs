//! The `flexmb` command line: outputs, exit codes and messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{Value, json};

const BIN: &str = env!("CARGO_BIN_EXE_flexmb");
const CANTILEVER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/scenes/cantilever.json"
);
const PENDULUM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/scenes/pendulum.json");
const TIP_LOAD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/scenes/tip_load.json");

// ---------------------------------------------------------------- helpers

/// A fresh temporary folder for one test, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(test: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("flexmb-cli-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create the temp dir");
        Self(dir)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// Writes `text` to `name` in the folder; returns its path.
    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).expect("write a temp file");
        p
    }

    /// Writes the scene `v` to `name`; returns its path.
    fn scene(&self, name: &str, v: &Value) -> PathBuf {
        self.write(name, &serde_json::to_string_pretty(v).unwrap())
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn read_scene(path: &str) -> Value {
    let text = std::fs::read_to_string(path).expect("a shipped scene");
    serde_json::from_str(&text).expect("a shipped scene is JSON")
}

/// The shipped cantilever with `end_time` 0.2 s.
fn short_cantilever() -> Value {
    let mut v = read_scene(CANTILEVER);
    v["solver"]["end_time"] = json!(0.2);
    v
}

fn flexmb<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    Command::new(BIN).args(args).output().expect("run flexmb")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("UTF-8 stdout")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("UTF-8 stderr")
}

/// Asserts success and parses stdout as one JSON object.
#[track_caller]
fn ok_json(o: &Output) -> Value {
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(o));
    let v: Value = serde_json::from_str(&stdout(o)).expect("stdout is one JSON value");
    assert!(v.is_object(), "{v}");
    assert_eq!(v["status"], "ok", "{v}");
    v
}

/// Asserts exit code `code` and a stderr naming every one of `needles`,
/// without a panic; returns stderr.
#[track_caller]
fn fails(o: &Output, code: i32, needles: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("flexmb: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "expected {n:?} in stderr: {err}");
    }
    err
}

/// A 2-array of finite numbers.
#[track_caller]
fn pair(v: &Value) -> [f64; 2] {
    let a = v.as_array().unwrap_or_else(|| panic!("not an array: {v}"));
    assert_eq!(a.len(), 2, "{v}");
    let p = [0, 1].map(|k| a[k].as_f64().unwrap_or_else(|| panic!("not a number: {v}")));
    assert!(p.iter().all(|x| x.is_finite()), "{v}");
    p
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 temp path")
}

// ------------------------------------------------------------ dynamic runs

#[test]
fn run_json_summary() {
    let dir = TempDir::new("run_json_summary");
    let scene = dir.scene("cantilever.json", &short_cantilever());
    let v = ok_json(&flexmb(["run", path_str(&scene), "--json"]));

    let steps = v["steps"].as_u64().expect("steps");
    assert_eq!(steps, 200);
    assert!(v["newton_iterations"].as_u64().expect("newton_iterations") >= steps);
    assert!(v["wall_time_s"].as_f64().expect("wall_time_s") >= 0.0);
    let end = v["end_time"].as_f64().expect("end_time");
    assert!((end - 0.2).abs() < 1e-9, "end_time {end}");
    assert!(
        v["scales"].is_null(),
        "scales \"none\" is null: {}",
        v["scales"]
    );

    let tip = &v["sensors"]["tip"];
    let [fin, mean, min, max] = ["final", "mean", "min", "max"].map(|k| pair(&tip[k]));
    for c in 0..2 {
        assert!(min[c] <= mean[c] && mean[c] <= max[c], "{tip}");
        assert!(min[c] <= fin[c] && fin[c] <= max[c], "{tip}");
    }
    // Released straight at rest: the tip starts at (1, 0) and goes down.
    assert_eq!(max[1], 0.0);
    assert!(min[1] < 0.0 && fin[1] < 0.0);
}

#[test]
fn run_json_paper_scales() {
    let dir = TempDir::new("run_json_paper_scales");
    let mut scene = short_cantilever();
    scene["solver"]["scales"] = json!("paper");
    scene["solver"]["end_time"] = json!(0.05);
    let path = dir.scene("cantilever_paper.json", &scene);
    let v = ok_json(&flexmb(["run", path_str(&path), "--json"]));
    let s = v["scales"].as_object().expect("scales is an object");
    let get = |k: &str| {
        s[k].as_f64()
            .unwrap_or_else(|| panic!("scales.{k}: {}", v["scales"]))
    };
    // L = beam length, F = weight of one element, T = sqrt(n L / g).
    let area = std::f64::consts::PI * 0.02f64.powi(2) / 4.0;
    assert!(rel(get("length"), 1.0) < 1e-12);
    assert!(rel(get("force"), 8030.0 * area * 9.8 * 0.1) < 1e-12);
    assert!(rel(get("time"), (10.0f64 / 9.8).sqrt()) < 1e-12);
    assert_eq!(v["steps"], 50);
}

#[test]
fn run_csv_matches_the_summary() {
    let dir = TempDir::new("run_csv_matches_the_summary");
    let scene = dir.scene("cantilever.json", &short_cantilever());
    let csv = dir.path("tip.csv");
    let v = ok_json(&flexmb([
        "run",
        path_str(&scene),
        "--csv",
        path_str(&csv),
        "--json",
    ]));
    let text = std::fs::read_to_string(&csv).expect("the CSV file");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,tip.x,tip.y"));
    let rows: Vec<[f64; 3]> = lines
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().expect("a number")).collect();
            assert_eq!(f.len(), 3, "{l}");
            [f[0], f[1], f[2]]
        })
        .collect();
    let steps = v["steps"].as_u64().unwrap() as usize;
    assert_eq!(rows.len(), steps + 1);
    assert_eq!(rows[0], [0.0, 1.0, 0.0]);
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]), "times increase");
    // Both outputs print shortest round-trip decimals, but serde_json's
    // default number parser (without its `float_roundtrip` feature) may be
    // off by one ulp: compare to a few ulps.
    let same = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
    let last = rows.last().unwrap();
    let fin = pair(&v["sensors"]["tip"]["final"]);
    assert!(
        same(last[1], fin[0]) && same(last[2], fin[1]),
        "{last:?} vs {fin:?}"
    );
    assert!(same(last[0], v["end_time"].as_f64().unwrap()), "{last:?}");
}

#[test]
fn run_text_output() {
    let dir = TempDir::new("run_text_output");
    let mut scene = short_cantilever();
    scene["solver"]["end_time"] = json!(0.01);
    let path = dir.scene("cantilever.json", &scene);
    let o = flexmb(["run", path_str(&path)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("10 steps"), "{out}");
    assert!(out.contains("tip: final"), "{out}");
}

// ----------------------------------------------------------------- statics

#[test]
fn static_cantilever_matches_the_closed_form() {
    let v = ok_json(&flexmb(["static", CANTILEVER, "--json"]));
    assert!(v["newton_iterations"].as_u64().expect("newton_iterations") >= 1);
    assert!(v["wall_time_s"].as_f64().expect("wall_time_s") >= 0.0);
    let [x, y] = pair(&v["sensors"]["tip"]["position"]);

    let (rho, d, g, l, e) = (8030.0, 0.02_f64, 9.8, 1.0_f64, 193e9);
    let pi = std::f64::consts::PI;
    let (a, i) = (pi * d * d / 4.0, pi * d.powi(4) / 64.0);
    let exact = -rho * a * g * l.powi(4) / (8.0 * e * i);
    assert!(rel(y, exact) < 1e-5, "tip y {y}, closed form {exact}");
    assert!((x - 1.0).abs() < 1e-5, "tip x {x}");
}

#[test]
fn static_tip_load_matches_the_closed_form() {
    let scene = read_scene(TIP_LOAD);
    let b = &scene["bodies"]["beam"];
    let (start, end) = (pair(&b["start"]), pair(&b["end"]));
    let l = (end[0] - start[0]).hypot(end[1] - start[1]);
    let e = b["youngs_modulus"].as_f64().unwrap();
    let i = b["section"]["second_moment"].as_f64().unwrap();
    let loads = scene["loads"].as_array().unwrap();
    assert_eq!(loads.len(), 1);
    assert_eq!(loads[0]["node"], -1);
    let p = pair(&loads[0]["force"])[1];
    assert!(
        scene.get("gravity").is_none_or(Value::is_null),
        "no gravity"
    );

    let v = ok_json(&flexmb(["static", TIP_LOAD, "--json"]));
    let y = pair(&v["sensors"]["tip"]["position"])[1];
    let exact = p * l.powi(3) / (3.0 * e * i);
    assert!(rel(y, exact) < 1e-4, "tip y {y}, closed form {exact}");
}

#[test]
fn static_text_output() {
    let o = flexmb(["static", CANTILEVER]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("static equilibrium in"), "{out}");
    assert!(out.contains("tip: x = "), "{out}");
}

#[test]
fn static_pendulum_has_no_equilibrium() {
    let o = flexmb(["static", PENDULUM]);
    let err = fails(&o, 1, &["no static equilibrium"]);
    assert!(err.contains("hint:"), "{err}");
}

// ------------------------------------------------------ solution failures

#[test]
fn soft_one_element_pendulum_is_unphysical() {
    let dir = TempDir::new("soft_one_element_pendulum_is_unphysical");
    let mut scene = read_scene(PENDULUM);
    scene["bodies"]["beam"]["elements"] = json!(1);
    scene["solver"]["end_time"] = json!(2.0);
    // Keep only the sensors that exist on one element.
    scene["sensors"] = json!({"tip": {"body": "beam", "node": -1}});
    let path = dir.scene("pendulum1.json", &scene);

    let o = flexmb(["run", path_str(&path)]);
    let err = fails(
        &o,
        1,
        &[
            "unphysical solution",
            "t = ",
            "(step ",
            "body 'beam'",
            "element 0",
        ],
    );
    assert!(err.contains("strain"), "{err}");
    assert!(stdout(&o).is_empty());

    let o = flexmb(["run", path_str(&path), "--json"]);
    fails(&o, 1, &["unphysical solution"]);
    let v: Value = serde_json::from_str(&stdout(&o)).expect("a JSON error report");
    assert_eq!(v["status"], "error");
    let msg = v["error"].as_str().expect("error message");
    for n in ["unphysical solution", "step ", "body 'beam'", "element 0"] {
        assert!(msg.contains(n), "expected {n:?} in {msg}");
    }
    assert!(v["hint"].as_str().is_some_and(|h| !h.is_empty()), "{v}");
}

// ------------------------------------------------------------- bad input

#[test]
fn malformed_scene_file() {
    let dir = TempDir::new("malformed_scene_file");
    let text = std::fs::read_to_string(CANTILEVER).unwrap();
    let path = dir.write("bad.json", &text.replacen("\"loads\"", "\"loads\" [", 1));
    for cmd in ["run", "static"] {
        let o = flexmb([cmd, path_str(&path)]);
        fails(&o, 2, &["invalid scene file", "line "]);
    }
    let o = flexmb(["run", path_str(&path), "--json"]);
    fails(&o, 2, &["invalid scene file"]);
    let v: Value = serde_json::from_str(&stdout(&o)).expect("a JSON error report");
    assert_eq!(v["status"], "error");
}

#[test]
fn unknown_body() {
    let dir = TempDir::new("unknown_body");
    let mut scene = short_cantilever();
    scene["sensors"]["tip"]["body"] = json!("bam");
    let path = dir.scene("bam.json", &scene);
    for cmd in ["run", "static"] {
        let o = flexmb([cmd, path_str(&path)]);
        fails(&o, 2, &["sensors.tip.body", "unknown body 'bam'"]);
    }
}

#[test]
fn over_constrained_scene() {
    let dir = TempDir::new("over_constrained_scene");
    let mut scene = short_cantilever();
    scene["joints"]
        .as_array_mut()
        .unwrap()
        .push(json!({"type": "clamp", "body": "beam", "node": 0}));
    let path = dir.scene("two_clamps.json", &scene);
    fails(
        &flexmb(["run", path_str(&path)]),
        2,
        &["joints[1]", "over-constrained"],
    );
}

#[test]
fn missing_file() {
    let dir = TempDir::new("missing_file");
    let path = dir.path("no_such_scene.json");
    let o = flexmb(["run", path_str(&path)]);
    fails(&o, 2, &["no_such_scene.json"]);
}

#[test]
fn unwritable_csv_file() {
    let dir = TempDir::new("unwritable_csv_file");
    let mut scene = short_cantilever();
    scene["solver"]["end_time"] = json!(0.01);
    let path = dir.scene("cantilever.json", &scene);
    let csv = dir.path("no_such_dir").join("tip.csv");
    let o = flexmb(["run", path_str(&path), "--csv", path_str(&csv)]);
    fails(&o, 2, &["tip.csv"]);
}

#[test]
fn unknown_option() {
    let o = flexmb(["run", CANTILEVER, "--jsn"]);
    fails(&o, 2, &["unknown option '--jsn'", "usage:"]);
    // --csv belongs to run only.
    let o = flexmb(["static", CANTILEVER, "--csv", "x.csv"]);
    fails(&o, 2, &["unknown option '--csv'"]);
}

#[test]
fn bad_command_lines() {
    fails(
        &flexmb::<[&str; 0], &str>([]),
        2,
        &["missing command", "usage:"],
    );
    fails(
        &flexmb(["simulate", CANTILEVER]),
        2,
        &["unknown command 'simulate'"],
    );
    fails(&flexmb(["run"]), 2, &["missing scene file"]);
    fails(&flexmb(["run", "--json"]), 2, &["missing scene file"]);
    fails(
        &flexmb(["run", CANTILEVER, "--csv"]),
        2,
        &["--csv needs a file name"],
    );
    fails(
        &flexmb(["run", CANTILEVER, CANTILEVER]),
        2,
        &["unexpected argument"],
    );
}

#[test]
fn run_reports_its_error_against_the_scene_reference() {
    let out = flexmb([
        "run",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/scenes/cantilever_reference.json"
        ),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The 2 s mean of the damped oscillation lies within 2|y_s|/(omega T)
    // = 2.4e-5 m of the static deflection.
    let e = v["error"]["tip"]["mean"].as_f64().unwrap();
    assert!(e > 0.0 && e < 2.4e-5, "{e}");
    // Energy sensors summarise as numbers.
    assert!(v["sensors"]["energy"]["final"].is_number());
}

#[test]
fn run_reports_history_error_against_a_reference_trajectory() {
    let dir = std::env::temp_dir().join(format!("flexmb-cli-{}-reftraj", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("ref.csv");
    let scene = dir.join("scene.json");
    let mut s = short_cantilever();
    std::fs::write(&scene, s.to_string()).unwrap();
    let out = flexmb([
        "run",
        scene.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    // The same scene against its own history: zero error. Twice the step
    // against it: a small, non-zero one.
    s["reference"] = serde_json::json!({"trajectory": "ref.csv"});
    std::fs::write(&scene, s.to_string()).unwrap();
    let same = flexmb(["run", scene.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&same.stdout).unwrap();
    assert_eq!(v["error"]["tip"]["history_max"].as_f64(), Some(0.0));
    s["solver"]["step"] = 2e-3.into();
    std::fs::write(&scene, s.to_string()).unwrap();
    let coarse = flexmb(["run", scene.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&coarse.stdout).unwrap();
    let e = v["error"]["tip"]["history_max"].as_f64().unwrap();
    assert!(e > 1e-7 && e < 1e-3, "{e}");
    // A missing file and a broken one are input errors.
    s["reference"] = serde_json::json!({"trajectory": "missing.csv"});
    std::fs::write(&scene, s.to_string()).unwrap();
    let missing = flexmb(["run", scene.to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("missing.csv"));
    std::fs::write(dir.join("bad.csv"), "t,tip.x,tip.y\n0,1,x\n").unwrap();
    s["reference"] = serde_json::json!({"trajectory": "bad.csv"});
    std::fs::write(&scene, s.to_string()).unwrap();
    let bad = flexmb(["run", scene.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("line 2"));
    // A folder (like a FIFO or a device, which would block or read without
    // end) is not a reference file.
    std::fs::create_dir_all(dir.join("folder.csv")).unwrap();
    s["reference"] = serde_json::json!({"trajectory": "folder.csv"});
    std::fs::write(&scene, s.to_string()).unwrap();
    let folder = flexmb(["run", scene.to_str().unwrap()]);
    assert_eq!(folder.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&folder.stderr).contains("not a regular file"));
    std::fs::remove_dir_all(&dir).ok();
}

// ------------------------------------------------------------ formulation

/// A `--json` result without its timing, which varies from run to run.
fn result(o: &Output) -> Value {
    let mut v = ok_json(o);
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

#[test]
fn formulation_option_sets_every_beam() {
    let dir = TempDir::new("formulation_option_sets_every_beam");
    let mut scene = read_scene(PENDULUM);
    assert!(scene["bodies"]["beam"].get("formulation").is_none());
    scene["bodies"]["beam"]["formulation"] = json!("nonlinear");
    let nonlinear = dir.scene("pendulum_nonlinear.json", &scene);
    let nonlinear = path_str(&nonlinear);

    let default = result(&flexmb(["run", PENDULUM, "--json"]));
    let file = result(&flexmb(["run", nonlinear, "--json"]));
    let option = result(&flexmb([
        "run",
        PENDULUM,
        "--formulation",
        "nonlinear",
        "--json",
    ]));
    assert_ne!(option["sensors"], default["sensors"]);
    assert_eq!(option, file);
    // And back: the option also overrides a beam's own formulation.
    let back = flexmb([
        "run",
        nonlinear,
        "--json",
        "--formulation",
        "linear_stiffness",
    ]);
    assert_eq!(result(&back), default);
}

#[test]
fn invalid_formulation() {
    for cmd in ["run", "static", "modes"] {
        let err = fails(
            &flexmb([cmd, PENDULUM, "--formulation", "cable"]),
            2,
            &["usage:"],
        );
        // The first line names the value and every allowed one.
        let first = err.lines().next().unwrap();
        for n in ["--formulation", "cable", "linear_stiffness", "nonlinear"] {
            assert!(first.contains(n), "expected {n:?} in {first}");
        }
        fails(
            &flexmb([cmd, PENDULUM, "--formulation"]),
            2,
            &["--formulation needs linear_stiffness or nonlinear"],
        );
    }
    // `report` takes no scene, so no formulation.
    fails(
        &flexmb(["report", "--formulation", "nonlinear"]),
        2,
        &["unknown option '--formulation'"],
    );
}

#[test]
fn formulation_without_beams_warns() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenes/spring_mass.json"
    );
    assert!(!read_scene(scene).to_string().contains("ancf_beam"));
    let plain = flexmb(["static", scene, "--json"]);
    let o = flexmb(["static", scene, "--json", "--formulation", "nonlinear"]);
    assert_eq!(result(&o), result(&plain), "nothing to set");
    let err = stderr(&o);
    assert!(err.contains("warning: --formulation"), "{err}");
    assert!(err.contains("no ancf_beam body"), "{err}");
    assert!(!stderr(&plain).contains("warning"));
}

// ------------------------------------------------------------ closed pipe

#[test]
fn closed_stdout_is_a_quiet_exit() {
    use std::io::BufRead as _;
    use std::process::Stdio;

    // 1000 sensors make a summary of some 300 kB, far beyond a pipe's
    // buffer (64 kB on Linux): the binary is still writing when the reader
    // has taken one line and closed the pipe, so its next write fails.
    let dir = TempDir::new("closed_stdout_is_a_quiet_exit");
    let mut scene = read_scene(PENDULUM);
    for k in 0..1000 {
        scene["sensors"][format!("s{k}")] = json!({"body": "beam", "node": k % 11});
    }
    let path = dir.scene("many_sensors.json", &scene);
    let mut child = Command::new(BIN)
        .args(["run", path_str(&path), "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run flexmb");
    let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).expect("one line of stdout");
    assert_eq!(line, "{\n");
    drop(out);
    let o = child.wait_with_output().expect("wait for flexmb");
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.is_empty(), "{err}");
    assert_eq!(o.status.code(), Some(0), "{err}");
}

#[cfg(feature = "report")]
#[test]
fn run_plot_and_plot_write_an_svg_per_sensor_with_units() {
    // The cantilever with a position, a velocity, an energy and a clamp's
    // reaction (forces and moments: two figures).
    let dir = TempDir::new("plots");
    let mut v = short_cantilever();
    v["sensors"] = json!({
        "tip": {"body": "beam", "node": -1},
        "tip speed": {"body": "beam", "node": -1, "quantity": "velocity"},
        "energy": {"energy": "total"},
        "clamp": {"reaction": 0}
    });
    let scene = dir.scene("scene.json", &v);
    let (csv, from_run) = (dir.path("run.csv"), dir.path("from_run"));
    let o = flexmb([
        "run".as_ref(),
        scene.as_os_str(),
        "--csv".as_ref(),
        csv.as_os_str(),
        "--plot".as_ref(),
        from_run.as_os_str(),
        "--json".as_ref(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // stdout keeps the JSON summary.
    let summary: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(summary["status"], "ok");
    let read = |p: PathBuf| std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p:?}: {e}"));
    let expect = [
        ("tip.svg", "tip (m)"),
        ("tip_speed.svg", "tip speed (m/s)"),
        ("energy.svg", "energy (J)"),
        ("clamp_N.svg", "clamp (N)"),
        ("clamp_N_m.svg", "clamp (N m)"),
    ];
    for (file, label) in expect {
        let svg = read(from_run.join(file));
        assert!(svg.starts_with("<svg") && svg.contains(label), "{file}");
        assert!(svg.contains("t (s)"), "{file}");
    }
    // From the CSV with the scene: the same files; without it the energy
    // has no unit (a CSV does not say what a scalar is).
    let (with, without) = (dir.path("with"), dir.path("without"));
    let o = flexmb([
        "plot".as_ref(),
        csv.as_os_str(),
        "--out".as_ref(),
        with.as_os_str(),
        "--scene".as_ref(),
        scene.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(stdout(&o).lines().count(), expect.len());
    for (file, _) in expect {
        assert_eq!(read(with.join(file)), read(from_run.join(file)), "{file}");
    }
    let o = flexmb([
        "plot".as_ref(),
        csv.as_os_str(),
        "--out".as_ref(),
        without.as_os_str(),
    ]);
    assert!(o.status.success());
    let energy = read(without.join("energy.svg"));
    assert!(energy.contains("energy") && !energy.contains("energy (J)"));
    assert!(read(without.join("tip.svg")).contains("tip (m)"));
    // Bad input: exit 2 with what and where.
    let bad = dir.write("bad.csv", "t,a\n0,1\n0.1,x\n");
    let o = flexmb([
        "plot".as_ref(),
        bad.as_os_str(),
        "--out".as_ref(),
        without.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("line 3"));
    let o = flexmb(["plot", "/nonexistent/run.csv"]);
    assert_eq!(o.status.code(), Some(2));
    let o = flexmb(["plot"]);
    assert_eq!(o.status.code(), Some(2));
}

#[cfg(feature = "report")]
#[test]
fn run_and_modes_html_write_one_page_that_loads_nothing() {
    let dir = TempDir::new("html");
    let scene = dir.scene("scene.json", &short_cantilever());
    let page = dir.path("run.html");
    let o = flexmb([
        "run".as_ref(),
        scene.as_os_str(),
        "--html".as_ref(),
        page.as_os_str(),
        "--json".as_ref(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(summary["status"], "ok");
    let self_contained = |html: &str| {
        assert!(html.starts_with("<!DOCTYPE html>"));
        // uPlot and its style are inside the page...
        assert!(
            html.contains("var uPlot=function()"),
            "the embedded library"
        );
        assert!(html.contains(".uplot"), "the library's style");
        // ... and nothing is fetched: no external script, style sheet,
        // image or import.
        let lower = html.to_lowercase();
        for pattern in ["<script src", "<link", "src=", "href=", "@import", "url("] {
            assert!(!lower.contains(pattern), "{pattern}");
        }
        // Only the page's own closing tags: the data cannot end its script.
        assert_eq!(lower.matches("</script>").count(), 4);
    };
    let html = std::fs::read_to_string(&page).unwrap();
    self_contained(&html);
    assert!(html.contains("\"kind\":\"run\""));
    assert!(html.contains("<title>scene.json · flexmb viewer</title>"));

    let modes_page = dir.path("modes.html");
    let o = flexmb([
        "modes".as_ref(),
        scene.as_os_str(),
        "--count".as_ref(),
        "3".as_ref(),
        "--html".as_ref(),
        modes_page.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(&modes_page).unwrap();
    self_contained(&html);
    assert!(html.contains("\"kind\":\"modes\""));

    // An unwritable page fails before the run, as an input error; a
    // missing file name and `static --html` are usage errors.
    let o = flexmb([
        "run".as_ref(),
        scene.as_os_str(),
        "--html".as_ref(),
        "/nonexistent/dir/run.html".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("/nonexistent/dir/run.html"),
        "{}",
        stderr(&o)
    );
    let o = flexmb(["run".as_ref(), scene.as_os_str(), "--html".as_ref()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--html needs a file name"));
    let o = flexmb([
        "static".as_ref(),
        scene.as_os_str(),
        "--html".as_ref(),
        page.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown option '--html'"));
}

#[test]
fn help_prints_the_usage_on_stdout_and_succeeds() {
    for flag in ["--help", "-h", "help"] {
        let o = flexmb([flag]);
        assert_eq!(o.status.code(), Some(0), "{flag}: {}", stderr(&o));
        let text = stdout(&o);
        assert!(text.contains("flexmb run SCENE.json"), "{flag}: {text}");
        assert!(text.contains("--html FILE"), "{flag}: {text}");
    }
    // A real mistake is still a usage error.
    fails(
        &flexmb(["--hepl"]),
        2,
        &["unknown command '--hepl'", "usage:"],
    );
}
