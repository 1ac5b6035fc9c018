//! Keyframe sequences: one trajectory through K ≥ 2 key shapes (docs/conventions.md §7).

use super::{BlendDim, Spline};
use crate::error::{Error, Result};
use crate::math::dim::Dim;
use crate::math::point::Point;
use crate::mesh::shapes::Shapes;
use crate::method::interpolate::{
    ErrorKind, Interp, InterpolateOptions, InterpolationRun, Interpolator, follow_centroid_paths,
    frames_in_parallel, interpolation_trajectory,
};

/// The times of the keys: evenly spread over [0, 1], or given (K finite, strictly increasing
/// values; per-segment durations may differ).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum KeyTimes {
    /// t_j = j / (K − 1).
    #[default]
    Even,
    /// t_j as given.
    Given(Vec<f64>),
}

impl KeyTimes {
    /// The K key times, checked; errors name the option `key_times`.
    pub fn resolve(&self, keys: usize) -> Result<Vec<f64>> {
        match self {
            KeyTimes::Even => Ok((0..keys).map(|j| j as f64 / (keys - 1) as f64).collect()),
            KeyTimes::Given(times) => {
                if times.len() != keys {
                    return Err(Error::option(
                        "key_times",
                        format!("{} times given for {keys} keys", times.len()),
                    ));
                }
                if let Some(j) = times.iter().position(|t| !t.is_finite()) {
                    return Err(Error::option(
                        "key_times",
                        format!("time {j} is not a finite number"),
                    ));
                }
                if let Some(j) = times.windows(2).position(|w| w[1] <= w[0]) {
                    return Err(Error::option(
                        "key_times",
                        format!(
                            "times must increase strictly, but time {} ({}) is not after time {j} ({})",
                            j + 1,
                            times[j + 1],
                            times[j]
                        ),
                    ));
                }
                Ok(times.clone())
            }
        }
    }
}

/// A pinned vertex, its places at the keys and their tangents.
type PinPath<P> = (usize, Vec<P>, Vec<P>);

/// One key's coordinates at every element: the rotation and the stretch coordinate (S for
/// `polar`, log S for `exp`, A itself for `linear`).
type Coordinates<D> = Vec<(<D as Dim>::Rotation, <D as Dim>::Map)>;

/// A keyframe sequence prepared for frames: the key coordinates and their spline tangents,
/// and the interpolator of keys 0 → 1 whose factorised normal matrix every frame solves with.
#[derive(Debug)]
pub struct Keys<D: BlendDim> {
    /// Keys 0 → 1: the normal matrix (it depends on key 0 only) and the elements.
    base: Interpolator<D>,
    interp: Interp,
    spline: Spline,
    /// Per element: the rotations at the keys, their tangents; the stretch coordinates and
    /// their tangents.
    rotations: Vec<Vec<D::Rotation>>,
    rotation_tangents: Vec<Vec<D::Rotation>>,
    stretches: Vec<Vec<D::Map>>,
    stretch_tangents: Vec<Vec<D::Map>>,
    /// Per component: the mean of its real vertices at every key, and the tangents.
    centroids: Vec<Vec<D::Point>>,
    centroid_tangents: Vec<Vec<D::Point>>,
    counts: Vec<usize>,
    /// The pinned vertex, its places at the keys and their tangents.
    pin: Option<PinPath<D::Point>>,
    factorizations: usize,
    real: usize,
}

impl<D: BlendDim> Keys<D> {
    /// Prepares the sequence through `shapes` (in order) with the interpolation `options`
    /// (`interp`, `constraint`, `area_weights`, `turns` — added between keys 0 and 1 —,
    /// `consistent_rotations`, `tets`) at `times`. The `symmetric` error and `align` are
    /// refused: both are defined for one pair.
    pub fn new<P>(
        shapes: &Shapes<P>,
        options: &InterpolateOptions,
        times: &KeyTimes,
    ) -> Result<Keys<D>>
    where
        P: Point<Dim = D>,
        D: Dim<Point = P>,
    {
        if options.error == ErrorKind::Symmetric {
            return Err(Error::option(
                "error",
                "keyframe sequences use the frobenius error (symmetric is defined for one pair)",
            ));
        }
        if options.align {
            return Err(Error::option(
                "align",
                "keyframe sequences cannot align (the pre-pass moves one pair's source)",
            ));
        }
        let key_count = shapes.len();
        let spline = Spline::new(times.resolve(key_count)?);
        let pair_error = |e| Error::Pair {
            name: shapes.name_or("<unnamed>").to_owned(),
            defect: e,
        };
        // One interpolator per key 1..K: its local maps from key 0, flips refused, the walk.
        let mut interpolators = Vec::with_capacity(key_count - 1);
        for j in 1..key_count {
            let pair = shapes.pair(0, j).map_err(pair_error)?;
            interpolators.push(Interpolator::<D>::new(&pair, options)?);
        }
        let elements = interpolators[0].locals().len();
        let zero_stretch = match options.interp {
            Interp::Exp => D::IDENTITY * 0.0,
            Interp::Linear | Interp::Polar => D::IDENTITY,
        };
        let mut keys: Vec<Coordinates<D>> = vec![vec![(D::NO_ROTATION, zero_stretch); elements]];
        for (j, interpolator) in interpolators.iter().enumerate() {
            let locals = interpolator.locals();
            let mut rotations: Vec<D::Rotation> = locals.iter().map(|l| l.rotation).collect();
            if j > 0 {
                // Continue the previous key's walk: every element's rotation nearest to its
                // value at the previous key, then the walk from each component's first element.
                let previous = &keys[j];
                for (r, p) in rotations.iter_mut().zip(previous) {
                    *r = D::nearest(*r, p.0);
                }
                if options.consistent_rotations {
                    rotations = D::walk(interpolator, &rotations);
                }
            }
            let coordinates = locals
                .iter()
                .zip(rotations)
                .map(|(l, r)| match options.interp {
                    Interp::Linear => (D::NO_ROTATION, l.a),
                    Interp::Polar => (r, l.s),
                    Interp::Exp => (r, D::log_stretch(l.s)),
                })
                .collect();
            keys.push(coordinates);
        }
        let rotations: Vec<Vec<D::Rotation>> = (0..elements)
            .map(|e| keys.iter().map(|k| k[e].0).collect())
            .collect();
        let stretches: Vec<Vec<D::Map>> = (0..elements)
            .map(|e| keys.iter().map(|k| k[e].1).collect())
            .collect();
        let rotation_tangents = rotations.iter().map(|r| spline.tangents(r)).collect();
        let stretch_tangents = stretches.iter().map(|s| spline.tangents(s)).collect();

        let base = interpolators.swap_remove(0);
        let real = base.source().len();
        let component = base.components();
        let count = base.component_count();
        let mut counts = vec![0usize; count];
        for &c in &component[..real] {
            counts[c] += 1;
        }
        let centroids: Vec<Vec<D::Point>> = (0..count)
            .map(|c| {
                shapes
                    .shapes()
                    .iter()
                    .map(|shape| {
                        let sum = shape
                            .iter()
                            .zip(component)
                            .filter(|(_, k)| **k == c)
                            .fold(D::Point::ZERO, |s, (p, _)| s + *p);
                        sum / counts[c] as f64
                    })
                    .collect()
            })
            .collect();
        let centroid_tangents = centroids.iter().map(|c| spline.tangents(c)).collect();
        let pin = options.pin().map(|i| {
            let places: Vec<D::Point> = shapes.shapes().iter().map(|s| s[i]).collect();
            let tangents = spline.tangents(&places);
            (i, places, tangents)
        });
        Ok(Keys {
            factorizations: key_count - 1,
            base,
            interp: options.interp,
            spline,
            rotations,
            rotation_tangents,
            stretches,
            stretch_tangents,
            centroids,
            centroid_tangents,
            counts,
            pin,
            real,
        })
    }

    /// The key times.
    pub fn key_times(&self) -> &[f64] {
        self.spline.times()
    }

    /// Factorisations done in preparing (one per key after the first; frames solve with the
    /// first).
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// The interpolator of keys 0 → 1 (its source is key 0).
    pub fn base(&self) -> &Interpolator<D> {
        &self.base
    }

    /// The frame at time `t` (in key time): the real vertices.
    pub fn frame(&self, t: f64) -> Vec<D::Point> {
        let mut v = self.frame_extended(t);
        v.truncate(self.real);
        v
    }

    /// The frame at time `t` with its solved ghost vertices.
    pub fn frame_extended(&self, t: f64) -> Vec<D::Point> {
        let place = self.spline.place(t);
        let targets: Vec<D::Map> = (0..self.rotations.len())
            .map(|e| {
                let c = Spline::at(&place, &self.stretches[e], &self.stretch_tangents[e]);
                match self.interp {
                    Interp::Linear => c,
                    Interp::Polar | Interp::Exp => {
                        let r = Spline::at(&place, &self.rotations[e], &self.rotation_tangents[e]);
                        let stretch = if self.interp == Interp::Exp {
                            D::exp_symmetric(c)
                        } else {
                            c
                        };
                        D::rotation_at(r, 1.0) * stretch
                    }
                }
            })
            .collect();
        let pinned = self
            .pin
            .as_ref()
            .map(|(i, places, tangents)| (*i, Spline::at(&place, places, tangents)));
        let mut v = self.base.solve_unplaced(&targets, pinned);
        let means: Vec<(D::Point, D::Point, usize)> = self
            .centroids
            .iter()
            .zip(&self.centroid_tangents)
            .zip(&self.counts)
            .map(|((c, m), &n)| {
                let p = Spline::at(&place, c, m);
                (p, p, n)
            })
            .collect();
        let component = self.base.components();
        let pinned_component = pinned.map(|(i, _)| component[i]);
        follow_centroid_paths(&mut v, self.real, component, &means, pinned_component, 0.0);
        v
    }
}

/// Runs a keyframe sequence: F frames at the options' frame times u ∈ [0, 1] (with `ease` and
/// `t_range`), key time t = t_0 + u (t_{K−1} − t_0); measured like an interpolation run
/// (inversions against key 0, the Procrustes distance of the last frame to the last key).
pub fn interpolate_keys<P: Point>(
    shapes: &Shapes<P>,
    options: &InterpolateOptions,
    times: &KeyTimes,
) -> Result<InterpolationRun<P::Dim>>
where
    P::Dim: BlendDim + Dim<Point = P>,
{
    options.validate(shapes.vertex_count())?;
    let keys = Keys::<P::Dim>::new(shapes, options, times)?;
    let key_times = keys.key_times().to_vec();
    let (t0, t1) = (key_times[0], key_times[key_times.len() - 1]);
    let n = shapes.vertex_count();
    let (frames, flips) = frames_in_parallel(options.frames, n, |k| {
        let t = t0 + options.frame_time(k) * (t1 - t0);
        let vertices = keys.frame_extended(t);
        let state = <P::Dim as crate::method::interpolate::InterpolateDim>::inversions(
            keys.base(),
            &vertices,
        );
        (t, vertices, state)
    });
    let pair = shapes
        .pair(0, shapes.len() - 1)
        .map_err(|defect| Error::Pair {
            name: shapes.name_or("<unnamed>").to_owned(),
            defect,
        })?;
    let mut params = <P::Dim as crate::method::interpolate::InterpolateDim>::params(options);
    if let Some(map) = params.as_object_mut() {
        map.insert("keys".to_owned(), shapes.len().into());
        map.insert("key_times".to_owned(), key_times.clone().into());
    }
    let mut trajectory = interpolation_trajectory(&pair, params, frames, flips);
    // The keys' own colours, blended from key to key at the key times.
    if let Some(colours) = shapes.colours() {
        trajectory.colours = None;
        trajectory.key_colours = Some(crate::record::colours::KeyColours {
            times: key_times,
            colours: colours.to_vec(),
        });
    }
    Ok(InterpolationRun {
        trajectory,
        factorizations: keys.factorizations(),
    })
}
