//! The animation page: it embeds the run (frame times, body poses, end-effector positions equal to the run's samples, panels), keeps the peak samples exactly, stays within the frame and size bounds on a long run, embeds URDF visuals and STL meshes, and refuses bad input with typed errors.

use approx::assert_abs_diff_eq;
use ffsm_dynamics::{FloatingState, Model};
use ffsm_planner::{Problem, plan};
use ffsm_report::animation::{
    ANIMATION_HTML, AnimationError, AnimationInput, MAX_FRAMES, Panel, animation_data,
    animation_html,
};
use ffsm_report::{ReportInput, plan_animation, write_report};
use nalgebra::{DVector, UnitQuaternion, Vector3};
use serde_json::Value;
use std::path::Path;

fn data_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data"))
}

/// The JSON embedded in a page.
fn embedded(html: &str) -> Value {
    let open = r#"<script type="application/json" id="ffsm-data">"#;
    let a = html.find(open).expect("data script") + open.len();
    let b = a + html[a..].find("</script>").expect("end of data");
    serde_json::from_str(&html[a..b]).expect("valid JSON")
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn state(model: &Model, q: &[f64], base: [f64; 3]) -> FloatingState {
    let _ = model;
    FloatingState {
        base_position: Vector3::from(base),
        base_orientation: UnitQuaternion::from_euler_angles(0.01 * base[0], 0.0, 0.02 * base[1]),
        base_twist: ffsm_spatial::Motion::new(Vector3::zeros(), Vector3::zeros()),
        q: DVector::from_column_slice(q),
        qd: DVector::zeros(q.len()),
    }
}

#[test]
fn a_plan_page_embeds_the_run() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data/planar2.ron");
    let pb = Problem::from_ron_file(&p).unwrap();
    let res = plan(&pb, &mut |_| {}).unwrap();
    let out = std::env::temp_dir().join(format!("ffsm-animation-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let input = ReportInput::new(&pb, &res);
    write_report(&out, &input).unwrap();
    let html = std::fs::read_to_string(out.join(ANIMATION_HTML)).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    // Self-contained: three.js and the viewer are inline, nothing is loaded from elsewhere.
    assert!(html.contains("Copyright 2010-2024 Three.js Authors"));
    assert!(html.contains("window.ffsmViewer"));
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    let d = embedded(&html);
    let rec = &res.best_run;
    let t = nums(&d["t"]);
    let f = t.len();
    assert!(f >= 2 && f <= MAX_FRAMES.min(rec.t.len()));
    let ee = nums(&d["ee"]);
    let poses = nums(&d["body_poses"]);
    let nb = pb.model().bodies().len();
    assert_eq!(ee.len(), 3 * f);
    assert_eq!(poses.len(), 7 * nb * f);
    // Every frame is a sample of the run, its end effector the run's to the rounding (1e-7 m),
    // its base pose the state's.
    for (k, tk) in t.iter().enumerate() {
        let i = rec
            .t
            .iter()
            .position(|x| x == tk)
            .expect("frame time is a sample time");
        for c in 0..3 {
            assert_abs_diff_eq!(ee[3 * k + c], rec.ee_pose[i].trans[c], epsilon = 1e-7);
            assert_abs_diff_eq!(
                poses[7 * nb * k + c],
                rec.states[i].base_position[c],
                epsilon = 1e-7
            );
        }
    }
    let panels = d["panels"].as_array().unwrap();
    assert_eq!(panels.len(), 3);
    assert_eq!(nums(&panels[0]["values"]).len(), pb.model().nq() * f);
    assert_eq!(nums(&d["desired_ee"]).len() % 3, 0);
    assert_eq!(d["ee_frame"], pb.ee_frame_name());
    // The plan's input draws the same thing the report wrote.
    assert_eq!(animation_data(&plan_animation(&pb, &res)).unwrap(), d);
}

/// A long synthetic run of ffsm7 with the 25 t payload: `n` samples, a torque spike at `spike`
/// and an error spike at `err_spike`.
fn long_run(
    n: usize,
    spike: usize,
    err_spike: usize,
) -> (Model, Vec<f64>, Vec<FloatingState>, Vec<Panel>) {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots"));
    let model = Model::from_urdf_file(root.join("ffsm7.urdf"))
        .unwrap()
        .with_payload(
            &ffsm_dynamics::Payload::from_ron_file(root.join("ffsm7.payload.ron")).unwrap(),
        )
        .unwrap();
    let nq = model.nq();
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let states = t
        .iter()
        .map(|&s| {
            let q: Vec<f64> = (0..nq).map(|j| 0.3 * (s / 50.0 + j as f64).sin()).collect();
            state(&model, &q, [1e-3 * s, -2e-3 * s, 0.5e-3 * s])
        })
        .collect();
    let tau = t
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            (0..nq)
                .map(|j| {
                    if k == spike && j == 3 {
                        -900.0
                    } else {
                        100.0 * (s / 7.0 + j as f64).cos()
                    }
                })
                .collect()
        })
        .collect();
    let err = t
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            let e = if k == err_spike {
                0.05
            } else {
                1e-3 * (s / 3.0).sin()
            };
            vec![e, -0.5 * e, 0.25 * e]
        })
        .collect();
    let panels = vec![
        Panel {
            title: "Joint torques".into(),
            unit: "N·m".into(),
            labels: (1..=nq).map(|i| format!("τ{i}")).collect(),
            values: tau,
            keep_peaks: true,
        },
        Panel {
            title: "End-effector error".into(),
            unit: "m".into(),
            labels: vec!["x".into(), "y".into(), "z".into()],
            values: err,
            keep_peaks: true,
        },
    ];
    (model, t, states, panels)
}

#[test]
fn a_long_run_is_bounded_and_keeps_its_peaks() {
    // 200 000 samples (an hour and a half at dt = 0.01 s); the spikes fall between strides.
    let (n, spike, err_spike) = (200_000, 123_457, 77_777);
    let (model, t, states, panels) = long_run(n, spike, err_spike);
    let ee = model.frame_index("ee").unwrap();
    let input = AnimationInput {
        title: "long".into(),
        model: &model,
        mesh_dir: None,
        ee_frame: ee,
        t: &t,
        states: &states,
        desired_ee: Some(states.iter().map(|s| s.base_position).collect()),
        panels,
    };
    let html = animation_html(&input).unwrap();
    eprintln!("page of {n} samples: {} bytes", html.len());
    assert!(html.len() < 5_000_000, "{} bytes", html.len());
    let d = embedded(&html);
    let ft = nums(&d["t"]);
    assert!(ft.len() <= MAX_FRAMES, "{} frames", ft.len());
    assert!(ft.len() > MAX_FRAMES / 2);
    assert_eq!(ft.first(), Some(&t[0]));
    assert_eq!(ft.last(), Some(&t[n - 1]));
    assert!(nums(&d["desired_ee"]).len() <= 3 * (MAX_FRAMES + 1));
    // The spikes are frames, with their exact values.
    let k = ft
        .iter()
        .position(|&x| x == t[spike])
        .expect("torque peak kept");
    let tau = nums(&d["panels"][0]["values"]);
    assert_eq!(tau[k * model.nq() + 3], -900.0);
    let k = ft
        .iter()
        .position(|&x| x == t[err_spike])
        .expect("error peak kept");
    assert_eq!(nums(&d["panels"][1]["values"])[3 * k], 0.05);
}

#[test]
fn visuals_and_meshes_are_embedded() {
    let model = Model::from_urdf_file(data_dir().join("visual2.urdf")).unwrap();
    let t = [0.0, 0.5, 1.0];
    let states: Vec<FloatingState> = t
        .iter()
        .map(|&s| state(&model, &[s, -s], [0.0, 0.0, 0.0]))
        .collect();
    let input = AnimationInput {
        title: "visual2 <test>".into(),
        model: &model,
        mesh_dir: Some(data_dir()),
        ee_frame: model.frame_index("ee").unwrap(),
        t: &t,
        states: &states,
        desired_ee: None,
        panels: vec![],
    };
    let html = animation_html(&input).unwrap();
    assert!(html.contains("<title>visual2 &lt;test&gt;</title>"));
    let d = embedded(&html);
    let kinds = |b: usize| -> Vec<String> {
        d["bodies"][b]["shapes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["type"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(kinds(0), ["box"]);
    assert_eq!(
        d["bodies"][0]["shapes"][0]["color"],
        serde_json::json!([0.6, 0.6, 0.6, 1.0])
    );
    assert_eq!(kinds(1), ["cylinder", "sphere"]);
    // The merged `ee` link's mesh is on link2's body; link2 itself has no visual, so it is a
    // capsule from its origin to the ee frame.
    assert_eq!(kinds(2), ["mesh", "capsule"]);
    assert_eq!(nums(&d["bodies"][2]["shapes"][1]["to"]), [1.0, 0.0, 0.0]);
    assert_eq!(d["bodies"][2]["shapes"][0]["triangles"], 4);
    // The mesh sits at the ee frame, 1 m along link2.
    assert_eq!(
        nums(&d["bodies"][2]["shapes"][0]["pose"])[..3],
        [1.0, 0.0, 0.0]
    );
    assert_eq!(d["payload"], Value::Null);

    // Without the folder, or with a file that is not there, the mesh is a typed error naming it.
    let no_dir = AnimationInput {
        mesh_dir: None,
        ..input.clone()
    };
    let e = animation_html(&no_dir).unwrap_err();
    assert!(
        matches!(&e, AnimationError::Mesh { link, file, .. } if link == "ee" && file == "tool.stl"),
        "{e}"
    );
    let missing = AnimationInput {
        mesh_dir: Some(Path::new("/nonexistent-ffsm-dir")),
        ..input
    };
    let e = animation_html(&missing).unwrap_err();
    assert!(e.to_string().contains("cannot read"), "{e}");
}

#[test]
fn bad_input_is_a_typed_error() {
    let (model, t, states, panels) = long_run(50, 10, 20);
    let ee = model.frame_index("ee").unwrap();
    let good = AnimationInput {
        title: "x".into(),
        model: &model,
        mesh_dir: None,
        ee_frame: ee,
        t: &t,
        states: &states,
        desired_ee: None,
        panels: panels.clone(),
    };
    assert!(animation_html(&good).is_ok());

    let empty = AnimationInput {
        t: &[],
        states: &[],
        panels: vec![],
        ..good.clone()
    };
    assert!(matches!(animation_html(&empty), Err(AnimationError::Empty)));

    let short = AnimationInput {
        states: &states[..49],
        ..good.clone()
    };
    let e = animation_html(&short).unwrap_err();
    assert!(
        matches!(
            e,
            AnimationError::Length {
                expected: 50,
                got: 49,
                ..
            }
        ),
        "{e}"
    );

    let mut bad_t = t.clone();
    bad_t[7] = bad_t[6];
    let e = animation_html(&AnimationInput {
        t: &bad_t,
        ..good.clone()
    })
    .unwrap_err();
    assert!(matches!(e, AnimationError::Time { index: 7, .. }), "{e}");

    let mut nan = panels.clone();
    nan[1].values[12][2] = f64::NAN;
    let e = animation_html(&AnimationInput {
        panels: nan,
        ..good.clone()
    })
    .unwrap_err();
    assert!(
        matches!(&e, AnimationError::NonFinite { index: 12, what, .. } if what.contains("End-effector error")),
        "{e}"
    );

    let mut ragged = panels.clone();
    ragged[0].values[3].pop();
    let e = animation_html(&AnimationInput {
        panels: ragged,
        ..good.clone()
    })
    .unwrap_err();
    assert!(e.to_string().contains("row 3"), "{e}");

    let e = animation_html(&AnimationInput {
        ee_frame: 999,
        ..good.clone()
    })
    .unwrap_err();
    assert!(
        matches!(e, AnimationError::EeFrame { index: 999, .. }),
        "{e}"
    );

    let mut bad_q = states.clone();
    bad_q[30].q[0] = f64::INFINITY;
    let e = animation_html(&AnimationInput {
        states: &bad_q,
        ..good
    })
    .unwrap_err();
    assert!(
        matches!(e, AnimationError::NonFinite { index: 30, .. }),
        "{e}"
    );
}
