//! Weighted blends of N shapes with one connectivity (docs/conventions.md §7).

use super::BlendDim;
use crate::error::{Error, Result};
use crate::math::dim::Dim;
use crate::math::point::Point;
use crate::mesh::pair::PairError;
use crate::mesh::shapes::Shapes;
use crate::method::interpolate::{InterpolateOptions, Interpolator, follow_centroid_paths};

/// N shapes prepared for blending: every shape's element frames in rotation and log-stretch
/// coordinates against a regular element, and one factorised normal matrix.
///
/// The normal matrix (the metric of the least-squares solve) is the interpolator's for the
/// *metric shape*: the input whose vertex list is least in lexicographic order of its
/// coordinates (compared with `f64::total_cmp`), a choice no order of the inputs changes. It
/// only weighs the solve's residuals: targets that fit together (one weight 1, or identical
/// shapes) come out the same for any metric shape.
#[derive(Debug)]
pub struct Blend<D: BlendDim> {
    /// The metric shape's interpolator (metric shape to itself).
    base: Interpolator<D>,
    metric_shape: usize,
    /// Per shape, per element: (rotation, log-stretch) of E_i F⁻¹.
    frames: Vec<Vec<(D::Rotation, D::Map)>>,
    /// Per element: F E_b⁻¹, taking the blended frame to the map from the metric shape.
    to_metric: Vec<D::Map>,
    /// Per shape, per component: the mean of the component's real vertices.
    centroids: Vec<Vec<D::Point>>,
    counts: Vec<usize>,
    real: usize,
}

/// Per component, Σ_i w_i mean_c(shape i): where a blend puts each component's centroid.
pub fn blend_centroids<P: Point>(centroids: &[Vec<P>], weights: &[f64]) -> Vec<P> {
    let count = centroids.first().map_or(0, Vec::len);
    (0..count)
        .map(|c| {
            centroids
                .iter()
                .zip(weights)
                .fold(P::ZERO, |s, (m, &w)| s + m[c] * w)
        })
        .collect()
}

/// The index of the least shape in lexicographic order of its coordinates.
fn least_shape<P: Point>(shapes: &[Vec<P>]) -> usize {
    let key = |s: &Vec<P>| -> Vec<f64> {
        s.iter()
            .flat_map(|p| (0..P::DIM).map(move |c| p[c]))
            .collect()
    };
    let keys: Vec<Vec<f64>> = shapes.iter().map(key).collect();
    (0..shapes.len())
        .min_by(|&a, &b| {
            keys[a]
                .iter()
                .zip(&keys[b])
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.cmp(&b))
        })
        .unwrap_or(0)
}

impl<D: BlendDim> Blend<D> {
    /// Prepares the blend of `shapes` with the interpolation `options` that apply
    /// (`area_weights` — the metric shape's areas —, `consistent_rotations`, `tets`); an
    /// element inverted in one shape against the metric shape is refused, naming the shape.
    pub fn new<P>(shapes: &Shapes<P>, options: &InterpolateOptions) -> Result<Blend<D>>
    where
        P: Point<Dim = D>,
        D: Dim<Point = P>,
    {
        let options = InterpolateOptions {
            constraint: crate::method::interpolate::Constraint::Centroid,
            align: false,
            turns: 0,
            error: crate::method::interpolate::ErrorKind::Frobenius,
            ..options.clone()
        };
        let name = || shapes.name_or("<unnamed>").to_owned();
        let metric_shape = least_shape(shapes.shapes());
        let pair = shapes
            .pair(metric_shape, metric_shape)
            .map_err(|defect| Error::Pair {
                name: name(),
                defect,
            })?;
        let base = Interpolator::<D>::new(&pair, &options)?;
        let triangles = shapes.triangles();
        let elements = base.elements();
        let metric = D::extend(&base, shapes.shape(metric_shape), triangles);
        let mut to_metric = Vec::with_capacity(elements.len());
        let mut regular = Vec::with_capacity(elements.len());
        for e in elements {
            let eb = D::edge_matrix(e, &metric);
            let f = D::regular(D::determinant(eb) > 0.0);
            to_metric.push(f * D::inverse(eb));
            regular.push(D::inverse(f));
        }
        // Principal coordinates of every shape's frames E_i F⁻¹.
        let mut principal: Vec<Vec<(D::Rotation, D::Map)>> = Vec::with_capacity(shapes.len());
        for (i, shape) in shapes.shapes().iter().enumerate() {
            let pose = D::extend(&base, shape, triangles);
            let mut frames = Vec::with_capacity(elements.len());
            let mut flipped = Vec::new();
            for (k, (e, f_inv)) in elements.iter().zip(&regular).enumerate() {
                let a = D::edge_matrix(e, &pose) * *f_inv;
                if D::determinant(a) <= 0.0 || !D::determinant(a).is_finite() {
                    flipped.push(k);
                }
                let (r, s) = D::polar(a);
                frames.push((r, s));
            }
            if !flipped.is_empty() {
                return Err(Error::Pair {
                    name: format!(
                        "{} shape {i}{}",
                        name(),
                        shapes
                            .shape_name(i)
                            .map_or(String::new(), |n| format!(" ('{n}')"))
                    ),
                    defect: PairError::OppositeOrientation {
                        triangles: flipped,
                        method: "blend".to_owned(),
                    },
                });
            }
            principal.push(frames);
        }
        // Unwrap every shape's rotations near a reference no order changes (the chordal mean
        // over the shapes, per element). Each element's rotation is measured against a
        // regular element, so neighbouring elements' rotations are unrelated: the consistency
        // walk runs on each shape's rotations relative to the metric shape's (a smooth field:
        // the local turn from one shape to the other), and then only picks the representative
        // of each rotation nearest that walk, so a shape's own rotations never change class.
        let references: Vec<D::Rotation> = (0..elements.len())
            .map(|k| {
                let rs: Vec<D::Rotation> = principal.iter().map(|f| f[k].0).collect();
                D::mean_rotation(&rs)
            })
            .collect();
        let mut rotations: Vec<Vec<D::Rotation>> = principal
            .iter()
            .map(|f| {
                f.iter()
                    .zip(&references)
                    .map(|(c, r)| D::nearest(c.0, *r))
                    .collect()
            })
            .collect();
        if options.consistent_rotations {
            let metric_rotations = rotations[metric_shape].clone();
            for shape in &mut rotations {
                let relative: Vec<D::Rotation> = shape
                    .iter()
                    .zip(&metric_rotations)
                    .map(|(r, b)| D::relative(*r, *b))
                    .collect();
                let walked = D::walk(&base, &relative);
                for ((r, w), b) in shape.iter_mut().zip(&walked).zip(&metric_rotations) {
                    *r = D::nearest(*r, D::after(*w, *b));
                }
            }
        }
        let frames: Vec<Vec<(D::Rotation, D::Map)>> = rotations
            .into_iter()
            .zip(principal)
            .map(|(rotations, f)| {
                rotations
                    .into_iter()
                    .zip(f)
                    .map(|(r, (_, s))| (r, D::log_stretch(s)))
                    .collect()
            })
            .collect();
        let real = shapes.vertex_count();
        let component = base.components();
        let count = base.component_count();
        let mut counts = vec![0usize; count];
        for &c in &component[..real] {
            counts[c] += 1;
        }
        let centroids = shapes
            .shapes()
            .iter()
            .map(|shape| {
                let mut sums = vec![D::Point::ZERO; count];
                for (p, &c) in shape.iter().zip(component) {
                    sums[c] += *p;
                }
                sums.iter()
                    .zip(&counts)
                    .map(|(s, &n)| *s / n as f64)
                    .collect()
            })
            .collect();
        Ok(Blend {
            base,
            metric_shape,
            frames,
            to_metric,
            centroids,
            counts,
            real,
        })
    }

    /// The number of shapes N.
    pub fn shape_count(&self) -> usize {
        self.frames.len()
    }

    /// The input whose normal matrix the solve uses (see [`Blend`]).
    pub fn metric_shape(&self) -> usize {
        self.metric_shape
    }

    /// Checks `weights`: one finite weight per shape, summing to 1 (within 1e-9); errors
    /// name the option `weights`.
    pub fn check_weights(&self, weights: &[f64]) -> Result<()> {
        if weights.len() != self.shape_count() {
            return Err(Error::option(
                "shape_weights",
                format!(
                    "{} weights given for {} shapes",
                    weights.len(),
                    self.shape_count()
                ),
            ));
        }
        if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
            return Err(Error::option(
                "shape_weights",
                format!("weight {i} is not a finite number"),
            ));
        }
        let sum: f64 = weights.iter().sum();
        if (sum - 1.0).abs() > 1e-9 {
            return Err(Error::option(
                "shape_weights",
                format!(
                    "the weights sum to {sum}, not 1 (weights outside [0, 1] extrapolate, but they must sum to 1)"
                ),
            ));
        }
        Ok(())
    }

    /// The blended shape for `weights` (checked by [`Blend::check_weights`]): the real
    /// vertices.
    pub fn blend(&self, weights: &[f64]) -> Result<Vec<D::Point>> {
        let mut v = self.blend_extended(weights)?;
        v.truncate(self.real);
        Ok(v)
    }

    /// Per element, the blended target map from the metric shape: the rotation Σ w_i r_i and
    /// the log-stretch Σ w_i L_i, the frame M = R(r) exp(L) F, then M E_b⁻¹. On one thread:
    /// computed in parallel the maps took 1.1 ms instead of 1.9 at 16,588 vertices, but the
    /// solve that reads them then took 0.6 ms longer, so a frame gained nothing.
    pub fn element_maps(&self, weights: &[f64]) -> Result<Vec<D::Map>> {
        self.check_weights(weights)?;
        Ok(self
            .to_metric
            .iter()
            .enumerate()
            .map(|(k, to_metric)| {
                let (mut r, mut l) = (D::NO_ROTATION, D::IDENTITY * 0.0);
                for (frames, &w) in self.frames.iter().zip(weights) {
                    r = r + frames[k].0 * w;
                    l = l + frames[k].1 * w;
                }
                D::rotation_at(r, 1.0) * D::exp_symmetric(l) * *to_metric
            })
            .collect())
    }

    /// The blended shape with its solved ghost vertices: the [`element_maps`](Self::element_maps),
    /// the global solve, and each component's centroid at Σ w_i mean_c(shape i).
    pub fn blend_extended(&self, weights: &[f64]) -> Result<Vec<D::Point>> {
        let targets = self.element_maps(weights)?;
        let mut v = self.base.solve_unplaced(&targets, None);
        let means: Vec<(D::Point, D::Point, usize)> = blend_centroids(&self.centroids, weights)
            .into_iter()
            .zip(&self.counts)
            .map(|(m, &n)| (m, m, n))
            .collect();
        follow_centroid_paths(&mut v, self.real, self.base.components(), &means, None, 0.0);
        Ok(v)
    }
}
