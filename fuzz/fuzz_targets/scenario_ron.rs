//! Fuzz target: planning-scenario RON text → `ffsm_planner::file::parse_ron`, then `Problem::new` against the repository's robots (embedded, no file is read); any panic is a bug, errors must be typed and name the file, and a scenario that validates must give finite, consistent derived quantities.

#![no_main]

use std::path::{Path, PathBuf};
use std::sync::LazyLock;

use ffsm_dynamics::{Model, Payload};
use ffsm_planner::file::{MAX_GRID_STEPS, parse_ron};
use ffsm_planner::trajectory::JointTrajectory;
use ffsm_planner::{PlannerError, Problem};
use libfuzzer_sys::fuzz_target;

/// A robot of the repository: the bare model and, when it has one, its payload.
struct Robot {
    bare: Model,
    payload: Option<Payload>,
}

fn robot(urdf: &str, name: &str, payload: Option<(&str, &str)>) -> Robot {
    let bare = Model::from_urdf_str(urdf, name).expect("repository robot loads");
    let payload = payload.map(|(text, file)| {
        let p = Payload::from_ron_str(text, file).expect("repository payload parses");
        bare.with_payload(&p).expect("repository payload applies");
        p
    });
    Robot { bare, payload }
}

/// The robots a scenario may name, by file stem; any other name gets ffsm7.
static ROBOTS: LazyLock<Vec<(&'static str, Robot)>> = LazyLock::new(|| {
    vec![
        (
            "ffsm7",
            robot(
                include_str!("../../robots/ffsm7.urdf"),
                "robots/ffsm7.urdf",
                Some((
                    include_str!("../../robots/ffsm7.payload.ron"),
                    "robots/ffsm7.payload.ron",
                )),
            ),
        ),
        (
            "sat6",
            robot(
                include_str!("../../robots/sat6.urdf"),
                "robots/sat6.urdf",
                Some((
                    include_str!("../../robots/sat6.payload.ron"),
                    "robots/sat6.payload.ron",
                )),
            ),
        ),
        (
            "dual6",
            robot(
                include_str!("../../robots/dual6.urdf"),
                "robots/dual6.urdf",
                Some((
                    include_str!("../../robots/dual6.payload.ron"),
                    "robots/dual6.payload.ron",
                )),
            ),
        ),
        (
            "planar2",
            robot(
                include_str!("../../crates/ffsm-planner/tests/data/planar2.urdf"),
                "planar2.urdf",
                None,
            ),
        ),
    ]
});

const LABEL: &str = "fuzz-scenario.ron";

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = Path::new(LABEL);
    let spec = match parse_ron(text, file) {
        Ok(spec) => spec,
        Err(e) => {
            assert!(matches!(e, PlannerError::Parse { .. }), "{e:?}");
            assert!(e.to_string().contains(LABEL), "{e}");
            return;
        }
    };
    let stem = spec
        .robot
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("");
    let robots = &*ROBOTS;
    let r = robots
        .iter()
        .find(|(name, _)| *name == stem)
        .map_or(&robots[0].1, |(_, r)| r);
    let payload = match (&spec.payload, &r.payload) {
        (Some(_), Some(p)) => Some(p.clone()),
        _ => None,
    };
    let n = r.bare.nq();
    let sc = match Problem::new(
        spec,
        file,
        PathBuf::from("robot.urdf"),
        None,
        r.bare.clone(),
        payload,
    ) {
        Ok(sc) => sc,
        Err(e) => {
            assert!(matches!(e, PlannerError::Field { .. }), "{e:?}");
            assert!(e.to_string().contains(LABEL), "{e}");
            return;
        }
    };
    // Validated: the derived quantities the planner starts from are finite and consistent.
    assert_eq!(sc.n(), n);
    let (q0, qd0) = (sc.q0(), sc.qd0());
    assert!(q0.len() == n && qd0.len() == n && finite(q0) && finite(qd0));
    let pose = sc.base_pose0();
    let r = pose.rot;
    assert!(
        finite(r.as_slice()) && finite(pose.trans.as_slice()),
        "{pose:?}"
    );
    let orth = (r.transpose() * r - ffsm_spatial::Mat3::identity()).amax();
    assert!(orth < 1e-9 && r.determinant() > 0.0, "not a rotation: {r}");
    let l = sc.limits();
    assert!(l.ee_position_tol > 0.0 && l.ee_position_tol.is_finite());
    assert!(l.ee_orientation_tol > 0.0 && l.ee_orientation_tol.is_finite());
    assert!(l.base_rate_max.iter().all(|&w| w > 0.0 && w.is_finite()));
    assert!(l.u_min.len() == n && l.u_max.len() == n && l.joint_rate_max.len() == n);
    for i in 0..n {
        assert!(l.u_min[i] < 0.0 && l.u_max[i] > 0.0);
        assert!(l.u_min[i].is_finite() && l.u_max[i].is_finite());
        assert!(l.joint_rate_max[i] > 0.0 && l.joint_rate_max[i].is_finite());
    }
    let w = &sc.weights().initial;
    assert!(w.q.len() == 2 * n && w.r.len() == n && w.s.len() == 6);
    assert!(w.q.iter().chain(&w.s).all(|&x| x >= 0.0 && x.is_finite()));
    assert!(w.r.iter().all(|&x| x > 0.0 && x.is_finite()));
    let g = sc.grid();
    let end = sc.motion_end();
    assert!(
        end.is_finite() && end <= g.horizon + 1e-9,
        "{end} > {}",
        g.horizon
    );
    let steps = (g.horizon + g.settle) / g.dt;
    assert!(
        steps.is_finite() && steps <= MAX_GRID_STEPS,
        "{steps} steps"
    );
    if let Some(mv) = sc.joint_move() {
        // The desired joint path is finite at its ends, inside and on the grid's last sample.
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let t_end = mv.t0 + mv.duration;
        for t in [
            0.0,
            mv.t0,
            mv.t0 + 0.25 * mv.duration,
            mv.t0 + 0.5 * mv.duration,
            t_end,
            g.horizon + g.settle,
        ] {
            mv.sample(t, &mut q, &mut qd, &mut qdd);
            assert!(
                finite(&q) && finite(&qd) && finite(&qdd),
                "desired path not finite at t = {t}: {q:?} {qd:?} {qdd:?}"
            );
        }
    }
});
