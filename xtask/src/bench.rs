//! `cargo xtask bench [--json] [--peers] [--quick] [--docs]`: side-by-side timings of ffsm's
//! dynamics and their derivatives, Riccati solvers and SDRE steps, with Pinocchio C++ (every
//! variant it offers, the fastest taken) and SciPy measured in the same run (`--peers`),
//! scaling runs, and target/bench/{bench.json, performance.md, img/*.svg}.
//!
//! Every figure is a median over ≥ 15 batches, each batch sized to last ≥ 1 ms, with p10/p90
//! and the median absolute deviation (see `bench/timing.rs`). Speed claims are ratios against
//! peers measured in the same run on the same machine; nothing here is a test.
//!
//! `--only dynamics` (for iterating on ffsm-dynamics) times only the dynamics and derivative
//! rows, on ffsm7 + payload and on the random chains (`--chains 2,7,18` picks the lengths), in
//! paired rounds against Pinocchio with `--peers`, prints their table and writes nothing.

mod chain;
mod ours;
mod peers;
mod planner;
mod report;
mod timing;

use ours::{CareProblem, State};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;
use thiserror::Error;
use timing::{Plan, Stats};

/// What can go wrong in the benchmark run.
#[derive(Debug, Error)]
pub enum BenchError {
    /// A flag of `cargo xtask bench` is wrong.
    #[error("usage: {0}\n{USAGE}")]
    Usage(String),
    /// Loading a model or running an ffsm algorithm on the benchmark inputs failed.
    #[error("{0}")]
    Model(String),
    /// A child process could not be started or failed.
    #[error("{what} failed: {detail}")]
    Process {
        /// The command.
        what: String,
        /// Its stderr or the OS error.
        detail: String,
    },
    /// A child printed something that is not the JSON expected.
    #[error("{what}: unexpected output: {detail}")]
    Output {
        /// The command.
        what: String,
        /// What was wrong.
        detail: String,
    },
    /// A file could not be read or written.
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    /// ffsm and a peer disagree on the quantities being timed.
    #[error("ffsm and {peer} compute different {what}: relative difference {err:.3e}")]
    Disagree {
        /// The peer.
        peer: String,
        /// The quantity.
        what: String,
        /// max |ffsm − peer| / max |peer|.
        err: f64,
    },
}

pub(crate) const USAGE: &str = "cargo xtask bench [--json] [--peers] [--python] [--quick] [--docs]
Times ffsm's kernels, the planner and `ffsm capacity`, and runs its own `cargo xtask reproduce`
into target/bench/reproduce (target/reproduce is left alone); writes target/bench/.
  --json   print target/bench/bench.json instead of the table
  --peers  also time Pinocchio C++ and SciPy in this run (venv target/pyenv, built on first use)
  --python also time the Python bindings' overhead (crates/ffsm-py/bench/overhead.py in the venv
           target/py-venv that .ci/run creates, with the ffsm package installed)
  --quick  reduced set for a smoke test (1 ms batches x 15, fewer sizes)
  --docs   also write docs/performance.md and docs/img/bench_*.svg from this run
  --only dynamics
           only the dynamics and derivative rows (ffsm7 + payload and the random chains, in
           paired rounds with Pinocchio under --peers): no Riccati, SDRE, planner, reproduce or
           capacity figures; prints the table and writes no file (not with --docs or --json)
  --chains N,N,..
           with --only dynamics: the chain lengths (default: those of the full run)";

struct Opts {
    json: bool,
    peers: bool,
    python: bool,
    quick: bool,
    docs: bool,
    /// `--only dynamics`.
    only_dynamics: bool,
    /// `--chains`: chain lengths for `--only dynamics`.
    chains: Option<Vec<usize>>,
}

fn parse(args: &[String]) -> Result<Opts, BenchError> {
    let mut o = Opts {
        json: false,
        peers: false,
        python: false,
        quick: false,
        docs: false,
        only_dynamics: false,
        chains: None,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--only" => match it.next().map(String::as_str) {
                Some("dynamics") => o.only_dynamics = true,
                Some(v) => {
                    return Err(BenchError::Usage(format!(
                        "--only takes `dynamics`, not `{v}`"
                    )));
                }
                None => return Err(BenchError::Usage("--only needs a value".into())),
            },
            "--chains" => {
                let v = it
                    .next()
                    .ok_or_else(|| BenchError::Usage("--chains needs a list".into()))?;
                let sizes = v
                    .split(',')
                    .map(|x| x.trim().parse::<usize>().ok().filter(|&n| n >= 1))
                    .collect::<Option<Vec<usize>>>()
                    .ok_or_else(|| {
                        BenchError::Usage(format!("--chains: `{v}` is not a list of lengths >= 1"))
                    })?;
                o.chains = Some(sizes);
            }
            "--json" => o.json = true,
            "--peers" => o.peers = true,
            "--python" => o.python = true,
            "--quick" => o.quick = true,
            "--docs" => o.docs = true,

            other => return Err(BenchError::Usage(format!("unknown flag {other}"))),
        }
    }
    if o.only_dynamics && (o.docs || o.json || o.python) {
        return Err(BenchError::Usage(
            "--only dynamics takes neither --docs, --json nor --python".into(),
        ));
    }
    if o.chains.is_some() && !o.only_dynamics {
        return Err(BenchError::Usage("--chains is for --only dynamics".into()));
    }
    Ok(o)
}

fn workspace_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(Path::to_path_buf).unwrap_or(manifest)
}

/// The Python bindings' overhead (`crates/ffsm-py/bench/overhead.py --json` in `target/py-venv`):
/// `free_floating_terms` at n = 7 from Python against the same Rust call, seconds per call.
fn python_overhead(root: &Path) -> Result<Value, BenchError> {
    let python = root.join("target/py-venv/bin/python");
    if !python.is_file() {
        return Err(BenchError::Usage(format!(
            "--python needs {} with the ffsm package: python3 -m venv target/py-venv && \
             target/py-venv/bin/python -m pip install -r crates/ffsm-py/requirements-test.txt \
             ./crates/ffsm-py (as .ci/run does)",
            python.display()
        )));
    }
    let what = "python crates/ffsm-py/bench/overhead.py";
    let out = crate::proc::run_cmd(
        Command::new(&python)
            .arg(root.join("crates/ffsm-py/bench/overhead.py"))
            .arg("--json")
            .stdin(Stdio::null()),
        what,
    )
    .map_err(|e| BenchError::Process {
        what: e.what,
        detail: e.detail,
    })?;
    serde_json::from_str(out.trim()).map_err(|e| BenchError::Output {
        what: what.into(),
        detail: format!("{e}: {}", out.trim()),
    })
}

/// The machine and revision the run was made on.
fn meta(root: &Path, o: &Opts) -> Value {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu = cpuinfo
        .lines()
        .find_map(|l| {
            l.strip_prefix("model name")
                .and_then(|r| r.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let logical = cpuinfo
        .lines()
        .filter(|l| l.starts_with("processor"))
        .count();
    let available = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(0);
    let git = |args: &[&str]| {
        Command::new("git")
            .current_dir(root)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let rev = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).map(|s| !s.is_empty());
    let mut cmd = String::from("cargo xtask bench");
    for (f, on) in [
        ("--peers", o.peers),
        ("--quick", o.quick),
        ("--json", o.json),
        ("--docs", o.docs),
    ] {
        if on {
            cmd.push(' ');
            cmd.push_str(f);
        }
    }
    json!({
        "date_utc": utc_now(), "cpu": cpu, "logical_cpus": logical, "available_parallelism": available,
        "git_rev": rev, "git_dirty": dirty, "command": cmd, "loadavg_start": loadavg(),
    })
}

/// The 1-minute load average (/proc/loadavg), if readable.
fn loadavg() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Current UTC time as `YYYY-MM-DD HH:MM:SS` (civil-from-days, H. Hinnant's algorithm).
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// Where the bench's own reproduction writes its report ([`reproduce_wall`]): not
/// target/reproduce, which stays the user's.
pub const BENCH_REPRODUCE_DIR: &str = "target/bench/reproduce";

/// Wall time of `xtask reproduce --out target/bench/reproduce` (this binary, as a subprocess)
/// and whether it says it is still an interim reproduction.
fn reproduce_wall(root: &Path) -> Result<(f64, bool), BenchError> {
    let exe = std::env::current_exe().map_err(|e| BenchError::Process {
        what: "current_exe".into(),
        detail: e.to_string(),
    })?;
    let t0 = Instant::now();
    let out = Command::new(exe)
        .arg("reproduce")
        .arg("--out")
        .arg(root.join(BENCH_REPRODUCE_DIR))
        .stdin(Stdio::null())
        .output()
        .map_err(|e| BenchError::Process {
            what: "xtask reproduce".into(),
            detail: e.to_string(),
        })?;
    let wall = t0.elapsed().as_secs_f64();
    if !out.status.success() {
        return Err(BenchError::Process {
            what: "xtask reproduce".into(),
            detail: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    let text = String::from_utf8_lossy(&out.stdout).to_lowercase();
    Ok((
        wall,
        text.contains("interim") || text.contains("not built yet"),
    ))
}

/// The re-planning's and the trade-off front's wall times of the reproduction just run, read
/// from its summary.json (`replan.wall_time_s`, `front_wall_time_s`; NaN when absent).
fn replan_and_front_wall(root: &Path) -> (f64, f64) {
    let v: Value = std::fs::read_to_string(root.join(BENCH_REPRODUCE_DIR).join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null);
    (
        v["replan"]["wall_time_s"].as_f64().unwrap_or(f64::NAN),
        v["front_wall_time_s"].as_f64().unwrap_or(f64::NAN),
    )
}

/// Wall time of `ffsm capacity` on the paper scenario with its default search (the release
/// CLI, built first, as a subprocess writing into target/bench/capacity).
fn capacity_wall(root: &Path) -> Result<f64, BenchError> {
    let build = Command::new(env!("CARGO"))
        .args(["build", "--release", "-q", "-p", "ffsm-cli"])
        .current_dir(root)
        .status()
        .map_err(|e| BenchError::Process {
            what: "cargo build -p ffsm-cli".into(),
            detail: e.to_string(),
        })?;
    if !build.success() {
        return Err(BenchError::Process {
            what: "cargo build -p ffsm-cli".into(),
            detail: format!("exit status {build}"),
        });
    }
    let t0 = Instant::now();
    let out = Command::new(root.join("target/release/ffsm"))
        .args([
            "capacity",
            "robots/scenarios/paper-7dof.ron",
            "--out",
            "target/bench/capacity",
        ])
        .current_dir(root)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| BenchError::Process {
            what: "ffsm capacity".into(),
            detail: e.to_string(),
        })?;
    let wall = t0.elapsed().as_secs_f64();
    if !out.status.success() {
        return Err(BenchError::Process {
            what: "ffsm capacity robots/scenarios/paper-7dof.ron".into(),
            detail: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    Ok(wall)
}

fn max_rel(ours: impl Iterator<Item = f64>, peer: &Value) -> f64 {
    let mut flat = Vec::new();
    fn walk(v: &Value, out: &mut Vec<f64>) {
        match v {
            Value::Array(a) => a.iter().for_each(|x| walk(x, out)),
            Value::Number(n) => out.push(n.as_f64().unwrap_or(f64::NAN)),
            _ => out.push(f64::NAN),
        }
    }
    walk(peer, &mut flat);
    let ours: Vec<f64> = ours.collect();
    if ours.len() != flat.len() {
        return f64::INFINITY;
    }
    let scale = flat
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    ours.iter()
        .zip(&flat)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

/// Checks that every variant pin_bench timed computes ffsm's values at the same state
/// (row-major): H*, c*, J_float of the bundle (crba LOCAL and WORLD), the mass matrix in Σ_I
/// base axes, the joint accelerations of ABA (LOCAL and WORLD), the joint torques of RNEA, and
/// the joint-joint blocks of the RNEA and ABA derivatives (both ABA-derivatives entry points).
/// Returns the worst relative difference.
fn check_agreement(c: &ours::Check, pin: &Value, label: &str) -> Result<f64, BenchError> {
    let chk = &pin["check"];
    let rows = |m: &nalgebra::DMatrix<f64>| {
        let mut v = Vec::with_capacity(m.len());
        for i in 0..m.nrows() {
            v.extend(m.row(i).iter().copied());
        }
        v
    };
    let vec = |v: &nalgebra::DVector<f64>| v.iter().copied().collect::<Vec<f64>>();
    let mut items: Vec<(String, Vec<f64>, &Value)> = Vec::new();
    for conv in ["LOCAL", "WORLD"] {
        items.extend([
            (
                format!("H* (bundle, crba {conv})"),
                rows(&c.h_star),
                &chk[conv]["H_star"],
            ),
            (
                format!("c* (bundle, crba {conv})"),
                vec(&c.c_star),
                &chk[conv]["c_star"],
            ),
            (
                format!("J_float (bundle, crba {conv})"),
                rows(&c.j_float),
                &chk[conv]["J_float"],
            ),
            (
                format!("joint accelerations (aba {conv})"),
                vec(&c.aba_qdd),
                &chk["aba_qdd"][conv],
            ),
        ]);
    }
    let dr = &chk["rnea_derivatives"];
    items.extend([
        (
            "mass matrix H (base in Σ_I axes)".to_string(),
            rows(&c.mass),
            &chk["M"],
        ),
        (
            "RNEA joint torques".into(),
            vec(&c.rnea_tau),
            &chk["rnea_tau"],
        ),
        ("dtau/dq joint block".into(), rows(&c.drnea_dq), &dr["dq"]),
        ("dtau/dv joint block".into(), rows(&c.drnea_dv), &dr["dv"]),
    ]);
    for var in ["full", "after_aba_world"] {
        let da = &chk["aba_derivatives"][var];
        items.extend([
            (
                format!("dqdd/dq joint block ({var})"),
                rows(&c.daba_dq),
                &da["dq"],
            ),
            (
                format!("dqdd/dv joint block ({var})"),
                rows(&c.daba_dv),
                &da["dv"],
            ),
            (
                format!("dqdd/dtau joint block ({var})"),
                rows(&c.daba_dtau),
                &da["dtau"],
            ),
            (
                format!("joint accelerations (ABA derivatives, {var})"),
                vec(&c.aba_qdd),
                &da["qdd"],
            ),
        ]);
    }
    let mut worst: f64 = 0.0;
    for (what, ours, peer) in items {
        let e = max_rel(ours.into_iter(), peer);
        if e.is_nan() || e > 1e-8 {
            return Err(BenchError::Disagree {
                peer: format!("Pinocchio ({label})"),
                what,
                err: e,
            });
        }
        worst = worst.max(e);
    }
    Ok(worst)
}

/// The goal ratios of issue 15 and earlier (smaller is faster), in the order of
/// [`goal_ratios`]: name and the largest value that meets the goal.
const GOALS: [(&str, f64); 9] = [
    ("bundle / pinocchio_bundle", 0.5),
    ("aba / pinocchio_aba", 0.5),
    ("crba / pinocchio_crba", 0.5),
    ("rnea / pinocchio_rnea", 0.5),
    ("rnea_derivatives / pinocchio_rnea_derivatives", 0.5),
    ("aba_derivatives / pinocchio_aba_derivatives", 0.5),
    ("reduced_derivatives / reduced_central_fd", 0.1),
    ("care14 / scipy_care14", 0.05),
    ("taylor_step / exact_step", 0.1),
];

/// The ratios of [`GOALS`] from one round of figures (`pin`: pin_bench's JSON or null).
fn goal_ratios(
    d: &ours::DynFigures,
    pin: &Value,
    care: Stats,
    scipy_care: Option<Stats>,
    sdre: &ours::SdreFigures,
) -> [Option<f64>; 9] {
    let r = |a: Stats, k: &str| stat(pin, k).map(|b| a.median_ns / b.median_ns);
    [
        r(d.bundle, "bundle"),
        r(d.aba, "aba"),
        r(d.crba, "crba"),
        r(d.rnea, "rnea"),
        r(d.rnea_derivatives, "rnea_derivatives"),
        r(d.aba_derivatives, "aba_derivatives"),
        d.reduced
            .as_ref()
            .map(|x| x.analytic.median_ns / x.central_fd.median_ns),
        scipy_care.map(|b| care.median_ns / b.median_ns),
        Some(sdre.taylor.median_ns / sdre.exact.median_ns),
    ]
}

fn stat(v: &Value, key: &str) -> Option<Stats> {
    Stats::from_json(v.get(key)?)
}

/// The random chain of `n` joints of the scaling study (seed 11): its URDF written to `dir`
/// (Pinocchio loads the same file), the model, its `ee` frame and the random state (seed
/// 1000 + n) both sides are timed at.
fn chain_case(
    dir: &Path,
    n: usize,
) -> Result<(PathBuf, ffsm_dynamics::Model, usize, State), BenchError> {
    let text = chain::random_chain_urdf(n, 11);
    let path = dir.join(format!("chain{n}.urdf"));
    std::fs::write(&path, &text).map_err(|e| BenchError::Io(path.clone(), e))?;
    let m = ffsm_dynamics::Model::from_urdf_str(&text, &path.display().to_string())
        .map_err(|e| BenchError::Model(format!("chain{n}: {e}")))?;
    let e = m
        .frame_index("ee")
        .ok_or_else(|| BenchError::Model(format!("chain{n}: no ee")))?;
    Ok((path, m, e, State::random(n, 1000 + n as u64)))
}

/// ffsm's figures of one chain length in the order of `report::CHAIN_ALGOS`.
fn ours_of(f: &ours::DynFigures) -> [Stats; 6] {
    [
        f.bundle,
        f.aba,
        f.crba,
        f.rnea,
        f.rnea_derivatives,
        f.aba_derivatives,
    ]
}

/// Pinocchio's figures and variant labels of one chain length (its JSON), in the order of
/// `report::CHAIN_ALGOS`.
fn pin_of(v: &Value) -> [Option<(Stats, String)>; 6] {
    report::CHAIN_ALGOS.map(|(key, _, _)| {
        let label = v[format!("{key}_variant")].as_str().unwrap_or("?");
        stat(v, key).map(|s| (s, label.to_string()))
    })
}

/// The `cargo xtask bench` entry point for the task table.
pub fn task(args: &[String]) -> Result<(), String> {
    run(args).map_err(|e| e.to_string())
}

/// Runs the benchmark with command-line `args` (after `bench`).
pub fn run(args: &[String]) -> Result<(), BenchError> {
    let o = parse(args)?;
    faer::set_global_parallelism(faer::Par::Seq);
    let root = workspace_root();
    let plan = if o.quick {
        Plan {
            min_batch_s: 1e-3,
            batches: 15,
        }
    } else {
        Plan {
            min_batch_s: 2e-3,
            batches: 31,
        }
    };
    if o.only_dynamics {
        return run_dynamics_only(&root, &o, plan);
    }
    let meta = meta(&root, &o);
    let say = |s: &str| eprintln!("bench: {s}");

    // ---- ffsm on ffsm7 + payload ------------------------------------------------------------
    let urdf = root.join("robots/ffsm7.urdf");
    let (model, ee) = ffsm7(&root)?;
    let state = State::random(model.nq(), 20_240_601);
    say("ffsm7 dynamics");
    let dynf = ours::dynamics(plan, &model, ee, &state, true)?;
    say("CARE / Lyapunov n = 14");
    let c14 = ours::care14_problem(&model)?;
    let (care14, care14_res) = ours::time_care(plan, &c14)?;
    let with_sep = ffsm_riccati::CareOptions {
        estimate_sep: true,
        ..ffsm_riccati::CareOptions::default()
    };
    let (care14_sep, _) = ours::time_care_with(plan, &c14, &with_sep)?;
    let care14_in_place = ours::time_care_in_place(plan, &c14)?;
    let lyap = ours::lyap14(plan, &c14)?;
    say("SDRE steps");
    let sdre = ours::sdre_steps(plan, &model)?;
    say("planner controller in closed loop (paper scenario, exact and Taylor)");
    let planner_steps = planner::controller_steps(&root, if o.quick { 1 } else { 3 })?;
    say("reproduce (subprocess)");
    let (repro_wall, repro_interim) = reproduce_wall(&root)?;
    let (replan_wall, front_wall) = replan_and_front_wall(&root);
    let python_bindings = if o.python {
        say("Python bindings' overhead (subprocess)");
        python_overhead(&root)?
    } else {
        Value::Null
    };
    let capacity_wall_s = if o.quick {
        None
    } else {
        say("ffsm capacity on the paper scenario (subprocess)");
        Some(capacity_wall(&root)?)
    };

    // ---- scaling ----------------------------------------------------------------------------
    let chain_sizes: Vec<usize> = if o.quick {
        vec![2, 7, 15, 30]
    } else {
        vec![2, 3, 4, 5, 6, 7, 8, 10, 12, 15, 18, 21, 25, 30]
    };
    let care_sizes: Vec<usize> = if o.quick {
        vec![4, 14, 28]
    } else {
        vec![4, 6, 8, 10, 14, 20, 28, 40, 56, 70, 84, 100]
    };
    let chain_dir = root.join("target/bench/chains");
    std::fs::create_dir_all(&chain_dir).map_err(|e| BenchError::Io(chain_dir.clone(), e))?;
    let mut chains = Vec::new();
    for &n in &chain_sizes {
        say(&format!("chain n = {n}"));
        let (path, m, e, s) = chain_case(&chain_dir, n)?;
        let f = ours::dynamics(plan, &m, e, &s, false)?;
        chains.push((n, path, m, s, f));
    }
    let mut cares: Vec<(CareProblem, Stats, f64)> = Vec::new();
    for &n in &care_sizes {
        say(&format!("CARE n = {n}"));
        let p = ours::random_care(n, 5);
        let (t, r) = ours::time_care(plan, &p)?;
        cares.push((p, t, r));
    }

    // ---- peers ------------------------------------------------------------------------------
    let mut pin7 = Value::Null;
    // per chain, the paired rounds of the scaling study: ffsm's figures and pin_bench's JSON
    let mut chain_rounds: Vec<Vec<(ours::DynFigures, Value)>> = Vec::new();
    let mut scipy = Value::Null;
    let mut peer_info = json!({});
    let mut paired: Vec<[Option<f64>; 9]> = Vec::new();
    if o.peers {
        say("peers: Python venv");
        let env = peers::pyenv(&root)?;
        let (bin, cmdline) = peers::build_pin_bench(&root, &env)?;
        say("peers: Pinocchio ffsm7");
        let joints: Vec<String> = model.joint_names().iter().map(|s| s.to_string()).collect();
        let payload = model.payload().map(|p| peers::PinPayload {
            link: model.bodies()[p.body].name.clone(),
            mass: p.mass,
            com: [p.com.x, p.com.y, p.com.z],
            inertia: [0, 1, 2].map(|i| [0, 1, 2].map(|j| p.inertia[(i, j)])),
        });
        pin7 = peers::run_pin_bench(&bin, &urdf, &joints, &state, payload.as_ref(), plan)?;
        let agree7 = check_agreement(&dynf.check, &pin7, "ffsm7")?;
        let mut agree_chains: f64 = 0.0;
        // Each length's ratios are the median over paired rounds, each timing ffsm and then
        // Pinocchio back to back (the machine's speed drifts between the phases of a run, and
        // a neighbour's burst skews a single pair).
        let rounds = if o.quick { 1 } else { 3 };
        for (n, path, m, s, _) in &chains {
            let e = m
                .frame_index("ee")
                .ok_or_else(|| BenchError::Model(format!("chain{n}: no ee")))?;
            let joints: Vec<String> = m.joint_names().iter().map(|s| s.to_string()).collect();
            let mut per = Vec::with_capacity(rounds);
            for r in 0..rounds {
                say(&format!(
                    "peers: ffsm and Pinocchio chain n = {n}, round {}/{rounds}",
                    r + 1
                ));
                let f = ours::dynamics(plan, m, e, s, false)?;
                let v = peers::run_pin_bench(&bin, path, &joints, s, None, plan)?;
                agree_chains =
                    agree_chains.max(check_agreement(&f.check, &v, &format!("chain{n}"))?);
                per.push((f, v));
            }
            chain_rounds.push(per);
        }
        say("peers: SciPy");
        let mut probs: Vec<&CareProblem> = vec![&c14];
        probs.extend(cares.iter().map(|c| &c.0));
        scipy = peers::run_scipy(&root, &env, plan, &probs, (&lyap.ac, &lyap.q))?;
        // Paired rounds: the machine's speed drifts between the phases of a run (a neighbour on
        // the host), which skews a ratio whose two sides were timed tens of seconds apart. Each
        // round times ffsm and then the peer back to back; the goal ratios are the median over
        // the rounds (round 0 = the figures above; the reduced derivatives against their
        // central differences, ffsm on both sides, are timed again in each round too).
        let rounds = if o.quick { 2 } else { 4 };
        for r in 0..rounds {
            say(&format!("paired round {}/{rounds}", r + 1));
            let d = ours::dynamics(plan, &model, ee, &state, true)?;
            let p = peers::run_pin_bench(&bin, &urdf, &joints, &state, payload.as_ref(), plan)?;
            let (c, _) = ours::time_care(plan, &c14)?;
            let sc = peers::run_scipy(&root, &env, plan, &[&c14], (&lyap.ac, &lyap.q))?;
            let sd = ours::sdre_steps(plan, &model)?;
            paired.push(goal_ratios(&d, &p, c, stat(&sc["care"], "care14"), &sd));
        }
        peer_info = json!({
            "pinocchio_version": pin7["pinocchio_version"], "pin_bench_compile": cmdline,
            "agreement_ffsm7_max_rel": agree7, "agreement_chains_max_rel": agree_chains,
            "scipy_version": scipy["scipy"], "numpy_version": scipy["numpy"], "blas": scipy["blas"],
            "scipy_env_removed": ["OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE"],
            "scipy_blas_threads": "1 (threadpoolctl) for every SciPy figure; care14 also timed with BLAS's default thread count",
        });
    }

    // ---- assemble ---------------------------------------------------------------------------
    let mut figures: Vec<(&str, Stats)> = vec![
        ("free_floating_bundle_ns", dynf.bundle),
        ("aba_ns", dynf.aba),
    ];
    figures.push(("crba_ns", dynf.crba));
    figures.push(("rnea_ns", dynf.rnea));
    figures.extend(dynf.nle.map(|s| ("nonlinear_effects_ns", s)));
    figures.push(("rnea_derivatives_ns", dynf.rnea_derivatives));
    figures.push(("aba_derivatives_ns", dynf.aba_derivatives));
    if let Some(r) = &dynf.reduced {
        figures.push(("reduced_derivatives_ns", r.analytic));
        figures.push(("reduced_derivatives_central_fd_ns", r.central_fd));
    }
    figures.extend([
        ("care14_ns", care14),
        ("care14_with_sep_ns", care14_sep),
        ("care14_in_place_ns", care14_in_place),
        ("lyap14_prepared_ns", lyap.prepared),
        ("lyap14_full_ns", lyap.full),
        ("sdre_taylor_step_ns", sdre.taylor),
        ("sdre_taylor_separable_step_ns", sdre.taylor_separable),
        ("sdre_exact_step_ns", sdre.exact),
        ("planner_exact_step_ns", planner_steps.exact),
        ("planner_taylor_step_ns", planner_steps.taylor),
    ]);
    let mut meta = meta;
    meta["loadavg_end"] = json!(loadavg());
    let mut j = serde_json::Map::new();
    j.insert("meta".into(), meta.clone());
    for (k, s) in &figures {
        j.insert((*k).into(), json!(s.median_ns));
    }
    j.insert(
        "stats".into(),
        Value::Object(
            figures
                .iter()
                .map(|(k, s)| ((*k).to_string(), s.to_json()))
                .collect(),
        ),
    );
    j.insert("care14_relative_residual".into(), json!(care14_res));
    j.insert("lyap14_relative_residual".into(), json!(lyap.residual));
    j.insert("reproduce_wall_s".into(), json!(repro_wall));
    j.insert("replan_wall_s".into(), json!(replan_wall));
    j.insert("front_wall_s".into(), json!(front_wall));
    j.insert("capacity_wall_s".into(), json!(capacity_wall_s));
    j.insert("python_bindings".into(), python_bindings);
    j.insert(
        "reproduce_note".into(),
        json!(if repro_interim {
            "interim: `cargo xtask reproduce` is not the full pipeline yet (it says so itself)"
        } else {
            "full pipeline"
        }),
    );
    j.insert("cpu".into(), meta["cpu"].clone());
    j.insert("cores".into(), meta["logical_cpus"].clone());
    j.insert("git_rev".into(), meta["git_rev"].clone());
    j.insert("git_dirty".into(), meta["git_dirty"].clone());
    j.insert("state_seed".into(), json!(20_240_601));
    if let Some(r) = &dynf.reduced {
        j.insert(
            "reduced_derivatives_vs_central_fd_max_rel".into(),
            json!(r.fd_max_rel),
        );
    }

    let pin_stat = |k: &str| stat(&pin7, k);
    let sc_care = |name: &str| stat(&scipy["care"], name);
    let mut peers_j = serde_json::Map::new();
    if o.peers {
        for (k, pk) in [
            ("bundle", "bundle"),
            ("aba", "aba"),
            ("crba", "crba"),
            ("rnea", "rnea"),
            ("nonlinear_effects", "nle"),
            ("rnea_derivatives", "rnea_derivatives"),
            ("aba_derivatives", "aba_derivatives"),
        ] {
            if let Some(s) = pin_stat(pk) {
                peers_j.insert(format!("pinocchio_{k}_ns"), json!(s.median_ns));
                peers_j.insert(format!("pinocchio_{k}_stats"), s.to_json());
                peers_j.insert(
                    format!("pinocchio_{k}_variant"),
                    pin7[format!("{pk}_variant")].clone(),
                );
                peers_j.insert(
                    format!("pinocchio_{k}_variants"),
                    pin7[format!("{pk}_variants")].clone(),
                );
            }
        }
        if let Some(s) = sc_care("care14") {
            peers_j.insert("scipy_care14_ns".into(), json!(s.median_ns));
            peers_j.insert("scipy_care14_stats".into(), s.to_json());
            peers_j.insert(
                "scipy_care14_relative_residual".into(),
                scipy["care"]["care14"]["relative_residual"].clone(),
            );
        } else {
            peers_j.insert(
                "scipy_care14_error".into(),
                scipy["care"]["care14"]["error"].clone(),
            );
        }
        if let Some(s) = Stats::from_json(&scipy["care14_default_threads"]) {
            peers_j.insert("scipy_care14_default_threads_ns".into(), json!(s.median_ns));
            peers_j.insert("scipy_care14_default_threads_stats".into(), s.to_json());
        }
        if let Some(s) = stat(&scipy["lyap"], "lyap14") {
            peers_j.insert("scipy_lyap14_ns".into(), json!(s.median_ns));
            peers_j.insert("scipy_lyap14_stats".into(), s.to_json());
            peers_j.insert(
                "scipy_lyap14_relative_residual".into(),
                scipy["lyap"]["lyap14"]["relative_residual"].clone(),
            );
        }
        peers_j.insert("info".into(), peer_info);
    }
    j.insert("peers".into(), Value::Object(peers_j));

    // ratios against the goals
    let ratio =
        |a: Option<Stats>, b: Option<Stats>| a.zip(b).map(|(a, b)| a.median_ns / b.median_ns);
    let round0 = goal_ratios(&dynf, &pin7, care14, sc_care("care14"), &sdre);
    // per goal: the median over round 0 (the figures above) and the paired rounds, and the
    // worst (largest) round
    let goals: Vec<(&str, Option<f64>, Option<f64>, f64)> = GOALS
        .iter()
        .enumerate()
        .map(|(k, (n, g))| {
            let mut v: Vec<f64> = std::iter::once(round0[k])
                .chain(paired.iter().map(|r| r[k]))
                .flatten()
                .collect();
            v.sort_by(f64::total_cmp);
            let med = (!v.is_empty()).then(|| {
                let h = v.len() / 2;
                if v.len() % 2 == 1 {
                    v[h]
                } else {
                    0.5 * (v[h - 1] + v[h])
                }
            });
            (*n, med, v.last().copied(), *g)
        })
        .collect();
    let others: Vec<(&str, Option<f64>)> = vec![
        (
            "care14_with_sep / scipy_care14",
            ratio(Some(care14_sep), sc_care("care14")),
        ),
        (
            "nonlinear_effects / pinocchio_nle",
            ratio(dynf.nle, pin_stat("nle")),
        ),
        (
            "lyap14_full / scipy_lyap14",
            ratio(Some(lyap.full), stat(&scipy["lyap"], "lyap14")),
        ),
        (
            "lyap14_prepared / scipy_lyap14",
            ratio(Some(lyap.prepared), stat(&scipy["lyap"], "lyap14")),
        ),
        (
            "taylor_separable_step / exact_step",
            ratio(Some(sdre.taylor_separable), Some(sdre.exact)),
        ),
    ];
    j.insert(
        "ratios".into(),
        json!(goals.iter().enumerate().map(|(k, (n, v, v10, g))| json!({
            "name": n, "value": v, "value_worst_round": v10,
            "rounds": std::iter::once(round0[k]).chain(paired.iter().map(|r| r[k])).flatten().count(),
            "goal_max": g, "pass": v.map(|v| v <= *g),
        })).collect::<Vec<_>>()),
    );
    j.insert(
        "paired_rounds".into(),
        json!(
            paired
                .iter()
                .map(|r| Value::Object(
                    GOALS
                        .iter()
                        .zip(r)
                        .map(|((n, _), v)| ((*n).to_string(), json!(v)))
                        .collect()
                ))
                .collect::<Vec<_>>()
        ),
    );
    j.insert(
        "other_ratios".into(),
        json!(
            others
                .iter()
                .map(|(n, v)| json!({"name": n, "value": v}))
                .collect::<Vec<_>>()
        ),
    );

    // scaling
    let chain_rows: Vec<report::ChainRow> = chains
        .iter()
        .enumerate()
        .map(|(i, (n, _, _, _, f))| match chain_rounds.get(i) {
            Some(per) => report::ChainRow::from_rounds(
                *n,
                &per.iter().map(|(f, _)| ours_of(f)).collect::<Vec<_>>(),
                &per.iter().map(|(_, v)| pin_of(v)).collect::<Vec<_>>(),
            ),
            None => report::ChainRow::from_rounds(*n, &[ours_of(f)], &[]),
        })
        .collect();
    let care_rows: Vec<report::CareRow> = cares
        .iter()
        .map(|(p, t, r)| report::CareRow {
            n: p.a.nrows(),
            m: p.b.ncols(),
            ours: *t,
            residual: *r,
            scipy: sc_care(&p.name),
            scipy_residual: scipy["care"][&p.name]["relative_residual"].as_f64(),
            scipy_error: scipy["care"][&p.name]["error"].as_str().map(str::to_string),
        })
        .collect();
    let fits = report::fits(&chain_rows, &care_rows);
    j.insert(
        "scaling".into(),
        report::scaling_json(&chain_rows, &care_rows, &fits),
    );
    let j = Value::Object(j);

    // ---- write ------------------------------------------------------------------------------
    let out_dir = root.join("target/bench");
    let img = out_dir.join("img");
    std::fs::create_dir_all(&img).map_err(|e| BenchError::Io(img.clone(), e))?;
    let write =
        |p: PathBuf, s: &str| std::fs::write(&p, s).map_err(|e| BenchError::Io(p.clone(), e));
    let text = serde_json::to_string_pretty(&j).map_err(|e| BenchError::Output {
        what: "bench.json".into(),
        detail: e.to_string(),
    })?;
    write(out_dir.join("bench.json"), &text)?;
    let (svg_chain, svg_deriv, svg_care) = report::plots(&chain_rows, &care_rows);
    write(img.join("bench_chains.svg"), &svg_chain)?;
    write(img.join("bench_chains_derivatives.svg"), &svg_deriv)?;
    write(img.join("bench_care.svg"), &svg_care)?;
    let table = report::table(
        &j,
        &figures,
        &goals,
        &others,
        &chain_rows,
        &care_rows,
        &fits,
    );
    let md = report::markdown(&j, &table);
    write(out_dir.join("performance.md"), &md)?;
    if o.docs {
        let dimg = root.join("docs/img");
        std::fs::create_dir_all(&dimg).map_err(|e| BenchError::Io(dimg.clone(), e))?;
        write(root.join("docs/performance.md"), &md)?;
        write(dimg.join("bench_chains.svg"), &svg_chain)?;
        write(dimg.join("bench_chains_derivatives.svg"), &svg_deriv)?;
        write(dimg.join("bench_care.svg"), &svg_care)?;
    }
    if o.json {
        println!("{text}");
    } else {
        print!("{table}");
        println!("wrote {}", out_dir.join("bench.json").display());
    }
    Ok(())
}

/// The ffsm7 model with its payload and its `ee` frame.
fn ffsm7(root: &Path) -> Result<(ffsm_dynamics::Model, usize), BenchError> {
    let urdf = root.join("robots/ffsm7.urdf");
    let ron = root.join("robots/ffsm7.payload.ron");
    let model = ffsm_dynamics::Model::from_urdf_file(&urdf)
        .and_then(|m| m.with_payload(&ffsm_dynamics::Payload::from_ron_file(&ron)?))
        .map_err(|e| BenchError::Model(format!("robots/ffsm7 + payload: {e}")))?;
    let ee = model
        .frame_index("ee")
        .ok_or_else(|| BenchError::Model("ffsm7 has no `ee` frame".into()))?;
    Ok((model, ee))
}

/// `--only dynamics`: the dynamics and derivative rows alone, ffsm7 + payload and the random
/// chains, each in paired rounds (ffsm, then Pinocchio under `--peers`); prints the table.
fn run_dynamics_only(root: &Path, o: &Opts, plan: Plan) -> Result<(), BenchError> {
    let say = |s: &str| eprintln!("bench: {s}");
    let urdf = root.join("robots/ffsm7.urdf");
    let (model, ee) = ffsm7(root)?;
    let state = State::random(model.nq(), 20_240_601);
    let pin = if o.peers {
        say("peers: Python venv");
        let env = peers::pyenv(root)?;
        Some(peers::build_pin_bench(root, &env)?.0)
    } else {
        None
    };
    let pin_run = |path: &Path,
                   m: &ffsm_dynamics::Model,
                   s: &State,
                   payload: bool|
     -> Result<Option<Value>, BenchError> {
        let Some(bin) = &pin else { return Ok(None) };
        let joints: Vec<String> = m.joint_names().iter().map(|s| s.to_string()).collect();
        let p = if payload {
            m.payload().map(|p| peers::PinPayload {
                link: m.bodies()[p.body].name.clone(),
                mass: p.mass,
                com: [p.com.x, p.com.y, p.com.z],
                inertia: [0, 1, 2].map(|i| [0, 1, 2].map(|j| p.inertia[(i, j)])),
            })
        } else {
            None
        };
        peers::run_pin_bench(bin, path, &joints, s, p.as_ref(), plan).map(Some)
    };
    let rounds7 = if o.quick { 2 } else { 5 };
    let rounds = if o.quick { 1 } else { 3 };
    let mut agree: f64 = 0.0;
    let mut rows = Vec::new();
    let mut per = Vec::new();
    for r in 0..rounds7 {
        say(&format!("ffsm7 round {}/{rounds7}", r + 1));
        let f = ours::dynamics(plan, &model, ee, &state, false)?;
        let v = pin_run(&urdf, &model, &state, true)?;
        if let Some(v) = &v {
            agree = agree.max(check_agreement(&f.check, v, "ffsm7")?);
        }
        per.push((ours_of(&f), v.as_ref().map(pin_of)));
    }
    let row7 = report::ChainRow::from_rounds(
        model.nq(),
        &per.iter().map(|p| p.0).collect::<Vec<_>>(),
        &per.iter().filter_map(|p| p.1.clone()).collect::<Vec<_>>(),
    );
    let sizes = o.chains.clone().unwrap_or_else(|| {
        if o.quick {
            vec![2, 7, 15, 30]
        } else {
            vec![2, 3, 4, 5, 6, 7, 8, 10, 12, 15, 18, 21, 25, 30]
        }
    });
    let chain_dir = root.join("target/bench/chains");
    std::fs::create_dir_all(&chain_dir).map_err(|e| BenchError::Io(chain_dir.clone(), e))?;
    for &n in &sizes {
        let (path, m, e, s) = chain_case(&chain_dir, n)?;
        let mut per = Vec::new();
        for r in 0..rounds {
            say(&format!("chain n = {n}, round {}/{rounds}", r + 1));
            let f = ours::dynamics(plan, &m, e, &s, false)?;
            let v = pin_run(&path, &m, &s, false)?;
            if let Some(v) = &v {
                agree = agree.max(check_agreement(&f.check, v, &format!("chain{n}"))?);
            }
            per.push((ours_of(&f), v.as_ref().map(pin_of)));
        }
        rows.push(report::ChainRow::from_rounds(
            n,
            &per.iter().map(|p| p.0).collect::<Vec<_>>(),
            &per.iter().filter_map(|p| p.1.clone()).collect::<Vec<_>>(),
        ));
    }
    println!(
        "== cargo xtask bench --only dynamics == git {} load {:?}",
        meta(root, o)["git_rev"].as_str().unwrap_or("?"),
        loadavg()
    );
    if pin.is_some() {
        println!("ffsm and Pinocchio agree to {agree:.1e} (max rel.)");
    }
    println!("-- ffsm7 + payload (n = 7), {rounds7} paired round(s); ratio = ffsm / Pinocchio --");
    // the chain table's layout without its heading (which names the random chains)
    let t7 = report::chain_table(std::slice::from_ref(&row7));
    print!(
        "{}",
        t7.split_once('\n').map_or(t7.as_str(), |(_, rest)| rest)
    );
    println!();
    print!("{}", report::chain_table(&rows));
    Ok(())
}
