//! Fast, deterministic GIF encoding of rendered frames with one global [`Palette`].
//!
//! Our frames hold few colours (background, fill, lines and their anti-aliased blends), so one
//! palette built from a histogram of every frame is usually exact and always cheap; the frames
//! are then indexed and LZW-compressed in parallel and written in order.
//!
//! A long run need not hold its frames: [`PaletteBuilder`] counts colours chunk by chunk (a
//! first pass), and [`GifWriter`] then takes the frames in order, a chunk at a time (a second
//! pass, e.g. rendering them again). The bytes are those of [`encode_gif`] on all frames. (Per-frame NeuQuant,
//! as `gif::Frame::from_rgba` does, is ~100× slower and flickers between frames.)
//!
//! Pixels are read as premultiplied RGBA composited over white: `c + (255 − a)` per channel,
//! exact in integers and equal to the colour itself for the opaque pixels we render.
//!
//! Frames after the first are written as deltas (docs/formats.md, "How morph.gif is
//! encoded"): only the tight rectangle of pixels whose palette index changed since the previous
//! frame, with disposal "keep"; inside it each unchanged pixel is written as itself or as a
//! transparent index, whichever continues the LZW code being built (long runs), so a viewer that composites frames shows exactly the whole
//! indexed frames. The transparent index is chosen per frame among the colour-table indices
//! that no changed pixel of the rectangle uses (none free: no transparency, the rectangle
//! written whole), so the palette and every decoded colour are those of the whole frames. A
//! frame equal to the previous one is a single transparent pixel, keeping the frame count.

use std::borrow::Cow;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use gif::{DisposalMethod, Encoder, Frame, Repeat};
use rayon::prelude::*;
use tiny_skia::Pixmap;

/// The most colours a GIF palette holds.
pub const MAX_COLORS: usize = 256;

/// The most colours a cut palette keeps exactly ([`PaletteBuilder::keep`]), the heaviest
/// first; the rest of the table goes to the median cut of the other colours.
pub const MAX_KEPT: usize = 128;

/// A cheap multiplicative hasher for the packed-RGB `u32` keys (lookups only: nothing here
/// depends on a map's iteration order).
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0 ^ (self.0 >> 32)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }

    fn write_u32(&mut self, n: u32) {
        self.0 = (self.0 ^ u64::from(n)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

type KeyMap<V> = HashMap<u32, V, BuildHasherDefault<KeyHasher>>;

/// Packs an RGB colour as `0x00RRGGBB`.
fn pack(rgb: [u8; 3]) -> u32 {
    u32::from(rgb[0]) << 16 | u32::from(rgb[1]) << 8 | u32::from(rgb[2])
}

/// Unpacks `0x00RRGGBB`.
fn unpack(key: u32) -> [u8; 3] {
    [(key >> 16) as u8, (key >> 8) as u8, key as u8]
}

/// The packed RGB of a premultiplied RGBA pixel composited over white.
#[inline]
fn pixel_key(px: &[u8]) -> u32 {
    let lift = 255 - px[3];
    // premultiplied: every channel ≤ alpha, so c + (255 − a) ≤ 255 (saturating guards bad data)
    pack([
        px[0].saturating_add(lift),
        px[1].saturating_add(lift),
        px[2].saturating_add(lift),
    ])
}

/// Pixel counts per distinct colour of one image (runs of equal pixels hash once).
fn histogram(pixmap: &Pixmap) -> KeyMap<u64> {
    let mut counts = KeyMap::default();
    let mut run: Option<(u32, u64)> = None;
    for px in pixmap.data().chunks_exact(4) {
        let key = pixel_key(px);
        match &mut run {
            Some((k, n)) if *k == key => *n += 1,
            _ => {
                if let Some((k, n)) = run {
                    *counts.entry(k).or_insert(0) += n;
                }
                run = Some((key, 1));
            }
        }
    }
    if let Some((k, n)) = run {
        *counts.entry(k).or_insert(0) += n;
    }
    counts
}

/// A global colour table of at most 256 colours, with the index of every colour seen in the
/// frames it was built from.
#[derive(Clone, Debug)]
pub struct Palette {
    /// The palette entries in index order.
    colors: Vec<[u8; 3]>,
    /// Palette index of each colour seen when building.
    lookup: KeyMap<u8>,
    /// True when every seen colour is itself an entry.
    exact: bool,
}

impl Palette {
    /// Builds the palette of all pixels of all frames: the distinct colours themselves when
    /// there are at most 256 (lossless), otherwise a weighted median cut to 256.
    pub fn from_frames(frames: &[Pixmap]) -> Palette {
        let mut builder = PaletteBuilder::new();
        builder.add(frames);
        builder.finish()
    }

    /// Builds the palette from `(packed colour, pixel count)` pairs sorted by colour; when
    /// they must be cut, the colours of `keep` that occur (at most [`MAX_KEPT`], the most
    /// frequent first) are entries themselves.
    fn from_counts(mut counts: Vec<(u32, u64)>, keep: &[u32]) -> Palette {
        if counts.len() <= MAX_COLORS {
            let colors = counts.iter().map(|&(k, _)| unpack(k)).collect();
            let lookup = counts
                .iter()
                .enumerate()
                .map(|(i, &(k, _))| (k, i as u8))
                .collect();
            return Palette {
                colors,
                lookup,
                exact: true,
            };
        }
        let keys: Vec<u32> = counts.iter().map(|&(k, _)| k).collect();
        let mut kept: Vec<(u32, u64)> = keep
            .iter()
            .filter_map(|k| {
                let i = counts.binary_search_by_key(k, |&(c, _)| c).ok()?;
                Some(counts[i])
            })
            .collect();
        kept.sort_unstable();
        kept.dedup();
        kept.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        kept.truncate(MAX_KEPT);
        kept.sort_unstable();
        let colors = if kept.is_empty() {
            median_cut(&mut counts, MAX_COLORS)
        } else {
            let mut rest: Vec<(u32, u64)> = counts
                .iter()
                .copied()
                .filter(|c| kept.binary_search(c).is_err())
                .collect();
            let mut colors: Vec<[u8; 3]> = kept.iter().map(|&(k, _)| unpack(k)).collect();
            colors.extend(median_cut(&mut rest, MAX_COLORS - kept.len()));
            colors
        };
        let mut palette = Palette {
            colors,
            lookup: KeyMap::default(),
            exact: false,
        };
        let indices: Vec<u8> = keys
            .par_iter()
            .map(|&k| palette.nearest(unpack(k)))
            .collect();
        palette.lookup = keys.into_iter().zip(indices).collect();
        palette
    }

    /// The entries in index order.
    pub fn colors(&self) -> &[[u8; 3]] {
        &self.colors
    }

    /// True when every colour of the source frames is an entry (indexing is lossless).
    pub fn is_exact(&self) -> bool {
        self.exact
    }

    /// The index of the entry nearest to `rgb` (squared RGB distance, ties to the lowest index).
    pub fn index_of(&self, rgb: [u8; 3]) -> u8 {
        match self.lookup.get(&pack(rgb)) {
            Some(&i) => i,
            None => self.nearest(rgb),
        }
    }

    /// Nearest entry by exhaustive search.
    fn nearest(&self, rgb: [u8; 3]) -> u8 {
        let mut best = (u32::MAX, 0u8);
        for (i, c) in self.colors.iter().enumerate() {
            let d: u32 = (0..3)
                .map(|ch| {
                    let e = i32::from(c[ch]) - i32::from(rgb[ch]);
                    (e * e) as u32
                })
                .sum();
            if d < best.0 {
                best = (d, i as u8);
            }
        }
        best.1
    }

    /// The palette indices of the pixmap's pixels, row by row.
    pub fn index_pixels(&self, pixmap: &Pixmap) -> Vec<u8> {
        let mut last: Option<(u32, u8)> = None;
        pixmap
            .data()
            .chunks_exact(4)
            .map(|px| {
                let key = pixel_key(px);
                match last {
                    Some((k, i)) if k == key => i,
                    _ => {
                        let i = match self.lookup.get(&key) {
                            Some(&i) => i,
                            None => self.nearest(unpack(key)),
                        };
                        last = Some((key, i));
                        i
                    }
                }
            })
            .collect()
    }

    /// The entries as `r, g, b, r, g, b, …` bytes (the GIF colour table).
    pub fn to_rgb_bytes(&self) -> Vec<u8> {
        self.colors.iter().flatten().copied().collect()
    }
}

/// Channel `ch` (0 = red) of a packed colour.
fn channel(key: u32, ch: usize) -> u8 {
    (key >> (16 - 8 * ch)) as u8
}

/// Median cut of the weighted colours into at most `n` representative colours.
///
/// Repeatedly splits the box with the widest channel range (ties: heavier, then earlier box) at
/// the weighted median of that channel; each box is represented by its weighted mean colour.
/// Reorders `counts` within boxes, deterministically (sorts break ties by the colour itself).
fn median_cut(counts: &mut [(u32, u64)], n: usize) -> Vec<[u8; 3]> {
    // (start, end, widest channel, its range, total weight)
    type Cell = (usize, usize, usize, u8, u64);
    let describe = |counts: &[(u32, u64)], start: usize, end: usize| -> Cell {
        let slice = &counts[start..end];
        let mut best = (0usize, 0u8);
        for ch in 0..3 {
            let lo = slice
                .iter()
                .map(|&(k, _)| channel(k, ch))
                .min()
                .unwrap_or(0);
            let hi = slice
                .iter()
                .map(|&(k, _)| channel(k, ch))
                .max()
                .unwrap_or(0);
            if hi - lo > best.1 {
                best = (ch, hi - lo);
            }
        }
        let weight = slice.iter().map(|&(_, w)| w).sum();
        (start, end, best.0, best.1, weight)
    };
    let mut cells: Vec<Cell> = vec![describe(counts, 0, counts.len())];
    while cells.len() < n {
        // max_by_key returns the last maximum; iterate reversed so ties go to the earliest cell
        let Some((pick, _)) = cells
            .iter()
            .enumerate()
            .rev()
            .filter(|(_, c)| c.3 > 0)
            .max_by_key(|(_, c)| (c.3, c.4))
        else {
            break; // every cell is a single colour
        };
        let (start, end, ch, _, weight) = cells[pick];
        let slice = &mut counts[start..end];
        slice.sort_unstable_by_key(|&(k, _)| (channel(k, ch), k));
        // first split point where the left half holds at least half the weight
        let mut acc = 0u64;
        let mut at = slice.len();
        for (i, &(_, w)) in slice.iter().enumerate() {
            acc += w;
            if 2 * acc >= weight {
                at = i + 1;
                break;
            }
        }
        let at = start + at.clamp(1, slice.len() - 1);
        cells[pick] = describe(counts, start, at);
        cells.push(describe(counts, at, end));
    }
    cells
        .iter()
        .map(|&(start, end, _, _, weight)| {
            let slice = &counts[start..end];
            let weight = weight.max(1);
            let mut rgb = [0u8; 3];
            for (ch, out) in rgb.iter_mut().enumerate() {
                let sum: u128 = slice
                    .iter()
                    .map(|&(k, w)| u128::from(channel(k, ch)) * u128::from(w))
                    .sum();
                let w = u128::from(weight);
                *out = ((sum + w / 2) / w) as u8;
            }
            rgb
        })
        .collect()
}

/// Pixel counts of every colour seen so far, fed frames in any order and any chunks: the
/// first pass of a streamed GIF ([`GifWriter`]), which needs every frame's colours before the
/// first frame is indexed. The palette depends only on the frames, not on how they were fed.
#[derive(Clone, Debug, Default)]
pub struct PaletteBuilder {
    counts: KeyMap<u64>,
    /// Colours to keep exactly should the palette be cut, packed.
    keep: Vec<u32>,
}

impl PaletteBuilder {
    /// An empty histogram.
    pub fn new() -> PaletteBuilder {
        PaletteBuilder::default()
    }

    /// Counts the pixels of `frames` (in parallel; integer sums, so order does not matter).
    pub fn add(&mut self, frames: &[Pixmap]) {
        let merged = frames
            .par_iter()
            .map(histogram)
            .reduce(KeyMap::default, merge_counts);
        self.counts = merge_counts(std::mem::take(&mut self.counts), merged);
    }

    /// Asks that `colours` be palette entries themselves, should the frames hold more than
    /// 256 colours and the palette be cut (at most [`MAX_KEPT`] of those that occur, the most
    /// frequent first): e.g. the fill colours of a run's parts, so large flat areas keep their
    /// exact colour. A palette that needs no cut holds every colour anyway.
    pub fn keep(&mut self, colours: &[[u8; 3]]) {
        self.keep.extend(colours.iter().map(|&c| pack(c)));
    }

    /// The palette of every pixel counted ([`Palette::from_frames`] of all frames fed, with
    /// the colours to keep).
    pub fn finish(self) -> Palette {
        // Sorted by colour: everything below is independent of the map's order.
        let mut counts: Vec<(u32, u64)> = self.counts.into_iter().collect();
        counts.sort_unstable();
        Palette::from_counts(counts, &self.keep)
    }
}

/// Adds the counts of `b` into `a`.
fn merge_counts(mut a: KeyMap<u64>, b: KeyMap<u64>) -> KeyMap<u64> {
    for (k, n) in b {
        *a.entry(k).or_insert(0) += n;
    }
    a
}

/// A GIF written frame by frame, in order, with a palette known in advance: frames are indexed
/// and LZW-compressed a chunk at a time in parallel, so memory stays bounded by the chunk.
/// The bytes equal [`encode_gif`]'s for the same frames.
pub struct GifWriter<W: std::io::Write> {
    encoder: Encoder<W>,
    palette: Palette,
    size: (u16, u16),
    delay: u16,
    frames: usize,
    /// Entries of the colour table as written (the palette padded to a power of two ≥ 2): the
    /// indices a frame may use, the transparent one included.
    table_len: usize,
    /// Palette indices of the last frame written, what a viewer shows after it.
    previous: Option<Vec<u8>>,
}

impl<W: std::io::Write> GifWriter<W> {
    /// Starts a `width`×`height` GIF on `out` with `palette`, `delay_centiseconds` per frame,
    /// looping forever if `looping`. Errors for a side over 65535 px or a failed write.
    pub fn new(
        out: W,
        palette: Palette,
        (w, h): (u32, u32),
        delay_centiseconds: u16,
        looping: bool,
    ) -> Result<GifWriter<W>, String> {
        let too_big = || format!("a {w}×{h} frame exceeds the GIF limit of 65535 px per side");
        let width = u16::try_from(w).map_err(|_| too_big())?;
        let height = u16::try_from(h).map_err(|_| too_big())?;
        let mut encoder =
            Encoder::new(out, width, height, &palette.to_rgb_bytes()).map_err(|e| e.to_string())?;
        if looping {
            encoder
                .set_repeat(Repeat::Infinite)
                .map_err(|e| e.to_string())?;
        }
        // as the gif crate pads the global table: 2^k ≥ max(entries, 2) entries
        let table_len = palette
            .colors()
            .len()
            .clamp(2, MAX_COLORS)
            .next_power_of_two();
        Ok(GifWriter {
            encoder,
            palette,
            size: (width, height),
            delay: delay_centiseconds,
            frames: 0,
            table_len,
            previous: None,
        })
    }

    /// Appends `frames` (the next ones in order). Errors for a frame of another size.
    pub fn write_frames(&mut self, frames: &[Pixmap]) -> Result<(), String> {
        let (width, height) = self.size;
        if let Some((i, f)) = frames
            .iter()
            .enumerate()
            .find(|(_, f)| (f.width(), f.height()) != (u32::from(width), u32::from(height)))
        {
            return Err(format!(
                "frame {} is {}×{} but frame 0 is {width}×{height}",
                self.frames + i,
                f.width(),
                f.height()
            ));
        }
        let mut indexed: Vec<Vec<u8>> = frames
            .par_iter()
            .map(|pixmap| self.palette.index_pixels(pixmap))
            .collect();
        let encoded: Vec<Frame<'static>> = (0..indexed.len())
            .into_par_iter()
            .map(|i| {
                let previous = match i {
                    0 => self.previous.as_deref(),
                    _ => Some(indexed[i - 1].as_slice()),
                };
                let mut frame = delta_frame(previous, &indexed[i], self.size, self.table_len);
                frame.delay = self.delay;
                frame.dispose = DisposalMethod::Keep;
                frame
            })
            .collect();
        for frame in &encoded {
            self.encoder
                .write_lzw_pre_encoded_frame(frame)
                .map_err(|e| e.to_string())?;
        }
        self.frames += frames.len();
        if let Some(last) = indexed.pop() {
            self.previous = Some(last);
        }
        Ok(())
    }

    /// Ends the GIF (errors when no frame was written) and returns the writer.
    pub fn finish(self) -> Result<W, String> {
        if self.frames == 0 {
            return Err("a GIF needs at least one frame".into());
        }
        self.encoder.into_inner().map_err(|e| e.to_string())
    }
}

/// The smallest rectangle `(left, top, width, height)` holding every pixel where the
/// `width`-wide images `a` and `b` (row by row, equal lengths) differ; `None` when equal.
fn changed_rect(a: &[u8], b: &[u8], width: usize) -> Option<(usize, usize, usize, usize)> {
    let rows = a.chunks_exact(width).zip(b.chunks_exact(width));
    let differ = |(ra, rb): &(&[u8], &[u8])| ra != rb;
    let top = rows.clone().position(|r| differ(&r))?;
    let bottom = a.len() / width - 1 - rows.clone().rev().position(|r| differ(&r))?;
    let (mut left, mut right) = (width, 0);
    for (ra, rb) in rows.skip(top).take(bottom + 1 - top) {
        // only the columns outside the span found so far can widen it
        if let Some(x) = (0..left).find(|&x| ra[x] != rb[x]) {
            left = x;
        }
        if let Some(x) = (right..width).rev().find(|&x| ra[x] != rb[x]) {
            right = x;
        }
    }
    Some((left, top, right + 1 - left, bottom + 1 - top))
}

/// The GIF frame that turns `previous` (the palette indices a viewer shows, `None` before the
/// first frame) into `current`, for a `w`×`h` canvas and a colour table of `table_len` entries:
/// the whole frame first; then the changed rectangle, its unchanged pixels free to be written
/// transparent when some table index is used by none of its changed pixels; a single
/// transparent pixel when nothing changed. LZW-encoded; delay and disposal are left to the
/// caller.
fn delta_frame(
    previous: Option<&[u8]>,
    current: &[u8],
    (w, h): (u16, u16),
    table_len: usize,
) -> Frame<'static> {
    let Some(previous) = previous else {
        let mut whole = Frame::from_indexed_pixels(w, h, current.to_vec(), None);
        whole.make_lzw_pre_encoded();
        return whole;
    };
    let width = usize::from(w);
    let Some((left, top, rw, rh)) = changed_rect(previous, current, width) else {
        let mut still = Frame::from_indexed_pixels(1, 1, vec![0], Some(0));
        still.make_lzw_pre_encoded();
        return still;
    };
    let rows = || {
        (top..top + rh).map(|y| {
            let span = y * width + left..y * width + left + rw;
            (&previous[span.clone()], &current[span])
        })
    };
    let mut used = [false; MAX_COLORS];
    for (p, c) in rows() {
        for (&p, &c) in p.iter().zip(c) {
            if p != c {
                used[usize::from(c)] = true;
            }
        }
    }
    let transparent = (0..table_len).find(|&i| !used[i]).map(|i| i as u8);
    let mut pixels = Vec::with_capacity(rw * rh);
    let mut free = Vec::with_capacity(rw * rh);
    for (p, c) in rows() {
        pixels.extend_from_slice(c);
        free.extend(p.iter().zip(c).map(|(p, c)| p == c));
    }
    // sides fit: the rectangle lies within the w×h canvas
    let (rw, rh) = (rw as u16, rh as u16);
    let buffer = match transparent {
        Some(t) => Cow::Owned(lzw_with_choices(&pixels, &free, t)),
        None => {
            let mut whole = Frame::from_indexed_pixels(rw, rh, pixels, None);
            whole.make_lzw_pre_encoded();
            whole.buffer
        }
    };
    Frame {
        left: left as u16,
        top: top as u16,
        width: rw,
        height: rh,
        transparent,
        buffer,
        ..Frame::default()
    }
}

/// Bits of the widest GIF LZW code.
const MAX_CODE_BITS: u32 = 12;

/// GIF LZW data (the minimum code size byte, then the packed codes, as
/// `gif::Frame::make_lzw_pre_encoded` gives) of `pixels`, where a pixel marked `free` may be
/// written as itself or as `alt` (the frame's transparent index): a greedy parse that, at a
/// free pixel, takes whichever of the two extends the current dictionary string (the kind
/// chosen at the last free pixel first, and that kind when neither does), so unchanged
/// pixels join the runs around them. (On our frames this beats writing every unchanged
/// pixel transparent, which can be larger than the whole frames, and writing none.) Codes follow the GIF rules: a clear code
/// first and whenever the 4096-entry table fills, widths from min size + 1 to 12 bits
/// growing as the decoder's table does, an end code last.
fn lzw_with_choices(pixels: &[u8], free: &[bool], alt: u8) -> Vec<u8> {
    let top = pixels.iter().fold(alt, |m, &p| m.max(p));
    let min_size = (u32::from(top) + 1)
        .max(4)
        .next_power_of_two()
        .trailing_zeros();
    let clear = 1u32 << min_size;
    // children[code * 256 + byte]: the code of string(code) + byte, 0 for none (no string
    // code is 0: codes below clear are the single pixels, which are never children)
    let mut children = vec![0u16; (1 << MAX_CODE_BITS) * 256];
    let mut added: Vec<usize> = Vec::with_capacity(1 << MAX_CODE_BITS);
    let mut out = vec![min_size as u8];
    let (mut acc, mut bits) = (0u64, 0u32);
    let mut emit = |code: u32, width: u32, out: &mut Vec<u8>| {
        acc |= u64::from(code) << bits;
        bits += width;
        while bits >= 8 {
            out.push(acc as u8);
            acc >>= 8;
            bits -= 8;
        }
    };
    // the width the decoder reads the next code with, its table holding `entries` codes
    let width_for =
        |entries: u32| (32 - entries.leading_zeros()).clamp(min_size + 1, MAX_CODE_BITS);
    let mut next = clear + 2;
    emit(clear, min_size + 1, &mut out);
    let Some((&first, rest)) = pixels.split_first() else {
        emit(clear + 1, min_size + 1, &mut out);
        if bits > 0 {
            out.push(acc as u8);
        }
        return out;
    };
    // the kind of choice last made at a free pixel (true: `alt`), tried first at the next one
    let mut kind_alt = true;
    let first = if free[0] { alt } else { first };
    let mut current = u32::from(first);
    for (&own, &is_free) in rest.iter().zip(&free[1..]) {
        let child = |byte: u8| children[current as usize * 256 + usize::from(byte)];
        let (byte, found) = if is_free {
            let (a, b) = if kind_alt { (alt, own) } else { (own, alt) };
            match (child(a), child(b)) {
                (0, 0) => (a, 0),
                (0, c) => (b, c),
                (c, _) => (a, c),
            }
        } else {
            (own, child(own))
        };
        if is_free {
            kind_alt = byte == alt && byte != own;
        }
        if found != 0 {
            current = u32::from(found);
            continue;
        }
        emit(current, width_for(next - 1), &mut out);
        if next < 1 << MAX_CODE_BITS {
            let slot = current as usize * 256 + usize::from(byte);
            children[slot] = next as u16;
            added.push(slot);
            next += 1;
        } else {
            emit(clear, MAX_CODE_BITS, &mut out);
            for slot in added.drain(..) {
                children[slot] = 0;
            }
            next = clear + 2;
        }
        current = u32::from(byte);
    }
    emit(current, width_for(next - 1), &mut out);
    emit(clear + 1, width_for(next), &mut out);
    if bits > 0 {
        out.push(acc as u8);
    }
    out
}

/// Encodes the frames as a GIF with one global palette, `delay_centiseconds` per frame,
/// looping forever if `looping`. Errors for no frames, frames of different sizes or a side
/// over 65535 px. The bytes depend only on the input.
pub fn encode_gif(
    frames: &[Pixmap],
    delay_centiseconds: u16,
    looping: bool,
) -> Result<Vec<u8>, String> {
    encode_gif_keeping(frames, delay_centiseconds, looping, &[])
}

/// [`encode_gif`] with a palette that keeps `keep` exactly should it need a cut
/// ([`PaletteBuilder::keep`]).
pub fn encode_gif_keeping(
    frames: &[Pixmap],
    delay_centiseconds: u16,
    looping: bool,
    keep: &[[u8; 3]],
) -> Result<Vec<u8>, String> {
    let first = frames.first().ok_or("a GIF needs at least one frame")?;
    let size = (first.width(), first.height());
    let mut builder = PaletteBuilder::new();
    builder.keep(keep);
    builder.add(frames);
    let palette = builder.finish();
    let mut writer = GifWriter::new(Vec::new(), palette, size, delay_centiseconds, looping)?;
    writer.write_frames(frames)?;
    writer.finish()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use tiny_skia::Color;

    /// One decoded frame's rectangle `(left, top, width, height)`, transparent index and
    /// disposal.
    pub(crate) type Header = ((u16, u16, u16, u16), Option<u8>, gif::DisposalMethod);

    /// A GIF as a viewer shows it: (width, height, repeat, the RGBA canvas after each frame,
    /// each frame's header). Composited here from the decoder's frames, independently of the
    /// encoder: a frame's opaque pixels are drawn over the canvas at its offset (transparent
    /// ones, alpha 0 in the decoder's RGBA, leave it), then its disposal applies.
    pub(crate) fn decode_full(bytes: &[u8]) -> (u16, u16, Repeat, Vec<Vec<u8>>, Vec<Header>) {
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::RGBA);
        let mut dec = opts.read_info(bytes).expect("header");
        let (w, h) = (usize::from(dec.width()), usize::from(dec.height()));
        let mut canvas = vec![0u8; 4 * w * h];
        let (mut shown, mut headers) = (Vec::new(), Vec::new());
        while let Some(f) = dec.read_next_frame().expect("frame") {
            let (l, t, fw, fh) = (
                usize::from(f.left),
                usize::from(f.top),
                usize::from(f.width),
                usize::from(f.height),
            );
            assert!(l + fw <= w && t + fh <= h, "frame inside the canvas");
            let before = canvas.clone();
            for y in 0..fh {
                for x in 0..fw {
                    let src = &f.buffer[4 * (y * fw + x)..4 * (y * fw + x) + 4];
                    if src[3] != 0 {
                        let i = 4 * ((t + y) * w + l + x);
                        canvas[i..i + 4].copy_from_slice(src);
                    }
                }
            }
            shown.push(canvas.clone());
            headers.push(((f.left, f.top, f.width, f.height), f.transparent, f.dispose));
            match f.dispose {
                gif::DisposalMethod::Background => {
                    for y in t..t + fh {
                        canvas[4 * (y * w + l)..4 * (y * w + l + fw)].fill(0);
                    }
                }
                gif::DisposalMethod::Previous => canvas = before,
                _ => {}
            }
        }
        (dec.width(), dec.height(), dec.repeat(), shown, headers)
    }

    /// Decoded GIF: (width, height, repeat, RGBA frames as shown).
    fn decode(bytes: &[u8]) -> (u16, u16, Repeat, Vec<Vec<u8>>) {
        let (w, h, repeat, shown, _) = decode_full(bytes);
        (w, h, repeat, shown)
    }

    /// The palette's colour of every pixel (composited over white, as the encoder reads it),
    /// as RGBA.
    fn palette_mapped(palette: &Palette, p: &Pixmap) -> Vec<u8> {
        p.pixels()
            .iter()
            .flat_map(|c| {
                let lift = 255 - c.alpha();
                let rgb = [c.red() + lift, c.green() + lift, c.blue() + lift];
                let [r, g, b] = palette.colors()[usize::from(palette.index_of(rgb))];
                [r, g, b, 255]
            })
            .collect()
    }

    /// The bounding box `(left, top, width, height)` of the pixels where two RGBA images of
    /// width `w` differ, by brute force; `None` when they are equal.
    fn brute_force_box(a: &[u8], b: &[u8], w: usize) -> Option<(u16, u16, u16, u16)> {
        let mut span: Option<(usize, usize, usize, usize)> = None;
        for (i, (pa, pb)) in a.chunks_exact(4).zip(b.chunks_exact(4)).enumerate() {
            if pa != pb {
                let (x, y) = (i % w, i / w);
                let s = span.get_or_insert((x, y, x, y));
                *s = (s.0.min(x), s.1.min(y), s.2.max(x), s.3.max(y));
            }
        }
        span.map(|(x0, y0, x1, y1)| {
            (
                x0 as u16,
                y0 as u16,
                (x1 + 1 - x0) as u16,
                (y1 + 1 - y0) as u16,
            )
        })
    }

    /// Encodes `frames` and checks the GIF against the palette-mapped frames: every shown
    /// canvas equals its frame pixel for pixel, the first frame is whole, each later one is
    /// the tight box of the change (1×1 and fully transparent when nothing changed), its
    /// transparent index, if any, is no colour its changed pixels need, every frame keeps
    /// its predecessor, and the global table is the palette's. Returns the headers.
    fn check_deltas(frames: &[Pixmap]) -> Vec<Header> {
        let palette = Palette::from_frames(frames);
        let bytes = encode_gif(frames, 3, true).expect("encode");
        let (w, h, _, shown, headers) = decode_full(&bytes);
        let (w, h) = (usize::from(w), usize::from(h));
        let want: Vec<Vec<u8>> = frames.iter().map(|f| palette_mapped(&palette, f)).collect();
        assert_eq!(shown.len(), frames.len());
        for (k, (got, want)) in shown.iter().zip(&want).enumerate() {
            assert!(got == want, "frame {k} as shown differs");
        }
        assert_eq!(headers[0].0, (0, 0, w as u16, h as u16));
        assert_eq!(headers[0].1, None);
        for k in 1..frames.len() {
            let (rect, transparent, dispose) = headers[k];
            assert_eq!(dispose, gif::DisposalMethod::Keep, "frame {k}");
            match brute_force_box(&want[k - 1], &want[k], w) {
                Some(b) => assert_eq!(rect, b, "frame {k}"),
                None => {
                    assert_eq!((rect.2, rect.3), (1, 1), "frame {k}");
                    assert!(transparent.is_some(), "frame {k}");
                }
            }
        }
        // the global table: the palette's colours, padded with black to a power of two
        let dec = gif::DecodeOptions::new()
            .read_info(&bytes[..])
            .expect("header");
        let mut table = palette.to_rgb_bytes();
        let n = palette.colors().len().clamp(2, 256).next_power_of_two();
        table.resize(3 * n, 0);
        assert_eq!(dec.global_palette(), Some(&table[..]));
        headers
    }

    /// A `w`×`h` white frame with an opaque `rgb` rectangle `(x, y, rw, rh)`.
    fn white_with_box(
        w: u32,
        h: u32,
        rgb: [u8; 3],
        (x, y, rw, rh): (u32, u32, u32, u32),
    ) -> Pixmap {
        let mut p = Pixmap::new(w, h).expect("size");
        p.fill(Color::WHITE);
        let data = p.data_mut();
        for yy in y..y + rh {
            for xx in x..x + rw {
                let i = 4 * (yy * w + xx) as usize;
                data[i..i + 4].copy_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
            }
        }
        p
    }

    /// The source pixels as straight RGB.
    fn rgb(p: &Pixmap) -> Vec<[u8; 3]> {
        p.pixels()
            .iter()
            .map(|c| {
                let c = c.demultiply();
                [c.red(), c.green(), c.blue()]
            })
            .collect()
    }

    fn solidish(w: u32, h: u32, seed: u8) -> Pixmap {
        let mut p = Pixmap::new(w, h).expect("size");
        p.fill(Color::from_rgba8(seed, 255 - seed, 40, 255));
        // a few stripes of other colours
        let data = p.data_mut();
        for y in 0..h {
            for x in 0..w {
                if (x + y + u32::from(seed)) % 7 == 0 {
                    let i = 4 * (y * w + x) as usize;
                    data[i..i + 4].copy_from_slice(&[seed / 2, 10, 200, 255]);
                }
            }
        }
        p
    }

    #[test]
    fn few_colours_round_trip_exactly() {
        let frames: Vec<Pixmap> = (0..5).map(|i| solidish(23, 17, 30 * i)).collect();
        let bytes = encode_gif(&frames, 4, true).expect("encode");
        let (w, h, repeat, decoded) = decode(&bytes);
        assert_eq!((w, h), (23, 17));
        assert_eq!(repeat, Repeat::Infinite);
        assert_eq!(decoded.len(), 5);
        for (src, out) in frames.iter().zip(&decoded) {
            let got: Vec<[u8; 3]> = out.chunks_exact(4).map(|c| [c[0], c[1], c[2]]).collect();
            assert!(out.chunks_exact(4).all(|c| c[3] == 255));
            assert_eq!(got, rgb(src));
        }
        // without looping there is no repeat extension (gif reports Finite(0))
        let once = encode_gif(&frames, 4, false).expect("encode");
        assert_eq!(decode(&once).2, Repeat::Finite(0));
    }

    #[test]
    fn delay_is_written() {
        let frames = vec![solidish(4, 4, 1), solidish(4, 4, 2)];
        let bytes = encode_gif(&frames, 7, false).expect("encode");
        let mut dec = gif::DecodeOptions::new()
            .read_info(&bytes[..])
            .expect("info");
        while let Some(f) = dec.read_next_frame().expect("frame") {
            assert_eq!(f.delay, 7);
        }
    }

    #[test]
    fn gradient_is_quantised_with_small_error() {
        let (w, h) = (256u32, 64u32);
        let mut p = Pixmap::new(w, h).expect("size");
        let data = p.data_mut();
        for y in 0..h {
            for x in 0..w {
                let i = 4 * (y * w + x) as usize;
                data[i..i + 4].copy_from_slice(&[x as u8, (4 * y) as u8, (x / 2 + y) as u8, 255]);
            }
        }
        let frames = vec![p];
        let palette = Palette::from_frames(&frames);
        assert!(!palette.is_exact());
        assert!(palette.colors().len() <= MAX_COLORS);
        let bytes = encode_gif(&frames, 10, false).expect("encode");
        let (_, _, _, decoded) = decode(&bytes);
        let src = rgb(&frames[0]);
        let mut err = [0u64; 3];
        for (s, d) in src.iter().zip(decoded[0].chunks_exact(4)) {
            for ch in 0..3 {
                err[ch] += u64::from(s[ch].abs_diff(d[ch]));
            }
        }
        for e in err {
            let mean = e as f64 / src.len() as f64;
            assert!(mean < 8.0, "mean abs error {mean}");
        }
    }

    /// A frame of a 256 × 64 gradient (more colours than a palette holds) and, below it, 40
    /// flat blocks of colours close to each other and to the gradient's.
    fn gradient_and_blocks() -> (Pixmap, Vec<[u8; 3]>) {
        let (w, h) = (256u32, 96u32);
        let blocks: Vec<[u8; 3]> = (0..40u8)
            .map(|i| [3 * i + 1, 100 + i, 200 - 2 * i])
            .collect();
        let mut p = Pixmap::new(w, h).expect("size");
        let data = p.data_mut();
        for y in 0..h {
            for x in 0..w {
                let i = 4 * (y * w + x) as usize;
                let rgb = if y < 64 {
                    [x as u8, (4 * y) as u8, (x / 2 + y) as u8]
                } else {
                    blocks[(x / 6).min(39) as usize]
                };
                data[i..i + 3].copy_from_slice(&rgb);
                data[i + 3] = 255;
            }
        }
        (p, blocks)
    }

    #[test]
    fn a_cut_palette_keeps_the_colours_asked_for() {
        let (frame, blocks) = gradient_and_blocks();
        let frames = vec![frame];
        let plain = Palette::from_frames(&frames);
        assert!(!plain.is_exact());
        // The median cut alone loses some of the blocks' colours ...
        let lost = blocks
            .iter()
            .filter(|b| !plain.colors().contains(b))
            .count();
        assert!(lost > 0, "the test needs a cut that merges blocks");
        // ... which kept colours are entries themselves, and decode exactly from the GIF.
        let mut builder = PaletteBuilder::new();
        // A colour that does not occur takes no entry.
        builder.keep(&[[1, 2, 3]]);
        builder.keep(&blocks);
        builder.add(&frames);
        let kept = builder.finish();
        assert!(kept.colors().len() <= MAX_COLORS);
        for b in &blocks {
            assert!(kept.colors().contains(b), "{b:?}");
        }
        assert!(!kept.colors().contains(&[1, 2, 3]));
        let bytes = encode_gif_keeping(&frames, 10, false, &blocks).expect("encode");
        let (_, _, _, decoded) = decode(&bytes);
        for (s, d) in rgb(&frames[0])
            .iter()
            .zip(decoded[0].chunks_exact(4))
            .skip(256 * 64)
        {
            assert_eq!(&d[..3], s);
        }
        // Without a cut the palette is every colour whatever is kept.
        let few = vec![solidish(20, 10, 9)];
        let mut builder = PaletteBuilder::new();
        builder.keep(&blocks);
        builder.add(&few);
        assert_eq!(
            builder.finish().colors(),
            Palette::from_frames(&few).colors()
        );
        // At most MAX_KEPT are kept, the most frequent first: the gradient's first 200 columns
        // of row 0 (one pixel each) lose to the blocks' colours (hundreds of pixels each).
        let row: Vec<[u8; 3]> = (0..200u32).map(|x| [x as u8, 0, (x / 2) as u8]).collect();
        let mut builder = PaletteBuilder::new();
        builder.keep(&row);
        builder.keep(&blocks);
        builder.add(&frames);
        let heavy = builder.finish();
        for b in &blocks {
            assert!(heavy.colors().contains(b), "{b:?}");
        }
        let from_row = row.iter().filter(|c| heavy.colors().contains(c)).count();
        assert!(from_row >= MAX_KEPT - blocks.len(), "{from_row}");
    }

    #[test]
    fn nearest_ties_go_to_the_lowest_index() {
        let counts: Vec<(u32, u64)> = (0..300u32).map(|i| (i * 3, 1)).collect();
        let palette = Palette::from_counts(counts, &[]);
        // recompute the nearest entry independently, with the tie rule
        for probe in [[0u8, 0, 0], [0, 1, 200], [7, 7, 7], [255, 255, 255]] {
            let d = |c: &[u8; 3]| -> u32 {
                (0..3)
                    .map(|k| u32::from(c[k].abs_diff(probe[k])).pow(2))
                    .sum()
            };
            let best = palette.colors().iter().map(d).min().expect("entries");
            let first = palette.colors().iter().position(|c| d(c) == best);
            assert_eq!(Some(palette.index_of(probe) as usize), first);
        }
    }

    #[test]
    fn encoding_is_deterministic() {
        let mut frames: Vec<Pixmap> = (0..5).map(|i| solidish(40, 30, 50 * i)).collect();
        // plus a many-colour frame so the median cut runs too
        let mut g = Pixmap::new(40, 30).expect("size");
        for (i, px) in g.data_mut().chunks_exact_mut(4).enumerate() {
            px.copy_from_slice(&[(i * 7) as u8, (i * 13) as u8, (i * 29) as u8, 255]);
        }
        frames.push(g);
        let a = encode_gif(&frames, 5, true).expect("encode");
        let b = encode_gif(&frames, 5, true).expect("encode");
        assert_eq!(a, b);
    }

    #[test]
    fn translucent_pixels_are_composited_over_white() {
        let mut p = Pixmap::new(2, 1).expect("size");
        // premultiplied: half-transparent black, fully transparent
        p.data_mut().copy_from_slice(&[0, 0, 0, 128, 0, 0, 0, 0]);
        let bytes = encode_gif(&[p], 1, false).expect("encode");
        let (_, _, _, decoded) = decode(&bytes);
        assert_eq!(decoded[0], vec![127, 127, 127, 255, 255, 255, 255, 255]);
    }

    #[test]
    fn streaming_in_chunks_gives_the_same_bytes() {
        let mut frames: Vec<Pixmap> = (0..7).map(|i| solidish(20, 9, 37 * i)).collect();
        let mut g = Pixmap::new(20, 9).expect("size");
        for (i, px) in g.data_mut().chunks_exact_mut(4).enumerate() {
            px.copy_from_slice(&[(i * 11) as u8, (i * 5) as u8, (i * 31) as u8, 255]);
        }
        frames.push(g);
        let whole = encode_gif(&frames, 3, true).expect("encode");
        for chunk in [1, 3, 8] {
            let mut builder = PaletteBuilder::new();
            for c in frames.chunks(chunk).rev() {
                builder.add(c);
            }
            let mut w =
                GifWriter::new(Vec::new(), builder.finish(), (20, 9), 3, true).expect("start");
            for c in frames.chunks(chunk) {
                w.write_frames(c).expect("frames");
            }
            assert_eq!(w.finish().expect("finish"), whole, "chunks of {chunk}");
        }
        let empty = GifWriter::new(Vec::new(), Palette::from_frames(&frames), (20, 9), 3, true)
            .expect("start");
        assert!(empty.finish().is_err());
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(encode_gif(&[], 1, true).is_err());
        let frames = vec![solidish(4, 4, 1), solidish(4, 5, 1)];
        let err = encode_gif(&frames, 1, true).expect_err("sizes differ");
        assert!(err.contains("frame 1"), "{err}");
        let wide = Pixmap::new(65536, 1).expect("size");
        assert!(encode_gif(&[wide], 1, true).is_err());
    }

    #[test]
    fn small_changes_none_and_all_are_tight_deltas() {
        let (w, h) = (64, 48);
        let red = [200, 30, 30];
        let frames = vec![
            white_with_box(w, h, red, (10, 10, 5, 5)),
            // a small move: the union of the two boxes changes
            white_with_box(w, h, red, (12, 11, 5, 5)),
            // nothing changes
            white_with_box(w, h, red, (12, 11, 5, 5)),
            // a single pixel at a corner
            {
                let mut p = white_with_box(w, h, red, (12, 11, 5, 5));
                p.data_mut()[4 * (64 * 48 - 1)..].copy_from_slice(&[0, 0, 255, 255]);
                p
            },
            // everything changes
            white_with_box(w, h, [0, 90, 0], (0, 0, w, h)),
            // and back to the first frame
            white_with_box(w, h, red, (10, 10, 5, 5)),
        ];
        let headers = check_deltas(&frames);
        assert_eq!(headers[1].0, (10, 10, 7, 6));
        assert_eq!(headers[3].0, (63, 47, 1, 1));
        assert_eq!(headers[4].0, (0, 0, 64, 48));
        // transparency where unchanged pixels sit inside the box
        assert!(headers[1].1.is_some());
    }

    #[test]
    fn full_palettes_choose_a_free_transparent_index_or_none() {
        // 16×16 frames holding all 256 colours once
        let colour = |i: usize| [i as u8, (255 - i) as u8, (i * 7) as u8, 255];
        let frame = |f: &dyn Fn(usize) -> usize| {
            let mut p = Pixmap::new(16, 16).expect("size");
            for (i, px) in p.data_mut().chunks_exact_mut(4).enumerate() {
                px.copy_from_slice(&colour(f(i)));
            }
            p
        };
        let frames = vec![
            frame(&|i| i),
            // every pixel changes and the changed pixels need all 256 colours: no transparency
            frame(&|i| (i + 1) % 256),
            // pixel 0 keeps its colour 1, the other 255 change to colours 3..=255, 0, 1: colour
            // 2 is the one free index, and the unchanged pixel is written with it
            frame(&|i| if i == 0 { 1 } else { (i + 2) % 256 }),
            // one pixel changes
            frame(&|i| match i {
                0 => 1,
                5 => 9,
                _ => (i + 2) % 256,
            }),
        ];
        let palette = Palette::from_frames(&frames);
        assert_eq!(palette.colors().len(), 256);
        assert!(palette.is_exact());
        let headers = check_deltas(&frames);
        assert_eq!(
            headers[1],
            ((0, 0, 16, 16), None, gif::DisposalMethod::Keep)
        );
        let two = palette.index_of([2, 253, 14]);
        assert_eq!(
            headers[2],
            ((0, 0, 16, 16), Some(two), gif::DisposalMethod::Keep)
        );
        assert_eq!(headers[3].0, (5, 0, 1, 1));
        assert!(headers[3].1.is_some());
    }

    #[test]
    fn frames_of_a_real_render_decode_exactly() {
        use crate::render::plane::{Style, Viewport, render_frames};
        use glam::DVec2;
        // a triangle pair sheared a little more each frame, wireframe and all
        let rest = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        let triangles: Vec<crate::Triangle> = vec![[0, 1, 2], [0, 2, 3]];
        let frames: Vec<Vec<DVec2>> = (0..8)
            .map(|k| {
                let s = 0.05 * (k.min(5) as f64);
                rest.iter()
                    .map(|p| DVec2::new(p.x + s * p.y, p.y))
                    .collect()
            })
            .collect();
        let refs: Vec<&[DVec2]> = frames.iter().map(Vec::as_slice).collect();
        let style = Style::default();
        let viewport = Viewport::for_frames(&refs, &[], 96, 80, style.margin);
        let pixmaps = render_frames(&refs, &triangles, None, &viewport, &style);
        let headers = check_deltas(&pixmaps);
        // frames 6 and 7 repeat frame 5
        assert_eq!((headers[6].0.2, headers[7].0.3), (1, 1));
    }

    #[test]
    fn noisy_deltas_that_fill_the_code_table_decode_exactly() {
        // pseudo-random pixels of 200 colours, then half of them changed at random: the
        // encoder's 4096-code table fills and clears many times, with free pixels throughout
        let mut state = 0x2545_f491_u32;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        let colour = |i: u32| [(i % 200) as u8, (3 * i % 251) as u8, 90, 255];
        let (w, h) = (300, 200);
        let mut frames = Vec::new();
        let mut pixels: Vec<u32> = (0..w * h).map(|_| next() % 200).collect();
        for _ in 0..3 {
            let mut p = Pixmap::new(w, h).expect("size");
            for (px, &c) in p.data_mut().chunks_exact_mut(4).zip(&pixels) {
                px.copy_from_slice(&colour(c));
            }
            frames.push(p);
            for c in pixels.iter_mut() {
                if next() % 2 == 0 {
                    *c = next() % 200;
                }
            }
        }
        let headers = check_deltas(&frames);
        // 200 colours in a 256-entry table: indices are free, so unchanged pixels are free
        assert!(headers[1].1.is_some() && headers[2].1.is_some());
    }
}
