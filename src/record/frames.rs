//! Choosing which iterates of a run become frames (conventions §4), as the run goes, in bounded memory.
//!
//! Frames are spaced evenly along a monotone *progress key*: the path's cumulative RMS vertex
//! displacement (constant apparent speed, the default) or the iteration number. The total is
//! known only at the end, so the selector keeps candidates at least `h` apart along the key and
//! doubles `h` (thinning the candidates) whenever more than `4·F` are held. At the end each of
//! the F evenly spaced key values takes its nearest candidate; the first and last iterates are
//! always frames. Memory: at most `4F + 2` payloads, whatever the number of iterations; the key
//! error of a chosen frame is at most a quarter of the frame spacing.
//!
//! A run keeps at most [`MAX_FRAMES`] frames ([`check_frames`], used by every method's
//! options); the selector's own arithmetic saturates, so no count overflows whatever it is
//! given.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The most frames a morph may have (`frames`, simulate and interpolate, 2D and 3D): 10,000
/// frames are over 6 minutes of GIF at 25 frames per second.
pub const MAX_FRAMES: usize = 10_000;

/// Checks a frame count: at least 2 and at most [`MAX_FRAMES`]; the error names `frames`.
pub fn check_frames(frames: usize) -> Result<()> {
    if frames < 2 {
        return Err(Error::option(
            "frames",
            format!("{frames} frames: a morph needs at least 2"),
        ));
    }
    if frames > MAX_FRAMES {
        return Err(Error::option(
            "frames",
            format!("{frames} frames: at most {MAX_FRAMES} are allowed"),
        ));
    }
    Ok(())
}

/// What frames are spaced evenly along.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum FrameSpacing {
    /// Cumulative RMS vertex displacement: the shape moves at a constant apparent speed.
    #[default]
    #[cfg_attr(
        feature = "cli",
        value(
            help = "Evenly along the cumulative RMS vertex displacement (constant apparent speed)"
        )
    )]
    Displacement,
    /// Iteration number.
    #[cfg_attr(feature = "cli", value(help = "Evenly spaced iterations"))]
    Iterations,
}

/// One candidate: its progress key and payload.
#[derive(Clone, Debug)]
struct Candidate<T> {
    key: f64,
    payload: T,
}

/// The most vertices the frames of one run may hold at once, over all frames: 2²⁶ (1 GiB of
/// plane vertices, 1.5 GiB in space), checked by [`check_held`] before any work.
pub const MAX_HELD_VERTICES: usize = 1 << 26;

/// Checks that `frames` payloads of `vertices` vertices each (a selector holds
/// [`FrameSelector::held_at_most`] of them) fit in [`MAX_HELD_VERTICES`]; the error names
/// `frames` and the figures.
pub fn check_held(payloads: usize, vertices: usize, frames: usize) -> Result<()> {
    let held = payloads.saturating_mul(vertices);
    if held > MAX_HELD_VERTICES {
        return Err(Error::option(
            "frames",
            format!(
                "{frames} frames of {vertices} vertices would hold {held} vertices at once (at \
                 most {MAX_HELD_VERTICES}); ask for fewer frames"
            ),
        ));
    }
    Ok(())
}

/// Streams iterates in and keeps the ones that can become frames.
#[derive(Clone, Debug)]
pub struct FrameSelector<T> {
    wanted: usize,
    capacity: usize,
    spacing: f64,
    candidates: Vec<Candidate<T>>,
}

impl<T> FrameSelector<T> {
    /// A selector for `wanted` frames (at least 2; keep it within [`MAX_FRAMES`]: it holds up
    /// to 4·`wanted` + 2 candidates).
    pub fn new(wanted: usize) -> FrameSelector<T> {
        let wanted = wanted.max(2);
        FrameSelector {
            wanted,
            capacity: wanted.saturating_mul(4),
            spacing: 0.0,
            candidates: Vec::new(),
        }
    }

    /// The most payloads a selector for `wanted` frames holds at once: 4·`wanted` + 2
    /// (saturating).
    pub fn held_at_most(wanted: usize) -> usize {
        wanted.max(2).saturating_mul(4).saturating_add(2)
    }

    /// Offers an iterate with progress `key` (non-decreasing from call to call); `payload` is
    /// built only if the iterate is kept. Pass the final iterate to [`finish`](Self::finish)
    /// instead.
    pub fn offer(&mut self, key: f64, payload: impl FnOnce() -> T) {
        let keep = match self.candidates.last() {
            None => true,
            Some(last) => key - last.key >= self.spacing && key > last.key,
        };
        if !keep {
            return;
        }
        self.candidates.push(Candidate {
            key,
            payload: payload(),
        });
        if self.candidates.len() > self.capacity {
            self.thin();
        }
    }

    /// Doubles the spacing (or sets it from the span so far) and drops candidates closer than it.
    fn thin(&mut self) {
        let first = self.candidates[0].key;
        let span = self.candidates[self.candidates.len() - 1].key - first;
        self.spacing = if self.spacing > 0.0 {
            2.0 * self.spacing
        } else {
            (2.0 * span / self.capacity as f64).max(f64::MIN_POSITIVE)
        };
        let spacing = self.spacing;
        let mut last_kept = f64::NEG_INFINITY;
        self.candidates.retain(|c| {
            let keep = c.key - last_kept >= spacing;
            if keep {
                last_kept = c.key;
            }
            keep
        });
    }

    /// Ends the run with its final iterate and returns the frames in order: at most `wanted`,
    /// fewer only when the run had fewer distinct iterates.
    pub fn finish(mut self, key: f64, payload: T) -> Vec<T> {
        self.candidates.push(Candidate { key, payload });
        let n = self.candidates.len();
        if n <= self.wanted {
            return self.candidates.into_iter().map(|c| c.payload).collect();
        }
        let first = self.candidates[0].key;
        let span = key - first;
        let f = self.wanted;
        let mut chosen = Vec::with_capacity(f);
        let mut next = 0usize;
        for k in 0..f {
            let target = first + span * k as f64 / (f - 1) as f64;
            // Leave room for the frames still to choose, and stay after the previous one.
            let hi = n - (f - k);
            let mut best = next.min(hi);
            for i in next..=hi {
                if (self.candidates[i].key - target).abs()
                    < (self.candidates[best].key - target).abs()
                {
                    best = i;
                }
                if self.candidates[i].key > target {
                    break;
                }
            }
            chosen.push(best);
            next = best + 1;
        }
        let mut keep = vec![false; n];
        for i in chosen {
            keep[i] = true;
        }
        self.candidates
            .into_iter()
            .zip(keep)
            .filter(|(_, k)| *k)
            .map(|(c, _)| c.payload)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs a selector over keys(i), i = 0..=last, payload = i.
    fn select(wanted: usize, last: usize, key: impl Fn(usize) -> f64) -> Vec<usize> {
        let mut s = FrameSelector::new(wanted);
        for i in 0..last {
            s.offer(key(i), || i);
        }
        s.finish(key(last), last)
    }

    #[test]
    fn keeps_first_and_last_and_the_count() {
        let frames = select(10, 5000, |i| i as f64);
        assert_eq!(frames.len(), 10);
        assert_eq!(frames[0], 0);
        assert_eq!(frames[9], 5000);
        assert!(frames.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn frames_are_evenly_spaced_along_the_key() {
        // A decaying run: displacement per iteration shrinks geometrically, as in descent.
        let key = |i: usize| 1.0 - 0.999f64.powi(i as i32);
        let (wanted, last) = (12, 20000);
        let frames = select(wanted, last, key);
        assert_eq!(frames.len(), wanted);
        let span = key(last);
        let gap = span / (wanted - 1) as f64;
        for (k, &i) in frames.iter().enumerate() {
            let err = (key(i) - span * k as f64 / (wanted - 1) as f64).abs();
            assert!(
                err <= 0.25 * gap + 1e-12,
                "frame {k}: iteration {i}, error {err} > gap/4"
            );
        }
    }

    #[test]
    fn memory_stays_bounded() {
        let mut s = FrameSelector::new(8);
        for i in 0..100_000 {
            s.offer(i as f64, || i);
            assert!(s.candidates.len() <= 4 * 8 + 1);
        }
    }

    #[test]
    fn frame_counts_are_checked_and_never_overflow() {
        for bad in [0, 1, MAX_FRAMES + 1, 1 << 62, (1 << 62) + 1, usize::MAX] {
            let e = check_frames(bad).expect_err("refused");
            assert!(
                e.to_string().contains("invalid option `frames`:") && e.is_bad_input(),
                "{e}"
            );
        }
        assert!(check_frames(2).is_ok() && check_frames(MAX_FRAMES).is_ok());
        // 4 × (2⁶² + 1) wrapped to 4 once, which thinned a run to 4 frames: now the selector
        // saturates and keeps every iterate of a run shorter than what it was asked for.
        for wanted in [(1 << 62) + 1, usize::MAX] {
            let frames = select(wanted, 500, |i| i as f64);
            assert_eq!(frames, (0..=500).collect::<Vec<_>>(), "{wanted}");
        }
    }

    #[test]
    fn the_vertices_frames_hold_are_bounded() {
        assert_eq!(FrameSelector::<()>::held_at_most(60), 242);
        assert_eq!(FrameSelector::<()>::held_at_most(usize::MAX), usize::MAX);
        // 60 frames of the default selector at 50,000 vertices: 12.1 million, allowed.
        assert!(check_held(242, 50_000, 60).is_ok());
        assert!(check_held(MAX_HELD_VERTICES, 1, 2).is_ok());
        for (payloads, vertices) in [
            (MAX_HELD_VERTICES + 1, 1),
            (40_002, 2_000),
            (usize::MAX, usize::MAX),
        ] {
            let e = check_held(payloads, vertices, 10_000).expect_err("refused");
            assert!(
                e.to_string().contains("invalid option `frames`:")
                    && e.to_string().contains("fewer frames"),
                "{e}"
            );
        }
    }

    #[test]
    fn short_runs_give_every_iterate_and_stalls_collapse() {
        assert_eq!(select(60, 3, |i| i as f64), vec![0, 1, 2, 3]);
        // No motion at all after iteration 2: only distinct keys are kept, plus the last.
        assert_eq!(select(5, 100, |i| i.min(2) as f64), vec![0, 1, 2, 100]);
    }
}
