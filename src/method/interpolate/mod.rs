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
//!
//! The method is written once over the dimension `D` ([`InterpolateDim`]): the options, the
//! solve, the constraint, the symmetric iterations and the run are shared; what differs — the
//! local maps, the rotation walk (angles in the plane, rotation vectors in space, see
//! `plane` and `space`), the rigid turn of the symmetric error and the inversion measure —
//! lives in `plane.rs` and `space.rs`. The local interpolation functions are in `interp.rs`, one
//! function per [`Interp`] written once for both dimensions (docs/ARCHITECTURE.md).

use std::fmt;
use std::fmt::Debug;
use std::ops::{Add, Mul, Sub};
use std::str::FromStr;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::math::dim::{Dim, Plane};
use crate::math::point::Point;
use crate::math::sparse::SparseCholesky;
use crate::mesh::pair::Pair;
use crate::mesh::tetrise::TetMode;
use crate::method::simulate::Normalisation;
use crate::record::trajectory::{Flips, Frame, Inversions, Summary, Trajectory};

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

mod interp;
pub(crate) mod plane;
pub(crate) mod space;
pub mod time;

pub use interp::Interp;
pub use plane::consistent_angles;
pub use space::{
    DEGENERATE_VOLUME_RATIO, Tetrised, add_turns, consistent_rotation_vectors, reference_axis,
    tet_neighbours,
};
pub use time::{Ease, TimeRange};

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
    /// Vertex i follows (1 − t) pᵢ + t qᵢ exactly (a real mesh vertex in space).
    Pin(usize),
}

names!(ErrorKind { Frobenius => "frobenius", Symmetric => "symmetric" });

/// Everything that defines an interpolation run, in the plane or in space.
///
/// In a run's `trajectory.json` the plane's parameters leave out `tets`, which only space uses
/// (see [`InterpolateDim::params`]); reading parameters without it gives the default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterpolateOptions {
    /// The local interpolation function.
    pub interp: Interp,
    /// The local error function.
    pub error: ErrorKind,
    /// The constraint.
    pub constraint: Constraint,
    /// Weight each element by its source area (volume in space) over the mean (else w_k = 1).
    pub area_weights: bool,
    /// Extra full turns added to every element's rotation (angle, or along the rotation axis in
    /// space: see [`add_turns`]).
    pub turns: i32,
    /// Make rotations consistent across neighbouring elements (conventions §2). Off only to
    /// show what the walk is for.
    pub consistent_rotations: bool,
    /// Run the shape-matching alignment pre-pass first (conventions §3).
    pub align: bool,
    /// The number of frames F (2 ≤ F ≤ [`crate::record::frames::MAX_FRAMES`]), at
    /// t = f / (F − 1) with the defaults of `ease` and `t_range` (see [`time`]).
    pub frames: usize,
    /// Space only: which ghost vertices the tetrisation adds (ignored in the plane).
    #[serde(default)]
    pub tets: TetMode,
    /// How the frames' even progress maps to time ([`time`]); left out of the parameters when
    /// `linear`.
    #[serde(default, skip_serializing_if = "Ease::is_linear")]
    pub ease: Ease,
    /// The times the frames span, A:B ([`time`]); left out of the parameters when 0:1.
    #[serde(default, skip_serializing_if = "TimeRange::is_unit")]
    pub t_range: TimeRange,
}

impl InterpolateOptions {
    /// Default number of frames.
    pub const DEFAULT_FRAMES: usize = 60;
    /// Local-global iterations of the `symmetric` error stop at this count at the latest.
    pub const MAX_SYMMETRIC_ITERATIONS: usize = 100;
    /// … or when an iteration lowers the energy by less than this fraction.
    pub const SYMMETRIC_TOLERANCE: f64 = 1e-10;

    /// Checks the values; errors name the option field.
    pub fn validate(&self, vertex_count: usize) -> Result<()> {
        crate::record::frames::check_frames(self.frames)?;
        crate::record::frames::check_held(self.frames, vertex_count, self.frames)?;
        self.t_range.validate()?;
        match self.constraint {
            Constraint::Pin(i) if i >= vertex_count => Err(Error::option(
                "constraint",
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
            tets: TetMode::default(),
            ease: Ease::default(),
            t_range: TimeRange::default(),
        }
    }
}

/// What the interpolation needs of a dimension beyond [`Dim`]: the local maps and their
/// algebra, the rotation walk, the rigid turn and the inversion measure. Implemented for
/// [`Plane`] in `plane.rs` and for `Space` in `space.rs`.
pub trait InterpolateDim:
    Dim<
    Map: Add<Output = Self::Map>
             + Sub<Output = Self::Map>
             + Mul<Output = Self::Map>
             + Mul<f64, Output = Self::Map>,
>
{
    /// The gradients g_c of an element's corners (B_k(V) = Σ_c v_c g_cᵀ).
    type Gradients: Copy + Debug + Send + Sync + AsRef<[Self::Point]>;
    /// The eigen-decomposition of a stretch S, for its powers S^t.
    type Eigen: Copy + Debug + Send + Sync;
    /// What the dimension keeps beside the shared data ([`Tetrised`] in space, nothing in the
    /// plane).
    type Shape: Debug + Send + Sync;

    /// The identity map.
    const IDENTITY: Self::Map;

    /// Prepares the pair: alignment, local maps, the rotation walk, then the shared solve.
    fn interpolator(
        pair: &Pair<Self::Point>,
        options: &InterpolateOptions,
    ) -> Result<Interpolator<Self>>;
    /// The rotation by `t` times `rotation` (R(tθ), or exp(t·\[ω\]×)).
    fn rotation_at(rotation: Self::Rotation, t: f64) -> Self::Map;
    /// S^t from S's eigen-decomposition.
    fn stretch_power(eigen: &Self::Eigen, t: f64) -> Self::Map;
    /// S(M) = (MᵀM)^½, the symmetric factor of M's polar decomposition.
    fn stretch(m: Self::Map) -> Self::Map;
    /// R of M's polar decomposition M = R S.
    fn rotation_of(m: Self::Map) -> Self::Map;
    /// ‖M‖²_F.
    fn squared_norm(m: Self::Map) -> f64;
    /// Row `i` of a map.
    fn row(m: &Self::Map, i: usize) -> Self::Point;
    /// B_k(V) = Σ_c v_c g_cᵀ over the corners of `element`.
    fn deformation(g: &Self::Gradients, element: &Self::Element, v: &[Self::Point]) -> Self::Map;
    /// Turns each component of `v` rigidly onto `reference` (the end of the symmetric error).
    fn turn_onto(
        interpolator: &Interpolator<Self>,
        v: &mut [Self::Point],
        reference: &[Self::Point],
    );
    /// The elements' inversion state in a frame with its ghosts.
    fn inversions(interpolator: &Interpolator<Self>, extended: &[Self::Point]) -> Inversions;
    /// The frames at which the boundary crosses itself (the plane only).
    fn crossing_frames(pair: &Pair<Self::Point>, frames: &[Frame<Self::Point>]) -> Option<usize>;
    /// The options as the run's `trajectory.json` records them.
    fn params(options: &InterpolateOptions) -> serde_json::Value;
}

/// One element's precomputed data (read by the keyframes and blends of `method::blend`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Local<D: InterpolateDim> {
    /// The gradient vectors g_c of the corners.
    pub(crate) g: D::Gradients,
    /// w_k.
    pub(crate) weight: f64,
    /// A_k.
    pub(crate) a: D::Map,
    /// θ_k or ω_k, made consistent (and turned).
    pub(crate) rotation: D::Rotation,
    /// S_k of A_k = R S.
    pub(crate) s: D::Map,
    /// S_k's eigen-decomposition (for S^t).
    pub(crate) s_eigen: D::Eigen,
}

impl<D: InterpolateDim> Local<D> {
    /// B_k(V).
    fn b(&self, element: &D::Element, v: &[D::Point]) -> D::Map {
        D::deformation(&self.g, element, v)
    }
}

/// A pair prepared for interpolation: local maps, rotations and the factorised normal matrix.
#[derive(Debug)]
pub struct Interpolator<D: InterpolateDim = Plane> {
    options: InterpolateOptions,
    /// P and Q with their ghosts (P aligned first if asked).
    source: Vec<D::Point>,
    target: Vec<D::Point>,
    /// The mesh's own vertex count (ghosts come after).
    real: usize,
    elements: Vec<D::Element>,
    locals: Vec<Local<D>>,
    /// Each (extended) vertex's component number.
    component: Vec<usize>,
    /// mean(P_c) and mean(Q_c) over each component's real vertices, and their count.
    component_means: Vec<(D::Point, D::Point, usize)>,
    /// For each vertex, its index among the free unknowns (usize::MAX for an anchor).
    free_index: Vec<usize>,
    /// K's column at the pinned vertex, restricted to free unknowns: (free index, K_ip).
    pin_column: Vec<(usize, f64)>,
    factor: SparseCholesky,
    factorizations: usize,
    shape: D::Shape,
}

/// The shared end of an interpolator's preparation: components, anchors, the free unknowns and
/// the factorised normal matrix.
#[allow(clippy::too_many_arguments)]
fn assemble<D: InterpolateDim>(
    options: &InterpolateOptions,
    source: Vec<D::Point>,
    target: Vec<D::Point>,
    real: usize,
    elements: Vec<D::Element>,
    locals: Vec<Local<D>>,
    component: Vec<usize>,
    shape: D::Shape,
) -> Result<Interpolator<D>> {
    let count = component[..real].iter().copied().max().map_or(0, |m| m + 1);
    let pin = options.pin();
    let component_means = component_means(&source[..real], &target[..real], &component, count);
    // One anchor per component: its lowest real vertex, or the pinned one.
    let free_index = free_unknowns(source.len(), real, &component, count, pin);
    let (factor, pin_column) = normal_matrix(&elements, &free_index, pin, |k| {
        (locals[k].weight, locals[k].g)
    })?;
    Ok(Interpolator {
        options: options.clone(),
        source,
        target,
        real,
        elements,
        locals,
        component,
        component_means,
        free_index,
        pin_column,
        factor,
        factorizations: 1,
        shape,
    })
}

impl InterpolateOptions {
    /// The time of frame `index` ([`time::frame_time`] with these options' frames, ease and
    /// range).
    pub fn frame_time(&self, index: usize) -> f64 {
        time::frame_time(index, self.frames, self.ease, self.t_range)
    }

    /// The pinned vertex, if any.
    pub(crate) fn pin(&self) -> Option<usize> {
        match self.constraint {
            Constraint::Pin(i) => Some(i),
            Constraint::Centroid => None,
        }
    }
}

impl<D: InterpolateDim> Interpolator<D> {
    /// Validates (and in space tetrises) the pair for the options, and factorises K; the
    /// dimension follows from the pair's point type.
    pub fn new<P>(pair: &Pair<P>, options: &InterpolateOptions) -> Result<Interpolator<D>>
    where
        P: Point<Dim = D>,
        D: Dim<Point = P>,
    {
        options.validate(pair.vertex_count())?;
        D::interpolator(pair, options)
    }

    /// How many times K was factorised (once per interpolator, whatever the frame count).
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// The consistent rotation of every element: the angle θ_k, or the vector ω_k in space,
    /// after the walk and the turns.
    pub fn rotations(&self) -> Vec<D::Rotation> {
        self.locals.iter().map(|l| l.rotation).collect()
    }

    /// The source the frames start from (P, or P' after alignment): the real vertices.
    pub fn source(&self) -> &[D::Point] {
        &self.source[..self.real]
    }

    /// The source with its ghost vertices (the plane has none).
    pub fn source_extended(&self) -> &[D::Point] {
        &self.source
    }

    /// The frame at time t: the real vertices.
    pub fn frame(&self, t: f64) -> Vec<D::Point> {
        let mut v = self.frame_extended(t);
        v.truncate(self.real);
        v
    }

    /// The frame at time t with its solved ghost vertices.
    pub fn frame_extended(&self, t: f64) -> Vec<D::Point> {
        let interp = self.options.interp;
        let targets: Vec<D::Map> = self.locals.iter().map(|l| interp.at(l, t)).collect();
        let frobenius = self.solve(&targets, t);
        match self.options.error {
            ErrorKind::Frobenius => frobenius,
            ErrorKind::Symmetric => self.symmetric(t, frobenius),
        }
    }

    /// The pinned vertex and its place at time t, if any.
    fn pinned(&self, t: f64) -> Option<(usize, D::Point)> {
        self.options
            .pin()
            .map(|i| (i, self.source[i] * (1.0 - t) + self.target[i] * t))
    }

    /// Minimises Σ w_k ‖A'_k − B_k(V)‖² for per-element targets A'_k, then applies the
    /// constraint at time t.
    fn solve(&self, targets: &[D::Map], t: f64) -> Vec<D::Point> {
        let mut v = self.solve_unplaced(targets, self.pinned(t));
        self.place_components(&mut v, t);
        v
    }

    /// The elements' precomputed data, in element order.
    pub(crate) fn locals(&self) -> &[Local<D>] {
        &self.locals
    }

    /// The elements (triangles, or tetrahedra over the extended vertices).
    pub(crate) fn elements(&self) -> &[D::Element] {
        &self.elements
    }

    /// Each extended vertex's component number.
    pub(crate) fn components(&self) -> &[usize] {
        &self.component
    }

    /// The number of connected components.
    pub(crate) fn component_count(&self) -> usize {
        self.component_means.len()
    }

    /// The global solve of [`Self::solve`] without the centroid placement: Σ w_k ‖A'_k −
    /// B_k(V)‖² minimised with one anchor per component at 0, or the `pinned` vertex at its
    /// given place. Shared with `method::blend`, whose placement follows its own paths.
    pub(crate) fn solve_unplaced(
        &self,
        targets: &[D::Map],
        pinned: Option<(usize, D::Point)>,
    ) -> Vec<D::Point> {
        let free = self.factor.dim();
        let dim = D::DIM;
        let mut columns = vec![vec![0.0; free]; dim];
        for ((element, local), a) in self.elements.iter().zip(&self.locals).zip(targets) {
            // The rows of A'_k (at most three).
            let rows: [D::Point; 3] = std::array::from_fn(|i| {
                if i < dim {
                    D::row(a, i)
                } else {
                    D::Point::ZERO
                }
            });
            for (&vertex, g) in element.as_ref().iter().zip(local.g.as_ref()) {
                let f = self.free_index[vertex];
                if f != usize::MAX {
                    for (column, row) in columns.iter_mut().zip(&rows[..dim]) {
                        column[f] += local.weight * g.dot(*row);
                    }
                }
            }
        }
        if let Some((_, p)) = pinned {
            for &(f, k) in &self.pin_column {
                for (c, column) in columns.iter_mut().enumerate() {
                    column[f] -= k * p[c];
                }
            }
        }
        let mut slices: Vec<&mut [f64]> = columns.iter_mut().map(Vec::as_mut_slice).collect();
        self.factor.solve_many_in_place(&mut slices);
        let mut v: Vec<D::Point> = self
            .free_index
            .iter()
            .map(|&f| {
                let mut p = D::Point::ZERO;
                if f != usize::MAX {
                    for (c, column) in columns.iter().enumerate() {
                        p[c] = column[f];
                    }
                }
                p
            })
            .collect();
        if let Some((i, p)) = pinned {
            v[i] = p;
        }
        v
    }

    /// Translates every component without a pinned vertex so that the centroid of its real
    /// vertices is on its path.
    fn place_components(&self, v: &mut [D::Point], t: f64) {
        let pinned = self.options.pin().map(|i| self.component[i]);
        follow_centroid_paths(
            v,
            self.real,
            &self.component,
            &self.component_means,
            pinned,
            t,
        );
    }

    /// E_R(V) = Σ w_k ‖S_k − S(B_k(V))‖² for the stretches S_k.
    fn symmetric_energy(&self, stretches: &[D::Map], v: &[D::Point]) -> f64 {
        self.elements
            .iter()
            .zip(&self.locals)
            .zip(stretches)
            .map(|((e, l), s)| l.weight * D::squared_norm(*s - D::stretch(l.b(e, v))))
            .sum()
    }

    /// The local-global minimisation of the symmetric-part error, from the Frobenius solution,
    /// turned rigidly onto it at the end.
    fn symmetric(&self, t: f64, frobenius: Vec<D::Point>) -> Vec<D::Point> {
        let interp = self.options.interp;
        let stretches: Vec<D::Map> = self
            .locals
            .iter()
            .map(|l| interp.stretch_at(l, t))
            .collect();
        let mut best = descend_while_falling(
            frobenius.clone(),
            |v| self.symmetric_energy(&stretches, v),
            |v| {
                // Local step: each element's current rotation R (B_k = R S(B_k)), so that the
                // target R S_k is off from B_k by S_k − S(B_k), the term being minimised.
                let targets: Vec<D::Map> = self
                    .elements
                    .iter()
                    .zip(&self.locals)
                    .zip(&stretches)
                    .map(|((e, l), s)| D::rotation_of(l.b(e, v)) * *s)
                    .collect();
                self.solve(&targets, t)
            },
        );
        D::turn_onto(self, &mut best, &frobenius);
        best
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
pub(crate) fn normal_matrix<P: Point, E: AsRef<[usize]>, G: AsRef<[P]>>(
    elements: &[E],
    free_index: &[usize],
    pin: Option<usize>,
    local: impl Fn(usize) -> (f64, G),
) -> Result<(SparseCholesky, Vec<(usize, f64)>)> {
    let free = free_index.iter().filter(|&&f| f != usize::MAX).count();
    let n = elements.first().map_or(0, |e| e.as_ref().len());
    let mut triplets = Vec::with_capacity(n * n * elements.len());
    let mut pin_column = Vec::new();
    for (k, t) in elements.iter().enumerate() {
        let (t, (weight, g)) = (t.as_ref(), local(k));
        let g = g.as_ref();
        for a in 0..t.len() {
            for b in 0..t.len() {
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
pub struct InterpolationRun<D: InterpolateDim = Plane> {
    /// The frames (real vertices) and summary; in space `summary.min_area_ratio` is the minimum
    /// signed volume ratio over frames and tetrahedra (see `space`).
    pub trajectory: Trajectory<D::Point>,
    /// Factorisations of K done for the run (1).
    pub factorizations: usize,
}

/// Frames `0..count` computed in parallel by `frame(k)` → (its time, its vertices with any
/// ghosts, its inversion state), kept in index order whatever thread computed each, each cut
/// to the mesh's `real` vertices; with the run's flip record (every frame is kept, so every
/// frame is measured). Shared by pair interpolation and keyframe sequences.
pub(crate) fn frames_in_parallel<P: Point>(
    count: usize,
    real: usize,
    frame: impl Fn(usize) -> (f64, Vec<P>, Inversions) + Sync,
) -> (Vec<Frame<P>>, Flips) {
    let computed: Vec<(Frame<P>, Inversions)> = (0..count)
        .into_par_iter()
        .map(|k| {
            let (t, mut vertices, state) = frame(k);
            vertices.truncate(real);
            let frame = Frame {
                index: k,
                t: Some(t),
                iteration: None,
                energy: None,
                vertices,
            };
            (frame, state)
        })
        .collect();
    let flips = Flips::of(computed.iter().map(|(_, r)| *r));
    (
        computed.into_iter().map(|(frame, _)| frame).collect(),
        flips,
    )
}

/// The trajectory of an interpolation from `pair`'s source to its target: `frames` with
/// their flip record `flips`, recorded with `params`; the summary's Procrustes distance is of
/// the last frame to the target in normalised units (conventions §4) — the frame at t = B of
/// `t_range`, so beyond B = 1 it measures how far the run overshoots (0 only when B = 1).
/// Shared by pair interpolation and keyframe sequences (whose pair runs from the first key to
/// the last).
pub(crate) fn interpolation_trajectory<P: Point>(
    pair: &Pair<P>,
    params: serde_json::Value,
    frames: Vec<Frame<P>>,
    flips: Flips,
) -> Trajectory<P>
where
    P::Dim: InterpolateDim,
{
    let last = frames
        .last()
        .map(|fr| fr.vertices.as_slice())
        .unwrap_or(&[]);
    let norm = Normalisation::of(pair.target());
    let procrustes = P::Dim::procrustes_distance(&norm.forward(last), &norm.forward(pair.target()));
    let crossing_frames = P::Dim::crossing_frames(pair, &frames);
    Trajectory {
        command: "interpolate".to_owned(),
        params,
        triangles: pair.triangles().to_vec(),
        colours: pair.colours().map(<[_]>::to_vec),
        key_colours: None,
        target: pair.target().to_vec(),
        view_box: None,
        summary: Summary {
            converged: true,
            iterations: frames.len(),
            procrustes,
            min_area_ratio: flips.worst_ratio,
            flips,
            crossing_frames,
            stop: "done".to_owned(),
            reason: None,
        },
        frames,
    }
}

/// Interpolates every frame (in parallel) and returns the trajectory; the dimension follows
/// from the pair's point type.
pub fn interpolate<P: Point>(
    pair: &Pair<P>,
    options: &InterpolateOptions,
) -> Result<InterpolationRun<P::Dim>>
where
    P::Dim: InterpolateDim,
{
    let interpolator = Interpolator::new(pair, options)?;
    let f = options.frames;
    let n = pair.vertex_count();
    let (frames, flips) = frames_in_parallel(f, n, |k| {
        let t = options.frame_time(k);
        let vertices = interpolator.frame_extended(t);
        let state = P::Dim::inversions(&interpolator, &vertices);
        (t, vertices, state)
    });
    let trajectory = interpolation_trajectory(pair, P::Dim::params(options), frames, flips);
    Ok(InterpolationRun {
        trajectory,
        factorizations: interpolator.factorizations(),
    })
}

#[cfg(test)]
mod tests;

/// A default interpolation of the built-in example `name` over `frames` frames: the small run
/// other modules' tests draw and write.
#[cfg(test)]
pub(crate) fn example_run(name: &str, frames: usize) -> Trajectory {
    let pair = crate::input::builtin::example(name).expect("built-in pair");
    let options = InterpolateOptions {
        frames,
        ..Default::default()
    };
    interpolate(&pair, &options)
        .expect("interpolates")
        .trajectory
}
