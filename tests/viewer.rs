//! The viewer page in a real browser: a headless Chromium, without
//! network, loads the flexible slider-crank's page with its self-test hook
//! (`#selftest=T1,T2`, see `flexmb::report::viewer`) and the test checks
//! what the page drew against the run:
//!
//! - no error and no `console.error` while the page loaded and drew;
//! - the rod's nodes, where the drawing placed them at two times, equal
//!   the run's coordinates at those frames within the rounding of the
//!   numbers written into the page, and its end nodes equal the sensors
//!   the run recorded there;
//! - moving the time slider changes the drawing (the canvas' pixels);
//! - the modes' page draws a mode as `q0 + a sin(omega t) phi`.
//!
//! It also saves a screenshot to `target/tmp/`. Without Chromium the test
//! says it skipped, unless `FLEXMB_BROWSER_TEST=1` (as `.ci/run` sets),
//! when a missing browser is a failure.
#![cfg(feature = "report")]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use flexmb::report::viewer;
use flexmb::{Scene, Simulation};
use serde_json::Value;

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/scenes/flexible_slider_crank.json"
);
/// The self-test's two times (s): a third and two thirds of the run.
const TIMES: [f64; 2] = [0.05, 0.1];
/// A browser that has not finished after this long has hung.
const TIMEOUT: Duration = Duration::from_secs(120);

/// The Chromium to use: `$FLEXMB_CHROMIUM`, or the first of the usual
/// names on the PATH.
fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("FLEXMB_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|name| std::env::split_paths(&path).map(move |dir| dir.join(name)))
        .find(|p| p.is_file())
}

/// Runs Chromium headless and offline on `url` with `extra` arguments;
/// its stdout. A fresh profile each time; the proxy and host rules make
/// any network request fail rather than reach out.
fn browse(chromium: &Path, url: &str, extra: &[&str]) -> String {
    let profile = std::env::temp_dir().join(format!(
        "flexmb-viewer-profile-{}-{}",
        std::process::id(),
        extra.len()
    ));
    let _ = std::fs::remove_dir_all(&profile);
    let mut child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--proxy-server=127.0.0.1:9",
            "--host-resolver-rules=MAP * ~NOTFOUND",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("start {}: {e}", chromium.display()));
    // Read stdout as it comes: a page's DOM overflows the pipe's buffer.
    let mut stdout = child.stdout.take().expect("piped stdout");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut text).map(|_| text)
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for chromium") {
            break status;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            panic!("chromium did not finish within {TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let _ = std::fs::remove_dir_all(&profile);
    assert!(status.success(), "chromium failed: {status:?}");
    reader
        .join()
        .expect("the reader thread")
        .expect("chromium's stdout")
}

/// The self-test's JSON from the dumped DOM (`<pre id="selftest">`).
fn selftest_result(dom: &str) -> Value {
    let at = dom.find("id=\"selftest\"").expect("the self-test element");
    let start = at + dom[at..].find('>').expect("its start tag") + 1;
    let end = start + dom[start..].find("</pre>").expect("its end tag");
    let text = dom[start..end]
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    assert!(!text.is_empty(), "the self-test did not run:\n{dom}");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

/// Writes `text` to stderr past the test harness' capture, so that a
/// passing run shows it too (a skip, the timing).
fn say(text: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "{text}");
}

fn number(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("a number, got {v}"))
}

#[test]
fn the_page_draws_the_run_in_a_browser() {
    let Some(chromium) = chromium() else {
        assert!(
            std::env::var("FLEXMB_BROWSER_TEST").as_deref() != Ok("1"),
            "FLEXMB_BROWSER_TEST=1 but no chromium on the PATH (install it: apt-get install chromium)"
        );
        say(
            "viewer browser test skipped: no chromium on the PATH (FLEXMB_BROWSER_TEST=1 makes it a failure)",
        );
        return;
    };
    let scene = Scene::from_file(SCENE).unwrap();
    let sim = Simulation::new(&scene).unwrap();
    let count = viewer::frame_count(sim.system().model());
    let (run, frames) = sim.run_with_frames(count).unwrap();
    assert_eq!(frames.len(), viewer::MAX_FRAMES);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let page = dir.join("viewer_flexible_slider_crank.html");
    viewer::write_run_html(&page, "flexible_slider_crank.json", &scene, &run, &frames).unwrap();
    let url = format!("file://{}", page.display());

    let start = Instant::now();
    let times = TIMES.map(|t| t.to_string()).join(",");
    let dom = browse(
        &chromium,
        &format!("{url}#selftest={times}"),
        &["--dump-dom"],
    );
    let result = selftest_result(&dom);
    let errors = result["errors"].as_array().expect("the errors seen");
    assert!(errors.is_empty(), "the page reported errors: {errors:?}");
    // One chart per sensor and unit: pin, mid, end, mid_moment, drive.
    assert_eq!(result["charts"], 5, "{result}");

    // The rounding of what the page stores: the fit's centre (a position
    // quantum per component), its angle (half an angle quantum times the
    // half length) and the deformation (a deformation quantum per
    // component), each rounded to the nearest: half a quantum.
    let quanta = &result["quanta"];
    let (pq, aq, dq) = (
        number(&quanta["position"]),
        number(&quanta["angle"]),
        number(&quanta["deformation"]),
    );
    let beam = &frames.model().beams[0];
    let tolerance = std::f64::consts::SQRT_2 * 0.5 * (pq + dq) + 0.5 * aq * 0.5 * beam.length();
    // A tolerance that tests something: under a micrometre on a 0.3 m rod
    // whose deformation the page magnifies.
    assert!(tolerance < 1e-6, "{tolerance}");

    let steps = result["steps"].as_array().unwrap();
    assert_eq!(steps.len(), TIMES.len());
    let end = run.trajectory.sensor("end").unwrap();
    let pin = run.trajectory.sensor("pin").unwrap();
    let mut worst: f64 = 0.0;
    for (s, &requested) in steps.iter().zip(&TIMES) {
        let time = number(&s["time"]);
        let k = s["frame"].as_u64().unwrap() as usize;
        // The frame nearest the requested time, at the time recorded.
        let nearest = (0..frames.len())
            .min_by(|&a, &b| {
                let d = |i: usize| (frames.times()[i] - requested).abs();
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        assert_eq!(k, nearest, "{s}");
        assert!((time - frames.times()[k]).abs() < 1e-9, "{time}");
        let rod = &s["beams"][0];
        assert_eq!(rod["name"], "rod");
        let nodes = rod["nodes"].as_array().unwrap();
        assert_eq!(nodes.len(), beam.elements + 1);
        let q = frames.coordinates(k);
        for (i, p) in nodes.iter().enumerate() {
            let d = beam.node_dof(i);
            let drawn = [number(&p[0]), number(&p[1])];
            let error = (drawn[0] - q[d]).hypot(drawn[1] - q[d + 1]);
            worst = worst.max(error);
            assert!(
                error <= tolerance,
                "t = {time} s, node {i}: {drawn:?} against {:?}: {error:e} m > {tolerance:e} m",
                [q[d], q[d + 1]]
            );
        }
        // The end nodes against the sensors the run recorded at that step
        // (the Recorder's own path from the state).
        let step = frames.steps()[k];
        for (node, sensor) in [(0, pin), (beam.elements, end)] {
            let drawn = [number(&nodes[node][0]), number(&nodes[node][1])];
            let recorded = sensor[step];
            let error = (drawn[0] - recorded[0]).hypot(drawn[1] - recorded[1]);
            assert!(
                error <= tolerance,
                "node {node} against its sensor: {error:e} m"
            );
        }
    }
    // The slider moved the drawing: other nodes, other pixels.
    assert_ne!(
        steps[0]["hash"], steps[1]["hash"],
        "the canvas did not change"
    );
    assert_ne!(steps[0]["beams"], steps[1]["beams"]);

    // The modes' page: at a quarter period (sin = 1) and amplitude 1, the
    // rod's nodes are drawn at q0 + phi of the mode shown, to the rounding
    // of the shape (half a quantum of its largest entry, per component).
    let modes = flexmb::modes::modes(&scene, &flexmb::modes::ModeOptions::default()).unwrap();
    let modes_page = dir.join("viewer_flexible_slider_crank_modes.html");
    viewer::write_modes_html(&modes_page, "flexible_slider_crank.json", &scene, &modes).unwrap();
    let dom = browse(
        &chromium,
        &format!("file://{}#mode=2&selftest=0.25", modes_page.display()),
        &["--dump-dom"],
    );
    let result = selftest_result(&dom);
    assert_eq!(result["errors"], serde_json::json!([]), "{result}");
    let phi = &modes.modes[1].shape;
    let largest = phi.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let shape_tolerance =
        std::f64::consts::SQRT_2 * 0.5 * 10f64.powi(largest.log10().floor() as i32 - 5);
    let nodes = result["steps"][0]["beams"][0]["nodes"].as_array().unwrap();
    for (i, p) in nodes.iter().enumerate() {
        let d = beam.node_dof(i);
        let expected = [modes.q[d] + phi[d], modes.q[d + 1] + phi[d + 1]];
        let error = (number(&p[0]) - expected[0]).hypot(number(&p[1]) - expected[1]);
        assert!(error <= shape_tolerance, "mode 2, node {i}: {error:e} m");
    }

    let png = dir.join("viewer_flexible_slider_crank.png");
    let _ = std::fs::remove_file(&png);
    browse(
        &chromium,
        &format!("{url}#t=0.1"),
        &[
            &format!("--screenshot={}", png.display()),
            "--window-size=1200,900",
        ],
    );
    let bytes = std::fs::read(&png).expect("the screenshot");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    let size = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    assert_eq!((size(16), size(20)), (1200, 900), "the window's size");
    // A blank 1200 x 900 page compresses to a few kB; the drawing and
    // the charts make tens.
    assert!(bytes.len() > 20_000, "{} bytes: a blank page?", bytes.len());
    say(&format!(
        "viewer browser test: {:.1} s in Chromium (two self-tests and a screenshot); nodes within {worst:.2e} m of the run (tolerance {tolerance:.2e} m); page {} kB; screenshot {}",
        start.elapsed().as_secs_f64(),
        std::fs::metadata(&page).unwrap().len() / 1000,
        png.display()
    ));
}
