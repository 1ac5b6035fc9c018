//! N shapes with one connectivity (docs/formats.md, the shapes file): the input of keyframe
//! sequences and weighted blends (`method::blend`, docs/conventions.md §7).
//!
//! A [`Shapes`] that exists is valid: at least two shapes, all with the same vertex count, and
//! every shape passes the pair checks of conventions §5 against the shared triangles (each
//! shape is checked as a [`Pair`] with itself, so a defect is named in the shape that has it).

use crate::math::point::Point;
use crate::mesh::colour::Colour;
use crate::mesh::pair::{Pair, PairError, Triangle};

/// What can be wrong with a set of shapes, naming the shape at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapesError {
    /// Fewer than two shapes.
    #[error("{count} shape(s) given; keys and blends need at least 2")]
    TooFew {
        /// How many were given.
        count: usize,
    },
    /// A shape's vertex count differs from the first shape's.
    #[error("shape {shape} ({name}) has {count} vertices but shape 0 has {expected}")]
    CountMismatch {
        /// The shape's position in the list.
        shape: usize,
        /// Its name, or `unnamed`.
        name: String,
        /// Its vertex count.
        count: usize,
        /// The first shape's.
        expected: usize,
    },
    /// A shape fails a pair check (its own vertices against the shared triangles).
    #[error("shape {shape} ({name}): {defect}")]
    Shape {
        /// The shape's position in the list.
        shape: usize,
        /// Its name, or `unnamed`.
        name: String,
        /// The pair check's message, with "source" left out (the shape is both sides).
        defect: String,
        /// The check that failed.
        #[source]
        pair: PairError,
    },
}

/// N ≥ 2 validated shapes with one triangle list: key poses of a sequence, or the inputs of a
/// blend, in the plane (`P = DVec2`) or in space (`P = DVec3`).
#[derive(Clone, Debug, PartialEq)]
pub struct Shapes<P> {
    name: Option<String>,
    triangles: Vec<Triangle>,
    shapes: Vec<Vec<P>>,
    names: Vec<Option<String>>,
    /// `colours[k][j]`: triangle k's fill colour in shape j, when the shapes have colours.
    colours: Option<Vec<Vec<Colour>>>,
}

/// `name` or "unnamed".
fn label(name: &Option<String>) -> String {
    name.as_deref()
        .map_or("unnamed".to_owned(), |n| format!("'{n}'"))
}

impl<P: Point> Shapes<P> {
    /// Validates and builds the shapes from triangle indices as a file wrote them (possibly
    /// negative or out of range, which the checks name).
    pub fn from_raw(
        name: Option<String>,
        triangles: &[[i64; 3]],
        shapes: Vec<(Option<String>, Vec<P>)>,
    ) -> Result<Shapes<P>, ShapesError> {
        if shapes.len() < 2 {
            return Err(ShapesError::TooFew {
                count: shapes.len(),
            });
        }
        let expected = shapes[0].1.len();
        let mut checked = None;
        for (k, (shape_name, points)) in shapes.iter().enumerate() {
            if points.len() != expected {
                return Err(ShapesError::CountMismatch {
                    shape: k,
                    name: label(shape_name),
                    count: points.len(),
                    expected,
                });
            }
            let pair = Pair::from_raw(None, points.clone(), points.clone(), triangles).map_err(
                |pair| ShapesError::Shape {
                    shape: k,
                    name: label(shape_name),
                    defect: pair
                        .to_string()
                        .replacen("source vertex", "vertex", 1)
                        .replacen(" in the source", "", 1),
                    pair,
                },
            )?;
            checked.get_or_insert_with(|| pair.triangles().to_vec());
        }
        let (names, shapes) = shapes.into_iter().unzip();
        Ok(Shapes {
            name,
            triangles: checked.unwrap_or_default(),
            shapes,
            names,
            colours: None,
        })
    }

    /// Validates and builds the shapes.
    pub fn new(
        name: Option<String>,
        triangles: &[Triangle],
        shapes: Vec<(Option<String>, Vec<P>)>,
    ) -> Result<Shapes<P>, ShapesError> {
        let raw: Vec<[i64; 3]> = triangles
            .iter()
            .map(|t| t.map(|i| i64::try_from(i).unwrap_or(i64::MAX)))
            .collect();
        Shapes::from_raw(name, &raw, shapes)
    }

    /// The set's name, if it has one.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    /// The name used for output folders: the set's name, or `fallback`.
    pub fn name_or<'a>(&'a self, fallback: &'a str) -> &'a str {
        self.name.as_deref().unwrap_or(fallback)
    }

    /// The shared triangles.
    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    /// The number of shapes N.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Always false: a valid set has at least two shapes.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// Shape `k`'s vertices.
    pub fn shape(&self, k: usize) -> &[P] {
        &self.shapes[k]
    }

    /// Every shape's vertices, in order.
    pub fn shapes(&self) -> &[Vec<P>] {
        &self.shapes
    }

    /// Shape `k`'s name, if it has one.
    pub fn shape_name(&self, k: usize) -> Option<&str> {
        self.names.get(k).and_then(|n| n.as_deref())
    }

    /// The number of vertices of every shape.
    pub fn vertex_count(&self) -> usize {
        self.shapes[0].len()
    }

    /// Shapes `i` and `j` as a validated pair (named after the set).
    pub fn pair(&self, i: usize, j: usize) -> Result<Pair<P>, PairError> {
        Pair::new(
            self.name.clone(),
            self.shapes[i].clone(),
            self.shapes[j].clone(),
            self.triangles.clone(),
        )?
        .with_colours(
            self.colours
                .as_ref()
                .map(|c| c.iter().map(|keys| [keys[i], keys[j]]).collect()),
        )
    }

    /// The same shapes with a fill colour per triangle and shape (`colours[k][j]`: triangle
    /// k's in shape j), or none; refused unless there is one list per triangle, each with one
    /// colour per shape.
    pub fn with_colours(
        mut self,
        colours: Option<Vec<Vec<Colour>>>,
    ) -> Result<Shapes<P>, PairError> {
        if let Some(c) = &colours
            && (c.len() != self.triangles.len() || c.iter().any(|k| k.len() != self.shapes.len()))
        {
            return Err(PairError::ColourCount {
                colours: c.len(),
                triangles: self.triangles.len(),
            });
        }
        self.colours = colours;
        Ok(self)
    }

    /// The fill colour of every triangle in every shape (`[k][j]`: triangle k in shape j), when
    /// the shapes have colours.
    pub fn colours(&self) -> Option<&[Vec<Colour>]> {
        self.colours.as_deref()
    }

    /// The same set with the shapes in another order: `order[k]` is the old index of the new
    /// shape k (a permutation of 0..N).
    pub fn permuted(&self, order: &[usize]) -> Shapes<P> {
        Shapes {
            name: self.name.clone(),
            triangles: self.triangles.clone(),
            shapes: order.iter().map(|&k| self.shapes[k].clone()).collect(),
            names: order.iter().map(|&k| self.names[k].clone()).collect(),
            colours: self.colours.as_ref().map(|c| {
                c.iter()
                    .map(|keys| order.iter().map(|&k| keys[k]).collect())
                    .collect()
            }),
        }
    }
}

/// A validated set of shapes in the plane or in space, as an input turned out to hold.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyShapes {
    /// Plane shapes.
    Plane(Shapes<glam::DVec2>),
    /// Poses of a triangle mesh in space.
    Space(Shapes<glam::DVec3>),
}

#[cfg(test)]
mod tests {
    use glam::DVec2;

    use super::*;

    fn square(scale: f64) -> Vec<DVec2> {
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
            .iter()
            .map(|p| DVec2::from_array(*p) * scale)
            .collect()
    }

    #[test]
    fn a_defect_is_named_in_the_shape_that_has_it() {
        let tris = [[0, 1, 2], [0, 2, 3]];
        let mut bad = square(2.0);
        bad[3] = DVec2::new(f64::NAN, 0.0);
        let e = Shapes::from_raw(
            None,
            &tris,
            vec![
                (None, square(1.0)),
                (Some("b".into()), square(3.0)),
                (None, bad),
            ],
        )
        .expect_err("NaN refused");
        assert_eq!(
            e.to_string(),
            "shape 2 (unnamed): vertex 3 has a non-finite coordinate"
        );
        let e = Shapes::from_raw(
            None,
            &tris,
            vec![
                (None, square(1.0)),
                (Some("b".into()), square(3.0)[..3].to_vec()),
            ],
        )
        .expect_err("count");
        assert!(
            e.to_string().contains("shape 1 ('b') has 3 vertices"),
            "{e}"
        );
        let e = Shapes::from_raw(None, &tris, vec![(None, square(1.0))]).expect_err("one");
        assert!(matches!(e, ShapesError::TooFew { count: 1 }));
        let ok = Shapes::from_raw(None, &tris, vec![(None, square(1.0)), (None, square(2.0))])
            .expect("valid");
        assert_eq!(ok.len(), 2);
        assert_eq!(ok.permuted(&[1, 0]).shape(0), square(2.0).as_slice());
    }
}
