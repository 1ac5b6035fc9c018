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

/// The triangles of one list of key colours.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourGroup {
    /// The colour at each key time ([`ColourGroups::times`]): the source's and the target's
    /// for a pair.
    pub keys: Vec<Colour>,
    /// The triangles, in increasing order.
    pub triangles: Vec<usize>,
}

/// The colour of `keys` (at `times`, increasing) at time `t`: the OKLab blend of the two keys
/// around it, the first or last key outside.
fn at_keys(keys: &[Colour], times: &[f64], t: f64) -> Colour {
    let n = keys.len().min(times.len());
    if n == 0 {
        return Colour::rgb(0, 0, 0);
    }
    let s = times[..n].partition_point(|&x| x <= t);
    if s == 0 {
        return keys[0];
    }
    if s >= n {
        return keys[n - 1];
    }
    let (t0, t1) = (times[s - 1], times[s]);
    let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
    keys[s - 1].blend(&keys[s], f)
}

/// The triangles grouped by their key colours, groups in order of their first triangle (the
/// order the parts were given in, so later parts are drawn over earlier ones), with the key
/// times the colours belong to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ColourGroups {
    groups: Vec<ColourGroup>,
    times: Vec<f64>,
}

impl ColourGroups {
    /// The groups of per-triangle `[source, target]` colours `colours` (key times 0 and 1).
    pub fn of(colours: &[[Colour; 2]]) -> ColourGroups {
        let keys: Vec<Vec<Colour>> = colours.iter().map(|c| c.to_vec()).collect();
        ColourGroups::of_keys(&keys, &[0.0, 1.0])
    }

    /// The groups of per-triangle key colours `colours` (`colours[k][j]`: triangle k's colour
    /// at key time `times[j]`).
    pub fn of_keys(colours: &[Vec<Colour>], times: &[f64]) -> ColourGroups {
        let mut index: HashMap<&[Colour], usize> = HashMap::new();
        let mut groups: Vec<ColourGroup> = Vec::new();
        for (k, keys) in colours.iter().enumerate() {
            let g = *index.entry(keys.as_slice()).or_insert_with(|| {
                groups.push(ColourGroup {
                    keys: keys.clone(),
                    triangles: Vec::new(),
                });
                groups.len() - 1
            });
            groups[g].triangles.push(k);
        }
        ColourGroups {
            groups,
            times: times.to_vec(),
        }
    }

    /// The groups, in drawing order.
    pub fn groups(&self) -> &[ColourGroup] {
        &self.groups
    }

    /// The key times the groups' colours belong to.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Group `g`'s colour at time `t`: the OKLab blend ([`Colour::blend`]) of its two keys
    /// around `t`, clamped to the first and last key.
    pub fn group_at(&self, g: &ColourGroup, t: f64) -> Colour {
        at_keys(&g.keys, &self.times, t)
    }

    /// Every group's colour at time `t`, in drawing order.
    pub fn at(&self, t: f64) -> Vec<Colour> {
        self.groups.iter().map(|g| self.group_at(g, t)).collect()
    }

    /// True when any colour of any group is not opaque.
    pub fn translucent(&self) -> bool {
        self.groups.iter().any(|g| g.keys.iter().any(|c| c.a < 255))
    }
}

/// Every triangle's colour at the key times of a keyframe run (or blend): the keys' own
/// colours, blended between keys like a pair's ([`ColourGroups::of_keys`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KeyColours {
    /// The key times, increasing, in the frames' time (`t`).
    pub times: Vec<f64>,
    /// `colours[k][j]`: triangle k's colour at key time j.
    #[serde(with = "per_triangle_keys")]
    pub colours: Vec<Vec<Colour>>,
}

/// Serde form of optional per-triangle key colours: `[["#rrggbb", …], …]`, one list of key
/// colours per triangle (module docs).
pub mod per_triangle_keys {
    use super::*;

    /// Writes each triangle's key colours as CSS hex strings.
    pub fn serialize<S: Serializer>(v: &[Vec<Colour>], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(
            v.iter()
                .map(|keys| keys.iter().map(css).collect::<Vec<_>>()),
        )
    }

    /// Reads them back; a colour that is not `#rrggbb` or `#rrggbbaa` is an error naming it
    /// and its triangle.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<Colour>>, D::Error> {
        let texts = Vec::<Vec<String>>::deserialize(d)?;
        texts
            .iter()
            .enumerate()
            .map(|(k, keys)| {
                keys.iter()
                    .map(|text| {
                        parse_css(text).ok_or_else(|| {
                            D::Error::custom(format!(
                                "colour '{text}' of triangle {k} is not #rrggbb or #rrggbbaa"
                            ))
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect()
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
            (g[0].keys.clone(), g[0].triangles.clone()),
            (vec![blue, red], vec![0, 2])
        );
        assert_eq!(
            (g[1].keys.clone(), g[1].triangles.clone()),
            (vec![red, red], vec![1, 4])
        );
        assert_eq!(
            (g[2].keys.clone(), g[2].triangles.clone()),
            (vec![green, blue], vec![3])
        );
        assert_eq!(groups.at(0.0), vec![blue, red, green]);
        assert_eq!(groups.at(1.0), vec![red, red, blue]);
        assert!(!groups.translucent());
        let faint = Colour { a: 10, ..red };
        assert!(ColourGroups::of(&[[red, faint]]).translucent());
    }

    #[test]
    fn key_colours_blend_between_the_two_keys_around_the_time() {
        let (red, blue, green) = (
            Colour::rgb(255, 0, 0),
            Colour::rgb(0, 0, 255),
            Colour::rgb(0, 255, 0),
        );
        let groups = ColourGroups::of_keys(&[vec![red, blue, green]], &[0.0, 0.4, 1.0]);
        // On the keys and outside them: the keys themselves.
        assert_eq!(groups.at(0.0), vec![red]);
        assert_eq!(groups.at(0.4), vec![blue]);
        assert_eq!(groups.at(1.0), vec![green]);
        assert_eq!(groups.at(-1.0), vec![red]);
        assert_eq!(groups.at(2.0), vec![green]);
        // Between keys: the pair blend of the two around, at the fraction of that interval.
        assert_eq!(groups.at(0.1), vec![red.blend(&blue, 0.25)]);
        assert_eq!(groups.at(0.7), vec![blue.blend(&green, 0.5)]);
        // Two keys at 0 and 1 are the pair's blend.
        let pair = ColourGroups::of(&[[red, green]]);
        assert_eq!(pair.at(0.3), vec![red.blend(&green, 0.3)]);
    }
}
