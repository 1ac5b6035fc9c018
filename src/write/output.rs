//! Writing a run's output folder (conventions §5): `trajectory.json`, `energy.csv`,
//! `frames/frame_NNNNN.png`, `morph.gif`, `strip.png` and `strip.gif`, and on request
//! `frames/frame_NNNNN.obj` ([`ObjFrames`]): each frame as an OBJ file like the input's, and
//! `morph.html` (the viewer of [`crate::render::html`], with `Formats::html`).
//!
//! A run is drawn by a [`Scene`] of the render layer (in the plane or in space), so the files
//! of a 3D run are written by the same code and in the same way as those of a 2D run; this
//! module only turns its pictures into bytes and files.
//!
//! [`write_run`] claims its folder ([`OutDir`]: locked, files staged in a private folder and
//! renamed into place at the end, never through a planted symlink), so the folder holds
//! exactly one complete run; [`write_run_into`] writes into a folder already claimed (the CLI
//! claims before computing; demo nests two runs in one claim). Every file is written through
//! an exclusive temporary file with an unpredictable name ([`write_atomic_with`]).
//!
//! Memory stays bounded whatever the frame count: frames are rendered a chunk at a time
//! (at most [`FRAME_BUDGET_BYTES`] of pixmaps at once). When all of a run's frames fit in that
//! budget they are rendered once; otherwise in two passes: one renders the frames, writes the
//! PNGs and counts the GIF palette's colours, the other reads the PNGs back (drawing a frame
//! again only if its PNG is not exactly its pixmap) and indexes them into the GIF in order
//! ([`GifWriter`]). The files are byte-identical either way.

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use tiny_skia::Pixmap;

use crate::error::{Error, Result};
use crate::input::obj::{ObjTemplate, write_minimal_obj};
use crate::math::point::Point;
use crate::method::energy::{TERMS, TermInfo};
use crate::method::simulate::LogRow;
use crate::record::trajectory::Trajectory;
use crate::render::animation::{GifWriter, PaletteBuilder, encode_gif_keeping};
use crate::render::plane::encode_png;
use crate::render::plot::{DEFAULT_SIZE, energy_plot};
use crate::render::scene::{RenderDim, Scene};
use crate::render::vector::VectorScene;
use crate::write::formats::Formats;
use crate::write::outdir::OutDir;

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Streams a file to `path` through a temporary file in the same folder and a rename: `fill`
/// writes the contents (buffered); on any failure the temporary file is removed.
///
/// The temporary file is created exclusively (`O_EXCL`) with an unpredictable name
/// (`.NAME.XXXXXX.tmp`, mode 0666 less the umask), so a symlink planted in the folder can
/// never redirect the write; the rename replaces a symlink at `path` itself, not its target.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .permissions(fs::Permissions::from_mode(0o666))
        .tempfile_in(parent)
        .map_err(io)?;
    let mut w = BufWriter::new(tmp);
    fill(&mut w).map_err(io)?;
    let tmp = w.into_inner().map_err(|e| io(e.into_error()))?;
    tmp.as_file().sync_data().map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// `energy.csv`: `iteration,total`, one column per term of the registry
/// ([`crate::method::energy::TERMS`], in its order) that has a value in the log, then
/// `procrustes`; one row per log entry. A plane log gives
/// `iteration,total,shape,edge,area,centroid,procrustes`, a space log (whose terms have a
/// `volume`) `iteration,total,shape,edge,area,volume,centroid,procrustes`.
pub fn energy_csv(log: &[LogRow]) -> String {
    // A plane term is always a column (an empty log still gets the plane's header); a term of
    // space only is one when the log has its value.
    let columns: Vec<&TermInfo> = TERMS
        .iter()
        .filter(|t| t.plane || log.iter().any(|r| (t.value)(&r.terms).is_some()))
        .collect();
    let mut out = String::from("iteration,total");
    for t in &columns {
        out.push(',');
        out.push_str(t.column);
    }
    out.push_str(",procrustes\n");
    for r in log {
        out.push_str(&format!("{},{}", r.iteration, r.terms.total));
        for t in &columns {
            out.push_str(&format!(",{}", (t.value)(&r.terms).unwrap_or(0.0)));
        }
        out.push_str(&format!(",{}\n", r.procrustes));
    }
    out
}

/// The iterations a key run's legs start at (`params.legs[..].first_iteration` of a
/// `simulate --keys` run, docs/formats.md); `None` for any other run.
fn leg_starts(params: &serde_json::Value) -> Option<Vec<usize>> {
    params
        .get("legs")?
        .as_array()?
        .iter()
        .map(|l| l.get("first_iteration")?.as_u64().map(|i| i as usize))
        .collect()
}

/// `energy.csv` of a key run ([`energy_csv`] with a last column `leg`, from 0, of each row:
/// [`crate::method::simulate::keys::leg_of`] the legs' first iterations `starts`).
pub fn energy_csv_legs(log: &[LogRow], starts: &[usize]) -> String {
    let plain = energy_csv(log);
    let mut out = String::with_capacity(plain.len() + 4 * log.len() + 4);
    let mut lines = plain.lines();
    if let Some(header) = lines.next() {
        out.push_str(header);
        out.push_str(",leg\n");
    }
    for (line, r) in lines.zip(log) {
        out.push_str(&format!(
            "{line},{}\n",
            crate::method::simulate::keys::leg_of(starts, r.iteration)
        ));
    }
    out
}

/// What [`write_run`] wrote.
#[derive(Clone, Debug, Default)]
pub struct Written {
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
}

/// Encodes one GIF of `frames` into `path`, its palette keeping `keep` exactly
/// ([`PaletteBuilder::keep`]).
fn write_gif(path: &Path, frames: &[Pixmap], delay: u16, keep: &[[u8; 3]]) -> Result<()> {
    let bytes = encode_gif_keeping(frames, delay, true, keep).map_err(|message| Error::Encode {
        path: path.to_owned(),
        message,
    })?;
    write_atomic(path, &bytes)
}

/// Encodes one PNG into `path`.
pub fn write_png(path: &Path, pixmap: &Pixmap) -> Result<()> {
    let bytes = encode_png(pixmap).map_err(|message| Error::Encode {
        path: path.to_owned(),
        message,
    })?;
    write_atomic(path, &bytes)
}

/// Writes the energy plot of `log` ([`energy_plot`]) at [`DEFAULT_SIZE`] to `path` as a PNG.
pub fn write_energy_plot(path: &Path, log: &[LogRow]) -> Result<()> {
    let (w, h) = DEFAULT_SIZE;
    let pixmap = energy_plot(log, w, h).map_err(|message| Error::Encode {
        path: path.to_owned(),
        message,
    })?;
    write_png(path, &pixmap)
}

/// Whether and how a run's frames are also written as OBJ files, `frames/frame_NNNNN.obj`.
#[derive(Clone, Copy, Debug, Default)]
pub enum ObjFrames<'a> {
    /// No OBJ frames (any left in `frames/` by an earlier run are removed with the images).
    #[default]
    Off,
    /// Each frame as a minimal OBJ: its `v` lines, then the run's triangles as `f` lines.
    Minimal,
    /// Each frame as the input OBJ file with only its `v` lines' coordinates replaced
    /// ([`ObjTemplate::write_frame`]), so UVs, normals, groups and materials survive.
    Like(&'a ObjTemplate),
}

impl<'a> ObjFrames<'a> {
    /// Off unless `on`; like `template` when there is one, else minimal.
    pub fn new(on: bool, template: Option<&'a ObjTemplate>) -> ObjFrames<'a> {
        match (on, template) {
            (false, _) => ObjFrames::Off,
            (true, None) => ObjFrames::Minimal,
            (true, Some(t)) => ObjFrames::Like(t),
        }
    }
}

/// Writes every frame of `trajectory` as `frames_dir/frame_NNNNN.obj` (atomically, in
/// parallel), creating the folder; nothing when `obj` is [`ObjFrames::Off`]. Returns the files
/// written. Meant for a fresh folder (a claimed [`OutDir`]'s staging): frames of earlier runs
/// are removed by the commit, not here.
pub fn write_obj_frames<P: Point>(
    frames_dir: &Path,
    trajectory: &Trajectory<P>,
    obj: ObjFrames,
) -> Result<Vec<PathBuf>> {
    if matches!(obj, ObjFrames::Off) {
        return Ok(Vec::new());
    }
    fs::create_dir_all(frames_dir).map_err(|source| Error::Io {
        path: frames_dir.to_owned(),
        source,
    })?;
    let names: Vec<PathBuf> = (0..trajectory.frames.len())
        .map(|i| frames_dir.join(format!("frame_{i:05}.obj")))
        .collect();
    trajectory
        .frames
        .par_iter()
        .zip(&names)
        .map(|(frame, path)| {
            write_atomic_with(path, |w| match obj {
                ObjFrames::Like(template) => template.write_frame(w, &frame.vertices),
                _ => write_minimal_obj(w, &frame.vertices, &trajectory.triangles),
            })
        })
        .collect::<Result<Vec<()>>>()?;
    Ok(names)
}

/// The names [`write_run`] may write at the top of its folder (what its commit owns).
pub const RUN_FILES: [&str; 10] = [
    "trajectory.json",
    "energy.csv",
    "energy.png",
    "frames",
    "morph.gif",
    "strip.png",
    "strip.gif",
    "morph.svg",
    "paths.json",
    "morph.html",
];

/// The most bytes of frame pixmaps held at once while writing a run: 256 MiB (64 frames at
/// 512×512). A run whose frames all fit is rendered once, a longer one in two passes (see the module
/// docs).
pub const FRAME_BUDGET_BYTES: u64 = 256 << 20;

/// Writes the output folder of conventions §5 for a finished run: always `trajectory.json` (and
/// `energy.csv` when a log is given), then the pictures of `formats` ([`Formats`]: PNG frames,
/// `strip.png` and with a log `energy.png`; `morph.gif` and `strip.gif`), drawn by `scene` (build it with
/// [`Scene::new`], in the plane or in space). Claims `dir`
/// ([`OutDir`]), so the folder ends holding exactly this run's files.
pub fn write_run<D: RenderDim>(
    dir: &Path,
    scene: &Scene<D>,
    log: Option<&[LogRow]>,
    formats: Formats,
) -> Result<Written> {
    write_run_with(dir, scene, log, formats, ObjFrames::Off)
}

/// [`write_run`], and with `obj` the frames as OBJ files too ([`write_obj_frames`]; written
/// whatever the `formats`).
pub fn write_run_with<D: RenderDim>(
    dir: &Path,
    scene: &Scene<D>,
    log: Option<&[LogRow]>,
    formats: Formats,
    obj: ObjFrames,
) -> Result<Written> {
    let out = OutDir::claim(dir)?;
    let staged = write_run_into(out.staging(), scene, log, formats, obj)?;
    let written = staged.moved(out.staging(), dir);
    out.commit(&RUN_FILES)?;
    Ok(written)
}

impl Written {
    /// The same files with the folder `from` replaced by `to` (staging to the final folder).
    pub fn moved(self, from: &Path, to: &Path) -> Written {
        let files = self
            .files
            .into_iter()
            .map(|p| match p.strip_prefix(from) {
                Ok(rel) => to.join(rel),
                Err(_) => p,
            })
            .collect();
        Written { files }
    }
}

/// The files of [`write_run_with`] written straight into `dir`, a fresh folder (a claimed
/// [`OutDir`]'s staging, or a sub-folder of it); creates `dir`. Returns the paths under `dir`.
pub fn write_run_into<D: RenderDim>(
    dir: &Path,
    scene: &Scene<D>,
    log: Option<&[LogRow]>,
    formats: Formats,
    obj: ObjFrames,
) -> Result<Written> {
    write_run_budget(dir, scene, log, formats, obj, FRAME_BUDGET_BYTES)
}

/// [`write_run_into`] holding at most `budget` bytes of frames at once.
fn write_run_budget<D: RenderDim>(
    dir: &Path,
    scene: &Scene<D>,
    log: Option<&[LogRow]>,
    formats: Formats,
    obj: ObjFrames,
    budget: u64,
) -> Result<Written> {
    let mut written = Written::default();
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| Error::Io { path, source }
    };
    fs::create_dir_all(dir).map_err(io(dir))?;
    let path = dir.join("trajectory.json");
    write_atomic_with(&path, |w| {
        serde_json::to_writer(&mut *w, scene.trajectory())?;
        w.write_all(b"\n")
    })?;
    written.files.push(path);
    if let Some(log) = log {
        let path = dir.join("energy.csv");
        let csv = match leg_starts(&scene.trajectory().params) {
            Some(starts) => energy_csv_legs(log, &starts),
            None => energy_csv(log),
        };
        write_atomic(&path, csv.as_bytes())?;
        written.files.push(path);
        if formats.png {
            let path = dir.join("energy.png");
            write_energy_plot(&path, log)?;
            written.files.push(path);
        }
    }
    let frames_dir = dir.join("frames");
    let objs = write_obj_frames(&frames_dir, scene.trajectory(), obj)?;
    written.files.extend(objs);
    if formats.html {
        let path = dir.join("morph.html");
        write_atomic(&path, run_page(scene, log).as_bytes())?;
        written.files.push(path);
    }
    if formats.raster() {
        if formats.png {
            fs::create_dir_all(&frames_dir).map_err(io(&frames_dir))?;
        }
        let names = write_frames_and_gif(dir, scene, budget, formats)?;
        written.files.extend(names);
        let strip_image = scene.strip().map_err(|message| Error::Encode {
            path: dir.join("strip.png"),
            message,
        })?;
        if formats.png {
            let path = dir.join("strip.png");
            write_png(&path, &strip_image)?;
            written.files.push(path);
        }
        if formats.gif {
            let path = dir.join("strip.gif");
            write_gif(
                &path,
                std::slice::from_ref(&strip_image),
                scene.options().delay_centiseconds(),
                &scene.fill_colours(),
            )?;
            written.files.push(path);
        }
    }
    if formats.svg {
        written.files.extend(write_vector(dir, scene)?);
    }
    Ok(written)
}

/// The title of a run's page: its command, its input (a built-in example's name or a file's)
/// and, for an interpolation, its function.
pub fn run_title<P>(trajectory: &Trajectory<P>) -> String {
    let interp = trajectory.params.get("interp").and_then(|v| v.as_str());
    let mut title = format!("morph {}", trajectory.command);
    if let Some(input) = input_name(trajectory) {
        title.push(' ');
        title.push_str(&input);
    }
    if let Some(interp) = interp {
        title.push_str(&format!(" ({interp})"));
    }
    title
}

/// The name of a run's input as its parameters record it: a built-in example's name or the
/// last component of an input file's path; for a key run (`"keys": [...]`), the key set's
/// name or the poses' file names joined by commas.
pub fn input_name<P>(trajectory: &Trajectory<P>) -> Option<String> {
    let last = |name: &str| {
        Path::new(name)
            .file_name()
            .map_or(name.to_owned(), |n| n.to_string_lossy().into_owned())
    };
    let input = trajectory.params.get("input").and_then(|i| i.as_object())?;
    input
        .values()
        .find_map(|v| v.as_str())
        .map(last)
        .or_else(|| {
            let names: Vec<String> = input
                .get("keys")?
                .as_array()?
                .iter()
                .filter_map(|v| v.as_str().map(last))
                .collect();
            (!names.is_empty()).then(|| names.join(", "))
        })
}

/// `morph.html` of a run ([`crate::render::html::viewer`]): one panel, with energy curves from
/// `log`, or without a log from the energies its frames carry (a re-rendered simulation).
pub fn run_page<D: RenderDim>(scene: &Scene<D>, log: Option<&[LogRow]>) -> String {
    let trajectory = scene.trajectory();
    let from_frames;
    let log = match log {
        Some(log) => log,
        None => {
            from_frames = crate::render::html::frame_energies(trajectory);
            &from_frames
        }
    };
    let panel = D::html_panel(scene).with_energy(log);
    crate::render::html::viewer(&run_title(trajectory), &[panel], scene.options().fps)
}

/// Writes the vector outputs of a plane run into `dir` ([`VectorScene`]):
/// `frames/frame_NNNNN.svg` (in parallel), `morph.svg` and `paths.json`; returns their paths in
/// that order. A run in space is refused (an error naming `format`: SVG output is 2D only).
pub fn write_vector<D: RenderDim>(dir: &Path, scene: &Scene<D>) -> Result<Vec<PathBuf>> {
    let vector = VectorScene::new(scene).map_err(|reason| Error::option("format", reason))?;
    let frames_dir = dir.join("frames");
    fs::create_dir_all(&frames_dir).map_err(|source| Error::Io {
        path: frames_dir.clone(),
        source,
    })?;
    let mut names: Vec<PathBuf> = (0..vector.frame_count())
        .map(|i| frames_dir.join(format!("frame_{i:05}.svg")))
        .collect();
    names
        .par_iter()
        .enumerate()
        .map(|(i, path)| write_atomic(path, vector.frame_svg(i).as_bytes()))
        .collect::<Result<Vec<()>>>()?;
    let morph = dir.join("morph.svg");
    write_atomic(&morph, vector.morph_svg().as_bytes())?;
    let paths = dir.join("paths.json");
    write_atomic(&paths, vector.paths_json().as_bytes())?;
    names.extend([morph, paths]);
    Ok(names)
}

/// The frames `range` for the GIF's second pass: read back from the PNGs just written (exact
/// for the opaque frames we draw, and cheaper than drawing), or drawn again when a PNG cannot
/// be read or holds a translucent pixel (premultiplying those again would not round-trip).
fn staged_or_rendered<D: RenderDim>(
    scene: &Scene<D>,
    names: &[PathBuf],
    range: std::ops::Range<usize>,
) -> Vec<Pixmap> {
    let read: Option<Vec<Pixmap>> = names[range.clone()]
        .par_iter()
        .map(|path| {
            Pixmap::load_png(path)
                .ok()
                .filter(|p| p.pixels().iter().all(|c| c.alpha() == 255))
        })
        .collect();
    read.unwrap_or_else(|| scene.frames_range(range))
}

/// Writes `dir/frames/frame_NNNNN.png` (with `formats.png`) and `dir/morph.gif` (with
/// `formats.gif`), holding at most `budget` bytes of frames at once (at least one frame);
/// returns the PNGs' paths then the GIF's.
fn write_frames_and_gif<D: RenderDim>(
    dir: &Path,
    scene: &Scene<D>,
    budget: u64,
    formats: Formats,
) -> Result<Vec<PathBuf>> {
    let count = scene.frame_count();
    let gif_path = dir.join("morph.gif");
    if count == 0 {
        return Err(Error::Encode {
            path: gif_path,
            message: "a GIF needs at least one frame".into(),
        });
    }
    let (w, h) = scene.size();
    // The colour bar widens a frame by well under its own width: count it as double.
    let bar = if scene.distortion_scale().is_some() {
        2
    } else {
        1
    };
    let frame_bytes = (4 * u64::from(w) * u64::from(h) * bar).max(1);
    let fits = (budget / frame_bytes).max(1);
    let names: Vec<PathBuf> = (0..count)
        .map(|i| dir.join("frames").join(format!("frame_{i:05}.png")))
        .collect();
    let write_pngs = |start: usize, pixmaps: &[Pixmap]| -> Result<()> {
        if !formats.png {
            return Ok(());
        }
        pixmaps
            .par_iter()
            .zip(&names[start..start + pixmaps.len()])
            .map(|(p, path)| write_png(path, p))
            .collect::<Result<Vec<()>>>()
            .map(|_| ())
    };
    let delay = scene.options().delay_centiseconds();
    // The parts' fill colours stay exact in the GIF's palette.
    let keep = scene.fill_colours();
    let encode = |message: String| Error::Encode {
        path: gif_path.clone(),
        message,
    };
    if count as u64 <= fits {
        // Everything fits: render once.
        let pixmaps = scene.frames_range(0..count);
        write_pngs(0, &pixmaps)?;
        if formats.gif {
            let bytes = encode_gif_keeping(&pixmaps, delay, true, &keep).map_err(encode)?;
            write_atomic(&gif_path, &bytes)?;
        }
    } else if !formats.gif {
        // PNGs only: a chunk at a time, no palette.
        let chunk = (4 * rayon::current_num_threads() as u64).clamp(1, fits) as usize;
        for start in (0..count).step_by(chunk) {
            let pixmaps = scene.frames_range(start..(start + chunk).min(count));
            write_pngs(start, &pixmaps)?;
        }
    } else {
        // A few frames per core, within the budget.
        let chunk = (4 * rayon::current_num_threads() as u64).clamp(1, fits) as usize;
        let ranges: Vec<std::ops::Range<usize>> = (0..count)
            .step_by(chunk)
            .map(|s| s..(s + chunk).min(count))
            .collect();
        let mut palette = PaletteBuilder::new();
        palette.keep(&keep);
        let mut size = (0, 0);
        for range in &ranges {
            let pixmaps = scene.frames_range(range.clone());
            if let Some(p) = pixmaps.first() {
                size = (p.width(), p.height());
            }
            palette.add(&pixmaps);
            write_pngs(range.start, &pixmaps)?;
        }
        let palette = palette.finish();
        let mut failure = None;
        let written = write_atomic_with(&gif_path, |out| {
            let run = || -> std::result::Result<(), String> {
                let mut gif = GifWriter::new(&mut *out, palette, size, delay, true)?;
                for range in &ranges {
                    gif.write_frames(&staged_or_rendered(scene, &names, range.clone()))?;
                }
                gif.finish().map(|_| ())
            };
            run().map_err(|message| {
                failure = Some(message);
                std::io::Error::other("GIF encoding failed")
            })
        });
        if let Some(message) = failure {
            return Err(encode(message));
        }
        written?;
    }
    let mut files = if formats.png { names } else { Vec::new() };
    if formats.gif {
        files.push(gif_path);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dim::Plane;
    use crate::render::scene::{RenderOptions, strip_indices};

    #[test]
    fn strip_indices_spread_evenly_with_both_ends() {
        assert_eq!(strip_indices(60, 8), vec![0, 8, 17, 25, 34, 42, 51, 59]);
        assert_eq!(strip_indices(3, 8), vec![0, 1, 2]);
        assert_eq!(strip_indices(10, 1), vec![9]);
        assert_eq!(strip_indices(0, 4), Vec::<usize>::new());
        for (len, count) in [(61, 7), (100, 2), (9, 9)] {
            let s = strip_indices(len, count);
            assert_eq!((s[0], s[s.len() - 1], s.len()), (0, len - 1, count));
            assert!(s.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn csv_has_a_header_and_a_row_per_entry() {
        let row = LogRow {
            iteration: 3,
            terms: crate::record::terms::Terms {
                total: 1.5,
                shape: 1.0,
                edge: 0.5,
                area: 0.0,
                centroid: 0.0,
                volume: None,
            },
            procrustes: 0.25,
        };
        let csv = energy_csv(&[
            row,
            LogRow {
                iteration: 4,
                ..row
            },
        ]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines,
            [
                "iteration,total,shape,edge,area,centroid,procrustes",
                "3,1.5,1,0.5,0,0,0.25",
                "4,1.5,1,0.5,0,0,0.25"
            ]
        );
        // A 3D log has a volume column.
        let row3 = LogRow {
            terms: crate::record::terms::Terms {
                volume: Some(0.125),
                ..row.terms
            },
            ..row
        };
        let csv = energy_csv(&[row3]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines,
            [
                "iteration,total,shape,edge,area,volume,centroid,procrustes",
                "3,1.5,1,0.5,0,0.125,0,0.25"
            ]
        );
    }

    /// bar-bend-90 interpolated over `frames` frames.
    fn small_run(frames: usize) -> Trajectory {
        crate::method::interpolate::example_run("bar-bend-90", frames)
    }

    fn small_render() -> RenderOptions {
        RenderOptions {
            width: 64,
            height: 48,
            strip_frames: 3,
            strip_height: 20,
            ..RenderOptions::default()
        }
    }

    /// Every file under `dir` with its bytes, by relative path, sorted.
    fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![dir.to_owned()];
        while let Some(d) = stack.pop() {
            for entry in fs::read_dir(&d).expect("read").flatten() {
                let path = entry.path();
                if path.is_dir() {
                    stack.push(path);
                } else {
                    let rel = path
                        .strip_prefix(dir)
                        .expect("under")
                        .to_string_lossy()
                        .into();
                    out.push((rel, fs::read(&path).expect("read")));
                }
            }
        }
        out.sort();
        out
    }

    #[test]
    fn streamed_frames_equal_the_one_pass_files_and_the_pixmaps() {
        let trajectory = small_run(11);
        let render = small_render();
        let scene = Scene::<Plane>::new(&trajectory, &render);
        let root = tempfile::tempdir().expect("temp");
        let (one, streamed) = (root.path().join("one"), root.path().join("streamed"));
        write_run_budget(
            &one,
            &scene,
            None,
            Formats::DEFAULT,
            ObjFrames::Off,
            u64::MAX,
        )
        .expect("one pass");
        // a budget of one frame: chunks of one, two passes
        write_run_budget(&streamed, &scene, None, Formats::DEFAULT, ObjFrames::Off, 1)
            .expect("streamed");
        let files = contents(&one);
        assert_eq!(files, contents(&streamed));
        assert!(files.iter().any(|(n, _)| n == "morph.gif"));

        // Independent check: decode the GIF and the PNGs and compare with the pixmaps.
        let pixmaps = scene.frames();
        let palette = crate::render::animation::Palette::from_frames(&pixmaps);
        let gif = fs::read(streamed.join("morph.gif")).expect("gif");
        // what a viewer shows, composited independently of the encoder
        let (_, _, _, screens, _) = crate::render::animation::tests::decode_full(&gif);
        assert_eq!(screens.len(), 11);
        for (k, shown) in screens.iter().enumerate() {
            let want: Vec<u8> = pixmaps[k]
                .pixels()
                .iter()
                .flat_map(|p| {
                    // composited over white, as the GIF is (exact in premultiplied integers),
                    // then the palette's entry for it (anti-aliasing makes over 256 colours)
                    let lift = 255 - p.alpha();
                    let rgb = [p.red() + lift, p.green() + lift, p.blue() + lift];
                    let [r, g, b] = palette.colors()[usize::from(palette.index_of(rgb))];
                    [r, g, b, 255]
                })
                .collect();
            assert_eq!(*shown, want, "GIF frame {k} as shown");
            let png =
                Pixmap::load_png(streamed.join(format!("frames/frame_{k:05}.png"))).expect("png");
            assert_eq!(png.data(), pixmaps[k].data(), "PNG {k}");
        }
    }

    #[test]
    fn a_failed_write_leaves_no_file_and_no_temporary() {
        let root = tempfile::tempdir().expect("temp");
        let path = root.path().join("out.txt");
        let err = write_atomic_with(&path, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("disk full"))
        })
        .expect_err("fails");
        assert!(err.to_string().contains("disk full"), "{err}");
        assert_eq!(fs::read_dir(root.path()).expect("read").count(), 0);
    }

    #[test]
    fn planted_symlinks_never_redirect_a_write() {
        use std::os::unix::fs::symlink;
        let root = tempfile::tempdir().expect("temp");
        let dir = root.path().join("shared");
        fs::create_dir(&dir).expect("mkdir");
        let victim = root.path().join("victim.txt");
        fs::write(&victim, "precious").expect("write");
        // at the old predictable temporary name, and at the destination itself
        symlink(
            &victim,
            dir.join(format!(".a.txt.tmp-{}", std::process::id())),
        )
        .expect("ln");
        symlink(&victim, dir.join("a.txt")).expect("ln");
        write_atomic(&dir.join("a.txt"), b"mine").expect("written");
        assert_eq!(fs::read(&victim).expect("victim"), b"precious");
        let meta = fs::symlink_metadata(dir.join("a.txt")).expect("a.txt");
        assert!(meta.file_type().is_file());
        assert_eq!(fs::read(dir.join("a.txt")).expect("a"), b"mine");
    }

    #[test]
    fn a_run_folder_holds_exactly_the_last_run() {
        let trajectory = small_run(5);
        let render = small_render();
        let scene = Scene::<Plane>::new(&trajectory, &render);
        let root = tempfile::tempdir().expect("temp");
        let dir = root.path().join("run");
        let longer = small_run(9);
        write_run(
            &dir,
            &Scene::<Plane>::new(&longer, &render),
            None,
            Formats::DEFAULT,
        )
        .expect("first");
        fs::write(dir.join("frames/mine.txt"), "foreign").expect("write");
        let written = write_run(&dir, &scene, None, Formats::NONE).expect("second");
        assert_eq!(written.files, [dir.join("trajectory.json")]);
        let mut names: Vec<String> = contents(&dir).into_iter().map(|(n, _)| n).collect();
        names.retain(|n| n != crate::write::outdir::LOCK);
        assert_eq!(names, ["frames/mine.txt", "trajectory.json"]);
    }

    #[test]
    fn frame_counts_are_checked_against_the_pixel_budget() {
        let o = RenderOptions::default();
        let most = (RenderOptions::MAX_RUN_PIXELS / (512 * 512)) as usize;
        assert_eq!(most, 15_258);
        assert!(o.check_frames(most).is_ok());
        let err = o.check_frames(most + 1).expect_err("over");
        assert!(
            err.is_bad_input() && err.to_string().contains("frames"),
            "{err}"
        );
        assert!(o.check_frames(usize::MAX).is_err());
    }

    #[test]
    fn delay_follows_fps() {
        let o = RenderOptions {
            fps: 25.0,
            ..RenderOptions::default()
        };
        assert_eq!(o.delay_centiseconds(), 4);
        assert_eq!(RenderOptions { fps: 100.0, ..o }.delay_centiseconds(), 2);
        assert!(RenderOptions { fps: 0.0, ..o }.validate().is_err());
    }

    #[test]
    fn writes_a_png() {
        let dir = std::env::temp_dir().join(format!("shapemorph-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("energy.png");
        write_energy_plot(&path, &crate::render::plot::tests::decay(true)).expect("write");
        let bytes = std::fs::read(&path).expect("read");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        if let Ok(out) = std::env::var("SHAPEMORPH_PLOT_OUT") {
            std::fs::copy(&path, out).expect("copy");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
