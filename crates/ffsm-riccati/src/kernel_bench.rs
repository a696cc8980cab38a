//! Hidden entry points for `cargo bench -p ffsm-riccati --bench riccati`: this crate's small
//! dense kernels that stay hand-written (LU with partial pivoting, the augmented-row solve,
//! Hessenberg reduction, the Householder reflector, the Givens rotation) side by side with
//! faer's (`linalg::lu`, `linalg::evd::hessenberg`, `linalg::householder`, `linalg::jacobi`,
//! sequential) on the same input, the bench rows their doc comments cite, and faer's Cholesky
//! (`linalg::cholesky::llt`) and triangular solve (`linalg::triangular_solve`), which the
//! solvers use. Not part of the API (`#[doc(hidden)]`).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::{LltRegularization, cholesky_in_place};
use faer::linalg::evd::hessenberg::{hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::householder::make_householder_in_place;
use faer::linalg::jacobi::JacobiRotation;
use faer::linalg::lu::partial_pivoting::factor::{lu_in_place, lu_in_place_scratch};
use faer::linalg::lu::partial_pivoting::solve::{solve_in_place, solve_in_place_scratch};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{ColMut, Mat, MatRef, Par};

use crate::dense::{Dm, givens, householder, lu_factor, row_layout, solve_rows};
use crate::schur::hessenberg;

/// One kernel input with the buffers both implementations work in (sized once).
pub struct KernelInput {
    a: Dm,
    work: Dm,
    fa: Mat<f64>,
    fwork: Mat<f64>,
    frhs: Mat<f64>,
    piv: Vec<usize>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    hh: Mat<f64>,
    v: Vec<f64>,
    w: Vec<f64>,
    mem: MemBuffer,
}

impl KernelInput {
    /// The square matrix `a` (its lower triangle is what the Cholesky kernels read).
    pub fn new(a: MatRef<'_, f64>) -> Self {
        let n = a.nrows();
        let req = StackReq::any_of(&[
            faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
                n,
                Par::Seq,
                Default::default(),
            ),
            lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default()),
            hessenberg_in_place_scratch::<f64>(n, 1, Par::Seq, Default::default()),
            solve_in_place_scratch::<usize, f64>(n, n, Par::Seq),
        ]);
        Self {
            a: Dm::from_faer(a),
            work: Dm::zeros(n, n),
            fa: a.to_owned(),
            fwork: Mat::zeros(n, n),
            frhs: Mat::zeros(n, n),
            piv: vec![0; n],
            perm: vec![0; n],
            perm_inv: vec![0; n],
            hh: Mat::zeros(1, n.saturating_sub(1)),
            v: Vec::with_capacity(n),
            w: Vec::with_capacity(n),
            mem: MemBuffer::new(req),
        }
    }

    /// faer's `cholesky_in_place` (sequential), then `ln det = Σ ln l_kk²` (the Cholesky the
    /// SDA's Cayley parameter uses).
    pub fn faer_cholesky_logdet(&mut self) -> Option<f64> {
        self.fwork.copy_from(self.fa.as_ref());
        cholesky_in_place(
            self.fwork.as_mut(),
            LltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        )
        .ok()?;
        Some(
            (0..self.fwork.nrows())
                .map(|k| 2.0 * self.fwork[(k, k)].ln())
                .sum(),
        )
    }

    /// This crate's LU with partial pivoting (the squared Smith iteration's and the Cayley
    /// parameter's kernel); returns `u_nn`.
    pub fn ours_lu(&mut self) -> f64 {
        self.work.d.copy_from_slice(&self.a.d);
        lu_factor(&mut self.work, &mut self.piv);
        let n = self.work.r;
        self.work[(n - 1, n - 1)]
    }

    /// faer's `lu_in_place` (partial pivoting, sequential); returns `u_nn`.
    pub fn faer_lu(&mut self) -> f64 {
        self.fwork.copy_from(self.fa.as_ref());
        let _ = lu_in_place(
            self.fwork.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        let n = self.fwork.nrows();
        self.fwork[(n - 1, n - 1)]
    }

    /// This crate's Householder Hessenberg reduction without the orthogonal factor; returns
    /// `h_n,n−1`.
    pub fn ours_hessenberg(&mut self) -> f64 {
        self.work.d.copy_from_slice(&self.a.d);
        hessenberg(&mut self.work, None, &mut self.v, &mut self.w);
        let n = self.work.r;
        self.work[(n - 1, n - 2)]
    }

    /// faer's `hessenberg_in_place` (block size 1, sequential) without forming the orthogonal
    /// factor; returns `h_n,n−1`.
    pub fn faer_hessenberg(&mut self) -> f64 {
        self.fwork.copy_from(self.fa.as_ref());
        hessenberg_in_place(
            self.fwork.as_mut(),
            self.hh.as_mut(),
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        let n = self.fwork.nrows();
        self.fwork[(n - 1, n - 2)]
    }

    /// faer's `cholesky_in_place` (sequential); returns `l_nn`.
    pub fn faer_cholesky(&mut self) -> f64 {
        self.fwork.copy_from(self.fa.as_ref());
        let _ = cholesky_in_place(
            self.fwork.as_mut(),
            LltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        let n = self.fwork.nrows();
        self.fwork[(n - 1, n - 1)]
    }

    /// faer's `solve_lower_triangular_in_place` on `Xᵀ` (sequential; `X·L⁻ᵀ = (L⁻¹·Xᵀ)ᵀ`);
    /// returns `x_n,n`.
    pub fn faer_trsm(&mut self, l: &Self) -> f64 {
        self.fwork.copy_from(self.fa.as_ref());
        solve_lower_triangular_in_place(
            l.fa.as_ref(),
            self.fwork.as_mut().transpose_mut(),
            Par::Seq,
        );
        let n = self.fwork.nrows();
        self.fwork[(n - 1, n - 1)]
    }

    /// This crate's Householder reflector of the first column (`alpha = a_00`, `x` the rest);
    /// returns `beta + tau`.
    pub fn ours_householder(&mut self) -> f64 {
        let n = self.work.r;
        self.v.clear();
        self.v.extend_from_slice(&self.a.d[1..n]);
        let (beta, tau) = householder(self.a.d[0], &mut self.v);
        beta + tau
    }

    /// faer's `make_householder_in_place` on the first column; returns `beta + tau`.
    pub fn faer_householder(&mut self) -> f64 {
        let n = self.work.r;
        self.v.clear();
        self.v.extend_from_slice(&self.a.d[1..n]);
        let mut head = self.a.d[0];
        let info = make_householder_in_place(&mut head, ColMut::from_slice_mut(&mut self.v));
        head + info.tau
    }

    /// This crate's `givens` on the n pairs `(a_i0, a_i1)`; returns the sum of `c + s + r`.
    pub fn ours_givens(&self) -> f64 {
        let n = self.a.r;
        (0..n)
            .map(|i| {
                let (c, s, r) = givens(self.a.d[i], self.a.d[i + n]);
                c + s + r
            })
            .sum()
    }

    /// faer's `JacobiRotation::rotg` (`(c, s, r)` from `(f, g)`) on the same pairs; returns the
    /// sum of `c + s + r`.
    pub fn faer_givens(&self) -> f64 {
        let n = self.a.r;
        (0..n)
            .map(|i| {
                let (rot, r) = JacobiRotation::rotg(self.a.d[i], self.a.d[i + n]);
                rot.c + rot.s + r
            })
            .sum()
    }

    /// This crate's `solve_rows` (Gaussian elimination with partial pivoting on the augmented
    /// rows, the SDA's and the Smith iteration's solver) for `M·X = B`, `M` = the input and `B`
    /// = `rhs`'s input (n right-hand sides); returns `x_n,n`.
    pub fn ours_solve(&mut self, rhs: &Self) -> f64 {
        let n = self.a.r;
        let (off, ld) = row_layout(n, n);
        self.v.clear();
        self.v.resize(ld * n, 0.0);
        for i in 0..n {
            let c = &mut self.v[i * ld..(i + 1) * ld];
            for j in 0..n {
                c[j] = self.a.d[i + j * n];
                c[off + j] = rhs.a.d[i + j * n];
            }
        }
        let _ = solve_rows(&mut self.v, ld, n, off);
        self.v[(n - 1) * ld + off + n - 1]
    }

    /// faer's `lu_in_place` then `solve_in_place` (partial pivoting, sequential) on the same
    /// `M` and `B`; returns `x_n,n`.
    pub fn faer_solve(&mut self, rhs: &Self) -> f64 {
        self.fwork.copy_from(self.fa.as_ref());
        self.frhs.copy_from(rhs.fa.as_ref());
        let (_, perm) = lu_in_place(
            self.fwork.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        solve_in_place(
            self.fwork.as_ref(),
            self.fwork.as_ref(),
            perm,
            self.frhs.as_mut(),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
        let n = self.frhs.nrows();
        self.frhs[(n - 1, n - 1)]
    }
}
