//! The reproduction's study sections of a report — robustness to model error and the paper's method alone — from real planar-arm runs and a stopped one: summary.json rows with the documented keys, the report.md tables, the plot.

use ffsm_planner::study::{PaperMethodRun, RobustnessController, RobustnessRun};
use ffsm_planner::{PlannerError, Problem, plan};
use ffsm_report::{PaperMethod, Robustness};
use std::path::Path;

fn planar2() -> Problem {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data/planar2.ron");
    Problem::from_ron_file(p).unwrap()
}

fn stopped() -> PlannerError {
    PlannerError::InvalidArgument {
        name: "test",
        reason: "a stopped run".into(),
    }
}

#[test]
fn the_robustness_section_lists_every_run() {
    let pb = planar2();
    let runs = vec![
        RobustnessRun {
            perturbation: "nominal".into(),
            controller: RobustnessController::SdreExact,
            result: plan(&pb, &mut |_| {}),
        },
        RobustnessRun {
            perturbation: "payload mass +10 %".into(),
            controller: RobustnessController::SdreExact,
            result: plan(&pb, &mut |_| {}),
        },
        RobustnessRun {
            perturbation: "payload mass +10 %".into(),
            controller: RobustnessController::OpenLoop,
            result: Err(stopped()),
        },
    ];
    let r = Robustness::from_runs(&runs, (0.01, 1.0), 1.5);
    let js = r.json();
    let rows = js.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for row in rows {
        for k in [
            "perturbation",
            "controller",
            "max_ee_position_error",
            "max_ee_orientation_error_deg",
            "torque_ratio",
            "within_tolerance",
            "failure",
        ] {
            assert!(row.get(k).is_some(), "{k} missing in {row}");
        }
    }
    assert!(rows[0]["max_ee_position_error"].as_f64().unwrap() < 0.01);
    assert_eq!(rows[0]["within_tolerance"], true);
    assert!(rows[2]["max_ee_position_error"].is_null());
    assert_eq!(rows[2]["within_tolerance"], false);
    assert!(
        rows[2]["failure"]
            .as_str()
            .unwrap()
            .contains("a stopped run")
    );
    let md = r.markdown();
    assert!(md.contains("## Robustness to model error"), "{md}");
    assert!(
        md.contains("| perturbation | sdre-exact | open-loop |"),
        "{md}"
    );
    assert!(
        md.contains("| payload mass +10 % |") && md.contains("stopped ✗"),
        "{md}"
    );
    let svg = r.svg();
    assert!(
        svg.contains("<svg") && svg.contains("tolerance 0.01 m"),
        "{svg}"
    );
    assert!(Robustness::default().markdown().is_empty());
}

#[test]
fn the_paper_method_section_picks_the_best_feasible_scale() {
    let pb = planar2();
    let runs = vec![
        PaperMethodRun {
            r_scale: 1.0,
            result: plan(&pb, &mut |_| {}),
        },
        PaperMethodRun {
            r_scale: 10.0,
            result: plan(&pb.with_r_scaled(10.0).unwrap(), &mut |_| {}),
        },
        PaperMethodRun {
            r_scale: 100.0,
            result: Err(stopped()),
        },
    ];
    let pm = PaperMethod::from_runs(&runs, 2.0);
    let js = pm.json();
    let sweep = js["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 3);
    for k in [
        "r_scale",
        "constraints_satisfied",
        "iterations",
        "best_iteration",
        "max_torque_desired",
        "max_torque_actual",
        "energy_desired",
        "energy_actual",
        "torque_ratio",
        "energy_ratio",
        "max_ee_position_error",
        "max_ee_orientation_error_deg",
        "max_base_angular_rate_deg_s",
        "r_profile_range",
    ] {
        assert!(sweep[0].get(k).is_some(), "{k} missing in {}", sweep[0]);
    }
    assert!(
        sweep[2]["failure"]
            .as_str()
            .unwrap()
            .contains("a stopped run")
    );
    // the best is the feasible scale with the least peak-torque ratio
    let best = &js["best"];
    let ratio = |v: &serde_json::Value| v["torque_ratio"].as_f64().unwrap();
    let feasible: Vec<&serde_json::Value> = sweep[..2]
        .iter()
        .filter(|v| v["constraints_satisfied"] == true)
        .collect();
    assert!(!feasible.is_empty());
    let least = feasible
        .iter()
        .map(|v| ratio(v))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(ratio(best), least);
    let md = pm.markdown();
    assert!(md.contains("## The paper's method alone"), "{md}");
    assert!(md.contains("Best feasible: R, ξ_R ×"), "{md}");
    assert!(md.contains("| 100 | stopped: "), "{md}");
}

/// The report states the base's rotation and drift (issue 20 item 1), the same numbers as
/// summary.json, and embeds its figures as Markdown images (item 4).
#[test]
fn the_report_states_the_base_motion_and_embeds_the_figures() {
    let pb = planar2();
    let res = plan(&pb, &mut |_| {}).unwrap();
    let b = ffsm_report::BaseMotion::of(&res).unwrap();
    // the planar arm turns its base about z only, and the base moves in the plane
    assert!(b.rotation_deg > 0.1, "{b:?}");
    assert!((b.axis[2].abs() - 1.0).abs() < 1e-9, "{b:?}");
    assert!(
        b.drift_m > 0.0 && b.displacement_m[2].abs() < 1e-12,
        "{b:?}"
    );
    let input = ffsm_report::ReportInput::new(&pb, &res);
    let js = ffsm_report::summary_json(&input);
    assert_eq!(js["base_rotation_deg"].as_f64().unwrap(), b.rotation_deg);
    assert_eq!(js["base_drift_m"].as_f64().unwrap(), b.drift_m);
    let md = ffsm_report::report_md(&input);
    assert!(md.contains("## Base motion"), "{md}");
    assert!(
        md.contains(&format!("the base turned by **{:.4}°**", b.rotation_deg)),
        "{md}"
    );
    assert!(
        md.contains(&format!("drifted **{:.4} m**", b.drift_m)),
        "{md}"
    );
    for (f, _) in ffsm_report::FIGURES {
        assert!(md.contains(&format!("]({f})")), "{f} not embedded");
    }
}

/// An infeasible plan's report names the binding constraint and a concrete next step (issue 20
/// item 3); on the torque-limited planar arm the duration it suggests makes the plan feasible.
#[test]
fn an_infeasible_report_says_what_to_do_and_the_advice_works() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data");
    let file = dir.join("planar2-infeasible.ron");
    let pb = Problem::from_ron_file(&file).unwrap();
    let res = plan(&pb, &mut |_| {}).unwrap();
    assert!(!res.feasible);
    let md = ffsm_report::report_md(&ffsm_report::ReportInput::new(&pb, &res));
    let line = md
        .lines()
        .find(|l| l.starts_with("**What to do:**"))
        .unwrap_or_else(|| panic!("no advice in {md}"));
    assert!(
        line.contains("the binding constraint is the joint torque"),
        "{line}"
    );
    let t: f64 = line
        .split("to about ")
        .nth(1)
        .and_then(|r| r.split(" s").next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("no duration in {line}"));
    assert!(t > 4.0, "{line}");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("duration: 4.0", &format!("duration: {t}"))
        .replace("horizon: 4.0", &format!("horizon: {t}"));
    let slower = Problem::from_ron_str(&text, &file, &dir).unwrap();
    let res = plan(&slower, &mut |_| {}).unwrap();
    assert!(res.feasible, "{:?}", res.best_iteration().report);
    assert!(ffsm_report::next_step(&slower, &res).is_none());
}

/// The rows of the table under the heading `heading` of `md` (header and rule skipped).
fn table_rows<'a>(md: &'a str, heading: &str) -> Vec<&'a str> {
    let at = md
        .find(heading)
        .unwrap_or_else(|| panic!("no `{heading}` in {md}"));
    md[at..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .collect()
}

/// "What was planned" (issue 20 item 2): the robot file as written in the scenario, no payload,
/// the initial and final joint configuration in rad and deg, the tolerances and limits of the
/// problem, and one margin row per constraint with the margin in % of its limit.
#[test]
fn the_report_says_what_was_planned_and_every_margin() {
    let pb = planar2();
    let res = plan(&pb, &mut |_| {}).unwrap();
    let md = ffsm_report::report_md(&ffsm_report::ReportInput::new(&pb, &res));
    let at = md.find("## What was planned").expect("section");
    let section = &md[at..md[at..].find("\n## ").map_or(md.len(), |e| at + e)];
    assert!(
        section.contains("- robot: `planar2.urdf` (2 joints; end effector: frame `ee`)"),
        "{section}"
    );
    assert!(section.contains("- payload: none"), "{section}");
    assert!(
        section.contains(
            "end-effector position **0.01 m**, orientation **1°** (0.01745329252 rad), Euclidean norm; no re-planning"
        ),
        "{section}"
    );
    assert!(
        section.contains("- base angular-rate limit: [20, 20, 20] deg/s per base axis"),
        "{section}"
    );
    // joint rows: initial (q_deg 10, 30), final of the desired path (+60, +45), the limits
    let rows = table_rows(section, "| joint | name |");
    assert_eq!(rows.len(), pb.n(), "{section}");
    let final_desired = res.desired.q.last().unwrap();
    for (i, (q0_deg, qf_deg)) in [(10.0f64, 70.0f64), (30.0, 75.0)].into_iter().enumerate() {
        approx::assert_abs_diff_eq!(pb.q0()[i], q0_deg.to_radians(), epsilon = 1e-12);
        approx::assert_abs_diff_eq!(final_desired[i], qf_deg.to_radians(), epsilon = 1e-9);
        let cells: Vec<&str> = rows[i].split('|').map(str::trim).collect();
        assert_eq!(cells[1], format!("{}", i + 1));
        assert_eq!(cells[2], format!("`joint{}`", i + 1));
        assert_eq!(
            cells[3],
            format!("{:.4} rad ({q0_deg:.4}°)", q0_deg.to_radians())
        );
        assert_eq!(
            cells[4],
            format!("{:.4} rad ({qf_deg:.4}°)", qf_deg.to_radians())
        );
        assert!(cells[5].ends_with("°)"), "{}", rows[i]);
        assert_eq!(cells[6], "60 deg/s");
        assert_eq!(cells[7], "[-100, 100] N·m");
    }
    // one margin row per constraint, the margin −100 × relative excess
    let checks = &res.best_iteration().report.checks;
    let rows = table_rows(section, "### Margin of every constraint");
    assert_eq!(rows.len(), checks.len(), "{section}");
    for (row, c) in rows.iter().zip(checks) {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[1], c.kind.label(), "{row}");
        let (scale, unit) = ffsm_report::constraint_unit(&pb, c.kind, c.index);
        assert_eq!(cells[5], unit, "{row}");
        let num = |s: &str| s.trim_end_matches(" %").parse::<f64>().unwrap();
        approx::assert_abs_diff_eq!(num(cells[3]), c.worst_value * scale, epsilon = 1e-5);
        approx::assert_abs_diff_eq!(num(cells[4]), c.limit * scale, epsilon = 1e-5);
        // a position limit's margin in % of the joint's range, the others of the limit
        let want = match (
            c.kind,
            pb.limits().joint_position.get(c.index).copied().flatten(),
        ) {
            (
                ffsm_planner::ConstraintKind::PositionUpper
                | ffsm_planner::ConstraintKind::PositionLower,
                Some((lo, hi)),
            ) => -100.0 * c.excess() / (hi - lo),
            _ => -100.0 * c.relative_excess(),
        };
        approx::assert_abs_diff_eq!(num(cells[6]), want, epsilon = 0.006);
        approx::assert_abs_diff_eq!(ffsm_report::margin_percent(&pb, c), want, epsilon = 1e-12);
        assert!(want <= 100.0, "{row}: a margin beyond its range");
    }
    // the planar plan is feasible: every margin is positive
    assert!(
        res.feasible
            && checks
                .iter()
                .all(|c| ffsm_report::margin_percent(&pb, c) > 0.0)
    );
}

/// With a payload file and a re-planning fraction: both as written in the scenario (relative),
/// the payload's mass, inertia about its centre of mass and attach link; no absolute path.
#[test]
fn what_was_planned_names_the_payload_file_and_the_replanning_fraction() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data");
    let dir = std::env::temp_dir().join(format!("ffsm-report-planned-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    std::fs::copy(data.join("planar2.urdf"), dir.join("robots/planar2.urdf")).unwrap();
    std::fs::write(
        dir.join("robots/box.payload.ron"),
        "(attach_to: \"link2\", mass: 0.5, inertia: (ixx: 0.01, iyy: 0.02, izz: 0.03, ixy: 0.001), com: (0.1, 0.0, 0.0))",
    )
    .unwrap();
    let text = std::fs::read_to_string(data.join("planar2.ron"))
        .unwrap()
        .replace(
            "robot: \"planar2.urdf\",",
            "robot: \"robots/planar2.urdf\",\n    payload: \"robots/box.payload.ron\",",
        )
        .replace(
            "planning: (max_iterations: 6),",
            "planning: (max_iterations: 1),\n    replan: Some((basis: 1, dt: 0.2, dt_check: 0.02, max_iterations: 5, tolerance_fraction: 0.5)),",
        );
    let pb = Problem::from_ron_str(&text, Path::new("box.ron"), &dir).unwrap();
    assert_eq!(pb.robot_file(), Path::new("robots/planar2.urdf"));
    assert_eq!(pb.payload_file(), Some(Path::new("robots/box.payload.ron")));
    let res = plan(&pb, &mut |_| {}).unwrap();
    let md = ffsm_report::report_md(&ffsm_report::ReportInput::new(&pb, &res));
    assert!(md.contains("- robot: `robots/planar2.urdf`"), "{md}");
    assert!(
        md.contains(
            "- payload: `robots/box.payload.ron`, attached to `link2`: mass **0.5 kg**; inertia about its centre of mass (payload axes) I_xx, I_yy, I_zz = 0.01, 0.02, 0.03 kg·m², I_xy, I_xz, I_yz = 0.001, 0, 0 kg·m²; centre of mass [0.1, 0, 0] m in the `link2` frame"
        ),
        "{md}"
    );
    assert!(
        md.contains("the re-planned path is held within **0.5** × these tolerances"),
        "{md}"
    );
    let dir_text = dir.to_str().unwrap();
    assert!(!md.contains(dir_text), "an absolute path in {md}");
    // Fig. 5 of a re-planned run: desired (dashed), re-planned (dotted), actual (solid) per joint
    let figs = ffsm_report::figures(&pb, &res);
    let fig5 = &figs[1].1;
    assert_eq!(figs[1].0, "fig5_joints.svg");
    assert_eq!(fig5.matches("<polyline").count(), 3 * pb.n(), "{fig5}");
    for kind in ["desired", "re-planned", "actual"] {
        assert!(fig5.contains(&format!(">{kind}</text>")), "{kind}: {fig5}");
    }
    let dotted = r#"stroke-dasharray="1.5,3""#;
    let dashed = r#"stroke-dasharray="6,4""#;
    // n lines and one legend sample each
    assert_eq!(fig5.matches(dotted).count(), pb.n() + 1, "{fig5}");
    assert_eq!(fig5.matches(dashed).count(), pb.n() + 1, "{fig5}");
    // the re-planned path is the tracked one, the actual the closed loop's: the three differ
    let tracked = res.tracked.as_ref().unwrap();
    assert!(
        tracked
            .q
            .iter()
            .zip(&res.desired.q)
            .any(|(a, b)| (a - b).norm() > 1e-6)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The limit and tolerance lines of the figures (issue 20 item 4): the torque limit ± on both
/// torque plots (drawn: the torque-limited plan reaches it), the end-effector tolerance ± and
/// the base-rate limit ± (labelled, drawn or named at the plot's edge); Fig. 5 of a plan
/// without re-planning has the desired and actual paths only.
#[test]
fn the_figures_show_the_limits_and_the_joint_paths() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data");
    let pb = Problem::from_ron_file(dir.join("planar2-infeasible.ron")).unwrap();
    let res = plan(&pb, &mut |_| {}).unwrap();
    let figs = ffsm_report::figures(&pb, &res);
    let fig = |name: &str| {
        &figs
            .iter()
            .find(|(f, _)| *f == name)
            .unwrap_or_else(|| panic!("no {name}"))
            .1
    };
    for f in ["fig7_torques_desired.svg", "fig8_torques_actual.svg"] {
        let s = fig(f);
        for l in ["torque limit u_max = 1 N·m", "torque limit u_min = -1 N·m"] {
            assert!(s.contains(&format!(">{l}</text>")), "{l} not drawn in {f}");
        }
    }
    // the applied torques saturate at the limit, so the lines are inside the plot
    assert_eq!(
        fig("fig8_torques_actual.svg")
            .matches(r#"<line class="limit""#)
            .count(),
        2
    );
    for (f, labels) in [
        (
            "fig6a_ee_position_error.svg",
            ["tolerance (on ‖·‖₂) +0.01 m", "tolerance (on ‖·‖₂) −0.01 m"],
        ),
        (
            "fig6b_ee_orientation_error.svg",
            ["tolerance (on ‖·‖₂) +1 deg", "tolerance (on ‖·‖₂) −1 deg"],
        ),
        (
            "fig9_base_rates.svg",
            ["base-rate limit +20 deg/s", "base-rate limit −20 deg/s"],
        ),
    ] {
        let s = fig(f);
        for l in labels {
            assert!(
                s.contains(&format!(">{l}</text>"))
                    || s.contains(&format!(">{l} (above"))
                    || s.contains(&format!(">{l} (below")),
                "{l} not in {f}: {s}"
            );
        }
        assert_eq!(s.matches(r#"class="limit-label""#).count(), 2, "{f}");
    }
    let fig5 = fig("fig5_joints.svg");
    assert_eq!(fig5.matches("<polyline").count(), 2 * pb.n(), "{fig5}");
    assert!(!fig5.contains(">re-planned</text>") && fig5.contains(">actual</text>"));
}

/// The trade-off and front plots mark every point and label it (issue 20 item 4).
#[test]
fn the_tradeoff_and_front_plots_have_markers_and_labels() {
    let point = |label: &str, e: f64, feasible: bool| ffsm_report::TradeoffPoint {
        label: label.into(),
        torque_ratio: 1.0 - e,
        energy_ratio: 1.0 + e,
        max_ee_position_error: e,
        max_ee_orientation_error_deg: 0.1,
        max_base_rate_deg_s: 0.5,
        feasible,
    };
    let pts = vec![
        point("R × 10", 0.003, true),
        point("R × 1", 0.001, true),
        point("R × 100", 0.009, false),
    ];
    let s = ffsm_report::tradeoff_svg(&pts);
    assert_eq!(s.matches("<circle").count(), 6, "{s}");
    for l in ["R × 1", "R × 10", "R × 100 ✗"] {
        assert!(s.contains(&format!(">{l}</text>")), "{l}: {s}");
    }
    assert_eq!(s.matches(r#"class="point-label""#).count(), 3);
    let front: Vec<ffsm_report::FrontPoint> = [("peak", 0.5), ("peak", 1.0), ("energy", 0.5)]
        .into_iter()
        .map(|(objective, f)| ffsm_report::FrontPoint {
            objective,
            tolerance_fraction: f,
            planned_torque_ratio: 0.9,
            planned_energy_ratio: 0.9,
            planned_feasible: true,
            kept_previous: false,
            replan_wall_time_s: 0.1,
            tracked: point("front", 0.002 * f, true),
        })
        .collect();
    let desired = point("no re-planning", 0.001, true);
    let s = ffsm_report::front_svg(&front, Some(&desired), None);
    // 3 front points and the desired path's pair (τ, E)
    assert_eq!(s.matches("<circle").count(), 5, "{s}");
    assert_eq!(s.matches(r#"class="point-label""#).count(), 5, "{s}");
    for l in ["0.5×", "1×", "desired path: τ", "desired path: E"] {
        assert!(s.contains(&format!(">{l}</text>")), "{l}: {s}");
    }
}
