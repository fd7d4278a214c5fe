//! The report stage: one self-contained page of a finished pipeline run, `DIR/report.html` — the
//! summary table, the reward curves, the distillation fit, both heatmaps (a slice viewer for grids
//! of more than four dimensions), the reach tube, the episode GIF, the AVR profile, the exported
//! program's listing and the timings, every image inlined. It reads what the run wrote
//! (`summary.json` and the files it names), so it can be made again for any finished run.

use super::{io, StageError};
use crate::atomic_file::write_atomic;
use crate::report::{grid_slices, html, Page};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Grids of more dimensions than this get the slice viewer instead of their heatmap image.
pub const VIEWER_ABOVE_DIMS: usize = 4;

/// Which run to report on.
pub struct ReportOptions<'a> {
    /// The run directory (`runs/<env>-s<seed>/`), with its `summary.json`.
    pub dir: &'a Path,
}

/// What was written.
pub struct Report {
    pub path: PathBuf,
    /// The images inlined, and the files the summary names that were not there.
    pub images: usize,
    pub missing: Vec<String>,
    pub bytes: usize,
}

/// Write `DIR/report.html` from the run in `opts.dir`.
pub fn run(opts: &ReportOptions, _progress: &dyn crate::progress::Progress) -> Result<Report, StageError> {
    let summary_path = opts.dir.join("summary.json");
    let text = std::fs::read_to_string(&summary_path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            StageError::Invalid(format!("{}: no summary.json: not a finished pipeline run", opts.dir.display()))
        } else {
            io(&summary_path)(e)
        }
    })?;
    let s: Value = serde_json::from_str(&text)
        .map_err(|e| StageError::Invalid(format!("{}: not a pipeline summary: {e}", summary_path.display())))?;
    let mut b = Builder { dir: opts.dir, page: Page::new(&title(&s)), images: 0, missing: Vec::new() };
    b.summary(&s);
    b.figures(&s);
    b.avr(&s);
    b.program();
    b.timings(&s);
    let page = b.page.finish();
    let path = opts.dir.join("report.html");
    write_atomic(&path, page.as_bytes()).map_err(io(&path))?;
    Ok(Report { path, images: b.images, missing: b.missing, bytes: page.len() })
}

fn title(s: &Value) -> String {
    format!("{} · seed {} · magnets run report", s["env"].as_str().unwrap_or("?"), s["seed"])
}

struct Builder<'a> {
    dir: &'a Path,
    page: Page,
    images: usize,
    missing: Vec<String>,
}

fn num(v: &Value, decimals: usize) -> String {
    v.as_f64().map_or_else(|| "–".to_string(), |x| format!("{x:.decimals$}"))
}

fn ret(r: &Value) -> String {
    if r.is_null() {
        return "–".into();
    }
    let mut out = format!("{} ± {}", num(&r["mean"], 2), num(&r["std"], 2));
    if r["cost_mean"].is_number() {
        out += &format!(" (cost {})", num(&r["cost_mean"], 2));
    }
    out
}

impl Builder<'_> {
    fn summary(&mut self, s: &Value) {
        self.page.heading("Summary", "summary");
        let layer_m = s["layer_m"].as_u64().unwrap_or(0);
        let dead = s["dead_neurons"].as_array().map_or(0, Vec::len) as u64;
        let k = &s["magnet_size"];
        self.page.paragraph(&format!(
            "Layer-M {layer_m}, {} MAGNets of {k}x{k} (one per live Layer-M neuron); returns over {} report episodes.",
            layer_m.saturating_sub(dead),
            s["return_magnets"]["episodes"]
        ));
        let rounded = &s["export"]["return_magnets_rounded"];
        let mut rows = vec![
            vec!["original".to_string(), ret(&s["return_original"]), s["params_original"].to_string()],
            vec!["modified (Layer-M)".to_string(), ret(&s["return_modified"]), s["params_modified"].to_string()],
            vec!["MAGNets".to_string(), ret(&s["return_magnets"]), s["params_magnets"].to_string()],
        ];
        if !rounded.is_null() {
            let name = format!("MAGNets, constants rounded to {} decimals", s["export"]["decimals"]);
            rows.push(vec![name, ret(rounded), s["params_magnets"].to_string()]);
        }
        self.page.table(&["policy", "return", "parameters"], &rows);
        let verify = vec![
            vec![
                "MAGNets".to_string(),
                format!("{} of {}", s["verify_exact_cubes_magnets"], s["verify_cubes"]),
                num(&s["verify_s_magnets"], 3),
            ],
            vec![
                "original".to_string(),
                format!("{} of {}", s["verify_exact_cubes_original"], s["verify_cubes"]),
                num(&s["verify_s_original"], 3),
            ],
        ];
        self.page.table(&["grid verification", "cubes exact", "seconds"], &verify);
        let r = &s["reach"];
        if r.is_object() {
            self.page.paragraph(&format!(
                "Closed-loop reach of the MAGNets policy: {} — {} of {} steps proved ({} s).",
                r["answer"].as_str().unwrap_or("?"),
                r["proved_steps"],
                r["steps"],
                num(&r["seconds"], 1)
            ));
        }
    }

    /// Inline `name` (relative to the run) if it is there; note it as missing otherwise.
    fn image(&mut self, name: &str, caption: &str) {
        let path = self.dir.join(name);
        match (std::fs::read(&path), html::image_mime(name)) {
            (Ok(bytes), Some(mime)) => {
                self.page.image(&bytes, mime, caption);
                self.images += 1;
            }
            _ => {
                self.page.note(&format!("{name}: not in this run"));
                self.missing.push(name.to_string());
            }
        }
    }

    fn figures(&mut self, s: &Value) {
        self.page.heading("Training", "training");
        self.image("reward_curve.png", "Reward curves of the original and modified policies");
        self.page.heading("Distillation", "distillation");
        self.image("distill_fit.png", "Each MAGNet against its Layer-M neuron on held-out states");
        self.page.heading("Verification grid", "verify");
        for (file, who) in [("verify_magnets", "MAGNets"), ("verify_original", "original")] {
            self.grid(s, file, who);
        }
        self.page.heading("Closed-loop reach", "reach");
        self.image("reach/reach.png", "The reach tube of the MAGNets policy, with simulated trajectories");
        self.page.heading("An episode", "episode");
        match s["render"]["gif"].as_str() {
            Some(gif) => self.image(gif, "The MAGNets policy's first report episode"),
            None => self
                .page
                .note(&format!("No frames: {}", s["render"]["skipped"].as_str().unwrap_or("the run rendered none"))),
        }
    }

    /// A grid's heatmap, or the slice viewer where it has more than `VIEWER_ABOVE_DIMS` dimensions.
    fn grid(&mut self, s: &Value, file: &str, who: &str) {
        let report: Option<Value> = std::fs::read_to_string(self.dir.join(format!("{file}.json")))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let dims = report.as_ref().and_then(|r| r["grid"]["axes"].as_array().map(Vec::len)).unwrap_or(0);
        if dims <= VIEWER_ABOVE_DIMS {
            self.image(&format!("{file}.png"), &format!("The {who} policy's actions on every cube of the grid"));
            return;
        }
        let names = crate::envs::make(s["env"].as_str().unwrap_or(""))
            .map(|e| e.spec().observation_names.clone())
            .unwrap_or_default();
        let Some(slices) = report.as_ref().and_then(|r| grid_slices(r, &names)) else {
            self.page.note(&format!("{file}.json: no cubes"));
            return;
        };
        let id = format!("slices-{file}");
        self.page.paragraph(&format!(
            "The {who} policy on the {dims}-D grid, two dimensions at a time: choose them and the other dimensions' cells."
        ));
        self.page.raw(&format!("<div id=\"{id}\"></div>"));
        let data = serde_json::to_string(&slices).expect("slices serialize");
        let viewer = include_str!("../report/viewer.js")
            .replace("getElementById(\"slices\")", &format!("getElementById(\"{id}\")"));
        self.page.script(&format!("(function(){{const DATA = {data};\n{viewer}\n}})();"));
    }

    fn avr(&mut self, s: &Value) {
        self.page.heading("On an ATmega328P", "avr");
        let rows: Vec<Vec<String>> = [("avr_magnets", "MAGNets"), ("avr_original_tables", "original (weight tables)")]
            .iter()
            .filter_map(|(k, who)| {
                let p = s["export"][k]["profiled"].as_object()?;
                let note = p.get("note").and_then(Value::as_str).unwrap_or("");
                Some(vec![
                    who.to_string(),
                    num(&p["cycles_mean"], 0),
                    num(&p["microseconds_mean"], 0),
                    p["policy_flash_bytes"].to_string(),
                    p["policy_stack_bytes"].to_string(),
                    note.to_string(),
                ])
            })
            .collect();
        if rows.is_empty() {
            self.page
                .note("The run has no AVR profile (avr-gcc and simavr were not found, or [export] turned it off).");
        } else {
            self.page
                .table(&["policy", "cycles a decision", "µs at 16 MHz", "flash bytes", "stack bytes", "note"], &rows);
        }
    }

    fn program(&mut self) {
        self.page.heading("The exported program", "program");
        match std::fs::read_to_string(self.dir.join("export/policy.py")) {
            Ok(code) => self.page.listing(&code, "export/policy.py: the MAGNets policy as Python"),
            Err(_) => {
                self.page.note("export/policy.py: not in this run");
                self.missing.push("export/policy.py".into());
            }
        }
    }

    fn timings(&mut self, s: &Value) {
        self.page.heading("Timings", "timings");
        let rows: Vec<Vec<String>> =
            s["wall_s"].as_object().into_iter().flatten().map(|(k, v)| vec![k.clone(), num(v, 2)]).collect();
        self.page.table(&["stage", "wall seconds"], &rows);
    }
}
