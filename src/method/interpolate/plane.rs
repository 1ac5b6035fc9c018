//! The plane's side of the interpolation: triangles, rotation angles made consistent by a walk
//! over shared edges, 2×2 local maps, and the rigid turn of the `symmetric` error.

use std::f64::consts::TAU;

use glam::{DMat2, DVec2};

use super::{InterpolateDim, InterpolateOptions, Interpolator, Local, assemble};
use crate::error::{Error, Result};
use crate::math::dim::{Dim, Plane, RigidMotion, Triangle};
use crate::math::geometry::triangle_area;
use crate::math::map2::{polar, rotation, stretch, sym_eigen};
use crate::mesh::align::align;
use crate::mesh::crossing;
use crate::mesh::pair::{Pair, PairError};
use crate::mesh::topology::{triangle_neighbours, vertex_components};
use crate::record::trajectory::{Frame, Inversions, area_inversions};

use super::Interp;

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

impl InterpolateDim for Plane {
    type Gradients = [DVec2; 3];
    /// Eigenvalues of S and the unit eigenvector of the first.
    type Eigen = (DVec2, DVec2);
    type Shape = ();

    const IDENTITY: DMat2 = DMat2::IDENTITY;

    fn interpolator(pair: &Pair, options: &InterpolateOptions) -> Result<Interpolator<Plane>> {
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
        let locals: Vec<Local<Plane>> = raw
            .iter()
            .zip(&angles)
            .map(|(&(a, g, weight), &theta)| {
                let s = crate::math::map2::symmetrise(rotation(theta).transpose() * a);
                Local {
                    g,
                    weight,
                    a,
                    rotation: theta,
                    s,
                    s_eigen: sym_eigen(s),
                }
            })
            .collect();
        let component = vertex_components(n, triangles);
        assemble(
            options,
            source.to_vec(),
            target.to_vec(),
            n,
            triangles.to_vec(),
            locals,
            component,
            (),
        )
    }

    fn rotation_at(theta: f64, t: f64) -> DMat2 {
        rotation(t * theta)
    }

    /// S^t = V diag(λ₁^t, λ₂^t) Vᵀ.
    fn stretch_power(&(lambda, v): &(DVec2, DVec2), t: f64) -> DMat2 {
        let w = v.perp();
        let outer = |u: DVec2| DMat2::from_cols(u * u.x, u * u.y);
        outer(v) * lambda.x.powf(t) + outer(w) * lambda.y.powf(t)
    }

    fn stretch(m: DMat2) -> DMat2 {
        stretch(m)
    }

    fn rotation_of(m: DMat2) -> DMat2 {
        rotation(polar(m).0)
    }

    fn squared_norm(m: DMat2) -> f64 {
        m.to_cols_array().iter().map(|e| e * e).sum::<f64>()
    }

    fn row(m: &DMat2, i: usize) -> DVec2 {
        m.row(i)
    }

    fn deformation(g: &[DVec2; 3], t: &Triangle, v: &[DVec2]) -> DMat2 {
        (0..3).fold(DMat2::ZERO, |m, c| {
            m + DMat2::from_cols(v[t[c]] * g[c].x, v[t[c]] * g[c].y)
        })
    }

    /// Least squares about each component's centroid (which then lands on the reference's),
    /// or, for the pinned component, about the pinned vertex (which stays on its path).
    fn turn_onto(interpolator: &Interpolator<Plane>, v: &mut [DVec2], reference: &[DVec2]) {
        let this = interpolator;
        let pin = this.options.pin();
        for c in 0..this.component_means.len() {
            let members: Vec<usize> = (0..v.len()).filter(|&i| this.component[i] == c).collect();
            let xs: Vec<DVec2> = members.iter().map(|&i| v[i]).collect();
            let rs: Vec<DVec2> = members.iter().map(|&i| reference[i]).collect();
            let pinned = pin.filter(|&i| this.component[i] == c);
            let motion = match pinned {
                Some(i) => {
                    let (o, r) = (v[i], reference[i]);
                    let (dot, cross) = xs.iter().zip(&rs).fold((0.0, 0.0), |(d, x), (a, b)| {
                        let (a, b) = (*a - o, *b - r);
                        (d + a.dot(b), x + crate::math::geometry::cross(a, b))
                    });
                    RigidMotion::<Plane>::from_angle(cross.atan2(dot), o, o)
                }
                None => Plane::fit_rigid(&xs, &rs),
            };
            for (&i, x) in members.iter().zip(&xs) {
                v[i] = motion.apply(*x);
            }
        }
    }

    /// The triangles' signed area ratios against the (aligned) source.
    fn inversions(interpolator: &Interpolator<Plane>, frame: &[DVec2]) -> Inversions {
        area_inversions(interpolator.source(), &interpolator.elements, frame)
    }

    fn crossing_frames(pair: &Pair, frames: &[Frame]) -> Option<usize> {
        Some(crossing::crossing_frames(
            pair.triangles(),
            frames.iter().map(|fr| fr.vertices.as_slice()),
        ))
    }

    /// The options without the space-only `tets`.
    fn params(options: &InterpolateOptions) -> serde_json::Value {
        let mut value = serde_json::to_value(options).unwrap_or_default();
        if let Some(map) = value.as_object_mut() {
            map.remove("tets");
        }
        value
    }
}
