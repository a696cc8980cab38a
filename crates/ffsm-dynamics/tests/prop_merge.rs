//! Property test on random kinematic trees: merging fixed joints changes neither frame placements nor the system's spatial inertia (compared with the same tree where those joints are revolute and held at 0).

use approx::abs_diff_eq;
use ffsm_dynamics::Model;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::cell::Cell;
use std::f64::consts::PI;

#[derive(Debug, Clone)]
struct LinkSpec {
    parent: usize,
    fixed: bool,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    mass: f64,
    com: [f64; 3],
    /// a, b, c > 0 give principal moments (b+c, a+c, a+b): always physical.
    abc: [f64; 3],
    irpy: [f64; 3],
}

fn v3(lo: f64, hi: f64) -> impl Strategy<Value = [f64; 3]> {
    [lo..hi, lo..hi, lo..hi]
}

fn link_spec(k: usize) -> impl Strategy<Value = LinkSpec> {
    (
        0..k,
        proptest::bool::weighted(0.4),
        v3(-1.0, 1.0),
        v3(-PI, PI),
        v3(-1.0, 1.0).prop_filter("non-zero axis", |a| {
            a.iter().map(|x| x * x).sum::<f64>() > 1e-2
        }),
        0.1..5.0f64,
        v3(-0.5, 0.5),
        v3(0.01, 1.0),
        v3(-PI, PI),
    )
        .prop_map(
            |(parent, fixed, xyz, rpy, axis, mass, com, abc, irpy)| LinkSpec {
                parent,
                fixed,
                xyz,
                rpy,
                axis,
                mass,
                com,
                abc,
                irpy,
            },
        )
}

fn tree() -> impl Strategy<Value = Vec<LinkSpec>> {
    (1usize..8).prop_flat_map(|n| (1..=n).map(link_spec).collect::<Vec<_>>())
}

fn urdf(links: &[LinkSpec], force_revolute: bool) -> String {
    let j = |a: &[f64; 3]| format!("{} {} {}", a[0], a[1], a[2]);
    let mut s = String::from("<robot name=\"random\">\n");
    s.push_str(r#"<link name="l0"><inertial><mass value="3"/><inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="2.5"/></inertial></link>"#);
    for (k, l) in links.iter().enumerate() {
        let [a, b, c] = l.abc;
        s.push_str(&format!(
            r#"<link name="l{}"><inertial><origin xyz="{}" rpy="{}"/><mass value="{}"/><inertia ixx="{}" ixy="0" ixz="0" iyy="{}" iyz="0" izz="{}"/></inertial></link>"#,
            k + 1,
            j(&l.com),
            j(&l.irpy),
            l.mass,
            b + c,
            a + c,
            a + b
        ));
    }
    for (k, l) in links.iter().enumerate() {
        let kind = if l.fixed && !force_revolute {
            "fixed"
        } else {
            "revolute"
        };
        s.push_str(&format!(
            r#"<joint name="j{}" type="{kind}"><parent link="l{}"/><child link="l{}"/><origin xyz="{}" rpy="{}"/><axis xyz="{}"/><limit lower="-4" upper="4" effort="1" velocity="1"/></joint>"#,
            k + 1,
            l.parent,
            k + 1,
            j(&l.xyz),
            j(&l.rpy),
            j(&l.axis)
        ));
    }
    s.push_str("</robot>\n");
    s
}

fn cases() -> u32 {
    std::env::var("FFSM_PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(96)
}

#[test]
fn fixed_merging_preserves_kinematics_and_inertia() {
    let n_cases = cases();
    let config = Config {
        cases: n_cases,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7u8; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    let ran = Cell::new(0u32);
    let merged_any = Cell::new(0u32);
    runner
        .run(
            &(tree(), proptest::collection::vec(-3.0..3.0f64, 8)),
            |(links, qs)| {
                ran.set(ran.get() + 1);
                let merged = Model::from_urdf_str(&urdf(&links, false), "merged")
                    .map_err(|e| TestCaseError::fail(e.to_string()))?;
                let full = Model::from_urdf_str(&urdf(&links, true), "full")
                    .map_err(|e| TestCaseError::fail(e.to_string()))?;
                if merged.nq() < full.nq() {
                    merged_any.set(merged_any.get() + 1);
                }
                // q for the merged model; the full model holds the merged joints at 0.
                let qm: Vec<f64> = qs[..merged.nq()].to_vec();
                let names = merged.joint_names();
                let qf: Vec<f64> = full
                    .joint_names()
                    .iter()
                    .map(|n| names.iter().position(|m| m == n).map_or(0.0, |i| qm[i]))
                    .collect();
                prop_assert_eq!(merged.frames().len(), links.len() + 1);
                prop_assert!(abs_diff_eq!(
                    merged.total_mass(),
                    full.total_mass(),
                    epsilon = 1e-12
                ));
                let sm = merged.system_inertia(&qm).unwrap().to_matrix();
                let sf = full.system_inertia(&qf).unwrap().to_matrix();
                prop_assert!(abs_diff_eq!(sm, sf, epsilon = 1e-9 * sf.abs().max()));
                for f in merged.frames() {
                    let a = merged.frame_placement(&qm, &f.name).unwrap();
                    let b = full.frame_placement(&qf, &f.name).unwrap();
                    prop_assert!(abs_diff_eq!(a.rot, b.rot, epsilon = 1e-12));
                    prop_assert!(abs_diff_eq!(a.trans, b.trans, epsilon = 1e-12));
                }
                Ok(())
            },
        )
        .unwrap();
    // Shrinking may add runs; at least the configured cases must have run.
    assert!(ran.get() >= n_cases, "only {} cases ran", ran.get());
    assert!(merged_any.get() > 0, "no case had a fixed joint");
}
