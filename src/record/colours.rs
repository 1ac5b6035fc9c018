//! The fill colours of a run: each triangle's colour in the source and in the target, as
//! `pair.json` and `trajectory.json` write them, grouped for drawing, and blended at a frame.
//!
//! A pair read from SVG files gives every triangle of a part that part's two colours
//! ([`crate::mesh::pair::Pair::colours`]); the run carries them
//! ([`crate::record::trajectory::Trajectory::colours`]). Every picture draws the triangles of
//! one pair of end colours as one group, filled in the blend of the two
//! ([`crate::mesh::colour::Colour::blend`], in OKLab) at the frame's time fraction
//! ([`crate::record::trajectory::Trajectory::colour_time`]).
//!
//! In JSON a colour is the CSS text `#rrggbb`, or `#rrggbbaa` when it is not opaque, and the
//! colours are one `[source, target]` pair per triangle, in triangle order.

use std::collections::HashMap;

use serde::{Deserialize, Deserializer, Serializer, de::Error as _};

use crate::mesh::colour::Colour;

/// The colour as CSS hex text: `#rrggbb` when opaque, else `#rrggbbaa`.
pub fn css(c: &Colour) -> String {
    if c.a == 255 {
        c.hex()
    } else {
        format!("{}{:02x}", c.hex(), c.a)
    }
}

/// The colour of CSS hex text `#rrggbb` or `#rrggbbaa` (either case); `None` for anything
/// else.
pub fn parse_css(text: &str) -> Option<Colour> {
    let digits = text.strip_prefix('#')?;
    if !(digits.len() == 6 || digits.len() == 8) || !digits.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(&digits[2 * i..2 * i + 2], 16).ok();
    Some(Colour {
        r: byte(0)?,
        g: byte(1)?,
        b: byte(2)?,
        a: if digits.len() == 8 { byte(3)? } else { 255 },
    })
}

/// Serde form of optional per-triangle colours: `[["#rrggbb", "#rrggbb"], …]` (module docs).
pub mod per_triangle {
    use super::*;

    /// Writes each `[source, target]` pair as two CSS hex strings (`None` is left to the
    /// field's `skip_serializing_if`).
    pub fn serialize<S: Serializer>(v: &Option<Vec<[Colour; 2]>>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(colours) => s.collect_seq(colours.iter().map(|[a, b]| [css(a), css(b)])),
            None => s.serialize_none(),
        }
    }

    /// Reads the pairs back; a colour that is not `#rrggbb` or `#rrggbbaa` is an error naming
    /// it and its triangle.
    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<Vec<[Colour; 2]>>, D::Error> {
        let Some(texts) = Option::<Vec<[String; 2]>>::deserialize(d)? else {
            return Ok(None);
        };
        texts
            .iter()
            .enumerate()
            .map(|(k, pair)| {
                let one = |text: &str| {
                    parse_css(text).ok_or_else(|| {
                        D::Error::custom(format!(
                            "colour '{text}' of triangle {k} is not #rrggbb or #rrggbbaa"
                        ))
                    })
                };
                Ok([one(&pair[0])?, one(&pair[1])?])
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }
}

/// The triangles of one pair of end colours.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourGroup {
    /// The colour in the source and in the target.
    pub ends: [Colour; 2],
    /// The triangles, in increasing order.
    pub triangles: Vec<usize>,
}

impl ColourGroup {
    /// The group's colour at time fraction `t` (clamped to [0, 1]): the OKLab blend of its
    /// ends.
    pub fn at(&self, t: f64) -> Colour {
        self.ends[0].blend(&self.ends[1], t)
    }
}

/// The triangles grouped by their end colours, groups in order of their first triangle (the
/// order the parts were given in, so later parts are drawn over earlier ones).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ColourGroups {
    groups: Vec<ColourGroup>,
}

impl ColourGroups {
    /// The groups of per-triangle colours `colours`.
    pub fn of(colours: &[[Colour; 2]]) -> ColourGroups {
        let mut index: HashMap<[Colour; 2], usize> = HashMap::new();
        let mut groups: Vec<ColourGroup> = Vec::new();
        for (k, ends) in colours.iter().enumerate() {
            let g = *index.entry(*ends).or_insert_with(|| {
                groups.push(ColourGroup {
                    ends: *ends,
                    triangles: Vec::new(),
                });
                groups.len() - 1
            });
            groups[g].triangles.push(k);
        }
        ColourGroups { groups }
    }

    /// The groups, in drawing order.
    pub fn groups(&self) -> &[ColourGroup] {
        &self.groups
    }

    /// Every group's colour at time fraction `t`, in drawing order.
    pub fn at(&self, t: f64) -> Vec<Colour> {
        self.groups.iter().map(|g| g.at(t)).collect()
    }

    /// True when any colour of any group is not opaque.
    pub fn translucent(&self) -> bool {
        self.groups.iter().any(|g| g.ends.iter().any(|c| c.a < 255))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn css_text_round_trips_and_refuses_other_forms() {
        let c = Colour {
            r: 0x12,
            g: 0xab,
            b: 0xff,
            a: 0x80,
        };
        assert_eq!(css(&c), "#12abff80");
        assert_eq!(css(&Colour::rgb(1, 2, 3)), "#010203");
        assert_eq!(parse_css("#12ABff80"), Some(c));
        assert_eq!(parse_css("#010203"), Some(Colour::rgb(1, 2, 3)));
        for bad in [
            "", "#", "#fff", "010203", "#01020", "#0102030", "#01020g", "#+10203",
        ] {
            assert_eq!(parse_css(bad), None, "{bad}");
        }
        // Every byte value survives.
        for v in 0..=255u8 {
            let c = Colour {
                r: v,
                g: 255 - v,
                b: v / 2,
                a: v,
            };
            assert_eq!(parse_css(&css(&c)), Some(c));
        }
    }

    #[test]
    fn groups_follow_first_appearance_and_hold_every_triangle_once() {
        let (red, blue, green) = (
            Colour::rgb(255, 0, 0),
            Colour::rgb(0, 0, 255),
            Colour::rgb(0, 255, 0),
        );
        let colours = [
            [blue, red],
            [red, red],
            [blue, red],
            [green, blue],
            [red, red],
        ];
        let groups = ColourGroups::of(&colours);
        let g = groups.groups();
        assert_eq!(g.len(), 3);
        assert_eq!(
            (g[0].ends, g[0].triangles.clone()),
            ([blue, red], vec![0, 2])
        );
        assert_eq!(
            (g[1].ends, g[1].triangles.clone()),
            ([red, red], vec![1, 4])
        );
        assert_eq!(
            (g[2].ends, g[2].triangles.clone()),
            ([green, blue], vec![3])
        );
        assert_eq!(groups.at(0.0), vec![blue, red, green]);
        assert_eq!(groups.at(1.0), vec![red, red, blue]);
        assert!(!groups.translucent());
        let faint = Colour { a: 10, ..red };
        assert!(ColourGroups::of(&[[red, faint]]).translucent());
    }
}
