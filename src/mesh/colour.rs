//! A shape's fill colour and the blend between two of them.
//!
//! SVG files give every painted element a colour; a morph keeps each part's colour and blends
//! the colours of matched parts along the frames. Blending the sRGB bytes directly dims the
//! middle of a blend (red to green passes through a muddy brown), so colours are blended in
//! OKLab (Björn Ottosson, "A perceptual color space for image processing", 2020), where equal
//! steps look equal: sRGB bytes are decoded to linear light, taken to OKLab, interpolated
//! linearly there and brought back. Alpha (straight, not premultiplied) is interpolated
//! linearly.

use serde::{Deserialize, Serialize};

/// An sRGB colour with straight alpha, 8 bits a channel, as SVG and PNG store it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Colour {
    /// Red, sRGB-encoded.
    pub r: u8,
    /// Green, sRGB-encoded.
    pub g: u8,
    /// Blue, sRGB-encoded.
    pub b: u8,
    /// Opacity: 0 transparent, 255 opaque.
    pub a: u8,
}

impl Colour {
    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Colour {
        Colour { r, g, b, a: 255 }
    }

    /// The colour as `#rrggbb` (opacity left out; see [`Colour::opacity`]).
    pub fn hex(&self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.r, self.g, self.b)
    }

    /// The opacity in [0, 1].
    pub fn opacity(&self) -> f64 {
        f64::from(self.a) / 255.0
    }

    /// The colour a fraction `t` of the way from `self` to `other`, blended in OKLab (alpha
    /// linearly); `t` is clamped to [0, 1], so `t = 0` gives `self` and `t = 1` gives `other`
    /// exactly.
    pub fn blend(&self, other: &Colour, t: f64) -> Colour {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        if t == 0.0 {
            return *self;
        }
        if t == 1.0 {
            return *other;
        }
        let (p, q) = (Oklab::from(*self), Oklab::from(*other));
        let mix = |x: f64, y: f64| x + (y - x) * t;
        let lab = Oklab {
            l: mix(p.l, q.l),
            a: mix(p.a, q.a),
            b: mix(p.b, q.b),
        };
        let [r, g, b] = lab.to_srgb();
        Colour {
            r,
            g,
            b,
            a: byte(mix(f64::from(self.a), f64::from(other.a)) / 255.0),
        }
    }
}

impl Colour {
    /// The weighted mix of `colours` (`weights`, summing to 1, as a blend's): their weighted
    /// mean in OKLab (the pair's [`Colour::blend`] for two colours and weights 1 − t, t), alpha
    /// weighted alike; out-of-gamut results are clipped per channel. A weight of 1 gives that
    /// colour exactly.
    pub fn mix(colours: &[Colour], weights: &[f64]) -> Colour {
        if let Some(k) = weights.iter().position(|&w| w == 1.0)
            && weights.iter().enumerate().all(|(j, &w)| j == k || w == 0.0)
            && let Some(c) = colours.get(k)
        {
            return *c;
        }
        let (mut l, mut a, mut b, mut alpha) = (0.0, 0.0, 0.0, 0.0);
        for (c, &w) in colours.iter().zip(weights) {
            let lab = Oklab::from(*c);
            l += w * lab.l;
            a += w * lab.a;
            b += w * lab.b;
            alpha += w * f64::from(c.a);
        }
        let [r, g, bl] = Oklab { l, a, b }.to_srgb();
        Colour {
            r,
            g,
            b: bl,
            a: byte(alpha / 255.0),
        }
    }
}

/// A colour in OKLab: perceived lightness `l` (0 black, 1 white) and the two opponent axes
/// `a` (green–red) and `b` (blue–yellow).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oklab {
    /// Lightness.
    pub l: f64,
    /// Green (negative) to red (positive).
    pub a: f64,
    /// Blue (negative) to yellow (positive).
    pub b: f64,
}

impl From<Colour> for Oklab {
    fn from(c: Colour) -> Oklab {
        let [r, g, b] = [c.r, c.g, c.b].map(|v| to_linear(f64::from(v) / 255.0));
        let l = 0.412_221_470_8 * r + 0.536_332_536_3 * g + 0.051_445_992_9 * b;
        let m = 0.211_903_498_2 * r + 0.680_699_545_1 * g + 0.107_396_956_6 * b;
        let s = 0.088_302_461_9 * r + 0.281_718_837_6 * g + 0.629_978_700_5 * b;
        let (l, m, s) = (l.cbrt(), m.cbrt(), s.cbrt());
        Oklab {
            l: 0.210_454_255_3 * l + 0.793_617_785_0 * m - 0.004_072_046_8 * s,
            a: 1.977_998_495_1 * l - 2.428_592_205_0 * m + 0.450_593_709_9 * s,
            b: 0.025_904_037_1 * l + 0.782_771_766_2 * m - 0.808_675_766_0 * s,
        }
    }
}

impl Oklab {
    /// The nearest sRGB bytes (out-of-gamut values are clipped per channel).
    pub fn to_srgb(&self) -> [u8; 3] {
        let l = self.l + 0.396_337_777_4 * self.a + 0.215_803_757_3 * self.b;
        let m = self.l - 0.105_561_345_8 * self.a - 0.063_854_172_8 * self.b;
        let s = self.l - 0.089_484_177_5 * self.a - 1.291_485_548_0 * self.b;
        let (l, m, s) = (l * l * l, m * m * m, s * s * s);
        let r = 4.076_741_662_1 * l - 3.307_711_591_3 * m + 0.230_969_929_2 * s;
        let g = -1.268_438_004_6 * l + 2.609_757_401_1 * m - 0.341_319_396_5 * s;
        let b = -0.004_196_086_3 * l - 0.703_418_614_7 * m + 1.707_614_701_0 * s;
        [r, g, b].map(|v| byte(to_srgb(v)))
    }
}

/// The sRGB transfer function, decoded: an encoded value in [0, 1] to linear light.
fn to_linear(v: f64) -> f64 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB transfer function: linear light to an encoded value (not clamped).
fn to_srgb(v: f64) -> f64 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// A value in [0, 1] (clamped; NaN gives 0) as the nearest byte.
fn byte(v: f64) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (v * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values from Ottosson's post (linear sRGB primaries and white in OKLab).
    #[test]
    fn oklab_matches_the_published_reference_values() {
        let close = |c: Colour, l: f64, a: f64, b: f64| {
            let o = Oklab::from(c);
            assert!(
                (o.l - l).abs() < 2e-4 && (o.a - a).abs() < 2e-4 && (o.b - b).abs() < 2e-4,
                "{c:?} → {o:?}, want ({l}, {a}, {b})"
            );
        };
        close(Colour::rgb(255, 255, 255), 1.0, 0.0, 0.0);
        close(Colour::rgb(255, 0, 0), 0.627_955, 0.224_863, 0.125_846);
        close(Colour::rgb(0, 255, 0), 0.866_440, -0.233_888, 0.179_498);
        close(Colour::rgb(0, 0, 255), 0.452_014, -0.032_457, -0.311_528);
        close(Colour::rgb(0, 0, 0), 0.0, 0.0, 0.0);
    }

    #[test]
    fn every_byte_triple_on_a_grid_round_trips() {
        for r in (0..=255u8).step_by(15) {
            for g in (0..=255u8).step_by(17) {
                for b in (0..=255u8).step_by(51) {
                    let c = Colour::rgb(r, g, b);
                    assert_eq!(Oklab::from(c).to_srgb(), [r, g, b], "{c:?}");
                }
            }
        }
    }

    #[test]
    fn blend_ends_are_exact_and_the_middle_is_the_oklab_midpoint() {
        let (red, blue) = (
            Colour::rgb(255, 0, 0),
            Colour {
                a: 0,
                ..Colour::rgb(0, 0, 255)
            },
        );
        assert_eq!(red.blend(&blue, 0.0), red);
        assert_eq!(red.blend(&blue, 1.0), blue);
        assert_eq!(red.blend(&blue, -3.0), red);
        assert_eq!(red.blend(&blue, 7.0), blue);
        let mid = red.blend(&blue, 0.5);
        // The midpoint's lightness is the mean of the ends' (closed form in OKLab).
        let want = (0.627_955 + 0.452_014) / 2.0;
        assert!((Oklab::from(mid).l - want).abs() < 5e-3, "{mid:?}");
        // Alpha is linear: (255 + 0) / 2 rounds to 128.
        assert_eq!(mid.a, 128);
        // A grey blend stays grey (a = b = 0 along the way).
        let grey = Colour::rgb(0, 0, 0).blend(&Colour::rgb(255, 255, 255), 0.5);
        assert!(grey.r == grey.g && grey.g == grey.b, "{grey:?}");
    }

    #[test]
    fn a_mix_of_two_is_the_blend_and_a_single_weight_is_the_colour() {
        let (red, blue, green) = (
            Colour::rgb(200, 30, 40),
            Colour::rgb(10, 60, 220),
            Colour::rgb(20, 200, 30),
        );
        for t in [0.1, 0.25, 0.5, 0.9] {
            let m = Colour::mix(&[red, blue], &[1.0 - t, t]);
            let b = red.blend(&blue, t);
            for (x, y) in [(m.r, b.r), (m.g, b.g), (m.b, b.b), (m.a, b.a)] {
                assert!(x.abs_diff(y) <= 1, "{t}: {m:?} vs {b:?}");
            }
        }
        assert_eq!(Colour::mix(&[red, blue, green], &[0.0, 1.0, 0.0]), blue);
        // Three equal weights: the OKLab centroid, computed here from the published matrices'
        // round trip of each colour.
        let third = 1.0 / 3.0;
        let m = Colour::mix(&[red, blue, green], &[third, third, third]);
        let labs = [red, blue, green].map(Oklab::from);
        let mean = Oklab {
            l: labs.iter().map(|x| x.l).sum::<f64>() / 3.0,
            a: labs.iter().map(|x| x.a).sum::<f64>() / 3.0,
            b: labs.iter().map(|x| x.b).sum::<f64>() / 3.0,
        };
        assert_eq!([m.r, m.g, m.b], mean.to_srgb());
    }

    #[test]
    fn hex_and_opacity() {
        assert_eq!(Colour::rgb(255, 16, 0).hex(), "#ff1000");
        assert_eq!(
            Colour {
                a: 51,
                ..Colour::rgb(0, 0, 0)
            }
            .opacity(),
            0.2
        );
    }
}
