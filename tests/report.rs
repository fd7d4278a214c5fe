//! The run report: `pipeline` writes `report.html`, one self-contained page, which headless
//! Chromium renders with every image decoded; a grid of more than four dimensions gets the slice
//! viewer, which draws. Chromium is Debian's `chromium` (`.ci/run` installs it and sets
//! `MAGNETS_REQUIRE_CHROMIUM=1`, so that there a missing browser fails instead of skipping).

use magnets::report::grid_slices;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("magnets-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Debian's chromium, or the reason the test cannot run (a failure where it is required).
fn chromium() -> Option<&'static str> {
    let found = ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| Command::new(b).arg("--version").output().is_ok_and(|o| o.status.success()));
    if found.is_none() {
        assert!(
            std::env::var_os("MAGNETS_REQUIRE_CHROMIUM").is_none(),
            "MAGNETS_REQUIRE_CHROMIUM is set but no chromium runs"
        );
        eprintln!("skipped: no chromium (apt-get install chromium)");
    }
    found
}

fn headless(browser: &str, page: &Path, extra: &[&str]) -> std::process::Output {
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let profile = page.parent().unwrap().join("chromium-profile");
    Command::new(browser)
        .args(["--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--virtual-time-budget=5000"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .unwrap()
}

/// The page's DOM after its scripts ran.
fn dom(browser: &str, page: &Path) -> String {
    let out = headless(browser, page, &["--dump-dom"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn attribute<'a>(dom: &'a str, name: &str) -> Option<&'a str> {
    let start = dom.find(&format!("{name}=\""))? + name.len() + 2;
    Some(&dom[start..start + dom[start..].find('"')?])
}

#[test]
fn the_pipeline_s_report_renders_in_headless_chromium_with_every_image() {
    let dir = scratch("pipeline");
    let cfg = dir.join("tiny.toml");
    std::fs::write(
        &cfg,
        "[ppo]\ntotal_steps = 512\nn_epochs = 2\n[magnets]\nepisodes_deterministic = 2\nepisodes_stochastic = 2\nepochs = 3\n\
         [verify]\nmax_boxes = 20\n[reach]\npipeline_budget_s = 1.0\n",
    )
    .unwrap();
    let run = dir.join("run");
    let out = Command::new(env!("CARGO_BIN_EXE_magnets"))
        .args(["pipeline", "cartpole", "--seed", "1", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&run)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let page = run.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    // self-contained: every image inlined, nothing fetched
    assert!(
        !html.contains("src=\"http") && !html.contains("src=\"file") && !html.contains("<link"),
        "external resource"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let mut expected = 5; // reward curve, distillation fit, both heatmaps, the reach tube
    if summary["render"]["gif"].is_string() {
        expected += 1;
    }
    assert_eq!(html.matches("<img ").count(), expected, "images in the page");
    for needle in ["Summary", "export/policy.py", "def get_action"] {
        assert!(html.contains(needle), "the page lacks {needle}");
    }
    let mean = summary["return_magnets"]["mean"].as_f64().unwrap();
    assert!(html.contains(&format!("{mean:.2} ±")), "the page lacks the MAGNets return {mean:.2}");

    let Some(browser) = chromium() else { return };
    let d = dom(browser, &page);
    assert_eq!(attribute(&d, "data-images-decoded"), Some(format!("{expected}/{expected}").as_str()), "decoded images");
    // the screenshot is not blank: the page's text and images put many colours on much of it
    let shot = dir.join("report.png");
    let out = headless(browser, &page, &["--window-size=1200,2000", &format!("--screenshot={}", shot.display())]);
    assert!(out.status.success() && shot.exists(), "{}", String::from_utf8_lossy(&out.stderr));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    let inked = pixels.iter().filter(|p| p[..3].iter().any(|&c| c < 200)).count();
    let colours: std::collections::BTreeSet<&[u8]> = pixels.iter().map(|p| &p[..3]).collect();
    assert!(inked * 20 > pixels.len(), "the screenshot is nearly blank: {inked} of {} pixels inked", pixels.len());
    assert!(colours.len() > 200, "the screenshot has only {} colours: no images drawn", colours.len());
}

/// A verify.json of a 5-D grid, 2 cells a dimension, whose action set is {0} where the first
/// coordinate is low and {0, 1} elsewhere.
fn five_d_report() -> serde_json::Value {
    let mut cubes = Vec::new();
    for i in 0..32u32 {
        let bounds: Vec<[f64; 2]> = (0..5).map(|d| if i >> d & 1 == 0 { [-1.0, 0.0] } else { [0.0, 1.0] }).collect();
        let actions = if i & 1 == 0 { vec![0] } else { vec![0, 1] };
        cubes.push(serde_json::json!({"index": i, "bounds": bounds, "actions": actions}));
    }
    let axis = serde_json::json!({"min": -1.0, "max": 1.0, "step": 1.0});
    serde_json::json!({"grid": {"axes": [axis, axis, axis, axis, axis]}, "cubes": cubes})
}

#[test]
fn a_grid_s_cubes_become_cells_and_labels_of_the_slice_viewer() {
    let names: Vec<String> = ["a", "b"].iter().map(|s| s.to_string()).collect();
    let s = grid_slices(&five_d_report(), &names).unwrap();
    assert_eq!(s.axes.len(), 5);
    assert_eq!((s.axes[0].name.as_str(), s.axes[2].name.as_str()), ("a", "x2"));
    assert_eq!(s.axes[3].cells, vec![[-1.0, 0.0], [0.0, 1.0]]);
    assert_eq!(s.kind, "actions");
    // cube 13 = 0b01101: cells 1, 0, 1, 1, 0
    assert_eq!(s.cells[13], vec![1, 0, 1, 1, 0]);
    assert_eq!((s.labels[12].as_str(), s.labels[13].as_str()), ("{0}", "{0, 1}"));
    assert_ne!(s.values[12], s.values[13]);
    assert!(grid_slices(&serde_json::json!({"cubes": []}), &names).is_none());
}

#[test]
fn a_grid_of_more_than_four_dimensions_gets_a_slice_viewer_that_draws() {
    let run = scratch("viewer");
    let summary = serde_json::json!({"env": "LunarLander-v3", "seed": 0, "layer_m": 4, "magnet_size": 4,
        "return_magnets": {"mean": 1.0, "std": 0.0, "episodes": 100}, "wall_s": {"verify": 1.0}});
    std::fs::write(run.join("summary.json"), summary.to_string()).unwrap();
    std::fs::write(run.join("verify_magnets.json"), five_d_report().to_string()).unwrap();
    let r =
        magnets::stages::report::run(&magnets::stages::report::ReportOptions { dir: &run }, &magnets::progress::Silent)
            .unwrap();
    let html = std::fs::read_to_string(&r.path).unwrap();
    assert!(html.contains("id=\"slices-verify_magnets\""), "no viewer for the 5-D grid");
    assert!(!html.contains("verify_magnets.png"), "a 5-D grid's poster image is not shown");
    assert!(r.missing.contains(&"reward_curve.png".to_string()), "{:?}", r.missing);
    let Some(browser) = chromium() else { return };
    let d = dom(browser, &r.path);
    assert_eq!(attribute(&d, "data-drawn"), Some("2x2"), "the viewer did not draw its slice");
    assert!(d.contains("<canvas"), "no canvas");
}
