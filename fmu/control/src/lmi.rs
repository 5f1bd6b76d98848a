//! PDC gain synthesis by LMIs (eqs 28-29, 46-50 as docs/paper-reading.md reads them), solved as an SDP by Clarabel.
//!
//! Per subsystem, with the errors in units of 0.01 m and 0.01 m/s and the pressure in 1e5 Pa,
//! find `Q = Q'`, `G` (1x2) and the effort bound `kappa` minimising `kappa` subject to
//!
//! - `Q A' + A Q + G' B_k' + B_k G + 2 alpha Q <= 0` at the three vertices `B_k = [0, f_k]`,
//! - `Q >= I`,
//! - `[[kappa, G], [G', Q]] >= 0` (so `kappa >= G Q^-1 G' = H Q H'`).
//!
//! Then `P = Q^-1` and `H = -G Q^-1` (eq 49). Plain feasibility would accept `G = 0` (each `A_i`
//! is Hurwitz); the decay rate makes the feedback necessary and the objective makes `H` unique.
//! Three numerical details, each documented where it is applied, make the interior-point solve
//! reach `Solved` over the whole range of loads and decay rates: a change of the velocity unit
//! (a congruence, see [`synthesize`]), a tiny tie-break on `trace(Q)` and a relative margin on
//! `alpha`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{PSDTriangleConeT, ZeroConeT},
};

use crate::ControlError;
use crate::fuzzy::{FuzzySubsystem, Subsystem};

/// Unit of the position and velocity errors in the SDP \[m\], [m/s].
pub const STATE_UNIT: f64 = 0.01;
/// Unit of the pressure in the SDP \[Pa\].
pub const PRESSURE_UNIT: f64 = 1e5;

/// Decision variables, in this order: `q11, q12, q22, g1, g2, kappa`.
const N_VARS: usize = 6;
const KAPPA: usize = 5;

/// Weight of `trace(Q_d)` added to the objective: the minimum-effort optimum is unique in `H`
/// but not in `Q`, and an interior-point method drifts along such a flat optimal face until it
/// stalls. This tie-break picks a bounded point; at 1e-4 it moves the paper's gains by less than
/// 1e-3 relative (the tests compare against the value docs/paper-reading.md gives).
const TIE_BREAK: f64 = 1e-4;

/// Relative margin on the decay rate in the LMIs, so that the solver's feasibility tolerance
/// (1e-8 on the scaled residuals, up to ~1e-6 on the decay rate) cannot leave the returned gains
/// below the requested `alpha`.
const DECAY_MARGIN: f64 = 1e-4;

/// The gains of one subsystem and the evidence that they are right.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubsystemGains {
    /// The subsystem.
    pub subsystem: Subsystem,
    /// State feedback `H = [h1 [Pa/m], h2 [Pa s/m]]`, used as `u = ... + H E` (eq 18-19).
    pub h: [f64; 2],
    /// Lyapunov matrix `P = Q^-1` for `V = E' P E` with `E` in SI units [1/m², s/m², s²/m²].
    pub p: [[f64; 2]; 2],
    /// Optimal effort bound `kappa` in scaled units (pressure in 1e5 Pa per 0.01 m of error).
    pub effort: f64,
    /// Clarabel's status (always `Solved` in a returned value).
    pub status: SolverStatus,
    /// Interior-point iterations used.
    pub iterations: u32,
    /// Inequality (40) and decay at every vertex for these gains.
    pub check: VertexCheck,
}

/// Result of checking gains at the three vertices of a subsystem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexCheck {
    /// Largest eigenvalue over the vertices of `(A - B_k H)' P + P (A - B_k H)` (eq 40), with `P`
    /// in scaled units; negative when (40) holds.
    pub max_lyapunov_eigenvalue: f64,
    /// Smallest over the vertices of `-max Re eig(A - B_k H)` [1/s]: the slowest decay rate.
    pub min_decay_rate: f64,
}

/// Synthesises the gains of one subsystem for decay rate `alpha` [1/s].
///
/// The optimal face of this problem is flat and unbounded in `Q` (for a deflation subsystem the
/// fast velocity mode leaves `Q22` nearly free, ~1e7 against `Q11` ~ 1), which stalls the
/// interior-point method just short of its tolerance in the units above. The same problem is
/// therefore solved with the velocity measured in units of `omega_n` times 0.01 m/s,
/// `omega_n = sqrt(K0 / M)` the subsystem's natural frequency: a congruence of every LMI by
/// `diag(1, 1/omega_n)` (with `Q >= I` becoming `Q_d >= diag(1, 1/omega_n²)`), so the feasible
/// set and the optimum are unchanged and only the conditioning improves.
///
/// Errors: an invalid `alpha`, a solver that cannot be set up, any final status but `Solved`
/// (the reason is the status), or gains that fail inequality (40) at a vertex.
pub fn synthesize(sub: &FuzzySubsystem, alpha: f64) -> Result<SubsystemGains, ControlError> {
    if !(alpha.is_finite() && alpha >= 0.0) {
        return Err(ControlError::InvalidDesign {
            name: "alpha",
            value: alpha,
        });
    }
    synthesize_problem(sub, Problem::MinimumEffort { alpha })
}

/// Synthesises the gains of one subsystem from Theorem 1 as printed: any `Q > 0`, `G` with
/// `Q A' + A Q + G' B_k' + B_k G < 0` at the three vertices (eqs 28-29), no decay rate and no
/// objective. Both inequalities are homogeneous in `(Q, G)`, so the strict ones are feasible
/// exactly when `Q >= I` and `L_k <= -I` (in the scaled units of the module docs) are, which is
/// what Clarabel solves; which feasible point it returns is the solver's choice (close to the
/// analytic centre of that set).
///
/// Errors as for [`synthesize`].
pub fn synthesize_theorem1(sub: &FuzzySubsystem) -> Result<SubsystemGains, ControlError> {
    synthesize_problem(sub, Problem::Feasibility)
}

/// Which SDP a synthesis solves.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Problem {
    /// Decay rate `alpha` [1/s] and minimum effort (the default design).
    MinimumEffort { alpha: f64 },
    /// Theorem 1 as printed: feasibility only.
    Feasibility,
}

fn synthesize_problem(
    sub: &FuzzySubsystem,
    problem: Problem,
) -> Result<SubsystemGains, ControlError> {
    let number = sub.model.subsystem.number();
    let a = sub.model.a_matrix();
    let input_scale = PRESSURE_UNIT / STATE_UNIT;
    let vertices = sub.memberships.centres.map(|f| f * input_scale);
    if !vertices
        .iter()
        .chain(a.iter().flatten())
        .all(|v| v.is_finite())
    {
        return Err(ControlError::NonFiniteModel { subsystem: number });
    }

    // Velocity unit: the natural frequency times the position unit (see above).
    let d = (-a[1][0]).sqrt();
    let d = if d.is_finite() && d > 0.0 { d } else { 1.0 };
    let solve = solve_balanced(number, &a, &vertices, problem, d)?;
    if solve.status != SolverStatus::Solved {
        return Err(ControlError::SynthesisFailed {
            subsystem: number,
            status: solve.status,
        });
    }
    let p_s = inverse_sym(&solve.q).ok_or(ControlError::SingularLyapunov { subsystem: number })?;
    // H = -G Q^-1 in scaled units, then back to Pa/m and Pa s/m.
    let g = solve.g;
    let h_s = [
        -(g[0] * p_s[0][0] + g[1] * p_s[1][0]),
        -(g[0] * p_s[0][1] + g[1] * p_s[1][1]),
    ];
    let h = h_s.map(|v| v * PRESSURE_UNIT / STATE_UNIT);
    let p_si = p_s.map(|row| row.map(|v| v / (STATE_UNIT * STATE_UNIT)));
    let check = check_vertices(sub, h, p_si);
    if check.max_lyapunov_eigenvalue.is_nan() || check.max_lyapunov_eigenvalue >= 0.0 {
        return Err(ControlError::LyapunovCheck {
            subsystem: number,
            max_eigenvalue: check.max_lyapunov_eigenvalue,
        });
    }
    Ok(SubsystemGains {
        subsystem: sub.model.subsystem,
        h,
        p: p_si,
        effort: solve.kappa,
        status: solve.status,
        iterations: solve.iterations,
        check,
    })
}

/// One SDP solve, mapped back to the scaled units of the module docs.
struct Solve {
    status: SolverStatus,
    iterations: u32,
    q: [[f64; 2]; 2],
    g: [f64; 2],
    kappa: f64,
}

/// Solves the minimum-effort problem with the velocity in units of `d` (see [`synthesize`]):
/// in those coordinates `A_d = D^-1 A D`, `b_d = D^-1 b`, `Q_d = D^-1 Q D^-1`, `G_d = G D^-1`
/// with `D = diag(1, d)`, and the floor `Q >= I` reads `Q_d >= D^-2`.
fn solve_balanced(
    number: i32,
    a: &[[f64; 2]; 2],
    vertices: &[f64; 3],
    problem: Problem,
    d: f64,
) -> Result<Solve, ControlError> {
    let (alpha, lmi_rhs) = match problem {
        Problem::MinimumEffort { alpha } => (alpha, [0.0; 6]),
        // s = -I - svec(L_k(x)): L_k <= -I.
        Problem::Feasibility => (
            0.0,
            svec(&[[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0; 3]], 2),
        ),
    };
    let a_d = [[a[0][0], a[0][1] * d], [a[1][0] / d, a[1][1]]];
    let vertices_d = vertices.map(|beta| beta / d);
    // Rows of A x + s = b, s in the PSD cones; each cone's rows are svec of a symmetric matrix
    // that is affine in x, built column by column from the unit vectors of x.
    let mut rows: Vec<[f64; N_VARS]> = Vec::with_capacity(18);
    let mut b: Vec<f64> = Vec::with_capacity(18);
    let mut cones = Vec::with_capacity(5);
    // L_k <= 0 is unchanged by a positive factor; dividing by the largest coefficient brings
    // these rows (entries up to ~1e5) to the size of the others, which the solver needs.
    let lmi_scale = 1.0
        / a_d
            .iter()
            .flatten()
            .chain(vertices_d.iter())
            .fold(alpha, |m, v| m.max(v.abs()));
    for &beta in &vertices_d {
        // s = -svec(L_k(x)) with b = 0, i.e. A = svec(L_k).
        let lmi = |x: &[f64; N_VARS]| {
            lyapunov_lmi(&a_d, beta, alpha * (1.0 + DECAY_MARGIN), x)
                .map(|row| row.map(|v| v * lmi_scale))
        };
        push_cone(&mut rows, &mut b, 2, lmi, lmi_rhs);
        cones.push(PSDTriangleConeT(2));
    }
    // s = svec(Q_d) - svec(D^-2): A = -svec(Q_d), b = -svec(D^-2).
    let floor = svec(&[[-1.0, 0.0, 0.0], [0.0, -1.0 / (d * d), 0.0], [0.0; 3]], 2);
    push_cone(&mut rows, &mut b, 2, |x| neg(q_matrix(x)), floor);
    cones.push(PSDTriangleConeT(2));
    let mut q = [0.0; N_VARS];
    if let Problem::MinimumEffort { .. } = problem {
        // s = svec(N(x)) with b = 0: A = -svec(N).
        push_cone(&mut rows, &mut b, 3, |x| neg(effort_matrix(x)), [0.0; 6]);
        cones.push(PSDTriangleConeT(3));
        q[KAPPA] = 1.0;
        q[0] = TIE_BREAK;
        q[2] = TIE_BREAK;
    } else {
        // No objective: kappa = 0, so that no variable is left free.
        let mut row = [0.0; N_VARS];
        row[KAPPA] = 1.0;
        rows.push(row);
        b.push(0.0);
        cones.push(ZeroConeT(1));
    }

    let a_mat = CscMatrix::from(&rows);
    let p_mat = CscMatrix::zeros((N_VARS, N_VARS));
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, settings).map_err(|e| {
        ControlError::SolverSetup {
            subsystem: number,
            reason: e.to_string(),
        }
    })?;
    solver.solve();
    let solution = &solver.solution;
    let x = &solution.x;
    Ok(Solve {
        status: solution.status,
        iterations: solution.iterations,
        q: [[x[0], x[1] * d], [x[1] * d, x[2] * d * d]],
        g: [x[3], x[4] * d],
        kappa: x[KAPPA],
    })
}

/// Synthesises all four subsystems (one G each: the paper's H_ik are equal in k).
pub fn synthesize_all(
    subs: &[FuzzySubsystem; 4],
    alpha: f64,
) -> Result<[SubsystemGains; 4], ControlError> {
    Ok([
        synthesize(&subs[0], alpha)?,
        synthesize(&subs[1], alpha)?,
        synthesize(&subs[2], alpha)?,
        synthesize(&subs[3], alpha)?,
    ])
}

/// Checks inequality (40), `(A - B_k H)' P + P (A - B_k H) < 0`, and the decay rate at each
/// vertex `B_k = [0, f_k]` for gains `h` \[SI\] and `p` \[SI\]. Both are invariant under the state
/// scaling, so they are evaluated in scaled units where the entries are of similar size.
pub fn check_vertices(sub: &FuzzySubsystem, h: [f64; 2], p: [[f64; 2]; 2]) -> VertexCheck {
    let a = sub.model.a_matrix();
    let p_s = p.map(|row| row.map(|v| v * STATE_UNIT * STATE_UNIT));
    let mut max_lyapunov_eigenvalue = f64::NEG_INFINITY;
    let mut min_decay_rate = f64::INFINITY;
    for f in sub.memberships.centres {
        // The closed loop is the same matrix in SI and scaled units (both states share a unit).
        let cl = [[a[0][0], a[0][1]], [a[1][0] - f * h[0], a[1][1] - f * h[1]]];
        max_lyapunov_eigenvalue = max_lyapunov_eigenvalue.max(lyapunov_max_eig(&p_s, &cl));
        min_decay_rate = min_decay_rate.min(-max_real_eig(&cl));
    }
    VertexCheck {
        max_lyapunov_eigenvalue,
        min_decay_rate,
    }
}

/// The Lyapunov LMI matrix `L = Q A' + A Q + G' b' + b G + 2 alpha Q`, `b = [0, beta]`.
fn lyapunov_lmi(a: &[[f64; 2]; 2], beta: f64, alpha: f64, x: &[f64; N_VARS]) -> [[f64; 3]; 3] {
    let q = [[x[0], x[1]], [x[1], x[2]]];
    let aq = mul(a, &q);
    let g = [x[3], x[4]];
    let mut l = [[0.0; 3]; 3];
    for i in 0..2 {
        for j in 0..2 {
            l[i][j] = aq[i][j] + aq[j][i] + 2.0 * alpha * q[i][j];
        }
    }
    // b G has the single nonzero row 1: beta * G.
    for j in 0..2 {
        l[1][j] += beta * g[j];
        l[j][1] += beta * g[j];
    }
    l
}

fn q_matrix(x: &[f64; N_VARS]) -> [[f64; 3]; 3] {
    [[x[0], x[1], 0.0], [x[1], x[2], 0.0], [0.0; 3]]
}

fn effort_matrix(x: &[f64; N_VARS]) -> [[f64; 3]; 3] {
    [
        [x[KAPPA], x[3], x[4]],
        [x[3], x[0], x[1]],
        [x[4], x[1], x[2]],
    ]
}

fn neg(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    m.map(|row| row.map(|v| -v))
}

/// Appends the rows of one PSD cone of size `n` whose matrix is linear in `x` (given by
/// `matrix`, upper-left `n x n` block used) with right-hand side `rhs` (svec, first entries).
fn push_cone(
    rows: &mut Vec<[f64; N_VARS]>,
    b: &mut Vec<f64>,
    n: usize,
    matrix: impl Fn(&[f64; N_VARS]) -> [[f64; 3]; 3],
    rhs: [f64; 6],
) {
    let len = n * (n + 1) / 2;
    let start = rows.len();
    rows.extend(std::iter::repeat_n([0.0; N_VARS], len));
    for var in 0..N_VARS {
        let mut unit = [0.0; N_VARS];
        unit[var] = 1.0;
        let column = svec(&matrix(&unit), n);
        for (r, value) in column.iter().take(len).enumerate() {
            rows[start + r][var] = *value;
        }
    }
    b.extend(rhs.iter().take(len));
}

/// Clarabel's svec: the upper triangle column by column, off-diagonal entries times sqrt(2).
fn svec(m: &[[f64; 3]; 3], n: usize) -> [f64; 6] {
    let mut out = [0.0; 6];
    let upper = (0..n).flat_map(|col| (0..=col).map(move |row| (row, col)));
    for (entry, (row, col)) in out.iter_mut().zip(upper) {
        let scale = if row == col {
            1.0
        } else {
            std::f64::consts::SQRT_2
        };
        *entry = scale * m[row][col];
    }
    out
}

fn mul(a: &[[f64; 2]; 2], b: &[[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

fn inverse_sym(m: &[[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    (det.is_finite() && det > 0.0).then(|| {
        [
            [m[1][1] / det, -m[0][1] / det],
            [-m[1][0] / det, m[0][0] / det],
        ]
    })
}

/// Largest eigenvalue of a symmetric 2x2 matrix.
/// The largest eigenvalue of `L = C' P + P C` for a symmetric `P`, accurate to the last bit of
/// the result for the given `P` and `C`: the entries of `L` and its eigenvalue are evaluated in
/// double-double arithmetic. In f64 they would carry errors of ~1e-16 `|L|`, and where (40) is
/// nearly tight (the paper's printed P_2 at 1 kg: an eigenvalue 1e8 below `|L|`) that is a
/// relative error of 1e-8 in the reported eigenvalue.
fn lyapunov_max_eig(p: &[[f64; 2]; 2], c: &[[f64; 2]; 2]) -> f64 {
    // (P C)_ij = p_i0 c_0j + p_i1 c_1j; L = P C + (P C)'.
    let pc = |i: usize, j: usize| Dd::prod(p[i][0], c[0][j]).add(Dd::prod(p[i][1], c[1][j]));
    let (l00, l11) = (pc(0, 0).scale(2.0), pc(1, 1).scale(2.0));
    let l01 = pc(0, 1).add(pc(1, 0));
    let mean = l00.add(l11).scale(0.5);
    let half_diff = l00.add(l11.scale(-1.0)).scale(0.5);
    let radius = half_diff.mul(half_diff).add(l01.mul(l01)).sqrt();
    mean.add(radius).hi
}

/// An unevaluated sum `hi + lo` with `|lo| <= ulp(hi) / 2` (double-double arithmetic, about 106
/// bits), built on the exact two-sum and FMA two-product.
#[derive(Clone, Copy, Debug)]
struct Dd {
    hi: f64,
    lo: f64,
}

impl Dd {
    /// `a + b` renormalised, for `|a| >= |b|` or `a = 0` (Dekker's fast two-sum).
    fn fast(a: f64, b: f64) -> Dd {
        let hi = a + b;
        Dd {
            hi,
            lo: b - (hi - a),
        }
    }

    /// `a b` exactly.
    fn prod(a: f64, b: f64) -> Dd {
        let hi = a * b;
        Dd {
            hi,
            lo: a.mul_add(b, -hi),
        }
    }

    fn add(self, o: Dd) -> Dd {
        // Knuth's two-sum of the high parts, then the low parts.
        let s = self.hi + o.hi;
        let v = s - self.hi;
        let e = (self.hi - (s - v)) + (o.hi - v);
        Dd::fast(s, e + self.lo + o.lo)
    }

    fn mul(self, o: Dd) -> Dd {
        let p = Dd::prod(self.hi, o.hi);
        Dd::fast(p.hi, p.lo + (self.hi * o.lo + self.lo * o.hi))
    }

    /// Times a power of two (exact).
    fn scale(self, k: f64) -> Dd {
        Dd {
            hi: self.hi * k,
            lo: self.lo * k,
        }
    }

    /// The square root of a non-negative value, by one Newton step on the f64 root.
    fn sqrt(self) -> Dd {
        if self.hi <= 0.0 {
            return Dd { hi: 0.0, lo: 0.0 };
        }
        let s = self.hi.sqrt();
        let square = Dd::prod(s, s);
        Dd::fast(s, ((self.hi - square.hi) - square.lo + self.lo) / (2.0 * s))
    }
}

/// Largest real part of the eigenvalues of a 2x2 matrix; the root of smaller magnitude is
/// taken as `det / q` to avoid the cancellation of `tr/2 + sqrt(disc)` when the roots are far
/// apart (here -20 against -15 000).
fn max_real_eig(m: &[[f64; 2]; 2]) -> f64 {
    let half_tr = 0.5 * (m[0][0] + m[1][1]);
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let disc = half_tr * half_tr - det;
    if disc < 0.0 {
        return half_tr;
    }
    let q = half_tr + half_tr.signum() * disc.sqrt();
    if q == 0.0 {
        return 0.0;
    }
    q.max(det / q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_helpers_match_known_matrices() {
        // Companion matrix of (s + 20)(s + 15000).
        let m = [[0.0, 1.0], [-300_000.0, -15_020.0]];
        assert!((max_real_eig(&m) + 20.0).abs() < 1e-12);
        // Complex pair -3 +- 4i.
        let m = [[0.0, 1.0], [-25.0, -6.0]];
        assert_eq!(max_real_eig(&m), -3.0);
        // P = I, C + C' = [[2, 1], [1, 2]]: eigenvalues 1 and 3.
        let identity = [[1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            lyapunov_max_eig(&identity, &[[1.0, 0.25], [0.75, 1.0]]),
            3.0
        );
        // Nearly singular: L = [[-2, 2 b], [2 b, -2]], b = 1 - 1e-12 (as rounded), has the
        // eigenvalue 2 (b - 1) = -2e-12, 1e12 below |L|. (tests/test_paper_design.py checks the
        // accuracy on the printed design against exact rational arithmetic.)
        let c = [[-1.0, 1.0 - 1e-12], [1.0 - 1e-12, -1.0]];
        let got = lyapunov_max_eig(&identity, &c);
        let exact = 2.0 * ((1.0 - 1e-12) - 1.0);
        assert!(
            (got - exact).abs() <= 1e-15 * exact.abs(),
            "{got} vs {exact}"
        );
    }

    #[test]
    fn svec_follows_clarabel_layout() {
        let m = [[1.0, 2.0, 4.0], [2.0, 3.0, 5.0], [4.0, 5.0, 6.0]];
        let r2 = std::f64::consts::SQRT_2;
        assert_eq!(svec(&m, 3), [1.0, 2.0 * r2, 3.0, 4.0 * r2, 5.0 * r2, 6.0]);
    }
}
