//! Ours against a peer, by the same outside judge: plans every map with each approach (and,
//! when `--peer` names a driver, with the peer), then runs the judge's `evaluate.py` (coverage,
//! efficiency) and `clearance.py` (exact clearance) on every plan file, and prints one markdown
//! table per approach, a summary table, and the length split of our plans
//! ([`isoc_host::bench::length_breakdown`]).
//!
//! ```sh
//! cargo run --release -p isoc-host --example judge_table -- maps/*.png \
//!     --judge JUDGE_DIR --out-dir target/judge [--approach auto,auto-quick,bcdc] \
//!     [--peer "peer=target/peer-venv/bin/python scripts/peer/run_peer.py"] \
//!     [--repeat 3] [--coverage-goal 99.6] [--json results.json]
//! ```
//!
//! The peer driver is any command that takes `MAP --width W -o PLAN.json` and writes a plan
//! file with `waypoints_px` (image frame) and `stats.plan_ms`; the one for
//! coverage-path-planner 1.4 is `scripts/peer/run_peer.py` (its venv: `scripts/peer/setup.sh`;
//! the whole "Against the peer" table: `scripts/peer/against_the_peer.sh`). Our planning time is
//! the median of `--repeat` runs of the planner; the peer's is what its driver reports.

use std::path::{Path, PathBuf};
use std::process::Command;

use clap::Parser;
use isoc_host::bench::length_breakdown::{anatomy, Anatomy};
use isoc_host::bench::{mean, median};
use isoc_host::cmd::plan::{execute, PlanArgs};
use isoc_host::planfile::PlanFile;
use serde::Serialize;

#[derive(Parser)]
#[command(about = "Ours and a peer, judged by the same outside judge")]
struct Cli {
    /// Maps (PNG).
    #[arg(required = true)]
    maps: Vec<PathBuf>,
    /// The outside judge's folder (evaluate.py, clearance.py); it is not part of this
    /// repository.
    #[arg(long)]
    judge: PathBuf,
    /// Where plan files and judge outputs go.
    #[arg(long, default_value = "judge-out")]
    out_dir: PathBuf,
    /// Our approaches.
    #[arg(long, value_delimiter = ',', default_value = "auto,auto-quick,bcdc")]
    approach: Vec<String>,
    /// Robot width, px.
    #[arg(long, default_value_t = 17.0)]
    width: f64,
    /// Coverage goal of our plans, percent.
    #[arg(long, default_value = "99.6")]
    coverage_goal: String,
    /// Planning runs of ours per map (the time is their median).
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// A peer, as NAME=CMD (repeatable): its driver command (split on spaces) is run as
    /// `CMD MAP --width W -o PLAN.json`.
    #[arg(long, value_parser = named)]
    peer: Vec<(String, String)>,
    /// Reuse plan files already in --out-dir (do not plan again).
    #[arg(long)]
    reuse: bool,
    /// Also write every figure as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Parser)]
struct PlanCli {
    #[command(flatten)]
    args: PlanArgs,
}

/// One plan, judged.
#[derive(Clone, Debug, Serialize)]
struct Judged {
    map: String,
    planner: String,
    length_px: f64,
    coverage_pct: f64,
    efficiency: f64,
    lower_bound_px: f64,
    min_clearance_px: f64,
    body_clear: bool,
    plan_ms: f64,
    turns: u64,
    anatomy: Option<AnatomyRow>,
}

#[derive(Clone, Debug, Serialize)]
struct AnatomyRow {
    lanes_px: f64,
    pieces_px: f64,
    spurs_px: f64,
    links_px: f64,
    spurs: usize,
    pieces: usize,
    extra_targets: u64,
}

fn named(s: &str) -> Result<(String, String), String> {
    let (n, c) = s.split_once('=').ok_or_else(|| format!("'{s}' is not NAME=CMD"))?;
    if n.trim().is_empty() || c.trim().is_empty() {
        return Err(format!("'{s}' is not NAME=CMD"));
    }
    Ok((n.trim().to_string(), c.trim().to_string()))
}

fn fail(msg: String) -> ! {
    eprintln!("error: {msg}");
    std::process::exit(2);
}

fn run_judge(cli: &Cli, script: &str, map: &Path, plan: &Path) -> serde_json::Value {
    let path = cli.judge.join(script);
    let out = Command::new("python3")
        .arg(&path)
        .arg(map)
        .arg(plan)
        .arg("--width")
        .arg(cli.width.to_string())
        .output()
        .unwrap_or_else(|e| fail(format!("cannot run {}: {e}", path.display())));
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).unwrap_or_else(|e| {
        fail(format!(
            "{} {} {}: no JSON ({e}): {}{}",
            path.display(),
            map.display(),
            plan.display(),
            text,
            String::from_utf8_lossy(&out.stderr)
        ))
    })
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or(f64::NAN)
}

fn judge(cli: &Cli, map: &Path, plan_path: &Path, planner: &str, plan_ms: f64) -> Judged {
    let e = run_judge(cli, "evaluate.py", map, plan_path);
    let c = run_judge(cli, "clearance.py", map, plan_path);
    let need = cli.width / 2.0 - 1e-3;
    Judged {
        map: stem(map),
        planner: planner.to_string(),
        length_px: num(&e, "length_px"),
        coverage_pct: num(&e, "coverage_pct"),
        efficiency: num(&e, "efficiency"),
        lower_bound_px: num(&e, "lower_bound_px"),
        min_clearance_px: num(&c, "min_clearance_px"),
        body_clear: num(&c, "min_clearance_px") >= need,
        plan_ms,
        turns: e["turns_over_5deg"].as_u64().unwrap_or(0),
        anatomy: None,
    }
}

fn stem(p: &Path) -> String {
    p.file_stem().map_or_else(|| p.display().to_string(), |s| s.to_string_lossy().into_owned())
}

fn ours(cli: &Cli, map: &Path, approach: &str) -> Judged {
    let out = cli.out_dir.join(format!("{}.{approach}.json", stem(map)));
    let mut times = Vec::new();
    if !(cli.reuse && out.exists()) {
        let w = format!("{}px", cli.width);
        let argv = [
            "plan",
            map.to_str().unwrap_or_else(|| fail(format!("{}: not UTF-8", map.display()))),
            "-w",
            &w,
            "--approach",
            approach,
            "--coverage-goal",
            &cli.coverage_goal,
            "-o",
            out.to_str().unwrap_or_else(|| fail("output path not UTF-8".into())),
        ];
        let args = PlanCli::try_parse_from(argv).unwrap_or_else(|e| fail(e.to_string())).args;
        for _ in 0..cli.repeat.max(1) {
            let o = execute(&args)
                .unwrap_or_else(|e| fail(format!("{} {approach}: {e}", map.display())));
            times.push(o.plan.stats.plan_ms);
        }
    }
    let plan = PlanFile::load(&out).unwrap_or_else(|e| fail(e.to_string()));
    let ms = median(&times).unwrap_or(plan.stats.plan_ms);
    let mut j = judge(cli, map, &out, approach, ms);
    let a: Anatomy = anatomy(&plan);
    j.anatomy = Some(AnatomyRow {
        lanes_px: a.lanes_px,
        pieces_px: a.pieces_px,
        spurs_px: a.spurs_px,
        links_px: a.links_px,
        spurs: a.spurs,
        pieces: a.pieces,
        extra_targets: plan.stats.extra_targets,
    });
    j
}

fn peer(cli: &Cli, name: &str, cmd: &str, map: &Path) -> Option<Judged> {
    let out = cli.out_dir.join(format!("{}.{name}.json", stem(map)));
    if !(cli.reuse && out.exists()) {
        let mut parts = cmd.split_whitespace();
        let prog = parts.next().unwrap_or_else(|| fail("empty --peer".into()));
        let st = Command::new(prog)
            .args(parts)
            .arg(map)
            .arg("--width")
            .arg(cli.width.to_string())
            .arg("-o")
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .status()
            .unwrap_or_else(|e| fail(format!("cannot run the peer '{cmd}': {e}")));
        if !st.success() {
            eprintln!("warning: the peer failed on {} ({st})", map.display());
            return None;
        }
    }
    let v: serde_json::Value = std::fs::read_to_string(&out)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_else(|| fail(format!("the peer wrote no plan JSON at {}", out.display())));
    let ms = v["stats"]["plan_ms"].as_f64().unwrap_or(f64::NAN);
    Some(judge(cli, map, &out, name, ms))
}

fn f(v: f64, d: usize) -> String {
    if v.is_finite() {
        format!("{v:.d$}")
    } else {
        "–".into()
    }
}

fn main() {
    let cli = Cli::parse();
    std::fs::create_dir_all(&cli.out_dir)
        .unwrap_or_else(|e| fail(format!("cannot create {}: {e}", cli.out_dir.display())));
    if !cli.judge.join("evaluate.py").exists() {
        fail(format!("no judge at {} (give --judge DIR)", cli.judge.display()));
    }
    let mut planners: Vec<String> = cli.approach.clone();
    planners.extend(cli.peer.iter().map(|(n, _)| n.clone()));
    let mut all: Vec<Judged> = Vec::new();
    for map in &cli.maps {
        for a in &cli.approach {
            all.push(ours(&cli, map, a));
        }
        for (name, cmd) in &cli.peer {
            all.extend(peer(&cli, name, cmd, map));
        }
        eprintln!("judged {}", map.display());
    }

    // per map: efficiency (coverage) of every planner
    let mut head = vec!["map".to_string()];
    for p in &planners {
        head.push(format!("{p} eff"));
        head.push(format!("{p} cov %"));
    }
    println!("| {} |", head.join(" | "));
    println!("|---|{}", "---:|".repeat(head.len() - 1));
    for map in &cli.maps {
        let mut row = vec![stem(map)];
        for p in &planners {
            match all.iter().find(|j| j.map == stem(map) && &j.planner == p) {
                Some(j) => {
                    let mark = if j.body_clear { "" } else { " ×" };
                    row.push(format!("{}{mark}", f(j.efficiency, 3)));
                    row.push(f(j.coverage_pct, 2));
                }
                None => row.extend(["failed".into(), "–".into()]),
            }
        }
        println!("| {} |", row.join(" | "));
    }
    println!("\n× : not body-clear (the judge's exact clearance below w/2).\n");

    // summary
    println!("| planner | maps | coverage min / mean % | mean efficiency | median plan ms | body-clear | least clearance px |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    for p in &planners {
        let js: Vec<&Judged> = all.iter().filter(|j| &j.planner == p).collect();
        let cov: Vec<f64> = js.iter().map(|j| j.coverage_pct).collect();
        let eff: Vec<f64> = js.iter().map(|j| j.efficiency).collect();
        let ms: Vec<f64> = js.iter().map(|j| j.plan_ms).collect();
        let clear = js.iter().filter(|j| j.body_clear).count();
        let least = js.iter().map(|j| j.min_clearance_px).fold(f64::INFINITY, f64::min);
        println!(
            "| {p} | {} | {} / {} | {} | {} | {}/{} | {} |",
            js.len(),
            f(cov.iter().copied().fold(f64::INFINITY, f64::min), 2),
            f(mean(&cov).unwrap_or(f64::NAN), 2),
            f(mean(&eff).unwrap_or(f64::NAN), 3),
            f(median(&ms).unwrap_or(f64::NAN), 1),
            clear,
            js.len(),
            f(least, 3)
        );
    }

    // where our length goes
    println!("\n| map | planner | length px | lanes | pieces | spurs | links | turns | pieces # | spurs # | targets # |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for j in &all {
        if let Some(a) = &j.anatomy {
            println!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                j.map,
                j.planner,
                f(j.length_px, 0),
                f(a.lanes_px, 0),
                f(a.pieces_px, 0),
                f(a.spurs_px, 0),
                f(a.links_px, 0),
                j.turns,
                a.pieces,
                a.spurs,
                a.extra_targets
            );
        }
    }
    if let Some(path) = &cli.json {
        let text = serde_json::to_string_pretty(&all).unwrap_or_default();
        std::fs::write(path, text)
            .unwrap_or_else(|e| fail(format!("cannot write {}: {e}", path.display())));
    }
}
