//! The README's robot-less session, run as written: `isoc plan`, `khepera-sim --persist
//! --start-from plan.json` in the background, `isoc send` interrupted with Ctrl-C, `--resume
//! --dry-run`, `--resume` to the end, and the simulator ended with Ctrl-C. The commands are
//! taken from README.md (the test fails if the README's block changes without it), with the
//! programs built from their own sources by this package (`isoc-e2e-isoc`, `isoc-e2e-sim`) and
//! the pty the simulator prints in place of `/dev/pts/N`. Likewise the localized session of the
//! section "On a real robot": `isoc send --localize` on `khepera-sim --odometry-error typical`.

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use isoc_e2e::root;
use isoc_host::cmd::send::compile_plan;
use isoc_host::planfile::PlanFile;
use isoc_host::robot::journal;
use khepera_protocol::motion::DriveConfig;

const ISOC: &str = env!("CARGO_BIN_EXE_isoc-e2e-isoc");
const SIM: &str = env!("CARGO_BIN_EXE_isoc-e2e-sim");
const TIMEOUT: Duration = Duration::from_secs(120);

/// The commands of the session, as the README writes them, in order.
const SESSION: [&str; 5] = [
    "target/release/isoc plan maps/02_003__300x300.png -w 130mm --margin 10mm -o plan.json",
    "target/release/khepera-sim --pty --persist --map maps/02_003__300x300.png --start-from plan.json --speedup 50 > sim.txt &",
    "target/release/isoc send plan.json --port /dev/pts/N --journal mission.log",
    "target/release/isoc send plan.json --port /dev/pts/N --journal mission.log --resume --dry-run",
    "target/release/isoc send plan.json --port /dev/pts/N --journal mission.log --resume",
];

/// The README's session block: the lines of the code block after "A robot-less session".
fn readme_session() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = text.find("A robot-less session, end to end").expect("the session in the README");
    let block = &text[start..];
    let open = block.find("```sh\n").expect("its code block") + "```sh\n".len();
    let close = block[open..].find("```").unwrap();
    block[open..open + close].lines().map(str::to_string).collect()
}

/// `line` as a process: the program mapped to this package's build of it, `pty` for
/// `/dev/pts/N`, run in `dir`; a trailing `> FILE &` sends stdout to `FILE`.
fn command(line: &str, pty: &str, dir: &Path) -> Command {
    let mut words: Vec<&str> = line.split_whitespace().collect();
    let mut stdout = Stdio::piped();
    if words.last() == Some(&"&") {
        let file = words[words.len() - 2];
        assert_eq!(words[words.len() - 3], ">");
        stdout = Stdio::from(std::fs::File::create(dir.join(file)).unwrap());
        words.truncate(words.len() - 3);
    }
    let program = match words[0] {
        "target/release/isoc" => ISOC,
        "target/release/khepera-sim" => SIM,
        p => panic!("unknown program {p}"),
    };
    let mut c = Command::new(program);
    c.args(words[1..].iter().map(|w| if *w == "/dev/pts/N" { pty } else { w }))
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(Stdio::piped());
    c
}

fn wait(child: &mut Child, what: &str) -> (Option<i32>, String, String) {
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(t0.elapsed() < TIMEOUT, "{what} still running");
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut out = String::new();
    let mut err = String::new();
    if let Some(mut s) = child.stdout.take() {
        s.read_to_string(&mut out).unwrap();
    }
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    eprintln!("{what}:\n{err}");
    (child.wait().unwrap().code(), out, err)
}

fn interrupt(child: &Child) {
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
}

/// Reads the stderr of a background process as it comes (so that it never fills the pipe).
fn drain(child: &mut Child) -> std::thread::JoinHandle<String> {
    let mut err = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    })
}

#[test]
fn the_readme_session_plans_drives_is_interrupted_and_resumes() {
    let lines = readme_session();
    let mut at = 0;
    for cmd in SESSION {
        let found = lines[at..].iter().position(|l| l == cmd);
        at += found.unwrap_or_else(|| panic!("the README's session lacks, in order: {cmd}")) + 1;
    }
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(root().join("maps"), dir.path().join("maps")).unwrap();

    // isoc plan
    let (code, _, err) = wait(&mut command(SESSION[0], "", dir.path()).spawn().unwrap(), "plan");
    assert_eq!(code, Some(0), "{err}");
    let plan = PlanFile::load(&dir.path().join("plan.json")).unwrap();

    // khepera-sim, in the background: its pty from sim.txt
    let mut sim = command(SESSION[1], "", dir.path()).spawn().unwrap();
    let sim_err = drain(&mut sim);
    let t0 = Instant::now();
    let pty = loop {
        let text = std::fs::read_to_string(dir.path().join("sim.txt")).unwrap_or_default();
        if let Some(p) = text.lines().next().and_then(|l| l.strip_prefix("pty: ")) {
            break p.to_string();
        }
        assert!(t0.elapsed() < TIMEOUT, "no pty line");
        std::thread::sleep(Duration::from_millis(10));
    };

    // isoc send, interrupted with Ctrl-C once 40 moves are confirmed
    let journal = dir.path().join("mission.log");
    let mut send = command(SESSION[2], &pty, dir.path()).spawn().unwrap();
    let t0 = Instant::now();
    while journal::read(&journal).map_or(0, |j| j.confirmed.len()) < 40 {
        assert!(send.try_wait().unwrap().is_none(), "the sender ended early");
        assert!(t0.elapsed() < TIMEOUT, "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    interrupt(&send);
    let (code, out, err) = wait(&mut send, "send");
    assert_eq!(code, Some(130), "{err}");
    assert!(out.starts_with("start: place the robot at"), "{out}");
    assert!(err.contains("interrupted after"), "{err}");
    assert!(err.contains("continue with --journal mission.log --resume"), "{err}");
    let confirmed = journal::read(&journal).unwrap().confirmed.len();

    // --resume --dry-run: only what remains, the journal untouched
    let before = std::fs::read(&journal).unwrap();
    let (code, out, err) =
        wait(&mut command(SESSION[3], &pty, dir.path()).spawn().unwrap(), "dry run");
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(std::fs::read(&journal).unwrap(), before);
    let sent: Vec<&str> = out.lines().collect();
    assert_eq!(&sent[..4], ["", "B", "R", "J,l15000,l10"], "{out}");
    assert!(err.contains(&format!("confirms {confirmed} of")), "{err}");
    assert!(err.contains(&format!("(from move {})", confirmed + 1)), "{err}");
    let n = journal::read(&journal).unwrap().moves;
    // What the README says these commands print, with this run's counts.
    let says = |c: usize| {
        [
            format!("confirms {c} of {n} moves"),
            format!("remaining: {} of {n} moves (from move {})", n - c, c + 1),
            format!(
                "mission complete: {n} moves: {} moves driven (moves {} to {n}), {c} confirmed before;",
                n - c,
                c + 1
            ),
        ]
    };
    let [confirms, remaining, complete] = says(confirmed);
    assert!(err.contains(&confirms) && err.contains(&remaining), "{err}");

    // --resume to the end
    let (code, _, err) =
        wait(&mut command(SESSION[4], &pty, dir.path()).spawn().unwrap(), "resume");
    assert_eq!(code, Some(0), "{err}");
    // Ctrl-C brakes the robot where it is: if it was in the last metres of the next move, the
    // resume finds that move done from the robot's counters (and says so) instead of driving it.
    let c = confirmed;
    let complete = if err.contains(&format!("move {} recorded as done by its counters", c + 1)) {
        format!(
            "mission complete: {n} moves: {} moves driven (moves {} to {n}), 1 found done from \
             the robot's counters (move {}), {c} confirmed before;",
            n - c - 1,
            c + 2,
            c + 1
        )
    } else {
        complete
    };
    assert!(err.contains(&complete), "{err}");
    // The README's own example adds up the same way (its counts: a stop in move 97).
    let block = readme_session().join("\n");
    for line in says(96) {
        assert!(block.contains(&line), "the README's session lacks {line:?}");
    }
    assert!(block.contains("robot found in move 97 ("), "{block}");
    assert_eq!(sent.len() - 4, {
        let j = journal::read(&journal).unwrap();
        assert!(j.done);
        let idx: Vec<usize> = j.confirmed.iter().map(|c| c.0).collect();
        assert_eq!(idx, (0..idx.len()).collect::<Vec<_>>(), "each move confirmed once");
        idx.len() - confirmed
    });

    // The simulator, ended with Ctrl-C: no collision, the robot at the plan's end.
    interrupt(&sim);
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = sim.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < TIMEOUT, "the simulator does not end");
        std::thread::sleep(Duration::from_millis(20));
    };
    let err = sim_err.join().unwrap();
    eprintln!("khepera-sim:\n{err}");
    assert!(status.success(), "{status:?}");
    let summary = err.lines().last().unwrap();
    assert!(summary.contains(" 0 collisions"), "{summary}");
    let num = |key: &str| -> f64 {
        let rest = &summary[summary.find(key).unwrap() + key.len()..];
        rest.split_whitespace().next().unwrap().parse().unwrap()
    };
    let end = plan.waypoints_mm.last().unwrap();
    let off = (num("x=") - end[0]).hypot(num("y=") - end[1]);
    // Within the mission's pulse rounding of the plan's end, plus the summary's rounding to
    // 0.1 mm on each axis.
    let mission = compile_plan(plan.clone(), DriveConfig::default()).unwrap();
    let bound = mission.stats.max_rounding_error_mm + 0.05 * std::f64::consts::SQRT_2;
    assert!(off <= bound, "ends {off:.3} mm from the plan's end (bound {bound:.3}): {summary}");
}

/// The commands of the README's localized session ("On a real robot"), in order.
const LOCALIZED: [&str; 3] = [
    "target/release/isoc plan maps/02_003__300x300.png --robot-width 130mm --margin 20mm --resolution 7.65 -o plan.json",
    "target/release/khepera-sim --pty --map maps/02_003__300x300.png --start-from plan.json --odometry-error typical --speedup 50 > sim.txt &",
    "target/release/isoc send plan.json --port /dev/pts/N --localize",
];

#[test]
fn the_readme_localized_session_completes_on_a_robot_with_typical_odometry_errors() {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = text.find("The same mission through the real binaries").expect("the session");
    let block = &text[start..];
    let open = block.find("```sh\n").expect("its code block") + "```sh\n".len();
    let close = block[open..].find("```").unwrap();
    let lines: Vec<&str> = block[open..open + close].lines().collect();
    assert_eq!(lines, LOCALIZED, "the README's localized session changed");
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(root().join("maps"), dir.path().join("maps")).unwrap();
    let (code, _, err) = wait(&mut command(LOCALIZED[0], "", dir.path()).spawn().unwrap(), "plan");
    assert_eq!(code, Some(0), "{err}");
    let mut sim = command(LOCALIZED[1], "", dir.path()).spawn().unwrap();
    let sim_err = drain(&mut sim);
    let t0 = Instant::now();
    let pty = loop {
        let text = std::fs::read_to_string(dir.path().join("sim.txt")).unwrap_or_default();
        if let Some(p) = text.lines().next().and_then(|l| l.strip_prefix("pty: ")) {
            break p.to_string();
        }
        assert!(t0.elapsed() < TIMEOUT, "no pty line");
        std::thread::sleep(Duration::from_millis(10));
    };
    let (code, _, err) =
        wait(&mut command(LOCALIZED[2], &pty, dir.path()).spawn().unwrap(), "send --localize");
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("mission complete (localized)"), "{err}");
    // The simulator ends when its client closes the link (no --persist): no collision.
    let t0 = Instant::now();
    let mut asked = false;
    let status = loop {
        if let Some(s) = sim.try_wait().unwrap() {
            break s;
        }
        if !asked && t0.elapsed() > Duration::from_secs(5) {
            interrupt(&sim);
            asked = true;
        }
        assert!(t0.elapsed() < TIMEOUT, "the simulator does not end");
        std::thread::sleep(Duration::from_millis(20));
    };
    let err = sim_err.join().unwrap();
    eprintln!("khepera-sim:\n{err}");
    assert!(status.success(), "{status:?}");
    let summary = err.lines().last().unwrap();
    assert!(summary.contains(" 0 collisions"), "{summary}");
}
