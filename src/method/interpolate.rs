//! Affine-map interpolation (conventions §2; report §1; Alexa et al. 2000, Kaji et al. 2012).
//!
//! For triangle k = (i, j, l) with edge matrix E_X = [x_j − x_i, x_l − x_i]:
//! A_k = E_Q E_P⁻¹ maps the source triangle onto the target, and B_k(V) = E_V E_P⁻¹ is the same
//! for an unknown frame V, linear in V: B_k(V) = Σ_c v_c g_cᵀ over the corners c, with
//! g_j, g_l the rows of E_P⁻¹ and g_i = −(g_j + g_l).
//!
//! Each frame time t interpolates every A_k locally ([`Interp`]): linear (1 − t)I + tA, polar
//! R(tθ)((1 − t)I + tS) or exponential R(tθ)S^t, with A = R(θ)S and the θ made consistent
//! across neighbouring triangles (see [`consistent_angles`]). It then finds the V minimising
//! GE(V) = Σ_k w_k E(A_k(t), B_k(V)) under the constraint ([`Constraint`]):
//!
//! * `frobenius` E = ‖A − B‖²_F: GE is quadratic; for each coordinate the normal equations are
//!   K v = b with K = Σ_k w_k G_k G_kᵀ, the same for x and y and for every t. K is factorised
//!   once ([`SparseCholesky`]) and each frame is two back-substitutions.
//! * `symmetric` E = ‖S(A) − S(B)‖²_F with S(M) = (MᵀM)^½: minimised by local-global
//!   iterations from the Frobenius solution (fit each triangle's rotation R, the rotation of
//!   B_k(V)'s polar decomposition, so that R S_k differs from B_k by exactly S_k − S(B_k);
//!   solve again with targets R S_k; until the energy stops decreasing, keeping the best),
//!   then turned rigidly onto the Frobenius solution of the same t, so that frames do not spin
//!   freely.
//!
//! The constraint fixes what the energy leaves free: K is singular along translations of each
//! connected component. One vertex per component is eliminated from the solve (fixed at 0, or
//! at its pinned path), and each unpinned component is translated afterwards so that its
//! centroid follows (1 − t) mean(P_c) + t mean(Q_c) — for a connected mesh the conventions'
//! centroid path. Frames are independent given the factor, and are computed in parallel.

use std::f64::consts::TAU;
use std::fmt;
use std::str::FromStr;

use glam::{DMat2, DVec2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::math::geometry::triangle_area;
use crate::math::map2::{polar, rotation, stretch, sym_eigen};
use crate::math::point::Point;
use crate::math::procrustes::{fit_rigid, procrustes_distance};
use crate::math::sparse::SparseCholesky;
use crate::mesh::align::align;
use crate::mesh::crossing::crossing_frames;
use crate::mesh::pair::{Pair, PairError, Triangle};
use crate::mesh::topology::{triangle_neighbours, vertex_components};
use crate::method::simulate::Normalisation;
use crate::record::trajectory::{Flips, Frame, Summary, Trajectory, area_inversions};

/// The local interpolation function A(t), A(0) = I, A(1) = A.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Interp {
    /// (1 − t) I + t A.
    Linear,
    /// R(tθ) ((1 − t) I + t S) (Alexa et al. 2000).
    #[default]
    Polar,
    /// R(tθ) S^t (Kaji et al. 2012).
    Exp,
}

/// The local error function E(A, B).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ErrorKind {
    /// ‖A − B‖²_F.
    #[default]
    #[cfg_attr(
        feature = "cli",
        value(
            help = "‖A − B‖²: quadratic, one factorisation and two back-substitutions per frame"
        )
    )]
    Frobenius,
    /// ‖S(A) − S(B)‖²_F, rotation-invariant.
    #[cfg_attr(
        feature = "cli",
        value(help = "‖S(A) − S(B)‖²: rotation-invariant, iterated from the Frobenius solution")
    )]
    Symmetric,
}

/// What fixes the translation (and, for `symmetric`, the rotation) the energy leaves free.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Constraint {
    /// The centroid follows (1 − t) mean(P) + t mean(Q) exactly (per connected component).
    #[default]
    Centroid,
    /// Vertex i follows (1 − t) pᵢ + t qᵢ exactly.
    Pin(usize),
}

macro_rules! names {
    ($ty:ident { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// The name used on the command line and in files.
            pub fn name(self) -> &'static str {
                match self { $($ty::$variant => $name),+ }
            }
        }
        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
        impl FromStr for $ty {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s {
                    $($name => Ok($ty::$variant),)+
                    _ => Err(format!(
                        "unknown {} '{s}' (expected {})",
                        stringify!($ty).to_lowercase(),
                        [$($name),+].join(", ")
                    )),
                }
            }
        }
    };
}

names!(Interp { Linear => "linear", Polar => "polar", Exp => "exp" });
names!(ErrorKind { Frobenius => "frobenius", Symmetric => "symmetric" });

/// Everything that defines an interpolation run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterpolateOptions {
    /// The local interpolation function.
    pub interp: Interp,
    /// The local error function.
    pub error: ErrorKind,
    /// The constraint.
    pub constraint: Constraint,
    /// Weight each triangle by its source area over the mean area (otherwise w_k = 1).
    pub area_weights: bool,
    /// Extra full turns added to every triangle's rotation angle.
    pub turns: i32,
    /// Make rotation angles consistent across neighbouring triangles (conventions §2). Off only to
    /// show what the walk is for.
    pub consistent_rotations: bool,
    /// Run the shape-matching alignment pre-pass first (conventions §3).
    pub align: bool,
    /// The number of frames F (2 ≤ F ≤ [`crate::record::frames::MAX_FRAMES`]), at t = f / (F − 1).
    pub frames: usize,
}

impl InterpolateOptions {
    /// Default number of frames.
    pub const DEFAULT_FRAMES: usize = 60;
    /// Local-global iterations of the `symmetric` error stop at this count at the latest.
    pub const MAX_SYMMETRIC_ITERATIONS: usize = 100;
    /// … or when an iteration lowers the energy by less than this fraction.
    pub const SYMMETRIC_TOLERANCE: f64 = 1e-10;

    /// Checks the values; errors name the CLI flag.
    pub fn validate(&self, vertex_count: usize) -> Result<()> {
        crate::record::frames::check_frames(self.frames)?;
        crate::record::frames::check_held(self.frames, vertex_count, self.frames)?;
        match self.constraint {
            Constraint::Pin(i) if i >= vertex_count => Err(Error::option(
                "--pin",
                format!("vertex {i} does not exist (the pair has {vertex_count})"),
            )),
            _ => Ok(()),
        }
    }
}

impl Default for InterpolateOptions {
    fn default() -> Self {
        InterpolateOptions {
            interp: Interp::default(),
            error: ErrorKind::default(),
            constraint: Constraint::default(),
            area_weights: false,
            turns: 0,
            consistent_rotations: true,
            align: false,
            frames: Self::DEFAULT_FRAMES,
        }
    }
}

/// Rotation angles θ_k made consistent across the mesh (conventions §2): breadth-first over shared
/// edges from the lowest-indexed unvisited triangle of each component, neighbours in increasing
/// index, each newly reached θ_j replaced by the member of θ_j + 2πℤ nearest the θ of the
/// triangle it was reached from; then 2π·`turns` added to every angle.
pub fn consistent_angles(angles: &[f64], triangles: &[Triangle], turns: i32) -> Vec<f64> {
    let neighbours = triangle_neighbours(triangles);
    let mut out = angles.to_vec();
    let mut seen = vec![false; angles.len()];
    let mut queue = std::collections::VecDeque::new();
    for start in 0..angles.len() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        queue.push_back(start);
        while let Some(k) = queue.pop_front() {
            for &j in &neighbours[k] {
                if !seen[j] {
                    seen[j] = true;
                    out[j] += TAU * ((out[k] - out[j]) / TAU).round();
                    queue.push_back(j);
                }
            }
        }
    }
    let shift = TAU * f64::from(turns);
    out.iter_mut().for_each(|a| *a += shift);
    out
}

/// One triangle's precomputed data.
#[derive(Clone, Copy, Debug)]
struct Local {
    /// The gradient vectors g_i, g_j, g_l of the corners (B = Σ v_c g_cᵀ).
    g: [DVec2; 3],
    /// w_k.
    weight: f64,
    /// A_k.
    a: DMat2,
    /// θ_k, made consistent.
    theta: f64,
    /// S_k of A_k = R(θ)S.
    s: DMat2,
    /// Eigenvalues of S_k (for S^t) and the unit eigenvector of the first.
    s_eigen: (DVec2, DVec2),
}

impl Local {
    /// A_k(t) for the interpolation function.
    fn at(&self, interp: Interp, t: f64) -> DMat2 {
        match interp {
            Interp::Linear => DMat2::IDENTITY * (1.0 - t) + self.a * t,
            Interp::Polar => rotation(t * self.theta) * (DMat2::IDENTITY * (1.0 - t) + self.s * t),
            Interp::Exp => rotation(t * self.theta) * self.s_power(t),
        }
    }

    /// S_k(t), the symmetric part of A_k(t) (for the `symmetric` error).
    fn stretch_at(&self, interp: Interp, t: f64) -> DMat2 {
        match interp {
            Interp::Linear => stretch(self.at(interp, t)),
            Interp::Polar => DMat2::IDENTITY * (1.0 - t) + self.s * t,
            Interp::Exp => self.s_power(t),
        }
    }

    /// S^t = V diag(λ₁^t, λ₂^t) Vᵀ.
    fn s_power(&self, t: f64) -> DMat2 {
        let (lambda, v) = self.s_eigen;
        let w = v.perp();
        let outer = |u: DVec2| DMat2::from_cols(u * u.x, u * u.y);
        outer(v) * lambda.x.powf(t) + outer(w) * lambda.y.powf(t)
    }

    /// B_k(V).
    fn b(&self, t: &Triangle, v: &[DVec2]) -> DMat2 {
        (0..3).fold(DMat2::ZERO, |m, c| {
            m + DMat2::from_cols(v[t[c]] * self.g[c].x, v[t[c]] * self.g[c].y)
        })
    }
}

/// A pair prepared for interpolation: local maps, angles, and the factorised normal matrix.
#[derive(Debug)]
pub struct Interpolator {
    options: InterpolateOptions,
    source: Vec<DVec2>,
    target: Vec<DVec2>,
    triangles: Vec<Triangle>,
    locals: Vec<Local>,
    /// The vertex's component number.
    component: Vec<usize>,
    /// mean(P_c) and mean(Q_c) of each component, and its vertex count.
    component_means: Vec<(DVec2, DVec2, usize)>,
    /// For each vertex, its index among the free unknowns (usize::MAX for an anchor).
    free_index: Vec<usize>,
    /// The columns of K at the pinned vertex, restricted to free vertices: (free index, K_ip).
    pin_column: Vec<(usize, f64)>,
    factor: SparseCholesky,
    factorizations: usize,
}

impl Interpolator {
    /// Validates the pair for the options and factorises K.
    pub fn new(pair: &Pair, options: &InterpolateOptions) -> Result<Interpolator> {
        options.validate(pair.vertex_count())?;
        let pair = if options.align {
            align(pair)
        } else {
            pair.clone()
        };
        let (source, target, triangles) = (pair.source(), pair.target(), pair.triangles());
        let n = source.len();

        let mut raw = Vec::with_capacity(triangles.len());
        let mut flipped = Vec::new();
        let areas: Vec<f64> = triangles
            .iter()
            .map(|&t| triangle_area(source, t).abs())
            .collect();
        let mean_area = areas.iter().sum::<f64>() / areas.len() as f64;
        for (k, t) in triangles.iter().enumerate() {
            let edges = |x: &[DVec2]| DMat2::from_cols(x[t[1]] - x[t[0]], x[t[2]] - x[t[0]]);
            let inv = edges(source).inverse();
            let a = edges(target) * inv;
            if a.determinant() <= 0.0 {
                flipped.push(k);
            }
            // The rows of E_P⁻¹ are g_j and g_l.
            let gj = DVec2::new(inv.x_axis.x, inv.y_axis.x);
            let gl = DVec2::new(inv.x_axis.y, inv.y_axis.y);
            let weight = if options.area_weights {
                areas[k] / mean_area
            } else {
                1.0
            };
            raw.push((a, [-(gj + gl), gj, gl], weight));
        }
        if !flipped.is_empty() && options.interp != Interp::Linear {
            return Err(Error::Pair {
                name: pair.name_or("<unnamed>").to_owned(),
                defect: PairError::OppositeOrientation {
                    triangles: flipped,
                    method: options.interp.name().to_owned(),
                },
            });
        }
        let angles: Vec<f64> = raw.iter().map(|(a, _, _)| polar(*a).0).collect();
        let angles = if options.consistent_rotations {
            consistent_angles(&angles, triangles, options.turns)
        } else {
            angles
                .iter()
                .map(|a| a + TAU * f64::from(options.turns))
                .collect()
        };
        let locals: Vec<Local> = raw
            .iter()
            .zip(&angles)
            .map(|(&(a, g, weight), &theta)| {
                let s = crate::math::map2::symmetrise(rotation(theta).transpose() * a);
                Local {
                    g,
                    weight,
                    a,
                    theta,
                    s,
                    s_eigen: sym_eigen(s),
                }
            })
            .collect();

        // Components, anchors and the free unknowns.
        let component = vertex_components(n, triangles);
        let count = component.iter().copied().max().map_or(0, |m| m + 1);
        let pin = match options.constraint {
            Constraint::Pin(i) => Some(i),
            Constraint::Centroid => None,
        };
        let component_means = component_means(source, target, &component, count);
        let free_index = free_unknowns(n, n, &component, count, pin);
        let (factor, pin_column) = normal_matrix(triangles, &free_index, pin, |k| {
            (locals[k].weight, locals[k].g)
        })?;
        Ok(Interpolator {
            options: options.clone(),
            source: source.to_vec(),
            target: target.to_vec(),
            triangles: triangles.to_vec(),
            locals,
            component,
            component_means,
            free_index,
            pin_column,
            factor,
            factorizations: 1,
        })
    }

    /// How many times K was factorised (once per interpolator, whatever the frame count).
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// The consistent rotation angle θ_k of every triangle.
    pub fn angles(&self) -> Vec<f64> {
        self.locals.iter().map(|l| l.theta).collect()
    }

    /// The source the frames start from (P, or P' after alignment).
    pub fn source(&self) -> &[DVec2] {
        &self.source
    }

    /// The frame at time t.
    pub fn frame(&self, t: f64) -> Vec<DVec2> {
        let interp = self.options.interp;
        let targets: Vec<DMat2> = self.locals.iter().map(|l| l.at(interp, t)).collect();
        let frobenius = self.solve(&targets, t);
        match self.options.error {
            ErrorKind::Frobenius => frobenius,
            ErrorKind::Symmetric => self.symmetric(t, frobenius),
        }
    }

    /// Minimises Σ w_k ‖A'_k − B_k(V)‖² for per-triangle targets A'_k, then applies the
    /// constraint at time t.
    fn solve(&self, targets: &[DMat2], t: f64) -> Vec<DVec2> {
        let free = self.factor.dim();
        let (mut bx, mut by) = (vec![0.0; free], vec![0.0; free]);
        for ((tri, local), a) in self.triangles.iter().zip(&self.locals).zip(targets) {
            // Rows of A'_k.
            let row0 = DVec2::new(a.x_axis.x, a.y_axis.x);
            let row1 = DVec2::new(a.x_axis.y, a.y_axis.y);
            for (&vertex, g) in tri.iter().zip(&local.g) {
                let f = self.free_index[vertex];
                if f != usize::MAX {
                    bx[f] += local.weight * g.dot(row0);
                    by[f] += local.weight * g.dot(row1);
                }
            }
        }
        let pinned = match self.options.constraint {
            Constraint::Pin(i) => Some((i, self.source[i] * (1.0 - t) + self.target[i] * t)),
            Constraint::Centroid => None,
        };
        if let Some((_, p)) = pinned {
            for &(f, k) in &self.pin_column {
                bx[f] -= k * p.x;
                by[f] -= k * p.y;
            }
        }
        self.factor.solve2_in_place(&mut bx, &mut by);
        let mut v: Vec<DVec2> = self
            .free_index
            .iter()
            .map(|&f| {
                if f == usize::MAX {
                    DVec2::ZERO
                } else {
                    DVec2::new(bx[f], by[f])
                }
            })
            .collect();
        if let Some((i, p)) = pinned {
            v[i] = p;
        }
        self.place_components(&mut v, t);
        v
    }

    /// Translates every component without a pinned vertex so its centroid is on its path.
    fn place_components(&self, v: &mut [DVec2], t: f64) {
        let pinned = match self.options.constraint {
            Constraint::Pin(i) => Some(self.component[i]),
            Constraint::Centroid => None,
        };
        let n = v.len();
        follow_centroid_paths(v, n, &self.component, &self.component_means, pinned, t);
    }

    /// E_R(V) = Σ w_k ‖S_k − S(B_k(V))‖² for the stretches S_k.
    fn symmetric_energy(&self, stretches: &[DMat2], v: &[DVec2]) -> f64 {
        self.triangles
            .iter()
            .zip(&self.locals)
            .zip(stretches)
            .map(|((t, l), s)| {
                let d = *s - stretch(l.b(t, v));
                l.weight * d.to_cols_array().iter().map(|e| e * e).sum::<f64>()
            })
            .sum()
    }

    /// The local-global minimisation of the symmetric-part error, from the Frobenius solution,
    /// turned rigidly onto it at the end.
    fn symmetric(&self, t: f64, frobenius: Vec<DVec2>) -> Vec<DVec2> {
        let interp = self.options.interp;
        let stretches: Vec<DMat2> = self
            .locals
            .iter()
            .map(|l| l.stretch_at(interp, t))
            .collect();
        let mut best = descend_while_falling(
            frobenius.clone(),
            |v| self.symmetric_energy(&stretches, v),
            |v| {
                // Local step: each triangle's current rotation R (B_k = R S(B_k)), so that the
                // target R S_k is off from B_k by S_k − S(B_k), the term being minimised.
                let targets: Vec<DMat2> = self
                    .triangles
                    .iter()
                    .zip(&self.locals)
                    .zip(&stretches)
                    .map(|((tri, l), s)| rotation(polar(l.b(tri, v)).0) * *s)
                    .collect();
                self.solve(&targets, t)
            },
        );
        self.turn_onto(&mut best, &frobenius);
        best
    }

    /// Turns each component of `v` rigidly onto `reference` by least squares: about its
    /// centroid (which then lands on the reference's), or, for the pinned component, about the
    /// pinned vertex (which stays on its path).
    fn turn_onto(&self, v: &mut [DVec2], reference: &[DVec2]) {
        let pin = match self.options.constraint {
            Constraint::Pin(i) => Some(i),
            Constraint::Centroid => None,
        };
        for c in 0..self.component_means.len() {
            let members: Vec<usize> = (0..v.len()).filter(|&i| self.component[i] == c).collect();
            let xs: Vec<DVec2> = members.iter().map(|&i| v[i]).collect();
            let rs: Vec<DVec2> = members.iter().map(|&i| reference[i]).collect();
            let pinned = pin.filter(|&i| self.component[i] == c);
            let motion = match pinned {
                Some(i) => {
                    let (o, r) = (v[i], reference[i]);
                    let (dot, cross) = xs.iter().zip(&rs).fold((0.0, 0.0), |(d, x), (a, b)| {
                        let (a, b) = (*a - o, *b - r);
                        (d + a.dot(b), x + crate::math::geometry::cross(a, b))
                    });
                    crate::math::procrustes::RigidMotion {
                        angle: cross.atan2(dot),
                        from: o,
                        to: o,
                    }
                }
                None => fit_rigid(&xs, &rs),
            };
            for (&i, x) in members.iter().zip(&xs) {
                v[i] = motion.apply(*x);
            }
        }
    }
}

/// Per connected component c: (mean(P_c), mean(Q_c), its vertex count), over the first
/// `source.len()` vertices (the mesh's own; ghosts are not counted). Shared by 2D and 3D.
pub(crate) fn component_means<P: Point>(
    source: &[P],
    target: &[P],
    component: &[usize],
    count: usize,
) -> Vec<(P, P, usize)> {
    let mut means = vec![(P::ZERO, P::ZERO, 0usize); count];
    for v in 0..source.len() {
        let m = &mut means[component[v]];
        m.0 += source[v];
        m.1 += target[v];
        m.2 += 1;
    }
    for m in &mut means {
        m.0 = m.0 / m.2 as f64;
        m.1 = m.1 / m.2 as f64;
    }
    means
}

/// The numbering of the free unknowns among `total` vertices (the first `real` the mesh's own):
/// one anchor per component — its lowest real vertex, or the `pin`ned one — is fixed and gets
/// `usize::MAX`; the others are numbered in vertex order. Shared by 2D and 3D.
pub(crate) fn free_unknowns(
    total: usize,
    real: usize,
    component: &[usize],
    count: usize,
    pin: Option<usize>,
) -> Vec<usize> {
    let mut anchors = vec![usize::MAX; count];
    for v in (0..real).rev() {
        anchors[component[v]] = v;
    }
    if let Some(i) = pin {
        anchors[component[i]] = i;
    }
    let mut free_index = vec![usize::MAX; total];
    let mut free = 0;
    for v in 0..total {
        if anchors[component[v]] != v {
            free_index[v] = free;
            free += 1;
        }
    }
    free_index
}

/// K = Σ_k w_k G_k G_kᵀ over the free unknowns, factorised, and K's column at the pinned
/// vertex restricted to the free ones: (free index, K_ip). `local(k)` gives element k's weight
/// and the gradients G_k of B_k with respect to its N vertices. Shared by 2D (triangles) and 3D
/// (tetrahedra).
pub(crate) fn normal_matrix<P: Point, const N: usize>(
    elements: &[[usize; N]],
    free_index: &[usize],
    pin: Option<usize>,
    local: impl Fn(usize) -> (f64, [P; N]),
) -> Result<(SparseCholesky, Vec<(usize, f64)>)> {
    let free = free_index.iter().filter(|&&f| f != usize::MAX).count();
    let mut triplets = Vec::with_capacity(N * N * elements.len());
    let mut pin_column = Vec::new();
    for (k, t) in elements.iter().enumerate() {
        let (weight, g) = local(k);
        for a in 0..N {
            for b in 0..N {
                let value = weight * g[a].dot(g[b]);
                let (fa, fb) = (free_index[t[a]], free_index[t[b]]);
                if fa != usize::MAX && fb != usize::MAX {
                    triplets.push((fa, fb, value));
                } else if fa != usize::MAX && Some(t[b]) == pin {
                    pin_column.push((fa, value));
                }
            }
        }
    }
    // K restricted to the free unknowns is positive definite for any valid pair (one vertex
    // fixed per component); a failure here would be a bug, reported rather than panicked.
    let factor = SparseCholesky::factor(free, &triplets)
        .map_err(|e| Error::Numerical(format!("the normal matrix cannot be factorised: {e}")))?;
    Ok((factor, pin_column))
}

/// The centroid constraint, shared by 2D and 3D: translates every connected component but the
/// `pinned` one so that the mean of its first `real` vertices (the mesh's own, ghosts after
/// them) is at (1 − t) mean(P_c) + t mean(Q_c). `component[i]` is vertex i's component and
/// `means[c]` = (mean(P_c), mean(Q_c), real vertices in c).
pub(crate) fn follow_centroid_paths<P: Point>(
    v: &mut [P],
    real: usize,
    component: &[usize],
    means: &[(P, P, usize)],
    pinned: Option<usize>,
    t: f64,
) {
    let mut sums = vec![P::ZERO; means.len()];
    for (p, &c) in v[..real].iter().zip(component) {
        sums[c] += *p;
    }
    let shifts: Vec<P> = means
        .iter()
        .zip(&sums)
        .enumerate()
        .map(|(c, (&(mp, mq, count), &sum))| {
            if Some(c) == pinned {
                P::ZERO
            } else {
                mp * (1.0 - t) + mq * t - sum / count as f64
            }
        })
        .collect();
    for (p, &c) in v.iter_mut().zip(component) {
        *p += shifts[c];
    }
}

/// The iterations of the symmetric error's local–global minimisation, shared by 2D and 3D:
/// from `start`, take `next` while it lowers `energy` (a NaN never counts as lower), at most
/// [`InterpolateOptions::MAX_SYMMETRIC_ITERATIONS`] times, stopping early once an iteration
/// gains less than [`InterpolateOptions::SYMMETRIC_TOLERANCE`] of the energy; the best
/// iterate is returned.
pub(crate) fn descend_while_falling<T>(
    start: T,
    energy: impl Fn(&T) -> f64,
    next: impl Fn(&T) -> T,
) -> T {
    let mut best = start;
    let mut best_energy = energy(&best);
    for _ in 0..InterpolateOptions::MAX_SYMMETRIC_ITERATIONS {
        let candidate = next(&best);
        let candidate_energy = energy(&candidate);
        if candidate_energy.partial_cmp(&best_energy) != Some(std::cmp::Ordering::Less) {
            break;
        }
        let gain = best_energy - candidate_energy;
        best = candidate;
        best_energy = candidate_energy;
        if gain <= InterpolateOptions::SYMMETRIC_TOLERANCE * best_energy.max(f64::MIN_POSITIVE) {
            break;
        }
    }
    best
}

/// A finished interpolation: the trajectory and how many factorisations it took.
#[derive(Clone, Debug)]
pub struct InterpolationRun {
    /// The frames and summary.
    pub trajectory: Trajectory,
    /// Factorisations of K done for the run (1).
    pub factorizations: usize,
}

/// Interpolates every frame (in parallel) and returns the trajectory.
pub fn interpolate(pair: &Pair, options: &InterpolateOptions) -> Result<InterpolationRun> {
    let interpolator = Interpolator::new(pair, options)?;
    let f = options.frames;
    // collect() keeps the frames in index order, whatever thread computed each.
    let frames: Vec<Frame> = (0..f)
        .into_par_iter()
        .map(|k| {
            let t = k as f64 / (f - 1) as f64;
            Frame {
                index: k,
                t: Some(t),
                iteration: None,
                energy: None,
                vertices: interpolator.frame(t),
            }
        })
        .collect();
    let last = frames
        .last()
        .map(|fr| fr.vertices.as_slice())
        .unwrap_or(&[]);
    let norm = Normalisation::of(pair.target());
    let procrustes = procrustes_distance(&norm.forward(last), &norm.forward(pair.target()));
    // Every frame is kept, so every frame is measured (in parallel, counted in order).
    let inversions: Vec<_> = frames
        .par_iter()
        .map(|fr| area_inversions(interpolator.source(), pair.triangles(), &fr.vertices))
        .collect();
    let flips = Flips::of(inversions);
    let crossing = crossing_frames(
        pair.triangles(),
        frames.iter().map(|fr| fr.vertices.as_slice()),
    );
    let trajectory = Trajectory {
        command: "interpolate".to_owned(),
        params: serde_json::to_value(options).unwrap_or_default(),
        triangles: pair.triangles().to_vec(),
        target: pair.target().to_vec(),
        frames,
        summary: Summary {
            converged: true,
            iterations: f,
            procrustes,
            min_area_ratio: flips.worst_ratio,
            flips,
            crossing_frames: Some(crossing),
            stop: "done".to_owned(),
        },
    };
    Ok(InterpolationRun {
        trajectory,
        factorizations: interpolator.factorizations(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_counts_are_bounded_in_2d_and_3d() {
        use crate::method::interpolate3::InterpolateOptions3;
        use crate::record::frames::MAX_FRAMES;
        for frames in [0, 1, MAX_FRAMES + 1, (1 << 62) + 1, usize::MAX] {
            let two = InterpolateOptions {
                frames,
                ..InterpolateOptions::default()
            };
            let three = InterpolateOptions3 {
                frames,
                ..InterpolateOptions3::default()
            };
            for e in [two.validate(3), three.validate(3)] {
                let e = e.expect_err("refused");
                assert!(e.to_string().contains("--frames"), "{e}");
            }
        }
        let most = InterpolateOptions {
            frames: MAX_FRAMES,
            ..InterpolateOptions::default()
        };
        assert!(most.validate(3).is_ok());
    }
    use crate::math::map2::sym_apply;

    #[test]
    fn consistent_angles_unwrap_along_neighbours() {
        // A strip of four triangles whose raw angles wrap around ±π.
        let tris = [[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4]];
        let raw = [3.0, -3.1, 3.05, -3.0];
        let got = consistent_angles(&raw, &tris, 0);
        let want = [3.0, -3.1 + TAU, 3.05, -3.0 + TAU];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{got:?}");
        }
        let turned = consistent_angles(&raw, &tris, 2);
        assert!((turned[0] - (3.0 + 2.0 * TAU)).abs() < 1e-12);
    }

    #[test]
    fn names_round_trip() {
        for i in [Interp::Linear, Interp::Polar, Interp::Exp] {
            assert_eq!(i.name().parse::<Interp>(), Ok(i));
        }
        for e in [ErrorKind::Frobenius, ErrorKind::Symmetric] {
            assert_eq!(e.name().parse::<ErrorKind>(), Ok(e));
        }
        assert!("cubic".parse::<Interp>().is_err());
    }

    #[test]
    fn exp_of_s_power_is_the_matrix_power() {
        let s = DMat2::from_cols(DVec2::new(2.0, 0.3), DVec2::new(0.3, 0.8));
        let local = Local {
            g: [DVec2::ZERO; 3],
            weight: 1.0,
            a: s,
            theta: 0.0,
            s,
            s_eigen: sym_eigen(s),
        };
        let half = local.s_power(0.5);
        assert!(
            (half * half - s)
                .to_cols_array()
                .iter()
                .all(|e| e.abs() < 1e-12)
        );
        assert!(
            (local.s_power(1.0) - s)
                .to_cols_array()
                .iter()
                .all(|e| e.abs() < 1e-12)
        );
        let root = sym_apply(s, f64::sqrt);
        assert!(
            (root - half)
                .to_cols_array()
                .iter()
                .all(|e| e.abs() < 1e-12)
        );
    }
}
