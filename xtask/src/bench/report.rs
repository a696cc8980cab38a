//! Output of `cargo xtask bench`: the text table printed on stdout, the scaling rows, the
//! fitted exponents, the SVG plots and the generated `performance.md`.

use super::timing::{Stats, loglog_slope};
use ffsm_report::svg::{LinePlot, Series, Style};
use serde_json::{Value, json};
use std::fmt::Write;

/// One random chain of the joint-count scaling run.
pub struct ChainRow {
    /// Number of joints.
    pub n: usize,
    /// ffsm free_floating_terms.
    pub bundle: Stats,
    /// ffsm ABA.
    pub aba: Stats,
    /// Pinocchio bundle (with --peers).
    pub pin_bundle: Option<Stats>,
    /// Pinocchio ABA (with --peers).
    pub pin_aba: Option<Stats>,
}

/// One random CARE of the state-size scaling run.
pub struct CareRow {
    /// State size.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// ffsm care.
    pub ours: Stats,
    /// ffsm relative residual.
    pub residual: f64,
    /// SciPy solve_continuous_are (with --peers).
    pub scipy: Option<Stats>,
    /// SciPy's relative residual.
    pub scipy_residual: Option<f64>,
    /// SciPy's error, if it failed.
    pub scipy_error: Option<String>,
}

/// A fitted exponent: series name, size range used, exponent.
pub struct Fit {
    /// Series.
    pub name: String,
    /// Smallest size in the fit.
    pub from: usize,
    /// Largest size in the fit.
    pub to: usize,
    /// Least-squares slope of ln t against ln n.
    pub exponent: Option<f64>,
}

fn fit_of(name: &str, pts: &[(usize, Option<Stats>)], from: usize) -> Option<Fit> {
    let sel: Vec<(f64, f64)> = pts
        .iter()
        .filter(|(n, _)| *n >= from)
        .filter_map(|(n, s)| s.map(|s| (*n as f64, s.median_ns)))
        .collect();
    if sel.len() < 2 {
        return None;
    }
    let ns: Vec<usize> = pts
        .iter()
        .filter(|(n, s)| *n >= from && s.is_some())
        .map(|(n, _)| *n)
        .collect();
    Some(Fit {
        name: name.into(),
        from: ns.first().copied().unwrap_or(0),
        to: ns.last().copied().unwrap_or(0),
        exponent: loglog_slope(&sel),
    })
}

/// Exponents over the full range and over the upper part (chains n ≥ 8, CARE n ≥ 20), where
/// the fixed per-call overhead (the 6-DOF base, allocation-free setup) weighs less.
pub fn fits(chains: &[ChainRow], cares: &[CareRow]) -> Vec<Fit> {
    let mut out = Vec::new();
    type Pick = fn(&ChainRow) -> Option<Stats>;
    let series: [(&str, Pick); 4] = [
        ("ffsm bundle", |r| Some(r.bundle)),
        ("ffsm ABA", |r| Some(r.aba)),
        ("Pinocchio bundle", |r| r.pin_bundle),
        ("Pinocchio ABA", |r| r.pin_aba),
    ];
    for (name, f) in series {
        let pts: Vec<(usize, Option<Stats>)> = chains.iter().map(|r| (r.n, f(r))).collect();
        out.extend(fit_of(name, &pts, 0));
        out.extend(fit_of(name, &pts, 8));
    }
    let ours: Vec<(usize, Option<Stats>)> = cares.iter().map(|r| (r.n, Some(r.ours))).collect();
    let sc: Vec<(usize, Option<Stats>)> = cares.iter().map(|r| (r.n, r.scipy)).collect();
    for (name, pts) in [("ffsm care", &ours), ("SciPy solve_continuous_are", &sc)] {
        out.extend(fit_of(name, pts, 0));
        out.extend(fit_of(name, pts, 20));
    }
    out
}

fn sj(s: Option<Stats>) -> Value {
    s.map_or(Value::Null, |s| json!(s.median_ns))
}

/// The `scaling` object of bench.json.
pub fn scaling_json(chains: &[ChainRow], cares: &[CareRow], fits: &[Fit]) -> Value {
    json!({
        "chains": chains.iter().map(|r| json!({
            "n": r.n, "bundle_ns": r.bundle.median_ns, "aba_ns": r.aba.median_ns,
            "bundle_mad_ns": r.bundle.mad_ns, "aba_mad_ns": r.aba.mad_ns,
            "pinocchio_bundle_ns": sj(r.pin_bundle), "pinocchio_aba_ns": sj(r.pin_aba),
        })).collect::<Vec<_>>(),
        "care": cares.iter().map(|r| json!({
            "n": r.n, "m": r.m, "care_ns": r.ours.median_ns, "care_mad_ns": r.ours.mad_ns,
            "relative_residual": r.residual, "scipy_care_ns": sj(r.scipy),
            "scipy_relative_residual": r.scipy_residual, "scipy_error": r.scipy_error,
        })).collect::<Vec<_>>(),
        "fitted_exponents": fits.iter().map(|f| json!({
            "series": f.name, "from_n": f.from, "to_n": f.to, "exponent": f.exponent,
        })).collect::<Vec<_>>(),
    })
}

/// One line of a bench plot: legend, (x, y) points, dashed (the peers).
type Line<'a> = (&'a str, Vec<(f64, f64)>, bool);

/// A log-log plot with point markers ([`Style::log_log`]) of `series`.
fn loglog(title: &str, x_label: &str, y_label: &str, series: Vec<Line<'_>>) -> String {
    LinePlot {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        series: series
            .into_iter()
            .map(|(name, points, dashed)| Series {
                name: name.into(),
                x: points.iter().map(|p| p.0).collect(),
                y: points.iter().map(|p| p.1).collect(),
                dashed,
            })
            .collect(),
    }
    .to_svg_styled(&Style::log_log())
}

/// The two plots: time against joints (chains) and CARE time against state size.
pub fn plots(chains: &[ChainRow], cares: &[CareRow]) -> (String, String) {
    let pick = |f: &dyn Fn(&ChainRow) -> Option<Stats>| -> Vec<(f64, f64)> {
        chains
            .iter()
            .filter_map(|r| f(r).map(|s| (r.n as f64, s.median_ns)))
            .collect()
    };
    let mut cs = vec![
        ("ffsm bundle", pick(&|r| Some(r.bundle)), false),
        ("ffsm ABA", pick(&|r| Some(r.aba)), false),
    ];
    if chains.iter().any(|r| r.pin_bundle.is_some()) {
        cs.push(("Pinocchio bundle", pick(&|r| r.pin_bundle), true));
        cs.push(("Pinocchio ABA", pick(&|r| r.pin_aba), true));
    }
    let a = loglog(
        "Free-floating dynamics vs joints (random chains)",
        "joints n",
        "time per call (ns)",
        cs,
    );
    let mut ks = vec![(
        "ffsm care",
        cares
            .iter()
            .map(|r| (r.n as f64, r.ours.median_ns))
            .collect(),
        false,
    )];
    if cares.iter().any(|r| r.scipy.is_some()) {
        ks.push((
            "SciPy CARE",
            cares
                .iter()
                .filter_map(|r| r.scipy.map(|s| (r.n as f64, s.median_ns)))
                .collect(),
            true,
        ));
    }
    let b = loglog(
        "CARE vs state size (random, m = n/2)",
        "state size n",
        "time per solve (ns)",
        ks,
    );
    (a, b)
}

fn t(ns: f64) -> String {
    if ns < 1e4 {
        format!("{:.0} ns", ns)
    } else if ns < 1e7 {
        format!("{:.1} µs", ns / 1e3)
    } else {
        format!("{:.2} ms", ns / 1e6)
    }
}

fn spread(s: &Stats) -> String {
    format!("[{} – {}] MAD {}", t(s.p10_ns), t(s.p90_ns), t(s.mad_ns))
}

fn opt_t(s: Option<Stats>) -> String {
    s.map_or("-".into(), |s| t(s.median_ns))
}

/// The human-readable report (stdout, and the body of performance.md).
pub fn table(
    j: &Value,
    figures: &[(&str, Stats)],
    goals: &[(&str, Option<f64>, Option<f64>, f64)],
    others: &[(&str, Option<f64>)],
    chains: &[ChainRow],
    cares: &[CareRow],
    fits: &[Fit],
) -> String {
    let m = &j["meta"];
    let p = &j["peers"];
    let mut s = String::new();
    let _ = writeln!(s, "== cargo xtask bench ==");
    let _ = writeln!(s, "command : {}", m["command"].as_str().unwrap_or(""));
    let _ = writeln!(s, "date    : {} UTC", m["date_utc"].as_str().unwrap_or(""));
    let _ = writeln!(
        s,
        "cpu     : {} ({} logical CPUs, {} available)",
        m["cpu"].as_str().unwrap_or(""),
        m["logical_cpus"],
        m["available_parallelism"]
    );
    let dirty = match m["git_dirty"].as_bool() {
        Some(true) => " (dirty: uncommitted changes)",
        Some(false) => " (clean)",
        None => " (dirty state unknown)",
    };
    let _ = writeln!(
        s,
        "git     : {}{dirty}",
        m["git_rev"].as_str().unwrap_or("")
    );
    let la = |k: &str| m[k].as_f64().map_or("?".into(), |v| format!("{v:.2}"));
    let _ = writeln!(
        s,
        "load    : 1-min load average {} at start, {} at end (above the CPU count, other work shares the cores: read the p10 figures too)",
        la("loadavg_start"),
        la("loadavg_end")
    );
    if let Some(info) = p.get("info") {
        let _ = writeln!(
            s,
            "peers   : Pinocchio {} C++ (g++ -O3, baseline x86-64), SciPy {} / numpy {}; BLAS {}",
            info["pinocchio_version"].as_str().unwrap_or("?"),
            info["scipy_version"].as_str().unwrap_or("?"),
            info["numpy_version"].as_str().unwrap_or("?"),
            blas_summary(&info["blas"])
        );
        let _ = writeln!(
            s,
            "          ffsm and Pinocchio agree on H*, c*, J_float to {:.1e} (ffsm7), {:.1e} (chains), max rel.",
            info["agreement_ffsm7_max_rel"].as_f64().unwrap_or(f64::NAN),
            info["agreement_chains_max_rel"]
                .as_f64()
                .unwrap_or(f64::NAN)
        );
    } else {
        let _ = writeln!(s, "peers   : not run (pass --peers)");
    }
    let stats = &j["stats"];
    let _ = stats;
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "-- ffsm7 + payload (n = 7, free-floating), random state; median [p10 – p90] MAD --"
    );
    let peer_of = |k: &str| -> Option<f64> {
        let key = match k {
            "free_floating_bundle_ns" => "pinocchio_bundle_ns",
            "aba_ns" => "pinocchio_aba_ns",
            "crba_ns" => "pinocchio_crba_ns",
            "rnea_ns" => "pinocchio_rnea_ns",
            "nonlinear_effects_ns" => "pinocchio_nonlinear_effects_ns",
            "care14_ns" | "care14_with_sep_ns" | "care14_in_place_ns" => "scipy_care14_ns",
            "lyap14_full_ns" | "lyap14_prepared_ns" => "scipy_lyap14_ns",
            _ => return None,
        };
        p.get(key).and_then(Value::as_f64)
    };
    let _ = writeln!(
        s,
        "{:<32} {:>10}  {:<40} {:>10} {:>8}",
        "figure", "ffsm", "spread", "peer", "ratio"
    );
    for (k, st) in figures {
        let peer = peer_of(k);
        let _ = writeln!(
            s,
            "{:<32} {:>10}  {:<40} {:>10} {:>8}",
            k,
            t(st.median_ns),
            spread(st),
            peer.map_or("-".into(), t),
            peer.map_or("-".into(), |pv| format!("{:.3}", st.median_ns / pv))
        );
    }
    let _ = writeln!(
        s,
        "care14 relative residual {:.2e} (SciPy {}); lyap14 relative residual {:.2e} (SciPy {})",
        j["care14_relative_residual"].as_f64().unwrap_or(f64::NAN),
        p.get("scipy_care14_relative_residual")
            .and_then(Value::as_f64)
            .map_or("-".into(), |v| format!("{v:.2e}")),
        j["lyap14_relative_residual"].as_f64().unwrap_or(f64::NAN),
        p.get("scipy_lyap14_relative_residual")
            .and_then(Value::as_f64)
            .map_or("-".into(), |v| format!("{v:.2e}")),
    );
    if let Some(v) = p
        .get("scipy_care14_default_threads_ns")
        .and_then(Value::as_f64)
    {
        let _ = writeln!(
            s,
            "SciPy figures use 1 BLAS thread (as ffsm); SciPy care14 with BLAS's default threads: {}",
            t(v)
        );
    }
    if let Some(e) = p.get("scipy_care14_error").and_then(Value::as_str) {
        let _ = writeln!(s, "SciPy failed on care14: {e}");
    }
    let _ = writeln!(
        s,
        "reproduce_wall_s {:.3} s  ({})",
        j["reproduce_wall_s"].as_f64().unwrap_or(f64::NAN),
        j["reproduce_note"].as_str().unwrap_or("")
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "-- ratios against the goals (smaller is faster) --");
    let rounds = j["ratios"][0]["rounds"].as_u64().unwrap_or(1);
    let _ = writeln!(
        s,
        "(each ratio: the median over {rounds} round(s), each round timing ffsm and then the peer back to back; worst = the largest round)"
    );
    let _ = writeln!(s, "{:<36} {:>8} {:>9}   goal", "ratio", "median", "worst");
    for (name, v, v10, goal) in goals {
        let verdict = match v {
            Some(v) if *v <= *goal => "PASS",
            Some(_) => "MISS",
            None => "not measured (needs --peers)",
        };
        let _ = writeln!(
            s,
            "{:<36} {:>8} {:>9}   <= {:<5} {verdict}",
            name,
            v.map_or("-".into(), |v| format!("{v:.3}")),
            v10.map_or("-".into(), |v| format!("{v:.3}")),
            goal
        );
    }
    for (name, v) in others {
        let _ = writeln!(
            s,
            "{:<36} {:>8}   (no goal)",
            name,
            v.map_or("-".into(), |v| format!("{v:.3}"))
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "-- scaling: random chains, free-flyer root (median per call) --"
    );
    let _ = writeln!(
        s,
        "{:>4} {:>11} {:>11} {:>11} {:>11} {:>8} {:>8}",
        "n", "ffsm bundle", "pin bundle", "ffsm ABA", "pin ABA", "b ratio", "a ratio"
    );
    for r in chains {
        let rat = |a: Stats, b: Option<Stats>| {
            b.map_or("-".into(), |b| format!("{:.3}", a.median_ns / b.median_ns))
        };
        let _ = writeln!(
            s,
            "{:>4} {:>11} {:>11} {:>11} {:>11} {:>8} {:>8}",
            r.n,
            t(r.bundle.median_ns),
            opt_t(r.pin_bundle),
            t(r.aba.median_ns),
            opt_t(r.pin_aba),
            rat(r.bundle, r.pin_bundle),
            rat(r.aba, r.pin_aba)
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "-- scaling: CARE, random A, B (m = n/2), Q = C'C + 0.01 I, R = I --"
    );
    let _ = writeln!(
        s,
        "{:>4} {:>4} {:>11} {:>10} {:>11} {:>10} {:>8}",
        "n", "m", "ffsm care", "residual", "SciPy", "residual", "ratio"
    );
    for r in cares {
        let _ = writeln!(
            s,
            "{:>4} {:>4} {:>11} {:>10.1e} {:>11} {:>10} {:>8}",
            r.n,
            r.m,
            t(r.ours.median_ns),
            r.residual,
            r.scipy_error
                .as_ref()
                .map_or(opt_t(r.scipy), |_| "failed".into()),
            r.scipy_residual.map_or("-".into(), |v| format!("{v:.1e}")),
            r.scipy.map_or("-".into(), |sc| format!(
                "{:.3}",
                r.ours.median_ns / sc.median_ns
            ))
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "-- fitted exponents k of t ~ n^k (least squares on log-log) --"
    );
    for f in fits {
        let _ = writeln!(
            s,
            "{:<28} n = {:>3} .. {:<3}  k = {}",
            f.name,
            f.from,
            f.to,
            f.exponent.map_or("-".into(), |k| format!("{k:.2}"))
        );
    }
    s
}

fn blas_summary(b: &Value) -> String {
    b.as_array()
        .map(|a| {
            a.iter()
                .map(|i| {
                    format!(
                        "{} {} kernel {} ({} threads)",
                        i["internal_api"].as_str().unwrap_or("?"),
                        i["version"].as_str().unwrap_or("?"),
                        i["architecture"].as_str().unwrap_or("?"),
                        i["num_threads"]
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        })
        .unwrap_or_else(|| "?".into())
}

const EXPLAIN: &str = r#"## How the costs grow

- **ABA and RNEA are O(n)**: one outward and one inward pass over the bodies, a fixed
  amount of 6-D algebra per joint (Featherstone 2008, Tables 5.1 and 7.1). On short chains
  the free-flyer root (a 6-DOF articulated inertia to invert) and the call overhead are a
  large share, so the fitted exponent over the whole range is below 1; it approaches 1 as n
  grows.
- **The bundle is O(n²)**: CRBA fills the n×n joint-space inertia (O(n·d) for depth d, and a
  serial chain has d = n), H* = H_m + H_bmᵀJ_bm is a 6·n² product, and the Jacobians are
  6×n. On ffsm7-sized arms its O(n) parts (kinematics, RNEA) still dominate, so the
  exponent fitted over the range lies between 1 and 2.
- **CARE is O(n³)**: by default the structure-preserving doubling on n×n matrices (per
  doubling step one LU solve with 2n right-hand sides and six products; six steps on the
  FFSM problem), one Newton–Kleinman step (a squared Smith iteration, products again) and
  the closed-loop eigenvalues (Hessenberg reduction and QR sweeps) are all cubic, as is the
  ordered Schur method on the 2n×2n Hamiltonian that is the fallback. For small n the fixed
  costs (balancing, condition estimates, allocation) flatten the curve.
- **Lyapunov with a prepared factorization is O(n³)** too but without the Schur form: two
  n×n changes of basis and a triangular Sylvester solve.

The fitted exponents above are least-squares slopes of log t against log n, over the whole
range and over the upper part (chains n ≥ 8, CARE n ≥ 20).
"#;

/// The generated docs/performance.md: what was run, the real output, the plots, and the
/// explanation of the cost growth.
pub fn markdown(j: &Value, table: &str) -> String {
    let m = &j["meta"];
    let mut s = String::new();
    let _ = writeln!(s, "# Performance\n");
    let _ = writeln!(
        s,
        "Generated by `{}` on {} UTC, {} ({} logical CPUs), git {}{}. \
         Re-run it to refresh this page (`--docs` writes it); other work on the solvers changes these numbers.\n",
        m["command"].as_str().unwrap_or(""),
        m["date_utc"].as_str().unwrap_or(""),
        m["cpu"].as_str().unwrap_or(""),
        m["logical_cpus"],
        m["git_rev"].as_str().unwrap_or(""),
        if m["git_dirty"].as_bool() == Some(true) {
            " (with uncommitted changes)"
        } else {
            ""
        }
    );
    s.push_str(
        "Every figure is the median per-call time over ≥ 15 batches (31 without `--quick`), each batch \
         sized to last ≥ 1 ms (2 ms without `--quick`), with the 10 % and 90 % quantiles and the median \
         absolute deviation. The machine is shared (2 cores): the p90 column shows interference, the \
         median and MAD are the robust figures. Peers are measured in the same run on the same machine; \
         a ratio below 1 means ffsm is faster. The goal ratios are medians over paired rounds (ffsm, then \
         the peer, back to back), because the machine's speed drifts between the phases of a run.\n\n",
    );
    s.push_str("What is timed:\n\n");
    s.push_str(
        "- `free_floating_bundle_ns`: `ffsm_dynamics::free_floating_terms` on robots/ffsm7.urdf with the payload \
         at a seeded random state (CRBA, J_bm, H*, RNEA at the momentum-consistent base twist, c*, end-effector \
         Jacobian, J_float; it also returns centre of mass, momentum and kinetic energy). Pinocchio's bundle \
         (xtask/cpp/pin_bench.cpp) does `crba`, symmetrization, J_bm = −H_b⁻¹H_bm (6×6 LLT), H*, the zero-momentum \
         base twist, `rnea` at it, c*, `computeFrameJacobian` (LOCAL_WORLD_ALIGNED) and J_float. Before timing, \
         xtask checks that both return the same H*, c*, J_float.\n\
         - `aba_ns`, `crba_ns`, `rnea_ns`, `nonlinear_effects_ns`: floating-base algorithms at the same state \
         (zero-momentum base twist; Pinocchio with a free-flyer root, gravity zero).\n\
         - `care14_ns`: `ffsm_riccati::care` (default options) on the 14-state SDRE problem at q_ini: \
         A = [[0, I₇], [0, 0]], B = [0; H*⁻¹], Q = diag(1e10 I₇, 1e8 I₇), R = I₇; SciPy's \
         `solve_continuous_are` on the identical matrices (passed as JSON). `care14_with_sep_ns`: the same \
         with `estimate_sep: true` (the separation estimate, off by default: the full closed-loop Schur form \
         and one more Lyapunov solve). `care14_in_place_ns`: `care_in_place` with one caller-owned \
         `CareWorkspace` held across calls, the exact SDRE's per-step path (`care` allocates a workspace per call).\n\
         - `lyap14_prepared_ns`: `LyapunovFactor::solve_into` on the CARE14 closed loop (factorization prepared \
         once); `lyap14_full_ns`: `lyapunov` including the Schur form, the like-for-like figure for SciPy's \
         `solve_continuous_lyapunov`.\n\
         - `sdre_taylor_step_ns` (order 1, general expansion), `sdre_taylor_separable_step_ns` (eq. 22) and \
         `sdre_exact_step_ns` (`PointwiseSdre`, warm-started): one `SdreGain::regulate` call on the ffsm7 arm, \
         dynamics evaluation included, walking a path of states near q_ini (as crates/ffsm-sdre/benches/step.rs).\n\
         - `planner_exact_step_ns`, `planner_taylor_step_ns`: the controller `ffsm plan` runs (`SdreController`, \
         exact pointwise and Taylor order 1 with the planner's re-centring), timed inside closed-loop runs of the \
         paper scenario (desired path, one iteration, 13 001 steps): its `Controller::control` wall time per step, \
         gain update, feed-forward lookup and law; statistics over 3 runs.\n\
         - `reproduce_wall_s`: wall time of `xtask reproduce` run as a subprocess.\n\n",
    );
    s.push_str("## Output of the run\n\n```text\n");
    s.push_str(table);
    s.push_str("```\n\n");
    s.push_str("## Plots\n\n![time against joints](img/bench_chains.svg)\n\n![CARE time against state size](img/bench_care.svg)\n\n");
    s.push_str(EXPLAIN);
    if let Some(info) = j["peers"].get("info") {
        let _ = writeln!(
            s,
            "\n## How the peers were built\n\n- Pinocchio: the `pin` wheel in target/pyenv (pip: {}), C++ compiled by xtask as (`$VENV` = target/pyenv, `<repo>` = the repository)\n  `{}`.\n  `-march=native` is not used: it breaks the ABI with the wheel's baseline-x86-64 libraries (segfaults).\n- SciPy: `xtask/py/bench_scipy.py` in the same venv, with OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE removed from\n  its environment (they slow a current numpy's OpenBLAS) and BLAS limited to one thread (threadpoolctl), as ffsm's
  solvers are single-threaded; BLAS as reported by threadpoolctl: {}.",
            super::peers::PIP_PACKAGES.join(" "),
            info["pin_bench_compile"].as_str().unwrap_or(""),
            blas_summary(&info["blas"])
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(ns: f64) -> Stats {
        Stats {
            median_ns: ns,
            p10_ns: ns,
            p90_ns: ns,
            mad_ns: 0.0,
            batch: 1,
            batches: 1,
        }
    }

    /// Chain and CARE rows shaped like a `--peers` run: two joint counts, three state sizes.
    fn rows() -> (Vec<ChainRow>, Vec<CareRow>) {
        let chains = [
            (2, 536.0, 525.0, 2046.0, 1447.0),
            (30, 11_600.0, 3437.0, 24_600.0, 16_100.0),
        ]
        .map(|(n, b, a, pb, pa)| ChainRow {
            n,
            bundle: stats(b),
            aba: stats(a),
            pin_bundle: Some(stats(pb)),
            pin_aba: Some(stats(pa)),
        });
        let cares = [
            (4, 5172.0, 642_500.0),
            (14, 37_500.0, 1_436_300.0),
            (100, 8.9e6, 6.643e7),
        ]
        .map(|(n, ours, scipy)| CareRow {
            n,
            m: n / 2,
            ours: stats(ours),
            residual: 1e-15,
            scipy: Some(stats(scipy)),
            scipy_residual: Some(1e-15),
            scipy_error: None,
        });
        (chains.into(), cares.into())
    }

    #[test]
    fn plots_are_log_log_with_a_line_and_markers_per_series() {
        let (chains, cares) = rows();
        let (a, b) = plots(&chains, &cares);
        // chains: four series of two points; ns from 525 to 24 600 (under three decades), so
        // the y axis runs 500 .. 50 000 labelled at 1-2-5
        assert_eq!(a.matches("<polyline").count(), 4);
        assert_eq!(a.matches("<circle").count(), 8);
        assert_eq!(a.matches("stroke-dasharray").count(), 2 * 2);
        for l in ["500", "1000", "2000", "5000", "10000", "20000", "50000"] {
            assert!(
                a.contains(&format!(r#"text-anchor="end">{l}</text>"#)),
                "{l}"
            );
        }
        // CARE: 5172 ns .. 66 ms, over four decades: labels at decades 1e3 .. 1e8 only
        assert_eq!(b.matches("<polyline").count(), 2);
        assert_eq!(b.matches("<circle").count(), 6);
        for l in ["1000", "10000", "1e5", "1e6", "1e7", "1e8"] {
            assert!(
                b.contains(&format!(r#"text-anchor="end">{l}</text>"#)),
                "{l}"
            );
        }
        assert!(!b.contains(r#"text-anchor="end">5e5</text>"#));
        assert!(b.contains(">SciPy CARE<") && b.contains(">state size n<"));
    }
}
