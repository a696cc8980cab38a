//! The peers of `cargo xtask bench --peers`: the venv `target/pyenv` (pin, numpy, scipy and the
//! header packages), Pinocchio C++ (`xtask/cpp/pin_bench.cpp` built against the `pin` wheel)
//! and SciPy (`xtask/py/bench_scipy.py`), each run as a subprocess that prints JSON.

use super::BenchError;
use super::ours::{CareProblem, State};
use super::timing::Plan;
use faer::Mat;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// pip packages of the venv: Pinocchio's wheel and the header-only packages its C++ headers
/// include (Eigen, urdfdom headers; Boost and coal come with `pin`), SciPy, threadpoolctl.
pub const PIP_PACKAGES: [&str; 6] = [
    "pin",
    "numpy",
    "scipy",
    "cmeel-eigen",
    "cmeel-urdfdom-headers",
    "threadpoolctl",
];

/// The compiler flags of pin_bench (see docs/performance.md, "Peers", and the wheel's
/// `lib/cmake/pinocchio` targets): -O3 for baseline x86-64 (no -march=native: the wheel is
/// built for baseline x86-64 and mixing breaks its ABI), the Boost MPL/Fusion limits the
/// headers need, urdfdom and hpp-fcl/coal support. Header-only instantiation (no
/// PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION), so the algorithms are compiled in this unit.
pub const CXX_FLAGS: [&str; 9] = [
    "-O3",
    "-std=c++17",
    "-DNDEBUG",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
    "-DPINOCCHIO_WITH_URDFDOM",
    "-DPINOCCHIO_WITH_HPP_FCL",
];

/// Libraries pin_bench links (from the wheel's cmeel prefix).
const LIBS: [&str; 3] = [
    "-lpinocchio_default",
    "-lpinocchio_parsers",
    "-lurdfdom_model",
];

fn proc_err(what: &str, detail: impl Into<String>) -> BenchError {
    BenchError::Process {
        what: what.into(),
        detail: detail.into(),
    }
}

/// Runs `cmd`, returning stdout; a non-zero exit is an error carrying stderr.
pub fn run_cmd(cmd: &mut Command, what: &str) -> Result<String, BenchError> {
    let out = cmd.output().map_err(|e| proc_err(what, e.to_string()))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: String = err
            .lines()
            .rev()
            .take(30)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n");
        return Err(proc_err(what, format!("{}: {}", out.status, tail.trim())));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The Python environment of the peers.
pub struct PyEnv {
    /// The venv's python.
    pub python: PathBuf,
    /// The cmeel prefix inside site-packages (include/, lib/).
    pub prefix: PathBuf,
}

/// Creates or reuses `target/pyenv` with [`PIP_PACKAGES`], and finds the cmeel prefix.
pub fn pyenv(root: &Path) -> Result<PyEnv, BenchError> {
    let env = root.join("target/pyenv");
    let py = env.join("bin/python");
    let probe = "import pinocchio, numpy, scipy, threadpoolctl, cmeel, sys; \
                 import importlib.metadata as m; [m.version(p) for p in ('cmeel-eigen', 'cmeel-urdfdom-headers')]";
    let ok = py.is_file()
        && Command::new(&py)
            .args(["-c", probe])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false);
    if !ok {
        eprintln!(
            "bench: preparing {} (pip install {})",
            env.display(),
            PIP_PACKAGES.join(" ")
        );
        if !py.is_file() {
            run_cmd(
                Command::new("python3").arg("-m").arg("venv").arg(&env),
                "python3 -m venv target/pyenv",
            )?;
        }
        run_cmd(
            Command::new(env.join("bin/pip"))
                .args(["install", "--quiet"])
                .args(PIP_PACKAGES),
            "pip install (target/pyenv)",
        )?;
    }
    let site = run_cmd(
        Command::new(&py).args([
            "-c",
            "import sysconfig; print(sysconfig.get_paths()['purelib'])",
        ]),
        "python sysconfig",
    )?;
    let prefix = PathBuf::from(site.trim()).join("cmeel.prefix");
    for sub in [
        "include/pinocchio",
        "include/eigen3",
        "include/urdfdom_headers",
        "lib",
    ] {
        if !prefix.join(sub).exists() {
            return Err(proc_err(
                "locating the cmeel prefix",
                format!("{} is missing", prefix.join(sub).display()),
            ));
        }
    }
    Ok(PyEnv { python: py, prefix })
}

/// Builds target/bench/pin_bench (only when the source or the flags changed: a build takes
/// several minutes on 2 cores). Returns the binary and the compile command line, with the venv written `$VENV` and the repository `<repo>`.
pub fn build_pin_bench(root: &Path, env: &PyEnv) -> Result<(PathBuf, String), BenchError> {
    let src = root.join("xtask/cpp/pin_bench.cpp");
    let dir = root.join("target/bench");
    std::fs::create_dir_all(&dir).map_err(|e| BenchError::Io(dir.clone(), e))?;
    let bin = dir.join("pin_bench");
    let p = &env.prefix;
    let inc = |s: &str| format!("-I{}", p.join(s).display());
    let lib = p.join("lib");
    let mut args: Vec<String> = CXX_FLAGS.iter().map(|s| s.to_string()).collect();
    args.extend([
        inc("include"),
        inc("include/eigen3"),
        inc("include/urdfdom_headers"),
        inc("include/urdfdom"),
    ]);
    args.push(src.display().to_string());
    args.extend(["-o".into(), bin.display().to_string()]);
    args.push(format!("-L{}", lib.display()));
    args.push(format!("-Wl,-rpath,{}", lib.display()));
    args.extend(LIBS.iter().map(|s| s.to_string()));
    let cmdline = format!("g++ {}", args.join(" "));
    let stamp = dir.join("pin_bench.cmd");
    let source = std::fs::read(&src).map_err(|e| BenchError::Io(src.clone(), e))?;
    let key = format!("{cmdline}\n{:016x}\n", fnv1a(&source));
    let fresh = bin.is_file()
        && std::fs::read_to_string(&stamp)
            .map(|s| s == key)
            .unwrap_or(false);
    if !fresh {
        eprintln!(
            "bench: compiling {} (g++ -O3; takes a few minutes)",
            src.display()
        );
        let t0 = Instant::now();
        run_cmd(Command::new("g++").args(&args), "g++ pin_bench.cpp")?;
        eprintln!("bench: compiled in {:.0} s", t0.elapsed().as_secs_f64());
        std::fs::write(&stamp, key).map_err(|e| BenchError::Io(stamp.clone(), e))?;
    }
    Ok((
        bin,
        cmdline
            .replace(&root.join("target/pyenv").display().to_string(), "$VENV")
            .replace(&root.display().to_string(), "<repo>"),
    ))
}

/// FNV-1a 64-bit hash (to notice a changed source).
fn fnv1a(b: &[u8]) -> u64 {
    b.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &x| {
        (h ^ x as u64).wrapping_mul(0x100_0000_01b3)
    })
}

fn csv(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// A payload for pin_bench: link name, mass, com (link frame), inertia about com (link axes).
pub struct PinPayload {
    /// The link (body) name.
    pub link: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: [f64; 3],
    /// Inertia about the centre of mass, link axes (kg·m²), row-major 3×3.
    pub inertia: [[f64; 3]; 3],
}

/// Runs pin_bench on `urdf` at state `s` (every row, every variant); returns its JSON.
pub fn run_pin_bench(
    bin: &Path,
    urdf: &Path,
    joints: &[String],
    s: &State,
    payload: Option<&PinPayload>,
    plan: Plan,
) -> Result<Value, BenchError> {
    let mut c = Command::new(bin);
    c.arg("--urdf")
        .arg(urdf)
        .args(["--ee", "ee", "--joints", &joints.join(",")]);
    c.args([
        "--q",
        &csv(&s.q),
        "--qd",
        &csv(&s.qd),
        "--tau",
        &csv(&s.tau),
        "--qdd",
        &csv(&s.qdd),
    ]);
    let base: Vec<f64> = s.pos.iter().chain(s.quat_wxyz.iter()).copied().collect();
    c.args(["--base", &csv(&base)]);
    if let Some(p) = payload {
        let i = p.inertia;
        let v = [
            p.mass, p.com[0], p.com[1], p.com[2], i[0][0], i[0][1], i[0][2], i[1][1], i[1][2],
            i[2][2],
        ];
        c.args(["--payload", &format!("{},{}", p.link, csv(&v))]);
    }
    c.args([
        "--min-batch-ms",
        &format!("{}", plan.min_batch_s * 1e3),
        "--batches",
        &plan.batches.to_string(),
    ]);
    let out = run_cmd(&mut c, "pin_bench")?;
    serde_json::from_str(&out).map_err(|e| BenchError::Output {
        what: "pin_bench".into(),
        detail: e.to_string(),
    })
}

fn mat_json(m: &Mat<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!((0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>()))
            .collect(),
    )
}

/// Runs bench_scipy.py on the CARE problems and the Lyapunov problem `(A_c, Q)`; returns its
/// JSON. OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE are removed from this subprocess only (they
/// slow a current numpy's OpenBLAS, see the environment notes).
pub fn run_scipy(
    root: &Path,
    env: &PyEnv,
    plan: Plan,
    care: &[&CareProblem],
    lyap: (&Mat<f64>, &Mat<f64>),
) -> Result<Value, BenchError> {
    let req = json!({
        "min_batch_ms": plan.min_batch_s * 1e3,
        "batches": plan.batches,
        "care": care.iter().map(|p| json!({
            "name": p.name, "a": mat_json(&p.a), "b": mat_json(&p.b), "q": mat_json(&p.q), "r": mat_json(&p.r),
        })).collect::<Vec<_>>(),
        "lyap": [{"name": "lyap14", "a": mat_json(lyap.0), "q": mat_json(lyap.1)}],
    });
    let dir = root.join("target/bench");
    std::fs::create_dir_all(&dir).map_err(|e| BenchError::Io(dir.clone(), e))?;
    let path = dir.join("scipy_request.json");
    std::fs::write(&path, req.to_string()).map_err(|e| BenchError::Io(path.clone(), e))?;
    let out = run_cmd(
        Command::new(&env.python)
            .arg(root.join("xtask/py/bench_scipy.py"))
            .arg(&path)
            .env_remove("OPENBLAS_CORETYPE")
            .env_remove("OPENBLAS_L2_SIZE"),
        "xtask/py/bench_scipy.py",
    )?;
    serde_json::from_str(&out).map_err(|e| BenchError::Output {
        what: "bench_scipy.py".into(),
        detail: e.to_string(),
    })
}
