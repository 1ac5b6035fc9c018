//! Which kinds of picture a run writes (`--format png,svg,gif,html`): the raster frames and
//! strips, the GIFs, the vector frames with their outline paths, and the HTML viewer.

use crate::error::{Error, Result};
use crate::render::vector::SVG_IS_2D;

/// The kinds of output a run writes beside `trajectory.json` (and `energy.csv`), by name:
///
/// | name | files |
/// |---|---|
/// | `png` | `frames/frame_NNNNN.png`, `strip.png`, `energy.png` (simulations) |
/// | `gif` | `morph.gif`, `strip.gif` |
/// | `svg` | `frames/frame_NNNNN.svg`, `morph.svg` (animated), `paths.json` |
/// | `html` | `morph.html` (the self-contained viewer) |
///
/// The default is `png,gif`, what a run wrote before vector outputs existed; `none` writes
/// no picture (the old `--no-images`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Formats {
    /// PNG frames, `strip.png` and the energy plot.
    pub png: bool,
    /// `morph.gif` and `strip.gif`.
    pub gif: bool,
    /// SVG frames, the animated `morph.svg` and `paths.json`.
    pub svg: bool,
    /// The HTML viewer `morph.html`.
    pub html: bool,
}

impl Formats {
    /// No pictures: `trajectory.json` (and `energy.csv`) only.
    pub const NONE: Formats = Formats {
        png: false,
        gif: false,
        svg: false,
        html: false,
    };

    /// The default: PNG frames and strips, and the GIFs.
    pub const DEFAULT: Formats = Formats {
        png: true,
        gif: true,
        ..Formats::NONE
    };

    /// Every kind.
    pub const ALL: Formats = Formats {
        png: true,
        gif: true,
        svg: true,
        html: true,
    };

    /// The names a list may hold, in the order [`Formats::names`] gives them.
    pub const NAMES: [&'static str; 4] = ["png", "gif", "svg", "html"];

    /// The default when `images`, else [`Formats::NONE`].
    pub fn images(images: bool) -> Formats {
        if images {
            Formats::DEFAULT
        } else {
            Formats::NONE
        }
    }

    /// Parses a comma-separated list of [`Formats::NAMES`], `all` or `none` (spaces around
    /// names allowed, repeats ignored); an unknown or empty name is an error naming it.
    pub fn parse(list: &str) -> Result<Formats> {
        let mut formats = Formats::NONE;
        for name in list.split(',').map(str::trim) {
            match name {
                "png" => formats.png = true,
                "gif" => formats.gif = true,
                "svg" => formats.svg = true,
                "html" => formats.html = true,
                "all" => formats = Formats::ALL,
                "none" if list.trim() == "none" => {}
                _ => {
                    return Err(Error::option(
                        "format",
                        format!(
                            "'{name}' is not an output format (a comma-separated list of {}, or all, or none)",
                            Formats::NAMES.join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(formats)
    }

    /// The names of the kinds chosen, in [`Formats::NAMES`] order (`none` when empty).
    pub fn names(&self) -> String {
        let on = [self.png, self.gif, self.svg, self.html];
        let names: Vec<&str> = Formats::NAMES
            .iter()
            .zip(on)
            .filter(|(_, on)| *on)
            .map(|(n, _)| *n)
            .collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(",")
        }
    }

    /// True when some picture is written (frames have to be drawn or traced).
    pub fn any(&self) -> bool {
        self.png || self.gif || self.svg || self.html
    }

    /// Refuses `svg` for a run of dimension `dim` other than 2 (an error naming `format`,
    /// [`SVG_IS_2D`]): checked before any work, and again by every writer of vector files.
    pub fn check_dimension(&self, dim: usize) -> Result<()> {
        if self.svg && dim != 2 {
            return Err(Error::option("format", SVG_IS_2D));
        }
        Ok(())
    }

    /// True when raster frames are drawn (PNG or GIF).
    pub fn raster(&self) -> bool {
        self.png || self.gif
    }
}

impl Default for Formats {
    fn default() -> Self {
        Formats::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_parse_and_print_back() {
        assert_eq!(Formats::parse("png,gif").ok(), Some(Formats::DEFAULT));
        assert_eq!(
            Formats::parse(" svg , html,svg").ok().map(|f| f.names()),
            Some("svg,html".into())
        );
        assert_eq!(Formats::parse("all").ok(), Some(Formats::ALL));
        assert_eq!(Formats::parse("none").ok(), Some(Formats::NONE));
        assert_eq!(Formats::NONE.names(), "none");
        assert!(!Formats::NONE.any() && Formats::images(true).raster());
        for bad in ["jpeg", "", "png,,gif", "png,none"] {
            let err = Formats::parse(bad).expect_err(bad);
            assert!(
                err.is_bad_input() && err.to_string().contains("format"),
                "{err}"
            );
        }
        for f in [Formats::DEFAULT, Formats::ALL, Formats::images(false)] {
            assert_eq!(Formats::parse(&f.names()).ok(), Some(f));
        }
    }
}
