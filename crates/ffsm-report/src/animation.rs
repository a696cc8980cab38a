//! `animation.html`: one self-contained page that animates a run in 3-D (three.js, vendored and embedded) beside time-series panels, with the trajectory, the link poses and the geometry embedded as JSON; nothing is fetched at run time.
//!
//! What is computed here, in Rust, and what the page does:
//!
//! - **Frames.** The run's samples are downsampled to at most [`MAX_FRAMES`] frames: a uniform
//!   stride, the first and last sample, and — exactly — the samples where each panel marked
//!   [`Panel::keep_peaks`] peaks (per component `|x|` and the Euclidean norm over the components),
//!   so the peak torque and the peak end-effector error are on the page as computed.
//! - **Poses.** For every frame, [`ffsm_dynamics::forward_kinematics`] gives each body's pose
//!   `ᴵM_i` and the end-effector frame's origin in Σ_I; they are embedded (position and unit
//!   quaternion `[w, x, y, z]`, rounded to 1e-7), so the page does no kinematics.
//! - **Interpolation (the page).** Between two frames `k`, `k+1` at time `t`, with
//!   `a = (t − t_k)/(t_{k+1} − t_k)`: positions `p_k + a (p_{k+1} − p_k)`, orientations the slerp
//!   of the two quaternions; at a frame's time exactly that frame. The end-effector marker and
//!   `window.ffsmViewer.eePosition()` use the same linear interpolation of the embedded
//!   end-effector samples (docs/conventions.md, "animation.html").
//! - **Geometry.** Each URDF `<visual>` ([`ffsm_dynamics::Visual`]) on its body; STL meshes read
//!   from the URDF's folder and embedded (base64 little-endian `f32` triangle soup); a body
//!   whose own link has no visual is drawn as capsules from its origin to its children's joint
//!   origins and to its frames (merged links, the end effector), the base without visuals also as
//!   the box of its inertia; the payload as the box of its inertia, in its own colour.
//!
//! The page is [`animation_html`]'s string; [`crate::write_report`] writes it as
//! [`ANIMATION_HTML`] with the rest of a report.

use ffsm_dynamics::{Data, FloatingState, Model, VisualGeometry, forward_kinematics};
use ffsm_spatial::{Mat3, Transform, Vec3};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// File name of the page inside a report directory.
pub const ANIMATION_HTML: &str = "animation.html";

/// At most this many frames are embedded (uniform samples and the kept peaks together).
pub const MAX_FRAMES: usize = 2000;

/// The embedded meshes may have at most this many triangles in all (each costs 48 bytes of
/// base64), so that a page stays a few megabytes.
pub const MAX_MESH_TRIANGLES: usize = 60_000;

/// three.js r170 (npm `three@0.170.0`), `build/three.module.min.js`, unmodified.
const THREE_JS: &str = include_str!("../assets/three/three.module.min.js");
/// three.js r170 `examples/jsm/controls/OrbitControls.js`, unmodified.
const ORBIT_CONTROLS_JS: &str = include_str!("../assets/three/OrbitControls.js");
/// The page skeleton with `{{NAME}}` slots.
const PAGE_HTML: &str = include_str!("../assets/viewer/page.html");
/// The page's style sheet.
const VIEWER_CSS: &str = include_str!("../assets/viewer/viewer.css");
/// The classic script that turns the embedded module texts into blob URLs and imports them.
const LOADER_JS: &str = include_str!("../assets/viewer/loader.js");
/// The viewer module (scene, playback, panels, the `window.ffsmViewer` hook).
const VIEWER_JS: &str = include_str!("../assets/viewer/viewer.js");

/// Why a page could not be made: the input and where in it.
#[derive(Debug, thiserror::Error)]
pub enum AnimationError {
    /// The trajectory has no sample.
    #[error("animation: the trajectory has no samples")]
    Empty,
    /// A series does not have one entry per sample, or a row the wrong width.
    #[error("animation: {what} has {got} entries, expected {expected}")]
    Length {
        /// The series, e.g. `panel `Joint torques``.
        what: String,
        /// The expected count.
        expected: usize,
        /// The count found.
        got: usize,
    },
    /// Sample times are not finite and strictly increasing.
    #[error(
        "animation: sample {index}: time {t} s does not follow {prev} s (times must be finite and increase strictly)"
    )]
    Time {
        /// 0-based sample index.
        index: usize,
        /// Its time (s).
        t: f64,
        /// The previous sample's time (s).
        prev: f64,
    },
    /// A value is NaN or infinite.
    #[error("animation: {what} at sample {index} (t = {t} s) is not finite")]
    NonFinite {
        /// The quantity.
        what: String,
        /// 0-based sample index.
        index: usize,
        /// Its time (s).
        t: f64,
    },
    /// The end-effector frame index is not a frame of the model.
    #[error("animation: end-effector frame {index} is not one of the model's {frames} frames")]
    EeFrame {
        /// The index given.
        index: usize,
        /// The model's frame count.
        frames: usize,
    },
    /// Forward kinematics failed at a sample (a state the model does not accept).
    #[error("animation: forward kinematics at sample {index} (t = {t} s): {message}")]
    Kinematics {
        /// 0-based sample index.
        index: usize,
        /// Its time (s).
        t: f64,
        /// ffsm-dynamics' message.
        message: String,
    },
    /// A mesh named by the URDF could not be resolved, read or parsed.
    #[error("animation: mesh `{file}` of link `{link}`: {message}")]
    Mesh {
        /// The link whose `<visual>` names it.
        link: String,
        /// The file name as written in the URDF.
        file: String,
        /// What is wrong.
        message: String,
    },
}

/// One time-series panel beside the 3-D view.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Title, e.g. "Joint torques (applied)".
    pub title: String,
    /// The unit of the values, e.g. "N·m".
    pub unit: String,
    /// One label per component, e.g. `τ1`.
    pub labels: Vec<String>,
    /// One row per trajectory sample, one value per label.
    pub values: Vec<Vec<f64>>,
    /// Keep the samples where this panel peaks (per component and in norm) as exact frames.
    pub keep_peaks: bool,
}

/// Everything the page shows.
#[derive(Debug, Clone)]
pub struct AnimationInput<'a> {
    /// Page title.
    pub title: String,
    /// The robot (its visuals, payload and inertias are drawn).
    pub model: &'a Model,
    /// The folder mesh file names are relative to (the URDF's), `None` when there is none.
    pub mesh_dir: Option<&'a Path>,
    /// The end-effector frame (an index into [`Model::frames`]).
    pub ee_frame: usize,
    /// Sample times (s), strictly increasing.
    pub t: &'a [f64],
    /// The state at each sample (base pose and joint positions are used).
    pub states: &'a [FloatingState],
    /// The desired end-effector path in Σ_I (drawn as a dashed line), if any.
    pub desired_ee: Option<Vec<Vec3>>,
    /// The time-series panels, in display order.
    pub panels: Vec<Panel>,
}

/// The sample indices to embed: a uniform stride, the first and last sample and every kept
/// peak, sorted, at most [`MAX_FRAMES`].
pub fn frame_indices(n: usize, panels: &[Panel]) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let mut peaks = Vec::new();
    for p in panels.iter().filter(|p| p.keep_peaks) {
        let width = p.labels.len();
        let argmax = |f: &dyn Fn(&[f64]) -> f64| {
            (0..p.values.len())
                .max_by(|&a, &b| f(&p.values[a]).total_cmp(&f(&p.values[b])))
                .unwrap_or(0)
        };
        for c in 0..width {
            peaks.push(argmax(&|r: &[f64]| r.get(c).map_or(0.0, |x| x.abs())));
        }
        peaks.push(argmax(&|r: &[f64]| r.iter().map(|x| x * x).sum::<f64>()));
    }
    peaks.sort_unstable();
    peaks.dedup();
    peaks.truncate(MAX_FRAMES / 2);
    let uniform = (MAX_FRAMES - peaks.len()).max(2);
    let stride = (n - 1).div_ceil(uniform - 1).max(1);
    let mut idx: Vec<usize> = (0..n).step_by(stride).collect();
    idx.push(n - 1);
    idx.extend(peaks.into_iter().filter(|&k| k < n));
    idx.sort_unstable();
    idx.dedup();
    idx
}

fn round_to(x: f64, scale: f64) -> f64 {
    (x * scale).round() / scale
}

/// `x` to 6 significant digits.
fn sig6(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return 0.0;
    }
    let e = x.abs().log10().floor() as i32;
    let scale = 10f64.powi(5 - e);
    if scale.is_finite() && scale > 0.0 {
        (x * scale).round() / scale
    } else {
        x
    }
}

/// Position and quaternion `[x, y, z, w, qx, qy, qz]`, rounded to 1e-7.
fn pose7(m: &Transform) -> [f64; 7] {
    let q = m.quat();
    let q = q.quaternion();
    [m.trans[0], m.trans[1], m.trans[2], q.w, q.i, q.j, q.k].map(|x| round_to(x, 1e7))
}

fn vec3(v: &Vec3) -> [f64; 3] {
    [v[0], v[1], v[2]].map(|x| round_to(x, 1e7))
}

/// The box with the rotational inertia `inertia_com` of a uniform solid of `mass`: its side
/// lengths and its axes (the principal axes, a proper rotation). `None` without mass.
pub fn inertia_box(mass: f64, inertia_com: &Mat3) -> Option<(Vec3, Mat3)> {
    if mass <= 0.0 || !mass.is_finite() || !inertia_com.iter().all(|x| x.is_finite()) {
        return None;
    }
    let eig = nalgebra::SymmetricEigen::new(*inertia_com);
    let i = eig.eigenvalues;
    let sq = Vec3::new(
        6.0 * (i[1] + i[2] - i[0]) / mass,
        6.0 * (i[0] + i[2] - i[1]) / mass,
        6.0 * (i[0] + i[1] - i[2]) / mass,
    );
    let largest = sq.max();
    if largest <= 0.0 {
        return None;
    }
    // A flat or thin body gives a zero side: draw it as a thin plate, 1 % of the largest side.
    let floor = 1e-4 * largest;
    let size = sq.map(|s| s.max(floor).sqrt());
    let mut rot = eig.eigenvectors;
    if rot.determinant() < 0.0 {
        rot.set_column(2, &(-rot.column(2)));
    }
    Some((size, rot))
}

/// Standard base64 of `bytes`.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= c.len() {
                o.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                o.push('=');
            }
        }
    }
    o
}

/// The triangles of an STL file (binary or ASCII) as 9 coordinates each, in the file's units.
pub fn parse_stl(bytes: &[u8]) -> Result<Vec<[f32; 9]>, String> {
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if count.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            let mut tris = Vec::with_capacity(count);
            for k in 0..count {
                let at = 84 + 50 * k + 12;
                let mut t = [0f32; 9];
                for (c, x) in t.iter_mut().enumerate() {
                    let o = at + 4 * c;
                    *x = f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
                }
                tris.push(t);
            }
            return finite_triangles(tris);
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        "neither a binary STL (size does not match its triangle count) nor ASCII text".to_string()
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err("not an STL file: binary size mismatch and no ASCII `solid` header".into());
    }
    let mut coords = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let mut w = line.split_whitespace();
        if w.next() != Some("vertex") {
            continue;
        }
        for _ in 0..3 {
            let c = w
                .next()
                .ok_or_else(|| format!("line {}: a vertex needs 3 coordinates", ln + 1))?;
            coords.push(
                c.parse::<f32>()
                    .map_err(|_| format!("line {}: {c:?} is not a number", ln + 1))?,
            );
        }
    }
    if coords.len() % 9 != 0 {
        return Err(format!(
            "{} vertices do not make whole triangles",
            coords.len() / 3
        ));
    }
    let tris = coords
        .chunks(9)
        .map(|c| {
            let mut t = [0f32; 9];
            t.copy_from_slice(c);
            t
        })
        .collect();
    finite_triangles(tris)
}

fn finite_triangles(t: Vec<[f32; 9]>) -> Result<Vec<[f32; 9]>, String> {
    if t.is_empty() {
        return Err("has no triangles".into());
    }
    match t.iter().position(|x| x.iter().any(|v| !v.is_finite())) {
        Some(k) => Err(format!("triangle {} has a non-finite coordinate", k + 1)),
        None => Ok(t),
    }
}

/// Resolves a URDF mesh file name: `file://` stripped, relative names against `dir`.
fn resolve_mesh(filename: &str, dir: Option<&Path>) -> Result<PathBuf, String> {
    if filename.starts_with("package://") {
        return Err("`package://` names are not resolved (no ROS package path); name the file relative to the URDF".into());
    }
    let p = PathBuf::from(filename.strip_prefix("file://").unwrap_or(filename));
    if p.is_absolute() {
        return Ok(p);
    }
    match dir {
        Some(d) => Ok(d.join(p)),
        None => Err("a relative name needs the URDF's folder, which this run does not have".into()),
    }
}

/// The shapes of every body (in the body's frame) and the payload box, as JSON.
fn geometry(input: &AnimationInput<'_>) -> Result<(Vec<Value>, Value), AnimationError> {
    let model = input.model;
    let bodies = model.bodies();
    let frames = model.frames();
    let mut shapes: Vec<Vec<Value>> = vec![Vec::new(); bodies.len()];
    let mut triangles = 0usize;
    for v in model.visuals() {
        let frame = &frames[v.frame];
        let m = frame.placement.compose(&v.origin);
        let mut s = match &v.geometry {
            VisualGeometry::Box { size } => json!({"type": "box", "size": vec3(size)}),
            VisualGeometry::Cylinder { radius, length } => {
                json!({"type": "cylinder", "radius": radius, "length": length})
            }
            VisualGeometry::Capsule { radius, length } => {
                json!({"type": "capsule_z", "radius": radius, "length": length})
            }
            VisualGeometry::Sphere { radius } => json!({"type": "sphere", "radius": radius}),
            VisualGeometry::Mesh { filename, scale } => {
                let err = |message: String| AnimationError::Mesh {
                    link: frame.name.clone(),
                    file: filename.clone(),
                    message,
                };
                let path = resolve_mesh(filename, input.mesh_dir).map_err(err)?;
                if !path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("stl"))
                {
                    return Err(err(
                        "only STL meshes are embedded (convert it to STL)".into()
                    ));
                }
                let bytes = std::fs::read(&path)
                    .map_err(|e| err(format!("cannot read `{}`: {e}", path.display())))?;
                let tris = parse_stl(&bytes).map_err(err)?;
                triangles += tris.len();
                if triangles > MAX_MESH_TRIANGLES {
                    return Err(err(format!(
                        "the meshes have more than {MAX_MESH_TRIANGLES} triangles in all; decimate them"
                    )));
                }
                let mut raw = Vec::with_capacity(tris.len() * 36);
                for t in &tris {
                    for (c, x) in t.iter().enumerate() {
                        // Scale in double precision, store as f32.
                        let y = (f64::from(*x) * scale[c % 3]) as f32;
                        raw.extend_from_slice(&y.to_le_bytes());
                    }
                }
                json!({"type": "mesh", "triangles": tris.len(), "positions": base64(&raw)})
            }
        };
        s["pose"] = json!(pose7(&m));
        s["color"] = json!(v.rgba);
        shapes[frame.body].push(s);
    }
    // Capsules for bodies without visuals: from the body origin to each child's joint origin and
    // to each of the body's frames away from its origin.
    let reach: f64 = bodies
        .iter()
        .map(|b| b.placement.trans.norm())
        .chain(frames.iter().map(|f| f.placement.trans.norm()))
        .sum();
    let radius = (0.02 * reach).max(1e-3);
    for (i, b) in bodies.iter().enumerate() {
        let own_visual = model
            .visuals()
            .iter()
            .any(|v| frames[v.frame].name == b.name);
        if own_visual {
            continue;
        }
        let mut ends: Vec<Vec3> = bodies
            .iter()
            .filter(|c| c.parent == Some(i))
            .map(|c| c.placement.trans)
            .chain(
                frames
                    .iter()
                    .filter(|f| f.body == i)
                    .map(|f| f.placement.trans),
            )
            .filter(|p| p.norm() > 1e-9)
            .collect();
        ends.dedup_by(|a, b| (*a - *b).norm() < 1e-9);
        if i == 0
            && let Some((size, rot)) = inertia_box(b.inertia.mass, &b.inertia.inertia_com)
        {
            let m = Transform::new(rot, b.inertia.com);
            shapes[0].push(
                json!({"type": "box", "size": vec3(&size), "pose": pose7(&m), "color": null}),
            );
        }
        for e in &ends {
            shapes[i].push(json!({"type": "capsule", "from": [0.0, 0.0, 0.0], "to": vec3(e), "radius": radius}));
        }
        if shapes[i].is_empty() {
            shapes[i].push(json!({"type": "sphere", "radius": 2.0 * radius, "pose": pose7(&Transform::from_translation(b.inertia.com)), "color": null}));
        }
    }
    let payload = match model.payload() {
        None => Value::Null,
        Some(p) => match inertia_box(p.mass, &p.inertia) {
            None => Value::Null,
            Some((size, rot)) => json!({
                "body": p.body,
                "attached_to": p.attached_to,
                "mass": p.mass,
                "size": vec3(&size),
                "pose": pose7(&Transform::new(rot, p.com)),
            }),
        },
    };
    let bodies_json = bodies
        .iter()
        .zip(shapes)
        .map(|(b, s)| json!({"name": b.name, "shapes": s}))
        .collect();
    Ok((bodies_json, payload))
}

/// Checks lengths, times and finiteness of the input.
fn validate(input: &AnimationInput<'_>) -> Result<(), AnimationError> {
    let n = input.t.len();
    if n == 0 {
        return Err(AnimationError::Empty);
    }
    let len = |what: String, expected: usize, got: usize| {
        if got == expected {
            Ok(())
        } else {
            Err(AnimationError::Length {
                what,
                expected,
                got,
            })
        }
    };
    len("the states".into(), n, input.states.len())?;
    if let Some(d) = &input.desired_ee {
        if d.is_empty() {
            return Err(AnimationError::Length {
                what: "the desired end-effector path".into(),
                expected: 1,
                got: 0,
            });
        }
        if let Some(k) = d.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(AnimationError::NonFinite {
                what: "the desired end-effector path".into(),
                index: k,
                t: f64::NAN,
            });
        }
    }
    let mut prev = f64::NEG_INFINITY;
    for (k, &t) in input.t.iter().enumerate() {
        if !t.is_finite() || t <= prev {
            return Err(AnimationError::Time { index: k, t, prev });
        }
        prev = t;
    }
    for (k, s) in input.states.iter().enumerate() {
        let finite = s.base_position.iter().all(|x| x.is_finite())
            && s.base_orientation.coords.iter().all(|x| x.is_finite())
            && s.q.iter().all(|x| x.is_finite());
        if !finite {
            return Err(AnimationError::NonFinite {
                what: "the state (base pose or joint positions)".into(),
                index: k,
                t: input.t[k],
            });
        }
    }
    for p in &input.panels {
        let what = format!("panel `{}`", p.title);
        len(what.clone(), n, p.values.len())?;
        for (k, row) in p.values.iter().enumerate() {
            len(format!("{what} row {k}"), p.labels.len(), row.len())?;
            if !row.iter().all(|x| x.is_finite()) {
                return Err(AnimationError::NonFinite {
                    what,
                    index: k,
                    t: input.t[k],
                });
            }
        }
    }
    if input.ee_frame >= input.model.frames().len() {
        return Err(AnimationError::EeFrame {
            index: input.ee_frame,
            frames: input.model.frames().len(),
        });
    }
    Ok(())
}

/// The embedded data (the `ffsm-data` JSON of the page): geometry, frame times, per-frame body
/// poses and end-effector positions, panels. Keys are described in docs/conventions.md.
pub fn animation_data(input: &AnimationInput<'_>) -> Result<Value, AnimationError> {
    validate(input)?;
    let model = input.model;
    let idx = frame_indices(input.t.len(), &input.panels);
    let (bodies, payload) = geometry(input)?;
    let mut data = Data::new(model);
    let nb = model.bodies().len();
    let mut poses = Vec::with_capacity(idx.len() * nb * 7);
    let mut ee = Vec::with_capacity(idx.len() * 3);
    for &k in &idx {
        let s = &input.states[k];
        let t = input.t[k];
        let kin = |message: String| AnimationError::Kinematics {
            index: k,
            t,
            message,
        };
        forward_kinematics(model, &mut data, &s.base_pose(), s.q.as_slice())
            .map_err(|e| kin(e.to_string()))?;
        for i in 0..nb {
            let m = data
                .body_pose(i)
                .ok_or_else(|| kin(format!("no pose for body {i}")))?;
            poses.extend(pose7(m));
        }
        let e = data
            .frame_pose(input.ee_frame)
            .ok_or_else(|| kin("no end-effector pose".into()))?;
        ee.extend(vec3(&e.trans));
    }
    let desired = input.desired_ee.as_ref().map(|d| {
        let stride = d.len().div_ceil(MAX_FRAMES).max(1);
        let mut k: Vec<usize> = (0..d.len()).step_by(stride).collect();
        if k.last() != Some(&(d.len() - 1)) {
            k.push(d.len() - 1);
        }
        k.iter().flat_map(|&i| vec3(&d[i])).collect::<Vec<f64>>()
    });
    let panels: Vec<Value> = input
        .panels
        .iter()
        .map(|p| {
            json!({
                "title": p.title,
                "unit": p.unit,
                "labels": p.labels,
                "values": idx.iter().flat_map(|&k| p.values[k].iter().map(|&x| sig6(x))).collect::<Vec<f64>>(),
            })
        })
        .collect();
    let ee_name = &model.frames()[input.ee_frame].name;
    Ok(json!({
        "format": "ffsm-animation/1",
        "title": input.title,
        "robot": model.name(),
        "ee_frame": ee_name,
        "source_samples": input.t.len(),
        "t": idx.iter().map(|&k| input.t[k]).collect::<Vec<f64>>(),
        "bodies": bodies,
        "payload": payload,
        "body_poses": poses,
        "ee": ee,
        "desired_ee": desired,
        "panels": panels,
    }))
}

/// Escapes text for an HTML element's content or a double-quoted attribute.
fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// JavaScript source made safe inside a `<script>` element: `</script` and `<!--` cannot occur
/// in it afterwards (`<\/script` and `<\!--` mean the same in JS strings, regexes and comments).
fn script_safe(js: &str) -> String {
    js.replace("</script", "<\\/script")
        .replace("</SCRIPT", "<\\/SCRIPT")
        .replace("<!--", "<\\!--")
}

/// Fills the `{{NAME}}` slots of `template` (slots inside filled-in text are not expanded).
fn fill(template: &str, slots: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + slots.iter().map(|s| s.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(a) = rest.find("{{") {
        out.push_str(&rest[..a]);
        let after = &rest[a + 2..];
        match after.find("}}") {
            Some(b) => {
                let name = &after[..b];
                match slots.iter().find(|(n, _)| *n == name) {
                    Some((_, v)) => out.push_str(v),
                    None => {
                        out.push_str("{{");
                        out.push_str(name);
                        out.push_str("}}");
                    }
                }
                rest = &after[b + 2..];
            }
            None => {
                out.push_str(&rest[a..]);
                rest = "";
            }
        }
    }
    out.push_str(rest);
    out
}

/// The whole page: three.js, the viewer and the data of [`animation_data`] in one HTML file.
pub fn animation_html(input: &AnimationInput<'_>) -> Result<String, AnimationError> {
    let data = animation_data(input)?;
    // `<` only occurs inside JSON strings, where `\u003c` is the same character.
    let data = data.to_string().replace('<', "\\u003c");
    Ok(fill(
        PAGE_HTML,
        &[
            ("TITLE", &html_escape(&input.title)),
            ("CSS", &VIEWER_CSS.replace("</", "<\\/")),
            ("DATA", &data),
            ("THREE", &script_safe(THREE_JS)),
            ("ORBIT", &script_safe(ORBIT_CONTROLS_JS)),
            ("VIEWER", &script_safe(VIEWER_JS)),
            ("LOADER", &script_safe(LOADER_JS)),
        ],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_examples() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn vendored_scripts_need_no_escaping() {
        for js in [THREE_JS, ORBIT_CONTROLS_JS, VIEWER_JS, LOADER_JS] {
            assert_eq!(script_safe(js), js);
        }
    }

    #[test]
    fn slots_are_filled_once() {
        assert_eq!(
            fill("a{{X}}b{{Y}}c{{Z}}", &[("X", "{{Y}}"), ("Y", "2")]),
            "a{{Y}}b2c{{Z}}"
        );
    }

    #[test]
    fn the_inertia_box_has_the_inertia() {
        // A 2 × 4 × 6 box of 3 kg, turned.
        let (a, b, c, m) = (2.0, 4.0, 6.0, 3.0);
        let d = Mat3::from_diagonal(&Vec3::new(
            m * (b * b + c * c) / 12.0,
            m * (a * a + c * c) / 12.0,
            m * (a * a + b * b) / 12.0,
        ));
        let r = Transform::from_rpy(0.3, -0.2, 1.1).rot;
        let (size, rot) = inertia_box(m, &(r * d * r.transpose())).unwrap();
        let mut s: Vec<f64> = size.iter().copied().collect();
        s.sort_by(f64::total_cmp);
        approx::assert_relative_eq!(s.as_slice(), [a, b, c].as_slice(), epsilon = 1e-9);
        approx::assert_relative_eq!(rot.determinant(), 1.0, epsilon = 1e-12);
        assert!(inertia_box(0.0, &d).is_none());
    }

    #[test]
    fn stl_in_both_encodings() {
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let t = parse_stl(ascii.as_bytes()).unwrap();
        assert_eq!(t, vec![[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]]);
        let mut bin = vec![0u8; 80];
        bin.extend(1u32.to_le_bytes());
        bin.extend([0u8; 12]);
        for x in t[0] {
            bin.extend(x.to_le_bytes());
        }
        bin.extend([0u8; 2]);
        assert_eq!(parse_stl(&bin).unwrap(), t);
        assert!(
            parse_stl(b"solid x\nvertex 0 0\n")
                .unwrap_err()
                .contains("line 2")
        );
        assert!(parse_stl(b"garbage").unwrap_err().contains("not an STL"));
    }
}
