//! The simulator's energy (conventions §4), in the plane and in space:
//! E = Σ w_term E_term over the terms of the registry [`TERMS`] that apply in the dimension
//! (plane: shape, edge, area, centroid; space: shape, edge, area, volume, centroid), each
//! term with its value and analytic gradient in its own file (`shape.rs`, `edge.rs`,
//! `area.rs`, `volume.rs`, `centroid.rs`; plane and space side by side).
//!
//! Every term is evaluated on normalised shapes (input divided by s, the RMS radius of Q), so
//! weights and step sizes mean the same at any input scale. [`Energy`] evaluates all terms and
//! the gradient in a few fused passes (`plane.rs`, `space.rs`), because at 50,000 vertices the
//! cost is memory traffic, not arithmetic; each term's file keeps its per-element formula and a
//! plain reference implementation that the tests compare with.
//!
//! Every sum runs in an order fixed by the mesh alone (fixed vertex chunks, fixed element
//! partitions), so the energy and its gradient have the same bits whatever the thread count.
//!
//! A new term is one file here plus one line of [`TERMS`] (its name, weight field, `energy.csv`
//! column, plot label and colour, sweep column, dimensions), a field in [`Weights`] and
//! [`Terms`], and its element loop in the fused pass of its dimension.

mod area;
mod centroid;
mod edge;
mod plane;
mod shape;
mod space;
pub mod stiffness;
mod volume;
pub mod weights;

pub use area::AreaTerm;
pub use centroid::CentroidTerm;
pub use edge::EdgeTerm;
pub use shape::ShapeTerm;
pub use stiffness::Stiffness;
pub use volume::VolumeTerm;

use std::fmt::Debug;
use std::sync::Arc;

use glam::{DMat2, DMat3, DVec2, DVec3};

use crate::math::dim::{Dim, Plane, Space, Triangle};
use crate::math::point::Point;
use crate::math::sparse::SparseError;
use crate::mesh::tetrise::Tetrisation;
use crate::method::stepper::Objective;
use crate::record::terms::Terms;
use crate::record::trajectory::Inversions;

use weights::Weights as TermWeights;

pub use weights::Weights;

/// One energy term as the rest of the crate sees it: its names in options, files and pictures,
/// its weight and value, and the dimensions it applies in. One line of [`TERMS`] per term.
#[derive(Clone, Copy, Debug)]
pub struct TermInfo {
    /// The term's name: its field in [`weights::Weights`] and [`Terms`], as in `describe`.
    pub name: &'static str,
    /// The option field of its weight, as errors name it (`weights.area`).
    pub field: &'static str,
    /// Its column in `energy.csv`.
    pub column: &'static str,
    /// Its series name in the energy plot's legend.
    pub label: &'static str,
    /// Its line colour in the energy plot.
    pub colour: [u8; 3],
    /// Its weight's column in `sweep.csv` and `sweep.json` (`w_area`).
    pub sweep_column: &'static str,
    /// Its weight's short name in `sweep.png`'s cell labels (`wa`).
    pub sweep_short: &'static str,
    /// One line on what it measures (for help texts).
    pub summary: &'static str,
    /// Whether it is a term of the plane's energy.
    pub plane: bool,
    /// Whether it is a term of the energy in space.
    pub space: bool,
    /// Its default weight.
    pub default: f64,
    /// Its weight in a set of weights.
    pub weight: fn(&TermWeights) -> f64,
    /// Its weight, to set it.
    pub weight_mut: fn(&mut TermWeights) -> &mut f64,
    /// Its weighted value in a set of terms (`None` where it does not apply).
    pub value: fn(&Terms) -> Option<f64>,
}

impl TermInfo {
    /// Whether the term is part of the energy in dimension `dim` (2 or 3).
    pub fn applies_in(&self, dim: usize) -> bool {
        if dim == 2 { self.plane } else { self.space }
    }

    /// The registry's line of the term named `name`.
    pub fn named(name: &str) -> Option<&'static TermInfo> {
        TERMS.iter().find(|t| t.name == name)
    }
}

/// Every energy term, in the order of `energy.csv`'s columns and the energy plot's lines.
pub const TERMS: &[TermInfo] = &[
    TermInfo {
        name: "shape",
        field: "weights.shape",
        column: "shape",
        label: "shape",
        colour: [31, 119, 180],
        sweep_column: "w_shape",
        sweep_short: "ws",
        summary: "shape matching ‖AᵀA − I‖² of the best affine fit",
        plane: true,
        space: true,
        default: TermWeights::DEFAULT_SHAPE,
        weight: |w| w.shape,
        weight_mut: |w| &mut w.shape,
        value: |t| Some(t.shape),
    },
    TermInfo {
        name: "edge",
        field: "weights.edge",
        column: "edge",
        label: "edge",
        colour: [255, 127, 14],
        sweep_column: "w_edge",
        sweep_short: "we",
        summary: "relative edge lengths",
        plane: true,
        space: true,
        default: TermWeights::DEFAULT_EDGE,
        weight: |w| w.edge,
        weight_mut: |w| &mut w.edge,
        value: |t| Some(t.edge),
    },
    TermInfo {
        name: "area",
        field: "weights.area",
        column: "area",
        label: "area",
        colour: [44, 160, 44],
        sweep_column: "w_area",
        sweep_short: "wa",
        summary: "relative triangle areas (signed in the plane)",
        plane: true,
        space: true,
        default: TermWeights::DEFAULT_AREA,
        weight: |w| w.area,
        weight_mut: |w| &mut w.area,
        value: |t| Some(t.area),
    },
    TermInfo {
        name: "volume",
        field: "weights.volume",
        column: "volume",
        label: "volume",
        colour: [140, 86, 75],
        sweep_column: "w_volume",
        sweep_short: "wv",
        summary: "relative signed tetrahedron volumes (space)",
        plane: false,
        space: true,
        default: TermWeights::DEFAULT_VOLUME,
        weight: |w| w.volume,
        weight_mut: |w| &mut w.volume,
        value: |t| t.volume,
    },
    TermInfo {
        name: "centroid",
        field: "weights.centroid",
        column: "centroid",
        label: "centroid",
        colour: [214, 39, 40],
        sweep_column: "w_centroid",
        sweep_short: "wc",
        summary: "distances from the centroid",
        plane: true,
        space: true,
        default: TermWeights::DEFAULT_CENTROID,
        weight: |w| w.centroid,
        weight_mut: |w| &mut w.centroid,
        value: |t| Some(t.centroid),
    },
];

/// What the energy needs of a dimension: its fused evaluation (`plane.rs`, `space.rs`) and the
/// closed-form Procrustes distance of its moments.
pub trait EnergyDim: Dim {
    /// The fused evaluation of the dimension's terms.
    type Fused: Clone + Debug + Send + Sync;
    /// The mesh an energy is built on besides its target: the (positively oriented) triangles
    /// in the plane; the faces and their tetrisation in space.
    type Mesh<'a>: Copy + Send + Sync;

    /// Builds the fused energy for a normalised target.
    fn build(target: &[Self::Point], mesh: Self::Mesh<'_>, weights: TermWeights) -> Self::Fused;
    /// See [`Energy::evaluate`].
    fn evaluate(
        f: &mut Self::Fused,
        x: &[Self::Point],
        grad: Option<&mut [Self::Point]>,
    ) -> Evaluation<Self>;
    /// See [`Objective::step_and_evaluate`].
    fn step_and_evaluate(
        f: &mut Self::Fused,
        x: &mut [Self::Point],
        grad: &mut [Self::Point],
        delta: f64,
    ) -> Evaluation<Self>;
    /// See [`Objective::evaluate_trial`].
    fn evaluate_trial(
        f: &mut Self::Fused,
        base: &[Self::Point],
        grad: &[Self::Point],
        delta: f64,
        trial: &mut [Self::Point],
        trial_grad: &mut [Self::Point],
    ) -> Evaluation<Self>;
    /// See [`Energy::watch_inversions`].
    fn watch_inversions(f: &mut Self::Fused, reference: &[Self::Point]);
    /// See [`Energy::inversions`].
    fn inversions(f: &Self::Fused, x: &[Self::Point], eval: &Evaluation<Self>) -> Inversions;
    /// The weights in use.
    fn weights(f: &Self::Fused) -> TermWeights;
    /// The Procrustes distance from the moments, by the dimension's closed form.
    fn procrustes_estimate(m: &Moments<Self>) -> f64;
    /// K̄ of [`stiffness`] for the energy built by [`EnergyDim::build`] on the same arguments,
    /// running `beside` on the other core while it is factorised.
    fn stiffness<R: Send>(
        target: &[Self::Point],
        mesh: Self::Mesh<'_>,
        weights: TermWeights,
        beside: impl FnOnce() -> R + Send,
    ) -> (Result<Option<Stiffness>, SparseError>, R);
    /// See [`Objective::flip_free_step`].
    fn flip_free_step(f: &Self::Fused, x: &[Self::Point], dir: &[Self::Point], cap: f64) -> f64;
}

impl EnergyDim for Plane {
    type Fused = plane::PlaneEnergy;
    type Mesh<'a> = &'a [Triangle];

    fn build(target: &[DVec2], triangles: &[Triangle], weights: TermWeights) -> Self::Fused {
        plane::PlaneEnergy::new(target, triangles, weights)
    }
    #[inline]
    fn evaluate(f: &mut Self::Fused, x: &[DVec2], grad: Option<&mut [DVec2]>) -> Evaluation {
        f.evaluate(x, grad)
    }
    #[inline]
    fn step_and_evaluate(
        f: &mut Self::Fused,
        x: &mut [DVec2],
        grad: &mut [DVec2],
        delta: f64,
    ) -> Evaluation {
        f.step_and_evaluate(x, grad, delta)
    }
    #[inline]
    fn evaluate_trial(
        f: &mut Self::Fused,
        base: &[DVec2],
        grad: &[DVec2],
        delta: f64,
        trial: &mut [DVec2],
        trial_grad: &mut [DVec2],
    ) -> Evaluation {
        f.evaluate_trial(base, grad, delta, trial, trial_grad)
    }
    fn watch_inversions(f: &mut Self::Fused, reference: &[DVec2]) {
        f.watch_inversions(reference)
    }
    fn inversions(f: &Self::Fused, x: &[DVec2], eval: &Evaluation) -> Inversions {
        f.inversions(x, eval)
    }
    fn weights(f: &Self::Fused) -> TermWeights {
        f.weights()
    }
    /// d² = (Σ‖x̃‖² + Σ‖q̃‖² − 2 sqrt((Σ x̃·q̃)² + (Σ x̃ × q̃)²)) / n.
    fn procrustes_estimate(m: &Moments<Plane>) -> f64 {
        let c: DMat2 = m.cross;
        let dot = c.x_axis.x + c.y_axis.y;
        let cross = c.y_axis.x - c.x_axis.y;
        let d2 = (m.spread + m.target_spread - 2.0 * dot.hypot(cross)) / m.n as f64;
        d2.max(0.0).sqrt()
    }
    fn stiffness<R: Send>(
        target: &[DVec2],
        triangles: &[Triangle],
        weights: TermWeights,
        beside: impl FnOnce() -> R + Send,
    ) -> (Result<Option<Stiffness>, SparseError>, R) {
        stiffness::plane_beside(target, triangles, weights, beside)
    }
    fn flip_free_step(f: &Self::Fused, x: &[DVec2], dir: &[DVec2], cap: f64) -> f64 {
        f.flip_free_step(x, dir, cap)
    }
}

impl EnergyDim for Space {
    type Fused = space::SpaceEnergy;
    type Mesh<'a> = (&'a [Triangle], &'a Tetrisation);

    fn build(
        target: &[DVec3],
        (faces, tets): (&[Triangle], &Tetrisation),
        weights: TermWeights,
    ) -> Self::Fused {
        space::SpaceEnergy::new(target, faces, tets, weights)
    }
    #[inline]
    fn evaluate(f: &mut Self::Fused, x: &[DVec3], grad: Option<&mut [DVec3]>) -> Evaluation<Space> {
        f.evaluate(x, grad)
    }
    #[inline]
    fn step_and_evaluate(
        f: &mut Self::Fused,
        x: &mut [DVec3],
        grad: &mut [DVec3],
        delta: f64,
    ) -> Evaluation<Space> {
        f.step_and_evaluate(x, grad, delta)
    }
    #[inline]
    fn evaluate_trial(
        f: &mut Self::Fused,
        base: &[DVec3],
        grad: &[DVec3],
        delta: f64,
        trial: &mut [DVec3],
        trial_grad: &mut [DVec3],
    ) -> Evaluation<Space> {
        f.evaluate_trial(base, grad, delta, trial, trial_grad)
    }
    fn watch_inversions(f: &mut Self::Fused, reference: &[DVec3]) {
        f.watch_inversions(reference)
    }
    fn inversions(f: &Self::Fused, x: &[DVec3], eval: &Evaluation<Space>) -> Inversions {
        f.inversions(x, eval)
    }
    fn weights(f: &Self::Fused) -> TermWeights {
        f.weights()
    }
    /// d² = (Σ‖x̃‖² + Σ‖q̃‖² − 2 (σ₀ + σ₁ + σ₂)) / n with σ the signed singular values of H
    /// (the best proper rotation's tr(R H)).
    fn procrustes_estimate(m: &Moments<Space>) -> f64 {
        let c: DMat3 = m.cross;
        let (_, sigma, _) = crate::math::map3::signed_svd(c);
        let d2 = (m.spread + m.target_spread - 2.0 * (sigma.x + sigma.y + sigma.z)) / m.n as f64;
        d2.max(0.0).sqrt()
    }
    fn stiffness<R: Send>(
        target: &[DVec3],
        (faces, tets): (&[Triangle], &Tetrisation),
        weights: TermWeights,
        beside: impl FnOnce() -> R + Send,
    ) -> (Result<Option<Stiffness>, SparseError>, R) {
        stiffness::space_beside(target, faces, tets, weights, beside)
    }
    fn flip_free_step(f: &Self::Fused, x: &[DVec3], dir: &[DVec3], cap: f64) -> f64 {
        f.flip_free_step(x, dir, cap)
    }
}

/// Sums over the (mesh) vertices taken in the fused pass, from which the shape fit, the
/// centroid and the Procrustes distance follow without another pass. Offsets are taken from x₀
/// (the first vertex) so the sums stay small whatever the shape's position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments<D: Dim = Plane> {
    /// The number of (mesh) vertices n.
    pub n: usize,
    /// mean(X) over the mesh vertices.
    pub mean: D::Point,
    /// H = Σᵢ (xᵢ − x₀) q̃ᵢᵀ over the mesh vertices (equal to Σᵢ x̃ᵢ q̃ᵢᵀ, as Σ q̃ᵢ = 0).
    pub cross: D::Map,
    /// Σᵢ ‖xᵢ − mean(X)‖² over the mesh vertices.
    pub spread: f64,
    /// Σᵢ ‖q̃ᵢ‖² of the target's mesh vertices.
    pub target_spread: f64,
}

impl<D: EnergyDim> Moments<D> {
    /// The Procrustes distance of the mesh vertices from the moments, by the closed form of the
    /// dimension. It loses accuracy to cancellation below d ≈ 1e-7; use
    /// [`Dim::procrustes_distance`] there.
    pub fn procrustes_estimate(&self) -> f64 {
        D::procrustes_estimate(self)
    }
}

/// One evaluation of the energy at X.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation<D: Dim = Plane> {
    /// E(X) by term (`volume` is `Some` in space, `None` in the plane).
    pub terms: Terms,
    /// The vertex sums of the pass.
    pub moments: Moments<D>,
    /// ‖∇E(X)‖² (0 when the gradient was not asked for).
    pub gradient_norm_squared: f64,
    /// The largest |component| of ∇E(X) (0 when the gradient was not asked for).
    pub gradient_max: f64,
    /// The smallest ratio of an element's signed measure (triangle area in the plane,
    /// tetrahedron volume in space) at X to its measure on the watched reference
    /// ([`Energy::watch_inversions`]); ∞ when nothing is watched. [`Energy::inversions`]
    /// counts the inverted elements when it is ≤ 0.
    pub min_ratio: f64,
}

/// The whole energy of conventions §4 for one target, in the plane or in space.
#[derive(Clone, Debug)]
pub struct Energy<D: EnergyDim = Plane> {
    fused: D::Fused,
    /// K̄ factorised, when built by [`Energy::with_stiffness`] (shared by clones).
    stiffness: Option<Arc<Stiffness>>,
}

impl<D: EnergyDim> Energy<D> {
    /// Builds the energy for a normalised target: in the plane Q with triangles oriented
    /// positively on it; in space the extended target Q̂ (mesh vertices, then the ghosts of
    /// the tetrisation) with the faces and their tetrisation.
    pub fn new(target: &[D::Point], mesh: D::Mesh<'_>, weights: TermWeights) -> Energy<D> {
        Energy {
            fused: D::build(target, mesh, weights),
            stiffness: None,
        }
    }

    /// Builds the energy as [`Energy::new`] does and runs `first` on it (a run's first
    /// evaluation), both on one core during the numeric factorisation of its stiffness K̄
    /// ([`stiffness`]) on the same target and mesh, for [`Objective::precondition`]. Returns the energy with K̄
    /// attached when it is definite, what `first` returned, and the factorisation's error
    /// otherwise (the energy then has no K̄).
    pub fn with_stiffness<R: Send>(
        target: &[D::Point],
        mesh: D::Mesh<'_>,
        weights: TermWeights,
        first: impl FnOnce(&mut Energy<D>) -> R + Send,
    ) -> (Energy<D>, R, Result<(), SparseError>) {
        // The energy's set-up needs no factor: it runs during the numeric factorisation, the
        // longest sequential piece, after the pattern's analysis and the assembly.
        let (stiffness, (mut energy, r)) = D::stiffness(target, mesh, weights, || {
            let mut energy = Energy::new(target, mesh, weights);
            let r = first(&mut energy);
            (energy, r)
        });
        let result = stiffness.map(|k| energy.stiffness = k.map(Arc::new));
        (energy, r, result)
    }

    /// From now on, every evaluation also measures each element's signed measure at X
    /// relative to its measure on `reference` (a state with X's unknowns, normalised like X:
    /// the run's start); [`Evaluation::min_ratio`] is the smallest. Taken inside the pass of
    /// the area (plane) or volume (space) term (a separate lightweight pass when that weight
    /// is 0).
    pub fn watch_inversions(&mut self, reference: &[D::Point]) {
        D::watch_inversions(&mut self.fused, reference)
    }

    /// The inverted elements of X (ratio to the watched reference ≤ 0), given its evaluation:
    /// counted by a pass only when `eval.min_ratio` ≤ 0, the rare states with a flip.
    pub fn inversions(&self, x: &[D::Point], eval: &Evaluation<D>) -> Inversions {
        D::inversions(&self.fused, x, eval)
    }

    /// The weights in use.
    pub fn weights(&self) -> TermWeights {
        D::weights(&self.fused)
    }

    /// E(X) by term, without the gradient.
    pub fn value(&mut self, x: &[D::Point]) -> Terms {
        self.evaluate(x, None).terms
    }

    /// E(X) by term, writing ∇E(X) into `grad` (overwritten; same length as `x`).
    pub fn value_and_gradient(&mut self, x: &[D::Point], grad: &mut [D::Point]) -> Terms {
        self.evaluate(x, Some(grad)).terms
    }

    /// The energy at X, its vertex moments and (when `grad` is given) its gradient. Terms of
    /// weight 0 are skipped and reported as 0.
    #[inline]
    pub fn evaluate(&mut self, x: &[D::Point], grad: Option<&mut [D::Point]>) -> Evaluation<D> {
        D::evaluate(&mut self.fused, x, grad)
    }

    /// The fused energy of the dimension (for the tests).
    #[cfg(test)]
    pub(crate) fn fused(&self) -> &D::Fused {
        &self.fused
    }
}

impl<D: EnergyDim> Objective<D::Point> for Energy<D> {
    type Evaluation = Evaluation<D>;

    fn total(eval: &Evaluation<D>) -> f64 {
        eval.terms.total
    }

    fn gradient_norm_squared(eval: &Evaluation<D>) -> f64 {
        eval.gradient_norm_squared
    }

    #[inline]
    fn evaluate_with_gradient(&mut self, x: &[D::Point], grad: &mut [D::Point]) -> Evaluation<D> {
        D::evaluate(&mut self.fused, x, Some(grad))
    }

    #[inline]
    fn step_and_evaluate(
        &mut self,
        x: &mut [D::Point],
        grad: &mut [D::Point],
        delta: f64,
    ) -> Evaluation<D> {
        D::step_and_evaluate(&mut self.fused, x, grad, delta)
    }

    #[inline]
    fn evaluate_trial(
        &mut self,
        base: &[D::Point],
        grad: &[D::Point],
        delta: f64,
        trial: &mut [D::Point],
        trial_grad: &mut [D::Point],
    ) -> Evaluation<D> {
        D::evaluate_trial(&mut self.fused, base, grad, delta, trial, trial_grad)
    }

    fn precondition(&self, v: &mut [D::Point], scratch: &mut Vec<D::Point>) -> bool {
        match &self.stiffness {
            Some(k) => {
                k.solve(v, scratch);
                true
            }
            None => false,
        }
    }

    fn flip_free_step(&self, x: &[D::Point], dir: &[D::Point], cap: f64) -> f64 {
        D::flip_free_step(&self.fused, x, dir, cap)
    }
}

/// The reference value of a term that is the mean of its elements' values:
/// (1/len) Σₖ valueₖ, summed in element order.
pub fn element_mean(len: usize, value: impl Fn(usize) -> f64) -> f64 {
    let sum: f64 = (0..len).map(value).sum();
    sum / len as f64
}

/// The reference gradient of such a term: each element's gradient at its N vertices, scaled by
/// 1/len and added onto those vertices in element order (`n` vertices in all).
pub fn element_mean_gradient<P: Point, const N: usize>(
    n: usize,
    len: usize,
    element: impl Fn(usize) -> ([usize; N], [P; N]),
) -> Vec<P> {
    let mut grad = vec![P::ZERO; n];
    let scale = 1.0 / len as f64;
    for k in 0..len {
        let (vertices, g) = element(k);
        for c in 0..N {
            grad[vertices[c]] += g[c] * scale;
        }
    }
    grad
}

/// Test helpers shared by the terms' gradient checks, in the plane and in space.
#[cfg(test)]
pub(crate) mod testing {
    use super::Point;
    use glam::{DVec2, DVec3};

    use crate::math::dim::Triangle;
    use crate::mesh::tetrise::{Tet, TetMode, Tetrisation};

    /// A small irregular mesh (a 3×2 grid, jittered) and a deformed copy to evaluate at.
    pub fn mesh() -> (Vec<DVec2>, Vec<DVec2>, Vec<Triangle>) {
        let mut target = Vec::new();
        for j in 0..3 {
            for i in 0..4 {
                let (x, y) = (i as f64, j as f64);
                target.push(DVec2::new(
                    x + 0.1 * (y * 1.3).sin(),
                    y + 0.15 * (x * 0.7).cos(),
                ));
            }
        }
        let mut triangles = Vec::new();
        for j in 0..2 {
            for i in 0..3 {
                let v = j * 4 + i;
                triangles.push([v, v + 1, v + 5]);
                triangles.push([v, v + 5, v + 4]);
            }
        }
        let c = crate::math::geometry::centroid(&target);
        let s = crate::math::geometry::rms_radius(&target);
        let target: Vec<DVec2> = target.iter().map(|p| (*p - c) / s).collect();
        let x = target
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let t = i as f64;
                DVec2::new(
                    1.3 * p.x + 0.2 * p.y + 0.05 * t.sin(),
                    0.8 * p.y - 0.1 * p.x + 0.04 * (2.0 * t).cos(),
                )
            })
            .collect();
        (target, x, triangles)
    }

    /// Largest error between an analytic gradient and central differences of `f`, relative to
    /// the gradient's largest component (in the plane or in space).
    pub fn gradient_error<P: Point>(x: &[P], grad: &[P], mut f: impl FnMut(&[P]) -> f64) -> f64 {
        let h = 1e-6;
        let scale = grad
            .iter()
            .map(|g| g.max_abs())
            .fold(0.0, f64::max)
            .max(1e-12);
        let mut worst: f64 = 0.0;
        let mut y = x.to_vec();
        for i in 0..x.len() {
            for axis in 0..P::DIM {
                let orig = y[i][axis];
                y[i][axis] = orig + h;
                let plus = f(&y);
                y[i][axis] = orig - h;
                let minus = f(&y);
                y[i][axis] = orig;
                let fd = (plus - minus) / (2.0 * h);
                worst = worst.max((fd - grad[i][axis]).abs() / scale);
            }
        }
        worst
    }

    /// A small tetrised mesh: extended target, a deformed extended state, and its parts.
    #[allow(dead_code)]
    pub struct Mesh3 {
        /// The number of mesh vertices.
        pub real: usize,
        /// Q̂, normalised, with ghosts.
        pub target: Vec<DVec3>,
        /// An irregular deformation of Q̂ to evaluate at.
        pub x: Vec<DVec3>,
        pub faces: Vec<Triangle>,
        pub tets: Vec<Tet>,
        pub tetrisation: Tetrisation,
        /// The unique edges of the tetrahedra.
        pub edges: Vec<[usize; 2]>,
    }

    /// A short bent tube (4 rings of 5), tetrised by `mode`, and a deformed copy.
    pub fn mesh3_with(mode: TetMode) -> Mesh3 {
        let pair = crate::input::builtin::bent_tube(4, 5, 70.0).expect("tube");
        let q = pair.target();
        let c = crate::math::geometry::centroid(q);
        let s = crate::math::geometry::rms_radius(q);
        let q: Vec<DVec3> = q.iter().map(|p| (*p - c) / s).collect();
        let faces = pair.triangles().to_vec();
        let tetrisation = Tetrisation::new(&faces, q.len(), mode);
        let target = tetrisation.extend(&q, &faces);
        let x = target
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let t = i as f64;
                DVec3::new(
                    1.2 * p.x + 0.2 * p.y + 0.05 * t.sin(),
                    0.9 * p.y - 0.1 * p.z + 0.04 * (2.0 * t).cos(),
                    1.1 * p.z + 0.1 * p.x + 0.03 * (3.0 * t).sin(),
                )
            })
            .collect();
        Mesh3 {
            real: q.len(),
            target,
            x,
            tets: tetrisation.tets().to_vec(),
            faces,
            edges: tetrisation.edges(),
            tetrisation,
        }
    }

    /// [`mesh3_with`] the default (face) tetrisation.
    pub fn mesh3() -> Mesh3 {
        mesh3_with(TetMode::Face)
    }
}

#[cfg(test)]
mod plane_tests {
    use super::testing::*;
    use super::*;
    use glam::DVec2;

    /// Weights that tell the terms apart.
    const UNEVEN: TermWeights = TermWeights {
        shape: 0.7,
        edge: 2.0,
        area: 1.5,
        volume: 0.8,
        centroid: 0.3,
    };

    #[test]
    fn total_gradient_matches_finite_differences_and_terms_sum() {
        let (target, x, triangles) = mesh();
        let weights = UNEVEN;
        let mut energy = Energy::<Plane>::new(&target, &triangles, weights);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let t = energy.value_and_gradient(&x, &mut grad);
        assert_eq!(t, energy.value(&x));
        assert!((t.shape + t.edge + t.area + t.centroid - t.total).abs() < 1e-15);
        assert!(t.shape > 0.0 && t.edge > 0.0 && t.area > 0.0 && t.centroid > 0.0);
        let err = gradient_error(&x, &grad, |y| energy.value(y).total);
        assert!(err < 1e-6, "relative gradient error {err}");
    }

    #[test]
    fn energy_vanishes_on_rigid_motions_of_the_target() {
        let (target, _, triangles) = mesh();
        let mut energy = Energy::<Plane>::new(&target, &triangles, TermWeights::default());
        let m = crate::math::dim::RigidMotion::<Plane>::from_angle(
            2.0,
            DVec2::ZERO,
            DVec2::new(3.0, -1.0),
        );
        let x = m.apply_all(&target);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let t = energy.value_and_gradient(&x, &mut grad);
        assert!(t.total < 1e-24, "{t:?}");
        assert!(grad.iter().all(|g| g.length() < 1e-12));
    }

    #[test]
    fn fused_evaluation_matches_the_reference_terms() {
        let (target, x, triangles) = mesh();
        let weights = UNEVEN;
        let mut energy = Energy::<Plane>::new(&target, &triangles, weights);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let e = energy.evaluate(&x, Some(&mut grad));
        let s = ShapeTerm::<Plane>::new(&target);
        let ed = EdgeTerm::<Plane>::new(&target, &triangles);
        let a = AreaTerm::<Plane>::new(&target, &triangles);
        let c = CentroidTerm::<Plane>::new(&target);
        let close = |u: f64, v: f64| (u - v).abs() <= 1e-13 * v.abs().max(1.0);
        assert!(close(e.terms.shape, 0.7 * s.value(&x)));
        assert!(close(e.terms.edge, 2.0 * ed.value(&x)));
        assert!(close(e.terms.area, 1.5 * a.value(&x)));
        assert!(close(e.terms.centroid, 0.3 * c.value(&x)));
        let (gs, ge, ga, gc) = (
            s.gradient(&x),
            ed.gradient(&x),
            a.gradient(&x),
            c.gradient(&x),
        );
        for i in 0..x.len() {
            let want = gs[i] * 0.7 + ge[i] * 2.0 + ga[i] * 1.5 + gc[i] * 0.3;
            assert!((grad[i] - want).length() < 1e-13, "vertex {i}");
        }
        let sq: f64 = grad.iter().map(|g| g.length_squared()).sum();
        assert!(close(e.gradient_norm_squared, sq));
        // the moments give the Procrustes distance and the centroid
        let d = crate::math::procrustes::procrustes_distance(&x, &target);
        assert!((e.moments.procrustes_estimate() - d).abs() < 1e-12);
        assert!((e.moments.mean - crate::math::geometry::centroid(&x)).length() < 1e-15);
    }

    #[test]
    fn large_meshes_split_into_partitions_with_the_same_result() {
        // A bar of 200 × 40 cells: 24,000+ edges, so several partitions run in parallel.
        let pair = crate::input::builtin::bent_bar(200, 180.0).expect("bar");
        let norm = crate::mesh::normalisation::Normalisation::of(pair.target());
        let q = norm.forward(pair.target());
        let x = norm.forward(pair.source());
        let tris = crate::method::simulate::oriented_on(&q, pair.triangles());
        let mut energy = Energy::<Plane>::new(&q, &tris, TermWeights::default());
        assert!(energy.fused().partitions.len() > 1);
        let mut grad = vec![DVec2::ZERO; x.len()];
        let e = energy.evaluate(&x, Some(&mut grad));
        let parts = [
            ShapeTerm::<Plane>::new(&q).gradient(&x),
            EdgeTerm::<Plane>::new(&q, &tris).gradient(&x),
            AreaTerm::<Plane>::new(&q, &tris).gradient(&x),
            CentroidTerm::<Plane>::new(&q).gradient(&x),
        ];
        let scale = grad.iter().map(|g| g.length()).fold(0.0, f64::max);
        for i in 0..x.len() {
            let want = parts[0][i] + parts[1][i] + parts[2][i] + parts[3][i];
            assert!(
                (grad[i] - want).length() <= 1e-12 * scale,
                "vertex {i}: {} vs {want}",
                grad[i]
            );
        }
        // The same bits with one thread.
        let mut again = vec![DVec2::ZERO; x.len()];
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let e1 = pool.install(|| energy.evaluate(&x, Some(&mut again)));
        assert_eq!(e, e1);
        assert_eq!(grad, again);
    }
}

#[cfg(test)]
mod space_tests {
    use super::testing::*;
    use super::*;
    use crate::math::parallel::CHUNK;
    use crate::mesh::tetrise::TetMode;
    use glam::DVec3;

    /// Weights that tell the terms apart.
    const UNEVEN: TermWeights = TermWeights {
        shape: 0.7,
        edge: 2.0,
        area: 1.5,
        volume: 0.8,
        centroid: 0.3,
    };

    #[test]
    fn total_gradient_matches_finite_differences_in_both_modes() {
        for mode in [TetMode::Face, TetMode::Edge] {
            let m = mesh3_with(mode);
            let mut energy = Energy::<Space>::new(&m.target, (&m.faces, &m.tetrisation), UNEVEN);
            let mut grad = vec![DVec3::ZERO; m.x.len()];
            let t = energy.value_and_gradient(&m.x, &mut grad);
            assert_eq!(t, energy.value(&m.x));
            let v = t.volume.expect("3D terms have a volume");
            assert!((t.shape + t.edge + t.area + v + t.centroid - t.total).abs() < 1e-15);
            assert!(t.shape > 0.0 && t.edge > 0.0 && t.area > 0.0 && v > 0.0 && t.centroid > 0.0);
            let err = gradient_error(&m.x, &grad, |y| energy.value(y).total);
            assert!(err < 1e-6, "{mode}: relative gradient error {err}");
        }
    }

    #[test]
    fn fused_evaluation_matches_the_reference_terms() {
        let m = mesh3();
        let mut energy = Energy::<Space>::new(&m.target, (&m.faces, &m.tetrisation), UNEVEN);
        let mut grad = vec![DVec3::ZERO; m.x.len()];
        let e = energy.evaluate(&m.x, Some(&mut grad));
        let s = ShapeTerm::<Space>::new(&m.target);
        let ed = EdgeTerm::<Space>::new(&m.target, &m.edges);
        let a = AreaTerm::<Space>::new(&m.target[..m.real], &m.faces);
        let v = VolumeTerm::new(&m.target, &m.tets);
        let c = CentroidTerm::<Space>::new(&m.target[..m.real]);
        let close = |u: f64, w: f64| (u - w).abs() <= 1e-13 * w.abs().max(1.0);
        assert!(close(e.terms.shape, 0.7 * s.value(&m.x)));
        assert!(close(e.terms.edge, 2.0 * ed.value(&m.x)));
        assert!(close(e.terms.area, 1.5 * a.value(&m.x)));
        assert!(close(
            e.terms.volume.unwrap_or(f64::NAN),
            0.8 * v.value(&m.x)
        ));
        assert!(close(e.terms.centroid, 0.3 * c.value(&m.x)));
        let parts = [
            s.gradient(&m.x),
            ed.gradient(&m.x),
            a.gradient(&m.x),
            v.gradient(&m.x),
            c.gradient(&m.x),
        ];
        for i in 0..m.x.len() {
            let want = parts[0][i] * 0.7
                + parts[1][i] * 2.0
                + parts[2][i] * 1.5
                + parts[3][i] * 0.8
                + parts[4][i] * 0.3;
            assert!((grad[i] - want).length() < 1e-13, "unknown {i}");
        }
        let sq: f64 = grad.iter().map(|g| g.length_squared()).sum();
        assert!(close(e.gradient_norm_squared, sq));
        // The moments give the Procrustes distance and centroid of the mesh vertices.
        let (x, q) = (&m.x[..m.real], &m.target[..m.real]);
        let d = crate::math::procrustes::procrustes_distance(x, q);
        assert!((e.moments.procrustes_estimate() - d).abs() < 1e-12);
        assert!((e.moments.mean - crate::math::geometry::centroid(x)).length() < 1e-15);
    }

    #[test]
    fn energy_and_gradient_vanish_on_rigid_motions_of_the_target() {
        let m = mesh3_with(TetMode::Edge);
        let mut energy = Energy::<Space>::new(
            &m.target,
            (&m.faces, &m.tetrisation),
            TermWeights::default(),
        );
        let r = DMat3::from_axis_angle(DVec3::new(1.0, 0.5, -0.3).normalize(), 2.0);
        let x: Vec<DVec3> = m
            .target
            .iter()
            .map(|q| r * *q + DVec3::new(3.0, -1.0, 2.0))
            .collect();
        let mut grad = vec![DVec3::ZERO; x.len()];
        let t = energy.value_and_gradient(&x, &mut grad);
        assert!(t.total < 1e-24, "{t:?}");
        assert!(grad.iter().all(|g| g.length() < 1e-12));
    }

    #[test]
    fn zero_weights_skip_their_terms() {
        let m = mesh3();
        let mut energy = Energy::<Space>::new(
            &m.target,
            (&m.faces, &m.tetrisation),
            TermWeights::SHAPE_ONLY,
        );
        let mut grad = vec![DVec3::ZERO; m.x.len()];
        let t = energy.value_and_gradient(&m.x, &mut grad);
        assert_eq!(
            (t.edge, t.area, t.volume, t.centroid),
            (0.0, 0.0, Some(0.0), 0.0)
        );
        let want = ShapeTerm::<Space>::new(&m.target).gradient(&m.x);
        assert!(
            grad.iter()
                .zip(&want)
                .all(|(g, w)| (*g - *w).length() < 1e-14)
        );
    }

    #[test]
    fn large_meshes_give_the_same_bits_on_one_thread() {
        // 60 × 60 quads: 7,200 faces and ghosts, so every pass splits into chunks.
        let pair = crate::input::builtin::bent_tube(61, 60, 120.0).expect("tube");
        let tets = Tetrisation::new(pair.triangles(), pair.vertex_count(), TetMode::Face);
        let q = tets.extend(pair.target(), pair.triangles());
        let x = tets.extend(pair.source(), pair.triangles());
        let mut energy =
            Energy::<Space>::new(&q, (pair.triangles(), &tets), TermWeights::default());
        assert!(x.len() > 2 * CHUNK);
        let mut grad = vec![DVec3::ZERO; x.len()];
        let e = energy.evaluate(&x, Some(&mut grad));
        let reference = [
            ShapeTerm::<Space>::new(&q).gradient(&x),
            EdgeTerm::<Space>::new(&q, &energy.fused().edges()).gradient(&x),
            AreaTerm::<Space>::new(&q[..pair.vertex_count()], pair.triangles()).gradient(&x),
            VolumeTerm::new(&q, tets.tets()).gradient(&x),
            CentroidTerm::<Space>::new(&q[..pair.vertex_count()]).gradient(&x),
        ];
        let scale = grad.iter().map(|g| g.length()).fold(0.0, f64::max);
        for i in 0..x.len() {
            let want: DVec3 = reference.iter().map(|r| r[i]).sum();
            assert!((grad[i] - want).length() <= 1e-12 * scale, "unknown {i}");
        }
        let mut again = vec![DVec3::ZERO; x.len()];
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let e1 = pool.install(|| energy.evaluate(&x, Some(&mut again)));
        assert_eq!(e, e1);
        assert_eq!(grad, again);
    }
}
