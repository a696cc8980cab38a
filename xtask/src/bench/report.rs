//! Output of `cargo xtask bench`: the text table printed on stdout, the scaling rows, the
//! fitted exponents, the SVG plots and the generated `performance.md`.

use super::timing::{Stats, loglog_slope};
use ffsm_report::svg::{LinePlot, Series, Style};
use serde_json::{Value, json};
use std::fmt::Write;

/// The algorithms of the joint-count scaling study, in table order: JSON key stem, label,
/// and whether it is drawn in the derivatives plot (else in the dynamics plot).
pub const CHAIN_ALGOS: [(&str, &str, bool); 6] = [
    ("bundle", "bundle", false),
    ("aba", "ABA", false),
    ("crba", "CRBA", false),
    ("rnea", "RNEA", false),
    ("rnea_derivatives", "RNEA derivatives", true),
    ("aba_derivatives", "ABA derivatives", true),
];

/// The goal of every chain-length ratio ffsm / Pinocchio of the scaling study.
pub const CHAIN_GOAL: f64 = 0.5;

/// One random chain of the joint-count scaling run.
pub struct ChainRow {
    /// Number of joints.
    pub n: usize,
    /// ffsm, per [`CHAIN_ALGOS`] (the round with the median time).
    pub ours: [Stats; 6],
    /// Pinocchio (with --peers), per [`CHAIN_ALGOS`]: its fastest variant and that variant's
    /// label (the convention, or which ABA-derivatives entry point), the round with the median
    /// time.
    pub pin: [Option<(Stats, String)>; 6],
    /// ffsm / Pinocchio per [`CHAIN_ALGOS`]: the median over the paired rounds.
    pub ratios: [Option<f64>; 6],
    /// Paired rounds (ffsm then Pinocchio back to back); 0 without peers.
    pub rounds: usize,
}

/// The middle element of `v` by `key` (the lower one of an even count).
fn middle<T: Clone>(mut v: Vec<T>, key: impl Fn(&T) -> f64) -> Option<T> {
    v.sort_by(|a, b| key(a).total_cmp(&key(b)));
    let k = v.len().checked_sub(1)? / 2;
    v.get(k).cloned()
}

impl ChainRow {
    /// The row of `n` joints from paired rounds: `ours[r]` and `pin[r]` timed back to back
    /// (`pin` empty without peers; `ours` non-empty).
    pub fn from_rounds(
        n: usize,
        ours: &[[Stats; 6]],
        pin: &[[Option<(Stats, String)>; 6]],
    ) -> ChainRow {
        // never used: `ours` has at least one round
        let missing = Stats {
            median_ns: f64::NAN,
            p10_ns: f64::NAN,
            p90_ns: f64::NAN,
            mad_ns: f64::NAN,
            batch: 0,
            batches: 0,
        };
        let k6 = [0usize, 1, 2, 3, 4, 5];
        ChainRow {
            n,
            ours: k6.map(|k| {
                middle(ours.iter().map(|r| r[k]).collect(), |s| s.median_ns).unwrap_or(missing)
            }),
            pin: k6.map(|k| {
                middle(pin.iter().filter_map(|r| r[k].clone()).collect(), |p| {
                    p.0.median_ns
                })
            }),
            ratios: k6.map(|k| {
                let mut v: Vec<f64> = ours
                    .iter()
                    .zip(pin)
                    .filter_map(|(o, p)| p[k].as_ref().map(|p| o[k].median_ns / p.0.median_ns))
                    .collect();
                v.sort_by(f64::total_cmp);
                let h = v.len() / 2;
                match v.len() {
                    0 => None,
                    l if l % 2 == 1 => Some(v[h]),
                    _ => Some(0.5 * (v[h - 1] + v[h])),
                }
            }),
            rounds: ours.len().min(pin.len()),
        }
    }

    /// ffsm / Pinocchio of algorithm `k` (index into [`CHAIN_ALGOS`]), the median over the
    /// paired rounds.
    pub fn ratio(&self, k: usize) -> Option<f64> {
        self.ratios[k]
    }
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
    /// Fitted over the upper part of the range only.
    pub upper: bool,
}

fn fit_of(name: &str, pts: &[(usize, Option<Stats>)], from: usize) -> Option<Fit> {
    let upper = from > 0;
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
        upper,
    })
}

/// Exponents over the full range and over the upper part (chains n ≥ 8, CARE n ≥ 20), where
/// the fixed per-call overhead (the 6-DOF base, allocation-free setup) weighs less.
pub fn fits(chains: &[ChainRow], cares: &[CareRow]) -> Vec<Fit> {
    let mut out = Vec::new();
    for (k, (_, label, _)) in CHAIN_ALGOS.iter().enumerate() {
        let ours: Vec<(usize, Option<Stats>)> =
            chains.iter().map(|r| (r.n, Some(r.ours[k]))).collect();
        let pin: Vec<(usize, Option<Stats>)> = chains
            .iter()
            .map(|r| (r.n, r.pin[k].as_ref().map(|p| p.0)))
            .collect();
        for (name, pts) in [
            (format!("ffsm {label}"), &ours),
            (format!("Pinocchio {label}"), &pin),
        ] {
            out.extend(fit_of(&name, pts, 0));
            out.extend(fit_of(&name, pts, 8));
        }
    }
    let ours: Vec<(usize, Option<Stats>)> = cares.iter().map(|r| (r.n, Some(r.ours))).collect();
    let sc: Vec<(usize, Option<Stats>)> = cares.iter().map(|r| (r.n, r.scipy)).collect();
    for (name, pts) in [("ffsm care", &ours), ("SciPy solve_continuous_are", &sc)] {
        out.extend(fit_of(name, pts, 0));
        out.extend(fit_of(name, pts, 20));
    }
    out
}

/// The largest ffsm / Pinocchio ratio of algorithm `k` over the chains: (n, ratio).
pub fn chain_worst(chains: &[ChainRow], k: usize) -> Option<(usize, f64)> {
    chains
        .iter()
        .filter_map(|r| r.ratio(k).map(|v| (r.n, v)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

fn sj(s: Option<Stats>) -> Value {
    s.map_or(Value::Null, |s| json!(s.median_ns))
}

/// The `scaling` object of bench.json.
pub fn scaling_json(chains: &[ChainRow], cares: &[CareRow], fits: &[Fit]) -> Value {
    json!({
        "chains": chains.iter().map(|r| {
            let mut o = serde_json::Map::new();
            o.insert("n".into(), json!(r.n));
            o.insert("paired_rounds".into(), json!(r.rounds));
            for (k, (key, _, _)) in CHAIN_ALGOS.iter().enumerate() {
                o.insert(format!("{key}_ns"), json!(r.ours[k].median_ns));
                o.insert(format!("{key}_mad_ns"), json!(r.ours[k].mad_ns));
                o.insert(format!("pinocchio_{key}_ns"), sj(r.pin[k].as_ref().map(|p| p.0)));
                o.insert(
                    format!("pinocchio_{key}_variant"),
                    r.pin[k].as_ref().map_or(Value::Null, |p| json!(p.1)),
                );
                o.insert(format!("{key}_over_pinocchio"), json!(r.ratio(k)));
            }
            Value::Object(o)
        }).collect::<Vec<_>>(),
        "chain_goals": CHAIN_ALGOS.iter().enumerate().map(|(k, (key, _, _))| {
            let worst = chain_worst(chains, k);
            json!({
                "algorithm": key, "goal_max": CHAIN_GOAL,
                "worst_ratio": worst.map(|w| w.1), "worst_n": worst.map(|w| w.0),
                "lengths_meeting_goal": chains.iter().filter(|r| r.ratio(k).is_some_and(|v| v <= CHAIN_GOAL)).count(),
                "lengths_measured": chains.iter().filter(|r| r.ratio(k).is_some()).count(),
            })
        }).collect::<Vec<_>>(),
        "care": cares.iter().map(|r| json!({
            "n": r.n, "m": r.m, "care_ns": r.ours.median_ns, "care_mad_ns": r.ours.mad_ns,
            "relative_residual": r.residual, "scipy_care_ns": sj(r.scipy),
            "scipy_relative_residual": r.scipy_residual, "scipy_error": r.scipy_error,
        })).collect::<Vec<_>>(),
        "fitted_exponents": fits.iter().map(|f| json!({
            "series": f.name, "from_n": f.from, "to_n": f.to, "exponent": f.exponent,
            "range": if f.upper { "upper" } else { "all" },
        })).collect::<Vec<_>>(),
    })
}

/// One line of a bench plot: legend, (x, y) points, dashed (the peers).
type Line<'a> = (&'a str, Vec<(f64, f64)>, bool);

/// [`Line`] with an owned legend.
type OwnedLine = (String, Vec<(f64, f64)>, bool);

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

/// The three plots: the dynamics and the derivatives against joints (chains), and CARE time
/// against state size.
pub fn plots(chains: &[ChainRow], cares: &[CareRow]) -> (String, String, String) {
    let peers = chains.iter().any(|r| r.pin.iter().any(Option::is_some));
    let chain_plot = |derivs: bool, title: &str| {
        let mut cs: Vec<OwnedLine> = Vec::new();
        for (k, (_, label, d)) in CHAIN_ALGOS.iter().enumerate() {
            if *d != derivs {
                continue;
            }
            let pts = |f: &dyn Fn(&ChainRow) -> Option<Stats>| -> Vec<(f64, f64)> {
                chains
                    .iter()
                    .filter_map(|r| f(r).map(|s| (r.n as f64, s.median_ns)))
                    .collect()
            };
            // legends short enough for the plot's legend column ("∂RNEA" for the derivatives)
            let label = short(label);
            cs.push((format!("ffsm {label}"), pts(&|r| Some(r.ours[k])), false));
            if peers {
                cs.push((
                    format!("Pinocchio {label}"),
                    pts(&|r| r.pin[k].as_ref().map(|p| p.0)),
                    true,
                ));
            }
        }
        loglog(
            title,
            "joints n",
            "time per call (ns)",
            cs.iter()
                .map(|(n, p, d)| (n.as_str(), p.clone(), *d))
                .collect(),
        )
    };
    let a = chain_plot(false, "Free-floating dynamics vs joints (random chains)");
    let d = chain_plot(
        true,
        "RNEA and ABA derivatives (∂) vs joints (random chains)",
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
    (a, d, b)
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
            "          ffsm and every Pinocchio variant agree on H*, c*, J_float, M, the ABA and RNEA outputs and the derivatives' joint blocks to {:.1e} (ffsm7), {:.1e} (chains), max rel.",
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
            "rnea_derivatives_ns" => "pinocchio_rnea_derivatives_ns",
            "aba_derivatives_ns" => "pinocchio_aba_derivatives_ns",
            "care14_ns" | "care14_with_sep_ns" | "care14_in_place_ns" => "scipy_care14_ns",
            "lyap14_full_ns" | "lyap14_prepared_ns" => "scipy_lyap14_ns",
            _ => return None,
        };
        p.get(key).and_then(Value::as_f64)
    };
    // the Pinocchio variant that was fastest (a convention, or the ABA-derivatives entry point)
    let variant_of = |k: &str| -> String {
        let stem = k.strip_suffix("_ns").unwrap_or(k);
        let stem = if stem == "free_floating_bundle" {
            "bundle"
        } else {
            stem
        };
        p.get(format!("pinocchio_{stem}_variant"))
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string()
    };
    let _ = writeln!(
        s,
        "{:<34} {:>10}  {:<40} {:>10} {:>8}  peer variant",
        "figure", "ffsm", "spread", "peer", "ratio"
    );
    for (k, st) in figures {
        let peer = peer_of(k);
        let _ = writeln!(
            s,
            "{:<34} {:>10}  {:<40} {:>10} {:>8}  {}",
            k,
            t(st.median_ns),
            spread(st),
            peer.map_or("-".into(), t),
            peer.map_or("-".into(), |pv| format!("{:.3}", st.median_ns / pv)),
            variant_of(k)
        );
    }
    if let Some(e) = j
        .get("reduced_derivatives_vs_central_fd_max_rel")
        .and_then(Value::as_f64)
    {
        let _ = writeln!(
            s,
            "reduced derivatives and their central differences agree to {e:.1e} (max rel.)"
        );
    }
    if p.get("info").is_some() {
        let _ = writeln!(
            s,
            "peer variant: Pinocchio's fastest of the variants it offers (LOCAL / WORLD convention; ABA derivatives: `full` = computeABADerivatives(q, v, tau), `after_aba_world` = aba(WORLD) then computeABADerivatives(model, data)); `-` = no choice"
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
    if let Some(py) = j["python_bindings"].as_object() {
        let us = |k: &str| py.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN) * 1e6;
        let over = us("overhead_s");
        let _ = writeln!(
            s,
            "python free_floating_terms n = 7: Python call {:.3} us, Rust call {:.3} us, \
             overhead {over:.3} us (goal <= 2 us) {}; with the .H_star array {:.3} us",
            us("python_call_s"),
            us("rust_call_s"),
            if over <= 2.0 { "PASS" } else { "MISS" },
            us("overhead_with_H_star_s")
        );
    }
    let _ = writeln!(
        s,
        "wall-time goals of the re-planning (this machine; not ratios):"
    );
    for (key, what, goal) in [
        ("replan_wall_s", "one re-planning of the paper case", 1.0),
        ("front_wall_s", "the whole trade-off front", 10.0),
        ("reproduce_wall_s", "cargo xtask reproduce once built", 15.0),
        (
            "capacity_wall_s",
            "ffsm capacity on the paper scenario",
            20.0,
        ),
    ] {
        match j[key].as_f64() {
            Some(v) if v.is_finite() => {
                let _ = writeln!(
                    s,
                    "  {key:<18} {v:>9.2} s  goal <= {goal} s  {}  ({what})",
                    if v <= goal { "PASS" } else { "MISS" }
                );
            }
            _ => {
                let _ = writeln!(
                    s,
                    "  {key:<18}         - (not measured in this run; {what})"
                );
            }
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "-- ratios against the goals (smaller is faster) --");
    let rounds = j["ratios"]
        .as_array()
        .and_then(|a| a.iter().filter_map(|r| r["rounds"].as_u64()).max())
        .unwrap_or(1);
    let _ = writeln!(
        s,
        "(each ratio: the median over up to {rounds} round(s), each round timing ffsm and then the peer back to back; worst = the largest round)"
    );
    let _ = writeln!(s, "{:<46} {:>8} {:>9}   goal", "ratio", "median", "worst");
    for (name, v, v10, goal) in goals {
        let verdict = match v {
            Some(v) if *v <= *goal => "PASS",
            Some(_) => "MISS",
            None => "not measured (needs --peers)",
        };
        let _ = writeln!(
            s,
            "{:<46} {:>8} {:>9}   <= {:<5} {verdict}",
            name,
            v.map_or("-".into(), |v| format!("{v:.3}")),
            v10.map_or("-".into(), |v| format!("{v:.3}")),
            goal
        );
    }
    for (name, v) in others {
        let _ = writeln!(
            s,
            "{:<46} {:>8}   (no goal)",
            name,
            v.map_or("-".into(), |v| format!("{v:.3}"))
        );
    }
    let _ = writeln!(s);
    s.push_str(&chain_table(chains));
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
        "-- fitted exponents k of t ~ n^k (least squares on log-log; chains: all n and n >= 8) --"
    );
    let k_of = |name: &str, upper: bool| -> String {
        fits.iter()
            .find(|f| f.name == name && f.upper == upper)
            .and_then(|f| f.exponent)
            .map_or("-".into(), |k| format!("{k:.2}"))
    };
    let range = |name: &str, upper: bool| -> String {
        fits.iter()
            .find(|f| f.name == name && f.upper == upper)
            .map_or("-".into(), |f| format!("{}..{}", f.from, f.to))
    };
    let _ = writeln!(
        s,
        "{:<18} {:>8} {:>10} {:>7} {:>10} {:>10} {:>7}",
        "algorithm", "n", "ffsm k", "pin k", "n", "ffsm k", "pin k"
    );
    for (_, label, _) in CHAIN_ALGOS {
        let (o, p) = (format!("ffsm {label}"), format!("Pinocchio {label}"));
        let _ = writeln!(
            s,
            "{:<18} {:>8} {:>10} {:>7} {:>10} {:>10} {:>7}",
            label,
            range(&o, false),
            k_of(&o, false),
            k_of(&p, false),
            range(&o, true),
            k_of(&o, true),
            k_of(&p, true)
        );
    }
    for f in fits.iter().filter(|f| {
        !CHAIN_ALGOS
            .iter()
            .any(|(_, l, _)| f.name.ends_with(&format!(" {l}")))
    }) {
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

/// A label short enough for a table column: "RNEA derivatives" becomes "∂RNEA".
/// The scaling table of the random chains: per pair of [`CHAIN_ALGOS`] ffsm, Pinocchio, their
/// ratio and Pinocchio's variant per length, then the goal line of every algorithm.
pub fn chain_table(chains: &[ChainRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "-- scaling: random chains, free-flyer root (median per call; ratio = ffsm / Pinocchio, goal <= {CHAIN_GOAL} at every n; pin = Pinocchio's fastest variant, named below) --"
    );
    let rounds = chains.iter().map(|r| r.rounds).max().unwrap_or(0);
    if rounds > 0 {
        let _ = writeln!(
            s,
            "(each ratio: the median over {rounds} paired round(s), each timing ffsm and then Pinocchio back to back; times: the median round)"
        );
    }
    for pair in CHAIN_ALGOS.chunks(2) {
        let ks: Vec<usize> = pair
            .iter()
            .filter_map(|a| CHAIN_ALGOS.iter().position(|b| b.0 == a.0))
            .collect();
        let mut head = format!("{:>4}", "n");
        for &k in &ks {
            let l = CHAIN_ALGOS[k].1;
            let _ = write!(
                head,
                " | {:>11} {:>11} {:>7} {:<15}",
                format!("ffsm {}", short(l)),
                format!("pin {}", short(l)),
                "ratio",
                "pin variant"
            );
        }
        let _ = writeln!(s, "{head}");
        for r in chains {
            let mut line = format!("{:>4}", r.n);
            for &k in &ks {
                let _ = write!(
                    line,
                    " | {:>11} {:>11} {:>7} {:<15}",
                    t(r.ours[k].median_ns),
                    opt_t(r.pin[k].as_ref().map(|p| p.0)),
                    r.ratio(k).map_or("-".into(), |v| format!(
                        "{v:.3}{}",
                        if v <= CHAIN_GOAL { "" } else { "!" }
                    )),
                    r.pin[k].as_ref().map_or("-", |p| p.1.as_str())
                );
            }
            let _ = writeln!(s, "{line}");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "(a ratio marked ! misses the goal)");
    for (k, (_, label, _)) in CHAIN_ALGOS.iter().enumerate() {
        let measured = chains.iter().filter(|r| r.ratio(k).is_some()).count();
        if measured == 0 {
            continue;
        }
        let meet = chains
            .iter()
            .filter(|r| r.ratio(k).is_some_and(|v| v <= CHAIN_GOAL))
            .count();
        let worst = chain_worst(chains, k);
        let _ = writeln!(
            s,
            "{:<18} ratio <= {CHAIN_GOAL} at {meet} of {measured} lengths; worst {} at n = {}  {}",
            label,
            worst.map_or("-".into(), |w| format!("{:.3}", w.1)),
            worst.map_or("-".into(), |w| w.0.to_string()),
            if meet == measured { "PASS" } else { "MISS" }
        );
    }
    s
}

fn short(label: &str) -> String {
    label
        .strip_suffix(" derivatives")
        .map_or_else(|| label.to_string(), |b| format!("∂{b}"))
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
- **The RNEA and ABA derivatives are O(n·d)** for depth d: the recursions fill the
  (6+n)×(6+n) matrices column by column along each joint's path to the base (Carpentier &
  Mansard 2018), so on a serial chain (d = n) they grow like n²; `aba_derivatives` adds H⁻¹
  (by blocks through H* = H_m + H_bmᵀJ_bm: an n×n Cholesky factorization and its explicit
  inverse) and the two products −H⁻¹·∂τ/∂q, −H⁻¹·∂τ/∂v of
  (6+n)×(6+n) matrices, O(n³) terms that Pinocchio's `computeABADerivatives` has too (its
  −M⁻¹·∂τ/∂q products).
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
         - `rnea_derivatives_ns`, `aba_derivatives_ns`: `rnea_derivatives` (∂τ/∂q, ∂τ/∂v and H, base ẍ_b = 0) and \
         `aba_derivatives` (∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ = H⁻¹) at the states of the RNEA and ABA rows, beside Pinocchio's \
         `computeRNEADerivatives` and `computeABADerivatives` at the same state mapped to its coordinates (base \
         acceleration [−ω × v; 0] in its local base frame).\n\
         - `reduced_derivatives_ns`: `reduced_forward_derivatives` (∂q̈*/∂q, ∂q̈*/∂q̇, ∂q̈*/∂τ of paper eq. 5, with \
         ∂τ*/∂q, ∂τ*/∂q̇ and ∂(J_bm q̇)/∂q) at the same state; `reduced_derivatives_central_fd_ns`: central differences \
         of `reduced_forward_dynamics` for the same three matrices (two evaluations per column, 6n in all, step \
         ∛ε·max(1, |x|)), checked against the analytical matrices before timing.\n\
         - Pinocchio at its fastest: where it offers a choice (Convention::LOCAL or WORLD for `crba`, `aba` and the \
         bundle's `crba`; for the ABA derivatives the full `computeABADerivatives(q, v, τ)` or `aba` in WORLD followed \
         by `computeABADerivatives(model, data)`, which reuses aba's world-frame quantities) every variant is timed \
         and the row takes the fastest, named in the `variant` column; `rnea`, `nonLinearEffects` and \
         `computeRNEADerivatives` offer no such choice in the installed headers. Before timing, xtask checks every \
         variant against ffsm at the same state: H*, c*, J_float, the mass matrix (base block mapped to Σ_I axes), \
         ABA's joint accelerations, RNEA's joint torques, and the joint-joint blocks of the derivatives.\n\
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
         - `reproduce_wall_s`: wall time of `xtask reproduce` run as a subprocess; `replan_wall_s` and \
         `front_wall_s`: the scenario's re-planning and the whole trade-off front inside that run (its \
         summary.json); `capacity_wall_s`: `ffsm capacity robots/scenarios/paper-7dof.ron` (default search) \
         as a subprocess, not measured with `--quick`.\n\
         - `python_bindings` (with `--python`): `crates/ffsm-py/bench/overhead.py` in `target/py-venv`, \
         `ffsm.Model.free_floating_terms` at n = 7 from Python against the same Rust call looped in Rust \
         (best of 15 batches of 20 000 calls each), and the overhead per call (goal ≤ 2 µs).\n\n",
    );
    s.push_str("## Output of the run\n\n```text\n");
    s.push_str(table);
    s.push_str("```\n\n");
    s.push_str("## Plots\n\n![time against joints](img/bench_chains.svg)\n\n![derivatives time against joints](img/bench_chains_derivatives.svg)\n\n![CARE time against state size](img/bench_care.svg)\n\n");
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
        // ours and Pinocchio's per CHAIN_ALGOS (bundle, ABA, CRBA, RNEA, ∂RNEA, ∂ABA)
        let chains = [
            (
                2,
                [536.0, 525.0, 300.0, 400.0, 900.0, 1200.0],
                [2046.0, 1447.0, 500.0, 700.0, 2000.0, 2600.0],
            ),
            (
                30,
                [11_600.0, 3437.0, 9000.0, 2500.0, 60_000.0, 80_000.0],
                [24_600.0, 16_100.0, 20_000.0, 5000.0, 150_000.0, 200_000.0],
            ),
        ]
        .map(|(n, ours, pin)| {
            ChainRow::from_rounds(
                n,
                &[ours.map(stats)],
                &[pin.map(|p| Some((stats(p), "WORLD".to_string())))],
            )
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
    fn chain_ratios_fits_and_goal_lines() {
        let (chains, cares) = rows();
        assert!((chains[0].ratio(0).unwrap_or(0.0) - 536.0 / 2046.0).abs() < 1e-15);
        // paired rounds: the median ratio, and the median round's times
        let three = ChainRow::from_rounds(
            7,
            &[100.0, 300.0, 200.0].map(|x| [stats(x); 6]),
            &[100.0, 1000.0, 250.0]
                .map(|x| std::array::from_fn(|_| Some((stats(x), "LOCAL".to_string())))),
        );
        assert!((three.ratio(4).unwrap_or(0.0) - 0.8).abs() < 1e-15);
        assert_eq!(three.ours[4].median_ns, 200.0);
        assert_eq!(three.pin[4].as_ref().map(|p| p.0.median_ns), Some(250.0));
        assert_eq!(three.rounds, 3);
        let alone = ChainRow::from_rounds(7, &[[stats(5.0); 6]], &[]);
        assert_eq!((alone.ratio(0), alone.rounds), (None, 0));
        assert_eq!(chain_worst(&chains, 3).map(|w| w.0), Some(2));
        let fits = fits(&chains, &cares);
        let k = |name: &str, upper: bool| {
            fits.iter()
                .find(|f| f.name == name && f.upper == upper)
                .and_then(|f| f.exponent)
        };
        let expect = (80_000.0f64 / 1200.0).ln() / 15.0f64.ln();
        assert!((k("ffsm ABA derivatives", false).unwrap_or(0.0) - expect).abs() < 1e-12);
        // one chain at n >= 8: no upper fit
        assert!(k("ffsm ABA derivatives", true).is_none());
        let j = json!({"meta": {}, "peers": {}, "ratios": []});
        let text = table(&j, &[], &[], &[], &chains, &cares, &fits);
        // RNEA misses at n = 2 (400 / 700) and meets the goal at n = 30 (2500 / 5000 = 0.5)
        assert!(
            text.contains(
                "RNEA               ratio <= 0.5 at 1 of 2 lengths; worst 0.571 at n = 2  MISS"
            ),
            "{text}"
        );
        assert!(
            text.contains(
                "ABA derivatives    ratio <= 0.5 at 2 of 2 lengths; worst 0.462 at n = 2  PASS"
            ),
            "{text}"
        );
        assert!(text.contains("0.571!"));
    }

    #[test]
    fn plots_are_log_log_with_a_line_and_markers_per_series() {
        let (chains, cares) = rows();
        let (a, d, b) = plots(&chains, &cares);
        // dynamics: ffsm and Pinocchio for bundle, ABA, CRBA, RNEA, two points each; ns from
        // 300 to 24 600 (under three decades), so the y axis is labelled at 1-2-5
        assert_eq!(a.matches("<polyline").count(), 8);
        assert_eq!(a.matches("<circle").count(), 16);
        // the four Pinocchio lines are dashed, in the plot and in the legend
        assert_eq!(a.matches("stroke-dasharray").count(), 4 * 2);
        for l in [
            "200", "500", "1000", "2000", "5000", "10000", "20000", "50000",
        ] {
            assert!(
                a.contains(&format!(r#"text-anchor="end">{l}</text>"#)),
                "{l}"
            );
        }
        assert!(a.contains(">Pinocchio CRBA<") && !a.contains("∂"));
        // derivatives: ∂RNEA and ∂ABA of both
        assert_eq!(d.matches("<polyline").count(), 4);
        assert_eq!(d.matches("<circle").count(), 8);
        assert!(d.contains(">ffsm ∂ABA<") && d.contains(">Pinocchio ∂RNEA<"));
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
