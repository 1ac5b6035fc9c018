//! What an SVG document paints, element by element, in painter's order: every visible fill and
//! every visible stroke as a *layer* (a set of flattened rings with a fill rule and a colour),
//! with the clip paths that bound it.
//!
//! A stroke is turned into the outline a browser fills for it by tiny-skia's stroker (the one
//! resvg paints with): the stroke's width, caps, joins, miter limit and dashes are applied in the
//! element's own user space, then the outline is transformed with the element (so a non-uniform
//! scale widens a stroke unevenly, as in a browser) and flattened like a fill; the outline is
//! filled by the nonzero rule. `paint-order` decides whether the stroke is painted over the fill
//! (the default) or under it.
//!
//! A layer is painted when its element is rendered (usvg drops `display="none"` elements and
//! everything in `<defs>`, `<clipPath>` and `<mask>` that is not used by a rendered element),
//! visible (`visibility` not `hidden`/`collapse`), and its opacity — `fill-opacity` or
//! `stroke-opacity`, times the alpha of the colour (`transparent` has none), times every
//! enclosing group's `opacity` — rounds to a non-zero 8-bit alpha; a stroke also needs a
//! width above zero.

use glam::DVec2;
use usvg::tiny_skia_path::{Path, PathStroker, Transform};

use super::{DENSE_TOLERANCE, MAX_DENSE_POINTS, MAX_RINGS, SvgError, flatten_path};
use crate::mesh::colour::Colour;

/// Flattened subpaths: dense points (closing point not repeated) and node indices.
pub(super) type Subpaths = Vec<(Vec<DVec2>, Vec<usize>)>;

/// One path element of the document (in document order).
pub(super) struct Element {
    /// Its id (empty when it has none).
    pub id: String,
    /// `'id'` or `#k (no id)`.
    pub label: String,
    /// Why it paints nothing, when it paints nothing.
    pub unpainted: Option<Unpainted>,
}

/// Why an element paints nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum Unpainted {
    /// `visibility="hidden"` (or `collapse`).
    Hidden,
    /// Neither a fill nor a stroke (`fill="none"`, no `stroke`, or `stroke-width="0"`).
    NoPaint,
    /// Its paint is fully transparent (opacity 0 or a colour without alpha).
    Transparent,
}

/// One painted layer: the fill or the stroke outline of one element.
pub(super) struct Layer {
    /// Index of its element in [`Scene::elements`].
    pub element: usize,
    /// Filled by the even-odd rule (else nonzero; stroke outlines are nonzero).
    pub evenodd: bool,
    /// Its colour with the opacity multiplied in; `None` for a pattern.
    pub colour: Option<Colour>,
    /// Its rings, y up.
    pub subpaths: Subpaths,
    /// Indices into [`Scene::clips`] of the clip regions it is cut to (all of them).
    pub clips: Vec<usize>,
}

/// One clip region: the union of its paths, each filled by its own `clip-rule`.
pub(super) struct ClipRegion {
    /// Each clip path's rings and whether its rule is even-odd.
    pub paths: Vec<(Subpaths, bool)>,
}

/// Everything a document paints.
pub(super) struct Scene {
    /// Every path element, painted or not, in document order.
    pub elements: Vec<Element>,
    /// The painted layers in painter's order (later ones are painted over earlier ones).
    pub layers: Vec<Layer>,
    /// The clip regions the layers refer to.
    pub clips: Vec<ClipRegion>,
}

/// Work done so far, against the file's limits.
struct Budget {
    /// Flattened points.
    points: usize,
}

impl Budget {
    /// Adds the points of `subpaths`, refusing more than [`MAX_DENSE_POINTS`] in all.
    fn add(&mut self, subpaths: &Subpaths) -> Result<(), SvgError> {
        self.points += subpaths.iter().map(|s| s.0.len()).sum::<usize>();
        if self.points > MAX_DENSE_POINTS {
            return Err(too_many_points());
        }
        Ok(())
    }
}

/// The error for a file past [`MAX_DENSE_POINTS`].
fn too_many_points() -> SvgError {
    SvgError::TooComplex {
        what: format!("more than {MAX_DENSE_POINTS} flattened points"),
        limit: MAX_DENSE_POINTS,
    }
}

/// Reads what `tree` paints.
pub(super) fn collect(tree: &usvg::Tree) -> Result<Scene, SvgError> {
    let mut scene = Scene {
        elements: Vec::new(),
        layers: Vec::new(),
        clips: Vec::new(),
    };
    let mut budget = Budget { points: 0 };
    walk(tree.root(), 1.0, &[], &mut scene, &mut budget)?;
    Ok(scene)
}

/// Appends the elements and layers under `group` (document order, depth first); `opacity` is
/// the product of the enclosing groups' opacities and `clips` their clip regions.
fn walk(
    group: &usvg::Group,
    opacity: f32,
    clips: &[usize],
    scene: &mut Scene,
    budget: &mut Budget,
) -> Result<(), SvgError> {
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => {
                let mut inner = clips.to_vec();
                if let Some(clip) = g.clip_path() {
                    add_clip(clip, g.abs_transform(), scene, budget, &mut inner)?;
                }
                walk(g, opacity * g.opacity().get(), &inner, scene, budget)?;
            }
            usvg::Node::Path(p) => path_layers(p, opacity, clips, scene, budget)?,
            _ => {}
        }
    }
    Ok(())
}

/// Adds the clip region of `clip` applied at `transform` (and of the clip paths it is itself
/// clipped by) to the scene, pushing their indices onto `out`.
fn add_clip(
    clip: &usvg::ClipPath,
    transform: Transform,
    scene: &mut Scene,
    budget: &mut Budget,
    out: &mut Vec<usize>,
) -> Result<(), SvgError> {
    let mut paths = Vec::new();
    clip_paths(
        clip.root(),
        transform.pre_concat(clip.transform()),
        &mut paths,
        budget,
    )?;
    out.push(scene.clips.len());
    scene.clips.push(ClipRegion { paths });
    if let Some(inner) = clip.clip_path() {
        add_clip(inner, transform, scene, budget, out)?;
    }
    Ok(())
}

/// The visible paths under a clip path's `group`, at `transform` (the clip's own transforms
/// accumulated, as resvg applies them). A clip path's child with a clip path of its own is
/// read whole (its own clip is not applied).
fn clip_paths(
    group: &usvg::Group,
    transform: Transform,
    out: &mut Vec<(Subpaths, bool)>,
    budget: &mut Budget,
) -> Result<(), SvgError> {
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => {
                clip_paths(g, transform.pre_concat(g.transform()), out, budget)?;
            }
            usvg::Node::Path(p) if p.is_visible() => {
                let evenodd = p
                    .fill()
                    .is_some_and(|f| f.rule() == usvg::FillRule::EvenOdd);
                let subpaths = flatten_path(p.data(), transform);
                budget.add(&subpaths)?;
                out.push((subpaths, evenodd));
            }
            _ => {}
        }
    }
    Ok(())
}

/// The 8-bit alpha of an opacity in [0, 1].
fn alpha_byte(opacity: f32) -> u8 {
    (f64::from(opacity).clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The colour of a paint at `opacity` (the paint's own and the groups' multiplied): a plain
/// colour as it is; a gradient by its first stop (with the stop's opacity); a pattern has none.
/// Returns the colour and the alpha byte it is painted with (0: not painted).
fn paint_colour(paint: &usvg::Paint, opacity: f32) -> (Option<Colour>, u8) {
    let (rgb, alpha) = match paint {
        usvg::Paint::Color(c) => (Some((c.red, c.green, c.blue)), opacity),
        usvg::Paint::LinearGradient(g) => gradient_colour(g.stops(), opacity),
        usvg::Paint::RadialGradient(g) => gradient_colour(g.stops(), opacity),
        usvg::Paint::Pattern(_) => (None, opacity),
    };
    let a = alpha_byte(alpha);
    (rgb.map(|(r, g, b)| Colour { r, g, b, a }), a)
}

/// A gradient's representative colour: its first stop, its opacity multiplied in (the most
/// opaque stop's opacity when the first is transparent). A gradient whose stops are all
/// transparent paints nothing.
fn gradient_colour(stops: &[usvg::Stop], opacity: f32) -> (Option<(u8, u8, u8)>, f32) {
    let Some(first) = stops.first() else {
        return (None, 0.0);
    };
    let c = first.color();
    // A transparent first stop: the most opaque stop's opacity (all transparent: none).
    let a = match first.opacity().get() {
        a if a > 0.0 => a,
        _ => stops
            .iter()
            .map(|s| s.opacity().get())
            .fold(0.0f32, f32::max),
    };
    (Some((c.red, c.green, c.blue)), opacity * a)
}

/// The element of `p` and its fill and stroke layers (in its paint order).
fn path_layers(
    p: &usvg::Path,
    opacity: f32,
    clips: &[usize],
    scene: &mut Scene,
    budget: &mut Budget,
) -> Result<(), SvgError> {
    let element = scene.elements.len();
    let id = p.id().to_string();
    let label = if id.is_empty() {
        format!("#{} (no id)", element + 1)
    } else {
        format!("'{id}'")
    };
    let mut fill = None;
    let mut stroke = None;
    let mut transparent = false;
    if p.is_visible() {
        if let Some(f) = p.fill() {
            let (colour, a) = paint_colour(f.paint(), opacity * f.opacity().get());
            if a == 0 {
                transparent = true;
            } else {
                let subpaths = flatten_path(p.data(), p.abs_transform());
                budget.add(&subpaths)?;
                fill = Some(Layer {
                    element,
                    evenodd: f.rule() == usvg::FillRule::EvenOdd,
                    colour,
                    subpaths,
                    clips: clips.to_vec(),
                });
            }
        }
        if let Some(s) = p.stroke() {
            let (colour, a) = paint_colour(s.paint(), opacity * s.opacity().get());
            if a == 0 {
                transparent = true;
            } else if let Some(outline) = stroke_outline(p.data(), s)? {
                let subpaths = flatten_path(&outline, p.abs_transform());
                budget.add(&subpaths)?;
                stroke = Some(Layer {
                    element,
                    evenodd: false,
                    colour,
                    subpaths,
                    clips: clips.to_vec(),
                });
            }
        }
    }
    let unpainted = if p.fill().is_none() && p.stroke().is_none() {
        Some(Unpainted::NoPaint)
    } else if !p.is_visible() {
        Some(Unpainted::Hidden)
    } else if fill.is_none() && stroke.is_none() {
        Some(if transparent {
            Unpainted::Transparent
        } else {
            Unpainted::NoPaint
        })
    } else {
        None
    };
    scene.elements.push(Element {
        id,
        label,
        unpainted,
    });
    let order = if p.paint_order() == usvg::PaintOrder::StrokeAndFill {
        [stroke, fill]
    } else {
        [fill, stroke]
    };
    scene.layers.extend(order.into_iter().flatten());
    Ok(())
}

/// The outline a browser fills for `stroke` along `data`, in the path's own coordinates, or
/// `None` when the stroke paints nothing (no length or no width). Dashes are applied first.
/// The stroker's curves are fitted to within about [`DENSE_TOLERANCE`] of the outline's size.
fn stroke_outline(data: &Path, stroke: &usvg::Stroke) -> Result<Option<Path>, SvgError> {
    let mut s = stroke.to_tiny_skia();
    if !(s.width.is_finite() && s.width > 0.0) {
        return Ok(None);
    }
    let b = data.bounds();
    let size = f64::from(b.width()).hypot(f64::from(b.height())) + f64::from(s.width);
    // The stroker works to a tolerance of about 1 / res_scale of the path's units.
    let res = (1.0 / (DENSE_TOLERANCE * size)).clamp(1e-6, 1e9) as f32;
    let dashed;
    let path = match s.dash.take() {
        Some(dash) => {
            // Bound the dash count before dashing: the length of the control polygon bounds
            // the path's length.
            let period = f64::from(stroke.dasharray().map_or(0.0, |d| d.iter().sum::<f32>()));
            let dashes = (control_length(data) / period.max(f64::MIN_POSITIVE)).ceil();
            let per_period = stroke.dasharray().map_or(1, |d| d.len().div_ceil(2)) as f64;
            let count = dashes * per_period;
            // NaN (no period) counts as too many.
            if count.is_nan() || count > MAX_RINGS as f64 {
                return Err(SvgError::TooComplex {
                    what: format!("a dashed stroke of about {count:.0} dashes"),
                    limit: MAX_RINGS,
                });
            }
            match data.dash(&dash, res) {
                Some(p) => {
                    dashed = p;
                    &dashed
                }
                None => return Ok(None),
            }
        }
        None => data,
    };
    // A stroke's outline has at most a few times the segments of its path.
    if path.len() > MAX_DENSE_POINTS {
        return Err(too_many_points());
    }
    Ok(PathStroker::new().stroke(path, &s, res))
}

/// The length of a path's control polygon (at least its arc length).
fn control_length(data: &Path) -> f64 {
    let pts = data.points();
    pts.windows(2)
        .map(|w| f64::from(w[0].x - w[1].x).hypot(f64::from(w[0].y - w[1].y)))
        .sum()
}

impl Unpainted {
    /// The reason in words.
    pub(super) fn describe(self) -> &'static str {
        match self {
            Unpainted::Hidden => "hidden (visibility)",
            Unpainted::NoPaint => "without fill or stroke",
            Unpainted::Transparent => "fully transparent",
        }
    }
}

/// Why nothing is painted, in words: how many of the document's path elements are hidden,
/// without paint, transparent, or painted but without area (`painted`: the elements that have
/// a layer with some area).
pub(super) fn summary(elements: &[Element], painted: &std::collections::BTreeSet<usize>) -> String {
    if elements.is_empty() {
        return "the file has no rendered path or basic shape (text and images are not read; \
                elements with display=\"none\" or inside <defs> are not rendered)"
            .to_string();
    }
    let mut counts: std::collections::BTreeMap<Option<Unpainted>, usize> = Default::default();
    for (k, e) in elements.iter().enumerate() {
        if e.unpainted.is_some() || !painted.contains(&k) {
            *counts.entry(e.unpainted).or_default() += 1;
        }
    }
    let parts: Vec<String> = counts
        .iter()
        .map(|(why, &n)| match why {
            Some(w) => format!("{n} {}", w.describe()),
            None => format!("{n} without area"),
        })
        .collect();
    let total = elements.len();
    let noun = if total == 1 { "element" } else { "elements" };
    format!("of {total} {noun}, {}", parts.join(", "))
}
