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

/// One frame placed along the path by [`FrameSelector::finish_along`].
#[derive(Clone, Debug, PartialEq)]
pub struct PathFrame<T> {
    /// Where the frame sits along the path, as a fraction of the run's progress span: k/(F − 1)
    /// for frame k of F, exactly 0 for the first and exactly 1 for the last.
    pub fraction: f64,
    /// The progress key the frame sits at: first + span·k/(F − 1), the final key for the last.
    pub key: f64,
    /// The payload: a candidate itself, or the interpolation of the two around `key`.
    pub payload: T,
}

/// How an interior frame of [`FrameSelector::finish_along`] is made from the candidates.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Source {
    /// A copy of candidate `i` (its key is the frame's, or the run has no span).
    Copy(usize),
    /// lerp(candidate `i`, candidate `i + 1`, λ), 0 < λ < 1.
    Between(usize, f64),
}

impl<T: Clone> FrameSelector<T> {
    /// Ends the run with its final iterate and returns exactly `wanted` frames at exactly
    /// evenly spaced progress keys, each the interpolation of the two candidates around its key
    /// (conventions §4): `finish`'s alternative for runs of few iterations, whose iterates alone
    /// would give too few, unevenly moving frames.
    ///
    /// Frame k of F sits at key t = first + span·k/(F − 1), span = `key` − the first key. It is
    /// `lerp(a, b, λ)` of the candidates a and b = the next one with a.key ≤ t < b.key, λ =
    /// (t − a.key)/(b.key − a.key) ∈ (0, 1); a candidate whose key is t exactly is cloned
    /// instead (λ = 0), so `lerp` is only ever called strictly between two candidates. The first
    /// frame is the first candidate and the last frame the final iterate, both moved, bit for
    /// bit. A run without a positive, finite span (it stopped at its first iterate, or never
    /// moved along the key) gives the first candidate, F − 2 clones of it, and the final
    /// iterate. Fractions are k/(F − 1) in every case.
    ///
    /// Memory: before any frame is made, the candidates no frame needs are dropped (each
    /// interior frame needs at most two), so the selector never holds more than
    /// [`held_at_most`](Self::held_at_most) payloads, the frames included.
    pub fn finish_along(
        mut self,
        key: f64,
        payload: T,
        mut lerp: impl FnMut(&T, &T, f64) -> T,
    ) -> Vec<PathFrame<T>> {
        self.candidates.push(Candidate { key, payload });
        let f = self.wanted;
        let first = self.candidates[0].key;
        let span = key - first;
        let moving = span.is_finite() && span > 0.0 && self.candidates.len() > 1;
        let last = f - 1;
        let key_at = |k: usize| {
            if k == last {
                key
            } else if moving {
                first + span * k as f64 / last as f64
            } else {
                first
            }
        };
        // Plan the interior frames on the keys alone: the largest candidate at or before t and
        // the next one (keys are non-decreasing, and t is too, so one forward scan serves).
        let n = self.candidates.len();
        let mut plan = Vec::with_capacity(f.saturating_sub(2));
        let mut i = 0usize;
        for k in 1..last {
            if !moving {
                plan.push(Source::Copy(0));
                continue;
            }
            let t = key_at(k);
            while i + 1 < n && self.candidates[i + 1].key <= t {
                i += 1;
            }
            let source = if i + 1 == n {
                Source::Copy(i)
            } else {
                let (a, b) = (self.candidates[i].key, self.candidates[i + 1].key);
                let lambda = (t - a) / (b - a);
                if lambda > 0.0 && lambda < 1.0 {
                    Source::Between(i, lambda)
                } else {
                    Source::Copy(i)
                }
            };
            plan.push(source);
        }
        // Drop the candidates no frame needs, renumbering the plan.
        let mut needed = vec![false; n];
        needed[0] = true;
        needed[n - 1] = true;
        for s in &plan {
            match *s {
                Source::Copy(i) => needed[i] = true,
                Source::Between(i, _) => {
                    needed[i] = true;
                    needed[i + 1] = true;
                }
            }
        }
        let mut renumber = vec![0usize; n];
        let mut kept = 0usize;
        for (j, &keep) in needed.iter().enumerate() {
            renumber[j] = kept;
            kept += usize::from(keep);
        }
        let mut keep = needed.into_iter();
        self.candidates.retain(|_| keep.next().unwrap_or(false));
        let c = &self.candidates;
        let mut interior = Vec::with_capacity(plan.len());
        for (k, s) in plan.into_iter().enumerate() {
            let payload = match s {
                Source::Copy(i) => c[renumber[i]].payload.clone(),
                Source::Between(i, lambda) => {
                    let j = renumber[i];
                    lerp(&c[j].payload, &c[j + 1].payload, lambda)
                }
            };
            interior.push(PathFrame {
                fraction: (k + 1) as f64 / last as f64,
                key: key_at(k + 1),
                payload,
            });
        }
        let mut candidates = self.candidates;
        let end = candidates.pop();
        let mut frames = Vec::with_capacity(f);
        // A single candidate is both the first and the last frame: the first is its clone.
        let start = match (candidates.into_iter().next(), &end) {
            (Some(c), _) => Some(c.payload),
            (None, Some(e)) => Some(e.payload.clone()),
            (None, None) => None,
        };
        if let Some(payload) = start {
            frames.push(PathFrame {
                fraction: 0.0,
                key: first,
                payload,
            });
        }
        frames.extend(interior);
        if let Some(e) = end {
            frames.push(PathFrame {
                fraction: 1.0,
                key,
                payload: e.payload,
            });
        }
        frames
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

    /// A payload that knows which iterate it came from (`None`: an interpolation) and carries
    /// a value linear in the key, so interpolation between iterates is exact.
    #[derive(Clone, Debug, PartialEq)]
    struct Linear {
        iterate: Option<usize>,
        value: f64,
    }

    fn value(key: f64) -> f64 {
        3.0 - 2.0 * key
    }

    fn lerp(a: &Linear, b: &Linear, lambda: f64) -> Linear {
        assert!(
            lambda > 0.0 && lambda < 1.0,
            "lerp only strictly between: {lambda}"
        );
        Linear {
            iterate: None,
            value: a.value + (b.value - a.value) * lambda,
        }
    }

    /// Runs a selector over keys(i), i = 0..=last, and finishes along the path.
    fn along(wanted: usize, last: usize, key: impl Fn(usize) -> f64) -> Vec<PathFrame<Linear>> {
        let payload = |i: usize| Linear {
            iterate: Some(i),
            value: value(key(i)),
        };
        let mut s = FrameSelector::new(wanted);
        for i in 0..last {
            s.offer(key(i), || payload(i));
        }
        s.finish_along(key(last), payload(last), lerp)
    }

    #[test]
    fn frames_along_sit_at_evenly_spaced_keys_and_interpolate() {
        // A decaying run (as descent), a short one, and one with a stall at the end.
        let decay = |i: usize| 1.0 - 0.93f64.powi(i as i32);
        let stall = |i: usize| (i.min(7) as f64).sqrt();
        for (wanted, last, key) in [
            (60, 30, &decay as &dyn Fn(usize) -> f64),
            (12, 20_000, &decay),
            (7, 3, &decay),
            (25, 40, &stall),
        ] {
            let frames = along(wanted, last, key);
            assert_eq!(frames.len(), wanted);
            let (first, span) = (key(0), key(last) - key(0));
            for (k, f) in frames.iter().enumerate() {
                let s = k as f64 / (wanted - 1) as f64;
                assert_eq!(f.fraction, s);
                let t = first + span * s;
                assert!(
                    (f.key - t).abs() <= 1e-15,
                    "frame {k}: key {} not {t}",
                    f.key
                );
                assert!((f.payload.value - value(t)).abs() < 1e-12, "frame {k}");
            }
            assert_eq!(
                frames[0].payload,
                Linear {
                    iterate: Some(0),
                    value: value(key(0))
                }
            );
            let end = Linear {
                iterate: Some(last),
                value: value(key(last)),
            };
            assert_eq!(frames[wanted - 1].payload, end);
            assert_eq!((frames[0].key, frames[wanted - 1].key), (key(0), key(last)));
        }
    }

    #[test]
    fn a_frame_on_a_candidate_is_that_candidate() {
        // Keys 0..=10 and 6 frames: every frame's key is an iterate's (lerp would panic if it
        // were called at λ = 0).
        let frames = along(6, 10, |i| i as f64);
        let iterates: Vec<Option<usize>> = frames.iter().map(|f| f.payload.iterate).collect();
        assert_eq!(iterates, [0, 2, 4, 6, 8, 10].map(Some));
    }

    #[test]
    fn every_run_gives_exactly_the_frames_wanted() {
        for wanted in 2..12 {
            for last in 0..30 {
                let frames = along(wanted, last, |i| (i as f64).powf(1.5));
                assert_eq!(frames.len(), wanted, "{wanted} frames of {last} iterations");
                assert_eq!(frames[0].payload.iterate, Some(0));
                assert_eq!(frames[wanted - 1].payload.iterate, Some(last));
                assert!(frames.windows(2).all(|w| w[0].key < w[1].key || last == 0));
            }
        }
    }

    #[test]
    fn a_run_without_span_gives_copies_of_its_first_iterate() {
        for last in [0, 1, 50] {
            let frames = along(5, last, |_| 2.0);
            let iterates: Vec<Option<usize>> = frames.iter().map(|f| f.payload.iterate).collect();
            assert_eq!(iterates, [Some(0), Some(0), Some(0), Some(0), Some(last)]);
            let fractions: Vec<f64> = frames.iter().map(|f| f.fraction).collect();
            assert_eq!(fractions, [0.0, 0.25, 0.5, 0.75, 1.0]);
            assert!(frames.iter().all(|f| f.key == 2.0));
        }
    }

    /// A payload that counts how many of its kind are alive.
    struct Counted {
        alive: std::rc::Rc<std::cell::Cell<(usize, usize)>>,
    }

    impl Counted {
        fn new(alive: &std::rc::Rc<std::cell::Cell<(usize, usize)>>) -> Counted {
            let (now, peak) = alive.get();
            alive.set((now + 1, peak.max(now + 1)));
            Counted {
                alive: alive.clone(),
            }
        }
    }

    impl Clone for Counted {
        fn clone(&self) -> Counted {
            Counted::new(&self.alive)
        }
    }

    impl Drop for Counted {
        fn drop(&mut self) {
            let (now, peak) = self.alive.get();
            self.alive.set((now - 1, peak));
        }
    }

    #[test]
    fn finishing_along_holds_no_more_than_the_bound() {
        for (wanted, last) in [(8, 100_000), (8, 33), (60, 59), (60, 250), (3, 1)] {
            let alive = std::rc::Rc::new(std::cell::Cell::new((0, 0)));
            let mut s = FrameSelector::new(wanted);
            for i in 0..last {
                s.offer(i as f64, || Counted::new(&alive));
            }
            let end = Counted::new(&alive);
            let frames = s.finish_along(last as f64, end, |a, _, _| Counted::new(&a.alive));
            assert_eq!(frames.len(), wanted);
            let (now, peak) = alive.get();
            assert_eq!(now, wanted, "only the frames are left");
            let bound = FrameSelector::<Counted>::held_at_most(wanted);
            assert!(
                peak <= bound,
                "{wanted} frames of {last}: peak {peak} > {bound}"
            );
        }
    }
}
