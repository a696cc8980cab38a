//! CARE against closed-form solutions: scalar, double integrator, CAREX (Benner–Laub–Mehrmann
//! 1995 / SLICOT BB01AD) examples with known X, and the 14-state FFSM SDRE problem.

mod common;

use approx::{assert_abs_diff_eq, assert_relative_eq};
use common::*;
use faer::{Mat, MatRef};
use ffsm_riccati::{CareOptions, care, care_warm};

/// Solves with the default options and checks the solver's relative residual against the one
/// of [`independent_care_residual`] on the returned X: they agree within a factor 4, or both are
/// at the rounding level `64·n·eps` of the independent evaluation.
fn solve(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>) -> ffsm_riccati::CareSolution {
    let s = care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &CareOptions::default(),
    )
    .expect("care");
    let indep =
        independent_care_residual(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.x.as_ref());
    let floor = 64.0 * a.nrows() as f64 * f64::EPSILON;
    assert!(
        indep <= (4.0 * s.relative_residual).max(floor),
        "independent residual {indep:e}, solver's {:e}",
        s.relative_residual
    );
    s
}

fn check_basic(s: &ffsm_riccati::CareSolution) {
    assert!(is_exactly_symmetric(s.x.as_ref()));
    assert!(
        s.closed_loop_max_real < 0.0,
        "closed loop {}",
        s.closed_loop_max_real
    );
}

#[test]
fn scalar_care_closed_form() {
    // a x·2 − x² b²/r + q = 0  ⇒  x = r(a + √(a² + b²q/r))/b²
    for &(a, b, q, r) in &[
        (1.0, 1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0, 0.1),
        (5.0, 2.0, 0.0, 1.0), // Q = 0, unstable A: X = 2ar/b²
        (1e-3, 1e3, 1e6, 1e-4),
    ] {
        let s = solve(
            &from_rows(&[&[a]]),
            &from_rows(&[&[b]]),
            &from_rows(&[&[q]]),
            &from_rows(&[&[r]]),
        );
        let x = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        assert_relative_eq!(s.x[(0, 0)], x, max_relative = 1e-14);
        assert!(s.relative_residual < 1e-15);
        check_basic(&s);
        // closed loop a − b²x/r = −√(a² + b²q/r)
        let cl = -(a * a + b * b * q / r).sqrt();
        assert_relative_eq!(s.closed_loop_max_real, cl, max_relative = 1e-13);
    }
}

#[test]
fn double_integrator_closed_form() {
    // A = [[0,1],[0,0]], B = [0;1], Q = diag(q1,q2), R = r:
    // x12 = √(q1 r), x22 = √(r(2 x12 + q2)), x11 = x12 x22 / r
    for &(q1, q2, r) in &[
        (1.0, 0.0, 1.0),
        (1.0, 2.0, 1.0),
        (1e4, 1e-2, 1e-3),
        (1e10, 1e8, 1.0),
    ] {
        let a = from_rows(&[&[0.0, 1.0], &[0.0, 0.0]]);
        let b = from_rows(&[&[0.0], &[1.0]]);
        let s = solve(&a, &b, &diag(&[q1, q2]), &from_rows(&[&[r]]));
        let x12 = (q1 * r).sqrt();
        let x22 = (r * (2.0 * x12 + q2)).sqrt();
        let x11 = x12 * x22 / r;
        let exact = from_rows(&[&[x11, x12], &[x12, x22]]);
        assert!(
            rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-13,
            "q1={q1}: {:?}",
            s.x
        );
        assert!(s.relative_residual < 1e-14, "{}", s.relative_residual);
        check_basic(&s);
    }
}

#[test]
fn diagonal_decoupled_closed_form() {
    // Decoupled scalar problems rotated by a random orthogonal V: A = V diag(a) Vᵀ, B = V diag(b),
    // Q = V diag(q) Vᵀ, R = I ⇒ X = V diag(x) Vᵀ.
    let mut rng = Rng(42);
    let n = 9;
    let v = random_orthogonal(n, &mut rng);
    let av: Vec<f64> = (0..n).map(|i| i as f64 - 4.0).collect();
    let bv: Vec<f64> = (0..n).map(|i| 0.5 + 0.25 * i as f64).collect();
    let qv: Vec<f64> = (0..n).map(|i| 10f64.powi(i as i32 - 4)).collect();
    let xv: Vec<f64> = (0..n)
        .map(|i| (av[i] + (av[i] * av[i] + bv[i] * bv[i] * qv[i]).sqrt()) / (bv[i] * bv[i]))
        .collect();
    let a = &v * diag(&av) * v.transpose();
    let b = &v * diag(&bv);
    let q = &v * diag(&qv) * v.transpose();
    let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    let exact = &v * diag(&xv) * v.transpose();
    let s = solve(&a, &b, &q, &eye(n));
    assert!(
        rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-12,
        "{}",
        rel_diff(s.x.as_ref(), exact.as_ref())
    );
    assert!(s.relative_residual < 1e-14);
    check_basic(&s);
}

#[test]
fn carex_1_1_and_1_2() {
    // 1.1: A = [[0,1],[0,0]], B = [0;1], Q = diag(1,2), R = 1: X = [[2,1],[1,2]].
    let s = solve(
        &from_rows(&[&[0.0, 1.0], &[0.0, 0.0]]),
        &from_rows(&[&[0.0], &[1.0]]),
        &diag(&[1.0, 2.0]),
        &eye(1),
    );
    let exact = from_rows(&[&[2.0, 1.0], &[1.0, 2.0]]);
    assert!(rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-15);
    // 1.2: A = [[4,3],[-4.5,-3.5]], B = [1;-1], Q = [[9,6],[6,4]], R = 1: X = (1+√2)·Q.
    let q = from_rows(&[&[9.0, 6.0], &[6.0, 4.0]]);
    let s = solve(
        &from_rows(&[&[4.0, 3.0], &[-4.5, -3.5]]),
        &from_rows(&[&[1.0], &[-1.0]]),
        &q,
        &eye(1),
    );
    let exact = Mat::from_fn(2, 2, |i, j| (1.0 + 2f64.sqrt()) * q[(i, j)]);
    assert!(rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-14, "{:?}", s.x);
    check_basic(&s);
}

/// CAREX 2.1 (Arnold & Laub 1984 Ex. 1): A = diag(1, −2), B = [ε; 0], Q = [[1,1],[1,1]], R = 1;
/// (A, B) becomes unstabilizable as ε → 0 and X₁₁ = (1 + √(1+ε²))/ε² blows up.
#[test]
fn carex_2_1_nearly_unstabilizable() {
    for &eps in &[1.0, 1e-2, 1e-4, 1e-6] {
        let a = diag(&[1.0, -2.0]);
        let b = from_rows(&[&[eps], &[0.0]]);
        let q = from_rows(&[&[1.0, 1.0], &[1.0, 1.0]]);
        let s = solve(&a, &b, &q, &eye(1));
        let t = (1.0f64 + eps * eps).sqrt();
        let x11 = (1.0 + t) / (eps * eps);
        let x12 = 1.0 / (2.0 + t);
        let x22 = (1.0 - eps * x12) * (1.0 + eps * x12) / 4.0;
        let exact = from_rows(&[&[x11, x12], &[x12, x22]]);
        // normwise (the small entries are only determined to eps·‖X‖), and the dominant X11
        assert!(
            rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-13,
            "eps={eps}: {:?}",
            s.x
        );
        assert_relative_eq!(s.x[(0, 0)], x11, max_relative = 1e-13);
        assert!(
            s.relative_residual < 1e-14,
            "eps={eps}: {:e}",
            s.relative_residual
        );
        check_basic(&s);
    }
}

/// CAREX 2.3 (Kenney, Laub & Wette 1989 Ex. 2): A = [[0, ε],[0, 0]], B = [0; 1], Q = I, R = 1;
/// ill-conditioned as ε → ∞: X = [[√(1+2ε)/ε, 1], [1, √(1+2ε)]].
#[test]
fn carex_2_3_ill_conditioned_large_eps() {
    for &eps in &[1.0, 1e3, 1e5, 1e7] {
        let a = from_rows(&[&[0.0, eps], &[0.0, 0.0]]);
        let b = from_rows(&[&[0.0], &[1.0]]);
        let s = solve(&a, &b, &eye(2), &eye(1));
        let t = (1.0 + 2.0 * eps).sqrt();
        let exact = from_rows(&[&[t / eps, 1.0], &[1.0, t]]);
        for i in 0..2 {
            for j in 0..2 {
                let e = ((s.x[(i, j)] - exact[(i, j)]) / exact[(i, j)]).abs();
                assert!(e < 1e-9, "eps={eps} X[{i},{j}] rel err {e:e}");
            }
        }
        assert!(
            s.relative_residual < 1e-14,
            "eps={eps}: {:e}",
            s.relative_residual
        );
        check_basic(&s);
    }
}

/// CAREX 2.4 (Bai & Qian 1994): A = [[1+ε, 1],[1, 1+ε]], G = I, Q = ε²I; the Hamiltonian is
/// ill-conditioned as ε → 0.
#[test]
fn carex_2_4_ill_conditioned_hamiltonian() {
    for &eps in &[1.0, 1e-2, 1e-4, 1e-6] {
        let t = eps + 1.0;
        let a = from_rows(&[&[t, 1.0], &[1.0, t]]);
        let s = solve(&a, &eye(2), &diag(&[eps * eps, eps * eps]), &eye(2));
        let x11 = (2.0 * t + 2f64.sqrt() * ((t * t + 1.0).sqrt() + eps)) / 2.0;
        let x12 = x11 / (x11 - t);
        let exact = from_rows(&[&[x11, x12], &[x12, x11]]);
        assert!(
            rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-12,
            "eps={eps}: {:?}",
            s.x
        );
        assert!(s.relative_residual < 1e-14);
        check_basic(&s);
    }
}

/// CAREX 2.5 (Laub 1992, H∞-type): A = [[3−ε, 1],[4, 2−ε]], B = [1; 1], indefinite
/// Q = [[4ε−11, 2ε−5],[2ε−5, 2ε−2]], R = 1; Hamiltonian eigenvalues ±ε ± i, X = [[2,1],[1,1]].
#[test]
fn carex_2_5_eigenvalues_near_axis() {
    for &eps in &[1.0, 1e-1, 1e-3] {
        let a = from_rows(&[&[3.0 - eps, 1.0], &[4.0, 2.0 - eps]]);
        let b = from_rows(&[&[1.0], &[1.0]]);
        let q = from_rows(&[
            &[4.0 * eps - 11.0, 2.0 * eps - 5.0],
            &[2.0 * eps - 5.0, 2.0 * eps - 2.0],
        ]);
        let s = solve(&a, &b, &q, &eye(1));
        let exact = from_rows(&[&[2.0, 1.0], &[1.0, 1.0]]);
        assert!(
            rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-12,
            "eps={eps}: {:?}",
            s.x
        );
        check_basic(&s);
        assert_abs_diff_eq!(s.closed_loop_max_real, -eps, epsilon = 1e-10);
    }
}

/// CAREX 2.6 (Petkov, Christov & Konstantinov 1987): increasingly badly scaled as ε → ∞.
/// V = I − (2/3)·11ᵀ, A = V·diag(ε, 2ε, 3ε)·V, B = I, R = εI, Q = V·diag(1/ε, 1, ε)·V,
/// X = V·diag(ε² + √(ε⁴+1), 2ε² + √(4ε⁴+ε), 3ε² + ε√(9ε²+1))·V.
#[test]
fn carex_2_6_badly_scaled() {
    for &eps in &[1.0, 1e2, 1e4, 1e6] {
        let v = Mat::from_fn(3, 3, |i, j| if i == j { 1.0 / 3.0 } else { -2.0 / 3.0 });
        let a = &v * diag(&[eps, 2.0 * eps, 3.0 * eps]) * &v;
        let a = Mat::from_fn(3, 3, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
        let q = &v * diag(&[1.0 / eps, 1.0, eps]) * &v;
        let q = Mat::from_fn(3, 3, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
        let r = diag(&[eps, eps, eps]);
        let e2 = eps * eps;
        let xd = [
            e2 + (e2 * e2 + 1.0).sqrt(),
            2.0 * e2 + (4.0 * e2 * e2 + eps).sqrt(),
            3.0 * e2 + eps * (9.0 * e2 + 1.0).sqrt(),
        ];
        let exact = &v * diag(&xd) * &v;
        let s = solve(&a, &eye(3), &q, &r);
        assert!(
            rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-12,
            "eps={eps}: {:e}",
            rel_diff(s.x.as_ref(), exact.as_ref())
        );
        assert!(
            s.relative_residual < 1e-14,
            "eps={eps}: {:e}",
            s.relative_residual
        );
        check_basic(&s);
    }
}

/// CAREX 2.8 (Arnold & Laub 1984 Ex. 2): poor separation of the closed-loop spectrum as ε → 0.
/// No closed form: residual and stability. For ε ≤ 1e-4 a closed-loop pole sits at ≈ −ε²/2,
/// inside the default imaginary-axis band (`imag_axis_tol·‖H‖₁`, 1e-8 relative, the accuracy of a
/// double eigenvalue on the axis): refused by default, solved when the band is switched off.
#[test]
fn carex_2_8_poor_separation() {
    let data = |eps: f64| {
        let a = from_rows(&[
            &[-eps, 1.0, 0.0, 0.0],
            &[-1.0, -eps, 0.0, 0.0],
            &[0.0, 0.0, eps, 1.0],
            &[0.0, 0.0, -1.0, eps],
        ]);
        (
            a,
            Mat::from_fn(4, 1, |_, _| 1.0),
            Mat::from_fn(4, 4, |_, _| 1.0),
            eye(1),
        )
    };
    for &eps in &[1.0, 1e-2] {
        let (a, b, q, r) = data(eps);
        let s = solve(&a, &b, &q, &r);
        assert!(
            s.relative_residual < 1e-13,
            "eps={eps}: {:e}",
            s.relative_residual
        );
        check_basic(&s);
    }
    for &eps in &[1e-4, 1e-6] {
        let (a, b, q, r) = data(eps);
        let e = care(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            &CareOptions::default(),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                ffsm_riccati::RiccatiError::ImaginaryAxisEigenvalues { .. }
            ),
            "{e}"
        );
        let opts = CareOptions {
            imag_axis_tol: 0.0,
            ..CareOptions::default()
        };
        let s =
            care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts).expect("care without band");
        assert!(s.relative_residual < 1e-13, "{:e}", s.relative_residual);
        check_basic(&s);
    }
}

/// CAREX 3.2 (Laub 1979 Ex. 5): circulant A (−2 diagonal, 1 on the cyclic off-diagonals), B = C =
/// R = I. X is circulant with first column x_j = (1/n)Σ_i d_i cos(2π(i)(j)/n),
/// d_i = −2 + 2c_i + √(5 + 4c_i(c_i − 2)), c_i = cos(2πi/n).
#[test]
fn carex_3_2_circulant() {
    for &n in &[8usize, 20, 64] {
        let a = Mat::from_fn(n, n, |i, j| {
            if i == j {
                -2.0
            } else if (i + 1) % n == j || (j + 1) % n == i {
                1.0
            } else {
                0.0
            }
        });
        let t = 2.0 * std::f64::consts::PI / n as f64;
        let d: Vec<f64> = (0..n)
            .map(|i| {
                let c = (t * i as f64).cos();
                -2.0 + 2.0 * c + (5.0 + 4.0 * c * (c - 2.0)).sqrt()
            })
            .collect();
        let col: Vec<f64> = (0..n)
            .map(|j| {
                (0..n)
                    .map(|i| d[i] * (t * (i * j) as f64).cos())
                    .sum::<f64>()
                    / n as f64
            })
            .collect();
        let exact = Mat::from_fn(n, n, |i, j| col[(i + n - j) % n]);
        let s = solve(&a, &eye(n), &eye(n), &eye(n));
        assert!(
            rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-13,
            "n={n}: {:e}",
            rel_diff(s.x.as_ref(), exact.as_ref())
        );
        assert!(s.relative_residual < 1e-14);
        check_basic(&s);
    }
}

/// CAREX 3.1 (Laub 1979 Ex. 4): string of l high-speed vehicles, n = 2l − 1. No closed form.
#[test]
fn carex_3_1_vehicle_string() {
    for &l in &[5usize, 20, 50] {
        let n = 2 * l - 1;
        let mut a = Mat::<f64>::zeros(n, n);
        let mut b = Mat::<f64>::zeros(n, l);
        let mut c = Mat::<f64>::zeros(l - 1, n);
        for i in 0..n {
            if i % 2 == 0 {
                a[(i, i)] = -1.0;
                b[(i, i / 2)] = 1.0;
            } else {
                a[(i, i - 1)] = 1.0;
                a[(i, i + 1)] = -1.0;
                c[(i / 2, i)] = 1.0;
            }
        }
        let q = c.transpose() * &c * 10.0;
        let s = solve(&a, &b, &q, &eye(l));
        assert!(
            s.relative_residual < 1e-14,
            "l={l}: {:e}",
            s.relative_residual
        );
        check_basic(&s);
    }
}

/// CAREX 4.1 (Laub 1979 Ex. 6): A = shift matrix, B = e_n, Q = q·e₁e₁ᵀ, R = r; the CARE is
/// ill-conditioned (‖X‖ grows fast with n). No closed form: residual and stability.
#[test]
fn carex_4_1_ill_conditioned_chain() {
    for &(n, q, r) in &[
        (5usize, 1.0, 1.0),
        (11, 1.0, 1.0),
        (21, 1.0, 1.0),
        (21, 1e2, 1e-2),
    ] {
        let a = Mat::from_fn(n, n, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
        let b = Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 });
        let qm = Mat::from_fn(n, n, |i, j| if i == 0 && j == 0 { q } else { 0.0 });
        let s = solve(&a, &b, &qm, &from_rows(&[&[r]]));
        assert!(
            s.relative_residual < 1e-13,
            "n={n}: {:e}",
            s.relative_residual
        );
        check_basic(&s);
    }
}

/// The 14-state FFSM SDRE problem (SLICOT SB02MD refuses it without balancing, see `ffsm_14_state_without_balancing_fails_like_sb02md`): A0 = double integrator
/// of size 14, B = [0; H*⁻¹], Q = diag(1e10·I7, 1e8·I7), R = I7. `hstar` is a parameter so that
/// the real H* at q_ini can be substituted.
fn check_ffsm(hstar: MatRef<'_, f64>) {
    let (a, b, q, r) = ffsm_problem(hstar, 1e10, 1e8);
    let s = solve(&a, &b, &q, &r);
    let exact = ffsm_closed_form(hstar, 1e10, 1e8);
    assert!(
        s.relative_residual <= 1e-13,
        "relative residual {:e}",
        s.relative_residual
    );
    let d = rel_diff(s.x.as_ref(), exact.as_ref());
    assert!(d < 1e-9, "difference from the closed form {d:e}");
    check_basic(&s);
    // `solve` checked the residual independently of the solver's own evaluation
    // the closed form itself satisfies the CARE to roundoff (checks the helper)
    let re = independent_care_residual(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        exact.as_ref(),
    );
    assert!(re < 1e-11, "closed form residual {re:e}");
    // warm start (the SDRE use): the previous step's X for a slightly different H* (+0.1 % on
    // the first row/column pair, kept SPD) is the initial guess; Newton must converge to this X.
    let mut h2 = hstar.to_owned();
    for j in 0..h2.ncols() {
        h2[(0, j)] *= 1.001;
        h2[(j, 0)] *= 1.001;
    }
    let (a2, b2, q2, r2) = ffsm_problem(h2.as_ref(), 1e10, 1e8);
    let prev = solve(&a2, &b2, &q2, &r2);
    let strict = CareOptions {
        warm_fallback: false,
        ..CareOptions::default()
    };
    let w = care_warm(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        prev.x.as_ref(),
        &strict,
    )
    .expect("warm");
    assert_eq!(w.method, ffsm_riccati::CareMethod::NewtonFromGuess);
    assert!(w.refinement_steps >= 1);
    assert!(
        w.relative_residual <= 1e-13,
        "warm residual {:e}",
        w.relative_residual
    );
    assert!(rel_diff(w.x.as_ref(), exact.as_ref()) < 1e-9);
    assert!(is_exactly_symmetric(w.x.as_ref()));
}

#[test]
fn ffsm_14_state_synthetic_hstar() {
    let h = synthetic_hstar();
    check_ffsm(h.as_ref());
}

#[test]
fn ffsm_14_state_without_balancing_fails_like_sb02md() {
    // Without scaling the Hamiltonian spans 1e-12..1e10 and the eigenvalue split is lost (13 of 14
    // stable eigenvalues found, as SLICOT SB02MD reports "less than n stable eigenvalues"): the
    // solver must refuse with a typed error, never return garbage. Balancing is what fixes it.
    let h = synthetic_hstar();
    let (a, b, q, r) = ffsm_problem(h.as_ref(), 1e10, 1e8);
    let opts = CareOptions {
        balance: false,
        ..CareOptions::default()
    };
    let e = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts).unwrap_err();
    assert!(
        matches!(
            e,
            ffsm_riccati::RiccatiError::ImaginaryAxisEigenvalues { .. }
        ),
        "{e}"
    );
}

/// The Lyapunov certificate of a warm solve (CareOptions::stability_certificate). Two decoupled
/// modes a = (−1, −3), B = R = I, q = (3, 7): X = I, A_c = diag(−2, −4), W = 2XGX − (AᵀX + XA)
/// = diag(4, 8); the certificate's bound `−(1/‖L_W⁻¹‖_F²)/(2‖X‖₁) = −(8/3)/2 = −4/3` (not the
/// abscissa −2, which the eigenvalues give without it). With `Q = 0` on a stable A the
/// solution is X = 0, the certificate is not conclusive (X is not positive definite) and the
/// eigenvalues decide: the abscissa −1 of A.
#[test]
fn the_stability_certificate_bounds_the_abscissa_and_defers_to_the_eigenvalues() {
    let cert = CareOptions {
        stability_certificate: true,
        ..CareOptions::default()
    };
    let diag = |d: [f64; 2]| Mat::from_fn(2, 2, |i, j| if i == j { d[i] } else { 0.0 });
    let (a, q, x0) = (diag([-1.0, -3.0]), diag([3.0, 7.0]), diag([1.1, 0.9]));
    let solve_with = |opts: &CareOptions| {
        care_warm(
            a.as_ref(),
            eye(2).as_ref(),
            q.as_ref(),
            eye(2).as_ref(),
            x0.as_ref(),
            opts,
        )
        .expect("warm")
    };
    let (s, e) = (solve_with(&cert), solve_with(&CareOptions::default()));
    assert_eq!(s.x, e.x);
    assert_abs_diff_eq!(s.x[(0, 0)], 1.0, epsilon = 1e-13);
    assert_abs_diff_eq!(s.x[(1, 1)], 1.0, epsilon = 1e-13);
    assert_relative_eq!(e.closed_loop_max_real, -2.0, max_relative = 1e-12);
    // balanced, the certificate holds in the scaled coordinates (another congruence of X and
    // W, so another bound, still above the abscissa); unbalanced it is the one above
    assert!(
        e.closed_loop_max_real < s.closed_loop_max_real && s.closed_loop_max_real < 0.0,
        "bound {}",
        s.closed_loop_max_real
    );
    let plain = solve_with(&CareOptions {
        balance: false,
        ..cert.clone()
    });
    assert_relative_eq!(plain.closed_loop_max_real, -4.0 / 3.0, max_relative = 1e-10);
    let z = Mat::<f64>::zeros(2, 2);
    let s = care_warm(
        diag([-1.0, -2.0]).as_ref(),
        eye(2).as_ref(),
        z.as_ref(),
        eye(2).as_ref(),
        z.as_ref(),
        &cert,
    )
    .expect("warm, Q = 0");
    assert_abs_diff_eq!(s.x[(0, 0)], 0.0, epsilon = 1e-15);
    assert_relative_eq!(s.closed_loop_max_real, -1.0, max_relative = 1e-13);
}
