//! `morph`: the command-line face of shapemorph. It parses arguments and calls the library;
//! everything it does is available from Rust too.

// The `///` comments of the argument structs are clap's `--help` text, where `<name>` and
// `[default: …]` are literal, not HTML or links.
#![allow(rustdoc::invalid_html_tags, rustdoc::broken_intra_doc_links)]

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{ArgMatches, Args, CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use shapemorph::Point;
use shapemorph::input::prepare::{self, AnyPair, PrepareOptions, Source};
use shapemorph::input::{builtin, builtin3};
use shapemorph::mesh::tetrise::TetMode;
use shapemorph::method::energy::Weights;
use shapemorph::method::energy3::Weights3;
use shapemorph::method::interpolate::{
    Constraint, ErrorKind, Interp, InterpolateOptions, interpolate,
};
use shapemorph::method::interpolate3::{InterpolateOptions3, interpolate3};
use shapemorph::method::simulate::{SimulateOptions, simulate};
use shapemorph::method::simulate3::{SimulateOptions3, simulate3};
use shapemorph::method::stepper::StepperKind;
use shapemorph::record::frames::FrameSpacing;
use shapemorph::render::distortion::Measure;
use shapemorph::render::plane::Style;
use shapemorph::render::space::Camera;
use shapemorph::workflow::compare::{
    COMPARE_FILES, Row, Row3, write_compare_into, write_compare3_into,
};
use shapemorph::write::outdir::{OutDir, safe_name};
use shapemorph::write::output::Film;
use shapemorph::write::output::{
    ObjFrames, RUN_FILES, RenderOptions, Scene, Scene3, write_atomic, write_run_into,
};
use shapemorph::{Error, Pair, Summary, Trajectory};

#[derive(Parser)]
#[command(
    name = "morph",
    version,
    about = "Morph one 2D shape into another and show the result"
)]
#[command(
    after_help = "Examples:\n  morph demo\n  morph simulate --example bar-bend-180\n  morph simulate --input my-pair.json --stepper gd --step 0.02 --w-area 5\n  morph examples --write pairs/"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Print nothing but errors (and no progress bar).
    #[arg(long, global = true)]
    quiet: bool,
    /// Print a machine-readable summary as JSON on stdout instead of the human one.
    #[arg(long, global = true)]
    json: bool,
    /// Read the command's flags from a TOML run file (keys are the flags' long names, e.g.
    /// `step = 0.1`); flags given on the command line override it.
    #[arg(long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,
}

/// What a command prints besides errors: the human lines, JSON, or nothing.
#[derive(Clone, Copy)]
struct Voice {
    quiet: bool,
    json: bool,
}

impl Voice {
    /// Prints a human line unless `--quiet` or `--json`.
    fn say(&self, line: impl std::fmt::Display) {
        if !self.quiet && !self.json {
            emit(format_args!("{line}"));
        }
    }

    /// Prints a warning on stderr unless `--quiet` (with `--json` too: stdout stays JSON).
    fn warn(&self, line: impl std::fmt::Display) {
        if !self.quiet {
            complain(format_args!("morph: warning: {line}"));
        }
    }

    /// Prints `value` as JSON when `--json` was given.
    fn report(&self, value: &impl serde::Serialize) -> anyhow::Result<()> {
        if self.json {
            emit(format_args!("{}", serde_json::to_string_pretty(value)?));
        }
        Ok(())
    }

    /// A progress bar of `len` steps, hidden unless stderr is a terminal and the user wants it.
    fn progress(&self, len: u64) -> ProgressBar {
        if self.quiet || self.json {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(len)
        }
    }
}

/// The first failure to write to stdout, if any: after it nothing more is printed, and
/// [`main`] ends quietly (a closed pipe, as `morph examples | head -1` makes) or with exit 1.
static STDOUT_FAILURE: std::sync::OnceLock<std::io::Error> = std::sync::OnceLock::new();

/// Writes one line to stdout without ever panicking (`println!` panics on a closed pipe or a
/// full disk); the first failure is kept in [`STDOUT_FAILURE`] and silences what follows.
fn emit(line: std::fmt::Arguments) {
    use std::io::Write;
    if STDOUT_FAILURE.get().is_some() {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}").and_then(|()| out.flush()) {
        let _ = STDOUT_FAILURE.set(e);
    }
}

/// Writes one line to stderr, ignoring failure (there is nowhere left to report it).
fn complain(line: std::fmt::Arguments) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

#[derive(Subcommand)]
enum Command {
    /// Figure 1 of the report: the 180° bar simulated with the shape term alone (stalls) and
    /// with all four terms (reaches the target), written to out/demo/.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Shape-matching + gradient-descent simulation (conventions §4).
    #[command(
        after_help = "Examples:\n  morph simulate --example bar-bend-300\n  morph simulate --example figure-arm --stepper momentum --step 0.01 --momentum 0.9\n  morph simulate --input pair.json --w-shape 1 --w-edge 0 --w-area 0 --w-centroid 0   # the report's top row\n  morph simulate --example disk-squash --no-write   # print the summary only"
    )]
    Simulate(SimulateArgs),
    /// Affine-map interpolation: per-triangle maps blended linearly, by polar decomposition or
    /// exponentially, solved globally for every frame (conventions §2).
    #[command(
        after_help = "Examples:\n  morph interpolate --example bar-bend-300 --interp exp\n  morph interpolate --input pair.json --interp polar --error symmetric --pin 0\n  morph interpolate --example square-rotate-150 --turns 1   # go the long way round"
    )]
    Interpolate(InterpolateArgs),
    /// One strip per method stacked in one picture (compare.png), all rows moving together
    /// (compare.gif), and legend.txt.
    #[command(
        after_help = "Examples:\n  morph compare --example bar-bend-300 --methods linear,polar,exp,simulate\n  morph compare --input pair.json --methods polar,exp --error symmetric"
    )]
    Compare(CompareArgs),
    /// Build the pair file from outlines, SVG or OBJ files (or any input), and a picture of
    /// both triangulated shapes side by side: pair.json and prepare.png.
    #[command(
        after_help = "Examples:\n  morph prepare --source examples/svg/star.svg --target examples/svg/blob.svg\n  morph prepare --input outlines.json --refine 3 --out pairs/"
    )]
    Prepare {
        #[command(flatten)]
        input: InputArgs,
        /// Output folder [default: out/<name>-prepare].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Re-render a finished run (frames, morph.gif, strip.png) from its trajectory.json, at
    /// another size, frame rate or strip length, without recomputing it.
    #[command(
        after_help = "Examples:\n  morph render out/bar-bend-180-simulate/trajectory.json --out out/bigger --size 1024x1024\n  morph render run/trajectory.json --out run-strip --strip-frames 12 --no-wireframe"
    )]
    Render {
        /// The trajectory.json of a finished run.
        trajectory: PathBuf,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        render: RenderArgs,
    },
    /// Print the run file (TOML) of a finished run, from its trajectory.json: every flag the
    /// run used, so `morph <command> --config FILE` repeats it to the byte.
    #[command(
        after_help = "Examples:\n  morph config out/bar-bend-180-simulate/trajectory.json > run.toml\n  morph simulate --config run.toml --out out/again\n  morph simulate --config run.toml --step 0.1 --out out/faster   # flags override the file"
    )]
    Config {
        /// The trajectory.json of a finished run.
        trajectory: PathBuf,
    },
    /// List the built-in pairs, or write them as pair files.
    Examples {
        /// Write every built-in pair to DIR/<name>.json.
        #[arg(long, value_name = "DIR")]
        write: Option<PathBuf>,
    },
    /// Parameter sweep of the simulator: every combination of the value lists, runs in
    /// parallel; writes sweep.csv, sweep.json, sweep.md (best first) and sweep.png.
    #[command(
        after_help = "Lists: 0.02,0.05,0.1   ranges: a:b:N (N values from a to b)   a:b:logN (geometric)\nRuns are numbered with the stepper slowest and --w-centroid fastest; --shard I/N (I from 1)\nruns those with run mod N = I - 1.\n\nExamples:\n  morph sweep --example bar-bend-180 --step 0.01:0.2:log5 --w-area 0,1,10\n  morph sweep --example figure-arm --stepper gd,momentum --step 0.005,0.01 --max-iters 5000\n  morph sweep --input pair.json --step 0.02,0.05 --shard $SLURM_ARRAY_TASK_ID/8 --out run/shard-$SLURM_ARRAY_TASK_ID\n  morph sweep merge run/shard-* --out run/all"
    )]
    Sweep(SweepArgs),
}

/// Where the pair comes from.
#[derive(Args)]
struct InputArgs {
    /// A pair file (JSON: source, target, triangles) or an outline pair (JSON:
    /// source_outline, target_outline).
    #[arg(long, value_name = "FILE", required_unless_present_any = ["example", "source"], conflicts_with_all = ["example", "source"])]
    input: Option<PathBuf>,
    /// A built-in pair (see `morph examples`).
    #[arg(long, value_name = "NAME", conflicts_with = "source")]
    example: Option<String>,
    /// The source shape: an .svg (every filled element, holes by the fill rule) or an .obj
    /// mesh; with --target.
    #[arg(long, value_name = "FILE", requires = "target")]
    source: Option<PathBuf>,
    /// The target shape, of the same kind as --source.
    #[arg(long, value_name = "FILE", requires = "source")]
    target: Option<PathBuf>,
    /// Exactly N samples on every SVG ring (outer rings and holes alike); default: as many as
    /// --tolerance needs, corners always included.
    #[arg(long, value_name = "N")]
    points: Option<usize>,
    /// Largest distance of a sampled SVG outline from the true curve, as a fraction of the
    /// shape's bounding-box diagonal.
    #[arg(long, value_name = "F", default_value_t = shapemorph::input::sample::DEFAULT_TOLERANCE)]
    tolerance: f64,
    /// How SVG outlines are put in correspondence: `placed` compares them as drawn (no
    /// rotation, so upright shapes stay upright); `rotation` allows any rotation (least
    /// Procrustes distance).
    #[arg(long = "match", value_name = "MODE", value_enum, default_value_t = MatchArg::Placed)]
    match_mode: MatchArg,
    /// Source path node I corresponds to target path node J (0-based, in drawing order of the
    /// first outline of each SVG; a node is a segment end point, node 0 the subpath start).
    #[arg(long, value_name = "I,J", value_parser = parse_start)]
    start: Option<(usize, usize)>,
    /// Vertices of the compatible mesh built for outline and SVG inputs (boundary included; a
    /// dense outline can force more). Interior Steiner vertices give it good triangles in
    /// both shapes.
    #[arg(long, value_name = "N", default_value_t = PrepareOptions::DEFAULT_VERTICES)]
    vertices: usize,
    /// Split every triangle of the compatible mesh into four, K times, after meshing.
    #[arg(long, value_name = "K", default_value_t = PrepareOptions::DEFAULT_REFINE)]
    refine: u32,
    /// Read only the SVG element with this id, with all of its subpaths (default: every filled
    /// element).
    #[arg(long, value_name = "ID")]
    path_id: Option<String>,
}

impl InputArgs {
    fn prepare_options(&self) -> PrepareOptions {
        PrepareOptions {
            points: self.points,
            tolerance: self.tolerance,
            match_mode: match self.match_mode {
                MatchArg::Placed => shapemorph::input::correspond::MatchMode::Placed,
                MatchArg::Rotation => shapemorph::input::correspond::MatchMode::Rotation,
            },
            start: self.start,
            vertices: self.vertices,
            refine: self.refine,
            path_id: self.path_id.clone(),
        }
    }
}

/// How SVG outlines are put in correspondence.
#[derive(Clone, Copy, ValueEnum)]
enum MatchArg {
    /// As placed: translation and scale allowed, rotation not.
    Placed,
    /// Any rotation: least Procrustes distance.
    Rotation,
}

/// Parses `--start I,J`.
fn parse_start(text: &str) -> std::result::Result<(usize, usize), String> {
    let (i, j) = text
        .split_once(',')
        .ok_or_else(|| format!("expected I,J (two node numbers), got '{text}'"))?;
    let num = |s: &str| {
        s.trim()
            .parse::<usize>()
            .map_err(|_| format!("'{s}' is not a node number (0, 1, 2, ...)"))
    };
    Ok((num(i)?, num(j)?))
}

#[derive(Clone, Copy, ValueEnum)]
enum StepperArg {
    /// Accelerated descent that never lets the energy rise: momentum restarts and the step
    /// backs off when it would, and grows while it falls.
    Adaptive,
    /// Fixed-step gradient descent X ← X − δ∇E (the report's algorithm).
    Gd,
    /// Heavy ball: v ← μv − δ∇E, X ← X + v.
    Momentum,
}

#[derive(Clone, Copy, ValueEnum)]
enum SpacingArg {
    /// Evenly along the cumulative RMS vertex displacement (constant apparent speed).
    Displacement,
    /// Evenly spaced iterations.
    Iterations,
}

#[derive(Args)]
#[command(allow_negative_numbers = true)]
struct SimulateArgs {
    #[command(flatten)]
    input: InputArgs,
    /// Step size δ (the initial step of the adaptive stepper).
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_STEP)]
    step: f64,
    /// How X moves downhill.
    #[arg(long, value_enum, default_value = "adaptive")]
    stepper: StepperArg,
    /// Momentum μ in [0, 1) of the momentum stepper.
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_MOMENTUM)]
    momentum: f64,
    /// Weight of the shape-matching term ‖AᵀA − I‖².
    #[arg(long, default_value_t = Weights::DEFAULT_SHAPE)]
    w_shape: f64,
    /// Weight of the relative edge-length term.
    #[arg(long, default_value_t = Weights::DEFAULT_EDGE)]
    w_edge: f64,
    /// Weight of the relative signed-area term.
    #[arg(long, default_value_t = Weights::DEFAULT_AREA)]
    w_area: f64,
    /// Weight of the distance-from-centroid term.
    #[arg(long, default_value_t = Weights::DEFAULT_CENTROID)]
    w_centroid: f64,
    /// 3D: weight of the relative signed-volume term of the tetrahedra (keeps the surface from
    /// turning inside out).
    #[arg(long, default_value_t = Weights3::DEFAULT_VOLUME)]
    w_volume: f64,
    /// 3D: the tetrisation's ghost vertices, one per face or one per interior edge (edge
    /// ghosts couple neighbouring faces, which the descent needs to bend a mesh far).
    #[arg(long, value_name = "face|edge", default_value = "edge", value_parser = parse_tets)]
    tets: TetMode,
    /// Iteration limit.
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_MAX_ITERS)]
    max_iters: usize,
    /// Stop when the Procrustes distance to the target falls below this (normalised units).
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_TOL)]
    tol: f64,
    /// Remove the best rigid motion between source and target first (shape-matching pre-pass).
    #[arg(long)]
    align: bool,
    /// Number of frames to keep.
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_FRAMES)]
    frames: usize,
    /// What the frames are spaced evenly along.
    #[arg(long, value_enum, default_value = "displacement")]
    spacing: SpacingArg,
    /// Write every N-th iteration to energy.csv (the last one always).
    #[arg(long, default_value_t = 1, value_name = "N")]
    log_every: usize,
    #[command(flatten)]
    output: OutputArgs,
    #[command(flatten)]
    render: RenderArgs,
}

#[derive(Clone, Copy, ValueEnum)]
enum InterpArg {
    /// (1 − t) I + t A.
    Linear,
    /// R(tθ) ((1 − t) I + t S) (Alexa et al. 2000).
    Polar,
    /// R(tθ) S^t (Kaji et al. 2012).
    Exp,
}

impl From<InterpArg> for Interp {
    fn from(a: InterpArg) -> Interp {
        match a {
            InterpArg::Linear => Interp::Linear,
            InterpArg::Polar => Interp::Polar,
            InterpArg::Exp => Interp::Exp,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum ErrorArg {
    /// ‖A − B‖²: quadratic, one factorisation and two back-substitutions per frame.
    Frobenius,
    /// ‖S(A) − S(B)‖²: rotation-invariant, iterated from the Frobenius solution.
    Symmetric,
}

impl From<ErrorArg> for ErrorKind {
    fn from(a: ErrorArg) -> ErrorKind {
        match a {
            ErrorArg::Frobenius => ErrorKind::Frobenius,
            ErrorArg::Symmetric => ErrorKind::Symmetric,
        }
    }
}

/// The options every interpolation shares (with `compare`).
#[derive(Args)]
struct InterpolationArgs {
    /// The local error function.
    #[arg(long, value_enum, default_value = "frobenius")]
    error: ErrorArg,
    /// Pin vertex I to its straight path instead of moving the centroid along its path.
    #[arg(long, value_name = "I")]
    pin: Option<usize>,
    /// Weight each triangle by its source area (relative to the mean).
    #[arg(long)]
    area_weights: bool,
    /// Add K full turns to every triangle's rotation.
    #[arg(
        long,
        value_name = "K",
        default_value_t = 0,
        allow_negative_numbers = true
    )]
    turns: i32,
    /// Skip the walk that makes rotation angles agree across neighbouring triangles (to see
    /// what it is for: shapes bent past 180° then turn the short way).
    #[arg(long)]
    no_consistency: bool,
    /// Remove the best rigid motion between source and target first (shape-matching pre-pass).
    #[arg(long)]
    align: bool,
    /// Number of frames, at t = f / (F − 1).
    #[arg(long, default_value_t = InterpolateOptions::DEFAULT_FRAMES)]
    frames: usize,
    /// 3D: the tetrisation's ghost vertices, one per face or one per interior edge [default:
    /// face for the interpolations, edge for the simulator].
    #[arg(long, value_name = "face|edge", value_parser = parse_tets)]
    tets: Option<TetMode>,
}

/// Parses `--tets`.
fn parse_tets(s: &str) -> Result<TetMode, String> {
    s.parse()
}

impl InterpolationArgs {
    /// The options of a 3D interpolation: the same, plus the tetrisation.
    fn options3(&self, interp: Interp) -> InterpolateOptions3 {
        let o = self.options(interp);
        InterpolateOptions3 {
            interp: o.interp,
            error: o.error,
            constraint: o.constraint,
            area_weights: o.area_weights,
            turns: o.turns,
            consistent_rotations: o.consistent_rotations,
            align: o.align,
            frames: o.frames,
            tets: self.tets.unwrap_or(InterpolateOptions3::default().tets),
        }
    }

    fn options(&self, interp: Interp) -> InterpolateOptions {
        InterpolateOptions {
            interp,
            error: self.error.into(),
            constraint: self.pin.map_or(Constraint::Centroid, Constraint::Pin),
            area_weights: self.area_weights,
            turns: self.turns,
            consistent_rotations: !self.no_consistency,
            align: self.align,
            frames: self.frames,
            // issue12 (interp): one options type for both dimensions; set by options3 in 3D.
            tets: TetMode::default(),
        }
    }
}

#[derive(Args)]
struct InterpolateArgs {
    #[command(flatten)]
    input: InputArgs,
    /// The local interpolation function.
    #[arg(long, value_enum, default_value = "polar")]
    interp: InterpArg,
    #[command(flatten)]
    interpolation: InterpolationArgs,
    #[command(flatten)]
    output: OutputArgs,
    #[command(flatten)]
    render: RenderArgs,
}

#[derive(Args)]
struct CompareArgs {
    #[command(flatten)]
    input: InputArgs,
    /// The methods, one row each, in this order: linear, polar, exp, simulate.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "linear,polar,exp,simulate"
    )]
    methods: Vec<String>,
    #[command(flatten)]
    interpolation: InterpolationArgs,
    /// Output folder [default: out/<name>-compare].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    #[command(flatten)]
    render: RenderArgs,
}

#[derive(Args)]
struct OutputArgs {
    /// Output folder [default: out/<name>-<command>].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write trajectory.json and energy.csv only.
    #[arg(long)]
    no_images: bool,
    /// Compute the whole run and print its summary as JSON; write no file.
    #[arg(long)]
    no_write: bool,
    /// Also write every frame as frames/frame_NNNNN.obj: for OBJ input, the source file with
    /// only its v lines' coordinates replaced (vt, vn, f, groups, materials kept, so the morph
    /// goes back into a 3D tool); for other inputs a minimal OBJ (v and f lines).
    #[arg(long)]
    obj: bool,
}

#[derive(Args)]
struct RenderArgs {
    /// Frame size in pixels.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_size)]
    size: (u32, u32),
    /// GIF frames per second.
    #[arg(long, default_value_t = RenderOptions::DEFAULT_FPS)]
    fps: f64,
    /// Fill the triangles without stroking their edges.
    #[arg(long)]
    no_wireframe: bool,
    /// Do not draw the faint outline of the target.
    #[arg(long)]
    no_target_outline: bool,
    /// Frames shown in strip.png.
    #[arg(long, default_value_t = RenderOptions::DEFAULT_STRIP_FRAMES, value_name = "N")]
    strip_frames: usize,
    /// Height of one strip cell in pixels.
    #[arg(long, default_value_t = RenderOptions::DEFAULT_STRIP_HEIGHT, value_name = "PX")]
    strip_height: u32,
    /// Fill each triangle by its distortion against the target: `stretch` (‖S − I‖ of its map
    /// to the target) or `area` (|ln area ratio|), with a colour bar; flipped triangles magenta.
    #[arg(long, value_name = "MEASURE")]
    colour_by: Option<Measure>,
    /// 3D: the camera's azimuth and elevation in degrees (0,0 looks down −z, x right, y up).
    #[arg(long, value_name = "AZ,EL", default_value = "30,20", value_parser = shapemorph::render::space::parse_view, allow_hyphen_values = true)]
    view: (f64, f64),
    /// 3D: a perspective camera instead of the orthographic one.
    #[arg(long)]
    perspective: bool,
    /// 3D: the perspective camera's field of view in degrees.
    #[arg(long, value_name = "DEGREES", default_value_t = shapemorph::render::space::DEFAULT_FOV)]
    fov: f64,
}

/// Parses `WxH`, e.g. `512x384`.
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}' is not WxH (e.g. 512x512)"))?;
    let side = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| *v > 0)
            .ok_or_else(|| format!("'{s}': '{v}' is not a positive whole number"))
    };
    Ok((side(w)?, side(h)?))
}

impl RenderArgs {
    /// The 3D camera, checked (bad values exit 2 before any work).
    fn camera(&self) -> Result<Camera, Error> {
        let camera = Camera::new(self.view.0, self.view.1);
        let camera = if self.perspective {
            camera.perspective(self.fov)
        } else {
            camera
        };
        camera.validate()?;
        Ok(camera)
    }

    fn options(&self) -> RenderOptions {
        RenderOptions {
            width: self.size.0,
            height: self.size.1,
            fps: self.fps,
            style: Style {
                wireframe: !self.no_wireframe,
                ..Style::default()
            },
            target_outline: !self.no_target_outline,
            strip_frames: self.strip_frames,
            strip_height: self.strip_height,
            colour_by: self.colour_by,
        }
    }
}

/// The pair and where it came from; `P` is `DVec2` for plane shapes, `DVec3` for meshes.
struct Input<P = glam::DVec2> {
    pair: Pair<P>,
    /// The name for default output folders.
    name: String,
    /// Where the pair came from, as recorded in trajectory.json.
    record: serde_json::Value,
    /// The pair file, if it came from one.
    path: Option<PathBuf>,
    /// The source OBJ file, parsed, when the pair came from two OBJ files (for `--obj`).
    obj: Option<shapemorph::input::obj::ObjTemplate>,
}

/// An input of either dimension.
enum AnyInput {
    Plane(Input),
    Space(Input<glam::DVec3>),
}

impl AnyInput {
    /// Loads the pair named by the arguments, in the plane or in space.
    fn load(input: &InputArgs) -> Result<AnyInput, Error> {
        let mut obj = None;
        let (pair, name, record, path) = if let (Some(a), Some(b)) = (&input.source, &input.target)
        {
            let pair;
            (pair, obj) = prepare::load_with_obj(
                &Source::Files(a.clone(), b.clone()),
                &input.prepare_options(),
            )?;
            let record = serde_json::json!({ "source": a, "target": b, "points": input.points, "vertices": input.vertices, "refine": input.refine });
            (pair, None, record, Some(a.clone()))
        } else if let Some(path) = &input.input {
            let pair = prepare::load_any(&Source::File(path.clone()), &input.prepare_options())?;
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "pair".into());
            (
                pair,
                Some(stem),
                serde_json::json!({ "file": path }),
                Some(path.clone()),
            )
        } else {
            let name = input.example.as_deref().unwrap_or_default();
            let pair = match (builtin::example(name), builtin3::example3(name)) {
                (Some(pair), _) => AnyPair::Plane(pair),
                (None, Some(pair)) => AnyPair::Space(pair),
                (None, None) => {
                    let names: Vec<&str> = builtin::names().chain(builtin3::names3()).collect();
                    return Err(Error::option(
                        "--example",
                        format!(
                            "no built-in pair '{name}' (there are: {})",
                            names.join(", ")
                        ),
                    ));
                }
            };
            (
                pair,
                Some(name.to_owned()),
                serde_json::json!({ "example": name }),
                None,
            )
        };
        Ok(match pair {
            AnyPair::Plane(pair) => AnyInput::Plane(Input {
                obj,
                ..Input::named(pair, name, record, path)
            }),
            AnyPair::Space(pair) => AnyInput::Space(Input {
                obj,
                ..Input::named(pair, name, record, path)
            }),
        })
    }
}

impl Input {
    /// Loads a pair in the plane; a mesh in space is refused, for the commands that are 2D only.
    fn load(input: &InputArgs) -> Result<Input, Error> {
        match AnyInput::load(input)? {
            AnyInput::Plane(input) => Ok(input),
            AnyInput::Space(_) => {
                let flag = if input.example.is_some() {
                    "--example"
                } else if input.source.is_some() {
                    "--source"
                } else {
                    "--input"
                };
                Err(Error::option(
                    flag,
                    "this is a 3D pair (a mesh in space), and this command works on 2D pairs only",
                ))
            }
        }
    }
}

impl<P: shapemorph::Point> Input<P> {
    /// The input of `pair`: named by the pair's own name, else `fallback`, else "pair".
    fn named(
        pair: Pair<P>,
        fallback: Option<String>,
        record: serde_json::Value,
        path: Option<PathBuf>,
    ) -> Input<P> {
        let name = pair
            .name()
            .map(str::to_owned)
            .or(fallback)
            .unwrap_or_else(|| "pair".into());
        Input {
            pair,
            name,
            record,
            path,
            obj: None,
        }
    }

    /// A method's complaint about the pair, naming the pair file when there is one.
    fn blame(&self, error: Error) -> Error {
        match (error, &self.path) {
            (Error::Pair { defect, .. }, Some(path)) => Error::Input {
                path: path.clone(),
                defect,
            },
            (error, _) => error,
        }
    }

    /// Records the input and the flags in effect in a trajectory's params.
    fn record_in(&self, trajectory: &mut Trajectory<P>, flags: &Flags) {
        if let serde_json::Value::Object(map) = &mut trajectory.params {
            map.insert("input".into(), self.record.clone());
            map.insert("flags".into(), serde_json::Value::Object(flags.clone()));
        }
    }
}

/// `out/<name>-<command>`, the default output folder, with the (untrusted) name made safe.
fn default_dir(name: &str, command: &str) -> PathBuf {
    Path::new("out").join(format!("{}-{command}", safe_name(name)))
}

/// Claims the folder `--out` names, if any, before anything is loaded or computed (so a busy,
/// unwritable or non-folder `--out` fails at once); nothing with `--no-write`.
fn claim_early(out: Option<&Path>, no_write: bool) -> Result<Option<OutDir>, Error> {
    match out {
        Some(dir) if !no_write => OutDir::claim(dir).map(Some),
        _ => Ok(None),
    }
}

/// The claimed output folder: the early claim, else `out/<name>-<command>` claimed now
/// (before computing); `None` with `--no-write`.
fn claim_for(
    early: Option<OutDir>,
    no_write: bool,
    name: &str,
    command: &str,
) -> Result<Option<OutDir>, Error> {
    match early {
        None if no_write => Ok(None),
        early => claim_or_default(early, name, command).map(Some),
    }
}

/// The early claim, else `out/<name>-<command>` claimed now.
fn claim_or_default(early: Option<OutDir>, name: &str, command: &str) -> Result<OutDir, Error> {
    match early {
        Some(out) => Ok(out),
        None => {
            // A default folder is made by morph, so a link there was planted by someone else:
            // refuse it rather than write (and clean up) wherever it points.
            let dir = default_dir(name, command);
            if dir
                .symlink_metadata()
                .is_ok_and(|m| m.file_type().is_symlink())
            {
                return Err(Error::option(
                    "--out",
                    format!(
                        "the default folder {} is a symbolic link; give --out to write through it",
                        dir.display()
                    ),
                ));
            }
            OutDir::claim(&dir)
        }
    }
}

/// Writes a finished run into its claimed folder `out` (or prints its summary with
/// `--no-write`, when `out` is `None`) and says what happened.
#[allow(clippy::too_many_arguments)]
fn finish_run<F: Film>(
    name: &str,
    command: &str,
    scene: &F,
    log: Option<&[shapemorph::method::simulate::LogRow]>,
    output: &OutputArgs,
    out: Option<OutDir>,
    obj: Option<&shapemorph::input::obj::ObjTemplate>,
    voice: Voice,
) -> anyhow::Result<()> {
    let trajectory = scene.trajectory();
    let summary = &trajectory.summary;
    let interp = trajectory.params.get("interp").and_then(|v| v.as_str());
    let warning = flip_warning(
        summary,
        command,
        F::Point::DIM,
        trajectory.frames.len(),
        interp,
    );
    let Some(out) = out else {
        // conventions §6: --no-write prints the summary as JSON, whatever else was asked.
        emit(format_args!("{}", serde_json::to_string_pretty(summary)?));
        if let Some(w) = warning {
            voice.warn(w);
        }
        return Ok(());
    };
    let dir = out.path().to_owned();
    let obj = ObjFrames::new(output.obj, obj);
    write_run_into(out.staging(), scene, log, !output.no_images, obj)?;
    out.commit(&RUN_FILES)?;
    voice.report(&serde_json::json!({ "summary": summary, "out": dir }))?;
    voice.say(format_args!(
        "{name}: {} after {} {}, Procrustes distance {:.3e}, smallest {} ratio {:.3}; wrote {}",
        summary.stop,
        summary.iterations,
        if command == "simulate" {
            "iterations"
        } else {
            "frames"
        },
        summary.procrustes,
        if F::Point::DIM == 3 { "volume" } else { "area" },
        summary.min_area_ratio,
        dir.display()
    ));
    if let Some(w) = warning {
        voice.warn(w);
    }
    Ok(())
}

/// A method's flips for `compare`'s line: "no flips", or how many states flipped (and at most
/// how many elements), and the frames whose outline crosses itself.
fn flip_note(summary: &Summary, simulated: bool) -> String {
    let f = &summary.flips;
    let states = if simulated { "iterates" } else { "frames" };
    let mut note = if f.any() {
        format!(
            "flips in {} {states} (at most {})",
            f.frames, f.most_elements
        )
    } else {
        "no flips".to_owned()
    };
    if let Some(c) = summary.crossing_frames.filter(|&c| c > 0) {
        note += &format!(", outline crosses itself in {c} frames");
    }
    note
}

/// What to say when elements of a run inverted in some iterate or frame, or a kept frame's
/// outline crossed itself (`None` for a clean run): how many at worst, in how many states, the
/// worst ratio and where, and what to try. `kept` is the number of frames written; `interp` the
/// interpolation function used, if any.
fn flip_warning(
    summary: &Summary,
    command: &str,
    dim: usize,
    kept: usize,
    interp: Option<&str>,
) -> Option<String> {
    let flips = &summary.flips;
    let crossings = summary.crossing_frames.unwrap_or(0);
    // A diverged run has its own message (and exit status): flips are the least of it.
    if (!flips.any() && crossings == 0) || summary.stop == "diverged" {
        return None;
    }
    let simulated = command == "simulate";
    let (elements, size) = if dim == 3 {
        ("tetrahedra", "volume")
    } else {
        ("triangles", "area")
    };
    let mut what = Vec::new();
    if flips.any() {
        let (states, total, at) = if simulated {
            ("iterates", summary.iterations + 1, "iteration")
        } else {
            ("frames", summary.iterations, "frame")
        };
        what.push(format!(
            "up to {} {elements} inverted, in {} of {total} {states} (smallest {size} ratio {:.3} at {at} {})",
            flips.most_elements, flips.frames, flips.worst_ratio, flips.worst_at
        ));
    }
    if crossings > 0 {
        what.push(format!(
            "the outline crosses itself in {crossings} of {kept} frames"
        ));
    }
    let hint = match (simulated, interp, dim) {
        (true, _, 3) => "a smaller --step or a larger --w-volume",
        (true, _, _) => "a smaller --step or a larger --w-area",
        (false, Some("linear"), _) => {
            "--interp polar or exp instead of linear, --turns, or a finer mesh"
        }
        (false, _, _) => "--interp exp, --turns, or a finer mesh",
    };
    Some(format!("{}.\n  To avoid it, try {hint}.", what.join("; ")))
}

/// What a command asks the process to exit with.
enum Outcome {
    Done,
    /// The run diverged or its stepper gave up: its files are written, and it exits 3.
    Failed(String),
}

impl SimulateArgs {
    /// The 2D simulator's options.
    fn options(&self) -> SimulateOptions {
        SimulateOptions {
            weights: Weights {
                shape: self.w_shape,
                edge: self.w_edge,
                area: self.w_area,
                centroid: self.w_centroid,
            },
            stepper: match self.stepper {
                StepperArg::Adaptive => StepperKind::Adaptive,
                StepperArg::Gd => StepperKind::Gd,
                StepperArg::Momentum => StepperKind::Momentum,
            },
            step: self.step,
            momentum: self.momentum,
            max_iters: self.max_iters,
            tol: self.tol,
            align: self.align,
            frames: self.frames,
            spacing: match self.spacing {
                SpacingArg::Displacement => FrameSpacing::Displacement,
                SpacingArg::Iterations => FrameSpacing::Iterations,
            },
            log_every: self.log_every,
        }
    }

    /// The 3D simulator's options: the same, plus the volume weight and the tetrisation.
    fn options3(&self) -> SimulateOptions3 {
        let o = self.options();
        SimulateOptions3 {
            weights: Weights3 {
                shape: o.weights.shape,
                edge: o.weights.edge,
                area: o.weights.area,
                volume: self.w_volume,
                centroid: o.weights.centroid,
            },
            tets: self.tets,
            stepper: o.stepper,
            step: o.step,
            momentum: o.momentum,
            max_iters: o.max_iters,
            tol: o.tol,
            align: o.align,
            frames: o.frames,
            spacing: o.spacing,
            log_every: o.log_every,
        }
    }
}

/// A progress bar for a simulation of at most `len` iterations.
fn simulation_bar(voice: Voice, len: usize) -> ProgressBar {
    let bar = voice.progress(len as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} simulate {pos}/{len} it  {msg}  [{elapsed}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// Shows an iterate on the bar (every 64th, to keep drawing cheap).
fn show_iterate(bar: &ProgressBar, iteration: usize, total: f64, procrustes: f64) {
    if iteration.is_multiple_of(64) {
        bar.set_position(iteration as u64);
        bar.set_message(format!("E {total:.3e}  d {procrustes:.3e}"));
    }
}

/// What `simulate` and `interpolate` check and claim before any work: the render options, the
/// frame count (its own bound, then what drawing that many frames would cost), the `--out`
/// folder, the input, and then the default folder named after it.
fn start_run(
    input: &InputArgs,
    render: &RenderArgs,
    output: &OutputArgs,
    frames: usize,
    command: &str,
) -> anyhow::Result<(AnyInput, Option<OutDir>, Camera, RenderOptions)> {
    let camera = render.camera()?;
    let render = render.options();
    render.validate()?;
    shapemorph::record::frames::check_frames(frames)?;
    if !output.no_images && !output.no_write {
        render.check_frames(frames)?;
    }
    let early = claim_early(output.out.as_deref(), output.no_write)?;
    let input = AnyInput::load(input)?;
    let name = match &input {
        AnyInput::Plane(i) => i.name.clone(),
        AnyInput::Space(i) => i.name.clone(),
    };
    let out = claim_for(early, output.no_write, &name, command)?;
    Ok((input, out, camera, render))
}

fn run_simulate(args: &SimulateArgs, voice: Voice, flags: &Flags) -> anyhow::Result<Outcome> {
    let options = args.options();
    options.validate()?;
    let (input, out, camera, render) = start_run(
        &args.input,
        &args.render,
        &args.output,
        options.frames,
        "simulate",
    )?;
    let bar = simulation_bar(voice, options.max_iters);
    let stop = match input {
        AnyInput::Plane(input) => {
            let mut run = simulate(&input.pair, &options, |it| {
                show_iterate(&bar, it.iteration, it.terms.total, it.procrustes)
            })?;
            bar.finish_and_clear();
            input.record_in(&mut run.trajectory, flags);
            let scene = Scene::new(&run.trajectory, &render);
            finish_run(
                &input.name,
                "simulate",
                &scene,
                Some(&run.log),
                &args.output,
                out,
                input.obj.as_ref(),
                voice,
            )?;
            run.stop
        }
        AnyInput::Space(input) => {
            let options = args.options3();
            options.validate()?;
            let mut run = simulate3(&input.pair, &options, |it| {
                show_iterate(&bar, it.iteration, it.terms.total, it.procrustes)
            })
            .map_err(|e| input.blame(e))?;
            bar.finish_and_clear();
            input.record_in(&mut run.trajectory, flags);
            let scene = Scene3::new(&run.trajectory, &render, &camera);
            finish_run(
                &input.name,
                "simulate",
                &scene,
                Some(&run.log),
                &args.output,
                out,
                input.obj.as_ref(),
                voice,
            )?;
            run.stop
        }
    };
    // A diverged or step-failed run is written, then exits 3 with what to change.
    Ok(stop.failure().map_or(Outcome::Done, Outcome::Failed))
}

fn run_interpolate(args: &InterpolateArgs, voice: Voice, flags: &Flags) -> anyhow::Result<Outcome> {
    let options = args.interpolation.options(args.interp.into());
    let (input, out, camera, render) = start_run(
        &args.input,
        &args.render,
        &args.output,
        options.frames,
        "interpolate",
    )?;
    match input {
        AnyInput::Plane(input) => {
            let mut run = interpolate(&input.pair, &options).map_err(|e| input.blame(e))?;
            input.record_in(&mut run.trajectory, flags);
            let scene = Scene::new(&run.trajectory, &render);
            finish_run(
                &input.name,
                "interpolate",
                &scene,
                None,
                &args.output,
                out,
                input.obj.as_ref(),
                voice,
            )?;
        }
        AnyInput::Space(input) => {
            let options = args.interpolation.options3(args.interp.into());
            let mut run = interpolate3(&input.pair, &options).map_err(|e| input.blame(e))?;
            input.record_in(&mut run.trajectory, flags);
            let scene = Scene3::new(&run.trajectory, &render, &camera);
            finish_run(
                &input.name,
                "interpolate",
                &scene,
                None,
                &args.output,
                out,
                input.obj.as_ref(),
                voice,
            )?;
        }
    }
    Ok(Outcome::Done)
}

/// The method of a `--methods` entry: an interpolation function, or `None` for `simulate`.
fn compare_method(method: &str) -> Result<Option<Interp>, Error> {
    if method == "simulate" {
        return Ok(None);
    }
    method
        .parse()
        .map(Some)
        .map_err(|reason: String| Error::option("--methods", format!("{reason}, or simulate")))
}

fn run_compare(args: &CompareArgs, voice: Voice) -> anyhow::Result<Outcome> {
    let camera = args.render.camera()?;
    let render = args.render.options();
    render.validate()?;
    let methods = args
        .methods
        .iter()
        .map(|m| Ok((m.clone(), compare_method(m)?)))
        .collect::<Result<Vec<_>, Error>>()?;
    let early = claim_early(args.out.as_deref(), false)?;
    let input = AnyInput::load(&args.input)?;
    let name = match &input {
        AnyInput::Plane(i) => i.name.clone(),
        AnyInput::Space(i) => i.name.clone(),
    };
    let out = claim_or_default(early, &name, "compare")?;
    let dir = out.path().to_owned();
    let (name, summaries, ratio) = match input {
        AnyInput::Plane(input) => {
            let mut trajectories = Vec::with_capacity(methods.len());
            for (label, method) in &methods {
                let trajectory = match method {
                    None => {
                        let options = SimulateOptions {
                            frames: args.interpolation.frames,
                            align: args.interpolation.align,
                            ..SimulateOptions::default()
                        };
                        simulate(&input.pair, &options, |_| {})?.trajectory
                    }
                    Some(interp) => {
                        interpolate(&input.pair, &args.interpolation.options(*interp))
                            .map_err(|e| input.blame(e))?
                            .trajectory
                    }
                };
                trajectories.push((label.clone(), trajectory));
            }
            let rows: Vec<Row> = trajectories.iter().map(|(l, t)| Row::new(l, t)).collect();
            write_compare_into(out.staging(), &rows, &render)?;
            (input.name, summaries_of(&trajectories), "area")
        }
        AnyInput::Space(input) => {
            let mut trajectories = Vec::with_capacity(methods.len());
            for (label, method) in &methods {
                let trajectory = match method {
                    None => {
                        let options = SimulateOptions3 {
                            frames: args.interpolation.frames,
                            align: args.interpolation.align,
                            tets: args
                                .interpolation
                                .tets
                                .unwrap_or(SimulateOptions3::DEFAULT_TETS),
                            ..SimulateOptions3::default()
                        };
                        simulate3(&input.pair, &options, |_| {})
                            .map_err(|e| input.blame(e))?
                            .trajectory
                    }
                    Some(interp) => {
                        interpolate3(&input.pair, &args.interpolation.options3(*interp))
                            .map_err(|e| input.blame(e))?
                            .trajectory
                    }
                };
                trajectories.push((label.clone(), trajectory));
            }
            let rows: Vec<Row3> = trajectories.iter().map(|(l, t)| Row::new(l, t)).collect();
            write_compare3_into(out.staging(), &rows, &render, &camera)?;
            (input.name, summaries_of(&trajectories), "volume")
        }
    };
    out.commit(&COMPARE_FILES)?;
    let rows: Vec<_> = summaries
        .iter()
        .map(|(label, summary)| serde_json::json!({ "method": label, "summary": summary }))
        .collect();
    voice.report(&serde_json::json!({ "rows": rows, "out": dir }))?;
    for (label, summary) in &summaries {
        voice.say(format_args!(
            "{label:<10} Procrustes distance {:.3e}, smallest {ratio} ratio {:.3}, {}",
            summary.procrustes,
            summary.min_area_ratio,
            flip_note(summary, label == "simulate")
        ));
    }
    let flipped: Vec<&str> = summaries
        .iter()
        .filter(|(_, s)| s.flipped())
        .map(|(label, _)| label.as_str())
        .collect();
    if !flipped.is_empty() {
        voice.warn(format_args!(
            "elements inverted or an outline crossed itself with {} (see the lines above or \
             --json's summaries)",
            flipped.join(", ")
        ));
    }
    voice.say(format_args!("wrote {} ({name})", dir.display()));
    Ok(Outcome::Done)
}

/// Each row's label and summary.
fn summaries_of<P>(trajectories: &[(String, Trajectory<P>)]) -> Vec<(String, Summary)> {
    trajectories
        .iter()
        .map(|(label, t)| (label.clone(), t.summary.clone()))
        .collect()
}

fn run_prepare(
    input: &InputArgs,
    out: Option<PathBuf>,
    render: &RenderArgs,
    voice: Voice,
) -> anyhow::Result<Outcome> {
    let render = render.options();
    render.validate()?;
    let early = claim_early(out.as_deref(), false)?;
    let input = Input::load(input)?;
    let out = claim_or_default(early, &input.name, "prepare")?;
    let dir = out.path().to_owned();
    let staging = out.staging();
    write_atomic(&staging.join("pair.json"), input.pair.to_json().as_bytes())?;
    let picture = prepare::picture(&input.pair, &render).map_err(|message| Error::Encode {
        path: dir.join("prepare.png"),
        message,
    })?;
    shapemorph::write::output::write_png(&staging.join("prepare.png"), &picture)?;
    out.commit(&["pair.json", "prepare.png"])?;
    let [q_source, q_target] = [input.pair.source(), input.pair.target()]
        .map(|points| shapemorph::input::meshing::quality::quality(points, input.pair.triangles()));
    let figures = |q: &shapemorph::input::meshing::quality::Quality| {
        serde_json::json!({
            "min_angle_degrees": q.min_angle,
            "p5_angle_degrees": q.p5_angle,
            "median_angle_degrees": q.median_angle,
            "below_2_degrees": q.below_2,
        })
    };
    voice.report(&serde_json::json!({
        "name": input.name,
        "vertices": input.pair.vertex_count(),
        "triangles": input.pair.triangles().len(),
        "min_angle_degrees": q_source.min_angle.min(q_target.min_angle),
        "quality": { "source": figures(&q_source), "target": figures(&q_target) },
        "out": dir,
    }))?;
    voice.say(format_args!(
        "{}: {} vertices, {} triangles; smallest angle {:.1}° / {:.1}°, 5th percentile {:.1}° / {:.1}° (source / target); wrote {}",
        input.name,
        input.pair.vertex_count(),
        input.pair.triangles().len(),
        q_source.min_angle,
        q_target.min_angle,
        q_source.p5_angle,
        q_target.p5_angle,
        dir.display()
    ));
    Ok(Outcome::Done)
}

fn run_render(
    path: &Path,
    out: &Path,
    render: &RenderArgs,
    voice: Voice,
) -> anyhow::Result<Outcome> {
    let camera = render.camera()?;
    let render = render.options();
    render.validate()?;
    // A trajectory's frame count is not a flag of `render`: only --size can make it fit.
    let fits = |frames: usize| {
        render.check_frames(frames).map_err(|e| match e {
            Error::Option { reason, .. } => Error::option(
                "--size",
                format!("{}: {reason}", path.display()).replace("fewer frames or ", ""),
            ),
            e => e,
        })
    };
    let dir = OutDir::claim(out)?;
    let staging = dir.staging();
    let off = ObjFrames::Off;
    let frames = if shapemorph::record::trajectory::dimension(path)? == 3 {
        let trajectory = shapemorph::record::trajectory::load::<glam::DVec3>(path)?;
        fits(trajectory.frames.len())?;
        let scene = Scene3::new(&trajectory, &render, &camera);
        write_run_into(staging, &scene, None, true, off)?;
        trajectory.frames.len()
    } else {
        let trajectory = shapemorph::record::trajectory::load(path)?;
        fits(trajectory.frames.len())?;
        write_run_into(staging, &Scene::new(&trajectory, &render), None, true, off)?;
        trajectory.frames.len()
    };
    dir.commit(&RUN_FILES)?;
    voice.report(&serde_json::json!({ "frames": frames, "out": out }))?;
    voice.say(format_args!(
        "rendered {} frames of {}; wrote {}",
        frames,
        path.display(),
        out.display()
    ));
    Ok(Outcome::Done)
}

fn run_examples(write: Option<&Path>, voice: Voice) -> anyhow::Result<Outcome> {
    // (example, dimension, vertices, triangles, pair file text) for the 2D then the 3D ones.
    let mut all = Vec::new();
    for example in builtin::EXAMPLES {
        let pair = builtin::example(example.name).context("a built-in example failed to build")?;
        let counts = (pair.vertex_count(), pair.triangles().len());
        all.push((example, 2, counts, pair.to_json()));
    }
    for example in builtin3::EXAMPLES3 {
        let pair =
            builtin3::example3(example.name).context("a built-in example failed to build")?;
        let counts = (pair.vertex_count(), pair.triangles().len());
        all.push((example, 3, counts, pair.to_json()));
    }
    let claimed = write.map(OutDir::claim).transpose()?;
    let mut names = Vec::new();
    let mut wrote = Vec::new();
    let mut listed = Vec::new();
    for (example, dimension, (vertices, triangles), json) in all {
        listed.push(serde_json::json!({
            "name": example.name,
            "dimension": dimension,
            "vertices": vertices,
            "triangles": triangles,
            "description": example.description,
        }));
        match write {
            None => voice.say(format_args!(
                "{:<18} {dimension}D {vertices:>5} vertices {triangles:>5} triangles  {}",
                example.name, example.description
            )),
            Some(dir) => {
                let name = format!("{}.json", example.name);
                let staging = claimed.as_ref().map_or(dir, |c| c.staging());
                write_atomic(&staging.join(&name), json.as_bytes())?;
                wrote.push(dir.join(&name));
                names.push(name);
            }
        }
    }
    if let Some(claimed) = claimed {
        let owned: Vec<&str> = names.iter().map(String::as_str).collect();
        claimed.commit(&owned)?;
        for path in &wrote {
            voice.say(format_args!("wrote {}", path.display()));
        }
    }
    voice.report(&listed)?;
    Ok(Outcome::Done)
}

fn run_config(path: &Path) -> anyhow::Result<Outcome> {
    let bad = |message: String| Error::BadFile {
        path: path.to_owned(),
        message,
    };
    let text = shapemorph::input::read::read_input(path, shapemorph::input::read::MAX_INPUT_BYTES)?;
    let trajectory: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a trajectory file: {e}")))?;
    let Some(command) = trajectory["command"].as_str() else {
        return Err(bad(
            "the trajectory records no command (a string such as \"simulate\")".into(),
        )
        .into());
    };
    // The command must be one of morph's (a nested one as "sweep merge"), and every recorded
    // flag one of its flags: a record that is not a run's is refused, never written out.
    let mut root = self::command();
    // Building propagates global flags to the subcommands, as when the run was parsed.
    root.build();
    let mut current = &root;
    for word in command.split(' ') {
        match current.find_subcommand(word) {
            Some(sub) if !word.is_empty() => current = sub,
            _ => {
                return Err(bad(format!(
                    "the trajectory's command {command:?} is not a morph command"
                ))
                .into());
            }
        }
    }
    let Some(serde_json::Value::Object(flags)) = trajectory["params"].get("flags") else {
        return Err(Error::BadFile {
            path: path.to_owned(),
            message: "the trajectory records no flags (it was written before run files existed, or not by morph)".into(),
        }
        .into());
    };
    if let Some(unknown) = flags.keys().find(|long| {
        long.as_str() == "config"
            || !current
                .get_arguments()
                .any(|a| !a.is_positional() && a.get_long() == Some(long.as_str()))
    }) {
        return Err(bad(format!(
            "the trajectory records a flag {unknown:?} that `morph {command}` does not have"
        ))
        .into());
    }
    let text = shapemorph::write::runfile::write(command, flags).map_err(bad)?;
    emit(format_args!("{}", text.trim_end_matches('\n')));
    Ok(Outcome::Done)
}

/// `morph sweep`: the grid's flags, or the `merge` subcommand.
#[derive(Args)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    allow_negative_numbers = true
)]
struct SweepArgs {
    #[command(subcommand)]
    merge: Option<SweepCommand>,
    #[command(flatten)]
    run: SweepRunArgs,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join the shards' sweep.json files into the four files of the whole sweep (the same as
    /// an unsharded sweep apart from wall times).
    #[command(
        after_help = "Example:\n  morph sweep merge run/shard-1 run/shard-2 run/shard-3 --out run/all"
    )]
    Merge(SweepMergeArgs),
}

#[derive(Args)]
struct SweepMergeArgs {
    /// The shards' output folders (or their sweep.json files).
    #[arg(required = true, value_name = "SHARD_DIR")]
    shards: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Size of one sweep.png cell [default: the shards'].
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    size: Option<(u32, u32)>,
}

#[derive(Args)]
struct SweepRunArgs {
    #[command(flatten)]
    input: InputArgs,
    /// Steppers, e.g. gd,momentum,adaptive.
    #[arg(long, value_name = "LIST", default_value = "adaptive")]
    stepper: String,
    /// Step sizes δ: a list, a:b:N or a:b:logN.
    #[arg(long, value_name = "LIST", default_value_t = SimulateOptions::DEFAULT_STEP.to_string())]
    step: String,
    /// Momenta μ in [0, 1) (used by the momentum stepper only).
    #[arg(long, value_name = "LIST", default_value_t = SimulateOptions::DEFAULT_MOMENTUM.to_string())]
    momentum: String,
    /// Weights of the shape-matching term.
    #[arg(long, value_name = "LIST", default_value_t = Weights::DEFAULT_SHAPE.to_string())]
    w_shape: String,
    /// Weights of the relative edge-length term.
    #[arg(long, value_name = "LIST", default_value_t = Weights::DEFAULT_EDGE.to_string())]
    w_edge: String,
    /// Weights of the relative signed-area term.
    #[arg(long, value_name = "LIST", default_value_t = Weights::DEFAULT_AREA.to_string())]
    w_area: String,
    /// Weights of the distance-from-centroid term.
    #[arg(long, value_name = "LIST", default_value_t = Weights::DEFAULT_CENTROID.to_string())]
    w_centroid: String,
    /// Iteration limit of every run.
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_MAX_ITERS)]
    max_iters: usize,
    /// Procrustes tolerance of every run (normalised units).
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_TOL)]
    tol: f64,
    /// Remove the best rigid motion between source and target first.
    #[arg(long)]
    align: bool,
    /// Frames kept per run (the smallest area ratio is taken over them, as in simulate).
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_FRAMES)]
    frames: usize,
    /// What the frames are spaced evenly along.
    #[arg(long, value_enum, default_value = "displacement")]
    spacing: SpacingArg,
    /// Run only shard I of N: the runs whose number mod N is I - 1 (I counts from 1).
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Output folder [default: out/<name>-sweep].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Size of one sweep.png cell.
    #[arg(long, value_name = "WxH", default_value = "160x160", value_parser = parse_size)]
    size: (u32, u32),
    /// Runs at a time [default: the number of cores; never more than the runs or the cores].
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
}

fn run_sweep(args: &SweepArgs, voice: Voice) -> anyhow::Result<Outcome> {
    use shapemorph::workflow::sweep::{self, Axes, Grid, Param, Shard, Shared, SweepFile};
    if let Some(SweepCommand::Merge(merge)) = &args.merge {
        let out = OutDir::claim(&merge.out)?;
        let files = merge
            .shards
            .iter()
            .map(|path| Ok((path.clone(), SweepFile::load(path)?)))
            .collect::<Result<Vec<_>, Error>>()?;
        let mut file = sweep::merge(&files)?;
        if let Some((w, h)) = merge.size {
            file.cell = [w, h];
        }
        sweep::write_sweep_into(out.staging(), &file)?;
        out.commit(&sweep::FILES)?;
        return report_sweep(&file, &merge.out, voice);
    }
    let a = &args.run;
    let mut axes = Axes {
        stepper: sweep::parse_steppers(&a.stepper)?,
        ..Axes::default()
    };
    for (param, text) in [
        (Param::Step, &a.step),
        (Param::Momentum, &a.momentum),
        (Param::WShape, &a.w_shape),
        (Param::WEdge, &a.w_edge),
        (Param::WArea, &a.w_area),
        (Param::WCentroid, &a.w_centroid),
    ] {
        *axes.values_mut(param) = param.parse(text)?;
    }
    let shared = Shared {
        max_iters: a.max_iters,
        tol: a.tol,
        align: a.align,
        frames: a.frames,
        spacing: match a.spacing {
            SpacingArg::Displacement => FrameSpacing::Displacement,
            SpacingArg::Iterations => FrameSpacing::Iterations,
        },
    };
    let grid = Grid::new(axes, shared)?;
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    let shard = shard.unwrap_or(Shard::WHOLE);
    sweep::picture_cells(&grid, a.size).map_err(|reason| Error::option("--size", reason))?;
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        return Err(Error::option("--jobs", "'0': at least 1 run must go at a time").into());
    }
    let early = claim_early(a.out.as_deref(), false)?;
    let input = Input::load(&a.input)?;
    let out = claim_or_default(early, &input.name, "sweep")?;

    let bar = voice.progress(shard.runs(grid.len()).count() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} sweep {pos}/{len} runs  [{elapsed} < {eta}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let rows = sweep::run_grid(&input.pair, &grid, shard, jobs, &|_, _| bar.inc(1))
        .map_err(|e| input.blame(e))?;
    bar.finish_and_clear();
    let file = SweepFile::new(
        &input.name,
        input.record.clone(),
        &input.pair,
        grid,
        shard,
        a.size,
        rows,
    );
    let dir = out.path().to_owned();
    sweep::write_sweep_into(out.staging(), &file)?;
    out.commit(&sweep::FILES)?;
    report_sweep(&file, &dir, voice)
}

/// Says how a sweep went: the JSON summary (rows, best run, out dir) or one human line.
fn report_sweep(
    file: &shapemorph::workflow::sweep::SweepFile,
    dir: &Path,
    voice: Voice,
) -> anyhow::Result<Outcome> {
    let best = file.ranked().first().copied();
    let clean = file.rows.iter().filter(|r| r.clean()).count();
    voice.report(&serde_json::json!({
        "rows": file.rows.len(),
        "runs": file.runs,
        "shard": file.shard.map(|s| s.to_string()),
        "clean": clean,
        "best": best.map(|b| serde_json::json!({
            "run": b.run,
            "params": b.params,
            "stop": b.stop,
            "converged": b.converged,
            "iterations": b.iterations,
            "procrustes": b.procrustes,
            "min_area_ratio": b.min_area_ratio,
            "flipped_iterates": b.flipped_iterates,
            "most_flipped": b.most_flipped,
            "crossing_frames": b.crossing_frames,
        })),
        "out": dir,
    }))?;
    let shard = file
        .shard
        .map(|s| format!(" (shard {s})"))
        .unwrap_or_default();
    voice.say(format_args!(
        "{}: {} of {} runs{shard}, {clean} converged without flips or crossings",
        file.name,
        file.rows.len(),
        file.runs
    ));
    if let Some(b) = best {
        voice.say(format_args!(
            "best: run {} ({}): {} after {} iterations, Procrustes distance {:.3e}, smallest area ratio {:.3}",
            b.run, b.params, b.stop, b.iterations, b.procrustes, b.min_area_ratio
        ));
    }
    voice.say(format_args!("wrote {}", dir.display()));
    Ok(Outcome::Done)
}

fn process(cli: Cli, flags: &Flags) -> anyhow::Result<Outcome> {
    let voice = Voice {
        quiet: cli.quiet,
        json: cli.json,
    };
    match cli.command {
        Command::Demo { out, render } => {
            let claimed = OutDir::claim(&out)?;
            let report =
                shapemorph::workflow::demo::demo_into(claimed.staging(), &render.options())?;
            claimed.commit(&shapemorph::workflow::demo::DEMO_FILES)?;
            let rows: Vec<_> = report
                .rows
                .iter()
                .map(|r| serde_json::json!({ "run": r.label, "terms": r.terms, "summary": r.summary }))
                .collect();
            voice.report(&serde_json::json!({ "rows": rows, "out": out }))?;
            voice.say(report.table().trim_end());
            voice.say(format_args!("wrote {}", out.display()));
            Ok(Outcome::Done)
        }
        Command::Simulate(args) => run_simulate(&args, voice, flags),
        Command::Interpolate(args) => run_interpolate(&args, voice, flags),
        Command::Config { trajectory } => run_config(&trajectory),
        Command::Compare(args) => run_compare(&args, voice),
        Command::Examples { write } => run_examples(write.as_deref(), voice),
        Command::Render {
            trajectory,
            out,
            render,
        } => run_render(&trajectory, &out, &render, voice),
        Command::Prepare { input, out, render } => run_prepare(&input, out, &render, voice),
        Command::Sweep(args) => run_sweep(&args, voice),
    }
}

/// The flags a run used, by long name, as their command-line text (`params.flags`).
type Flags = serde_json::Map<String, serde_json::Value>;

/// Flags that say where or whether to write, not what to compute: left out of a run's record.
const UNRECORDED: [&str; 8] = [
    "config",
    "out",
    "no-images",
    "no-write",
    "obj",
    "quiet",
    "json",
    "help",
];

/// The clap command with every flag allowed to override itself, so that a flag on the command
/// line wins over the same flag from a run file (whose words come first).
fn command() -> clap::Command {
    fn overriding(command: clap::Command) -> clap::Command {
        let names: Vec<String> = command
            .get_subcommands()
            .map(|s| s.get_name().to_owned())
            .collect();
        names
            .iter()
            .fold(command.args_override_self(true), |c, name| {
                c.mut_subcommand(name, overriding)
            })
    }
    overriding(Cli::command())
}

/// The value of `--config` among the words, if given.
fn config_path(words: &[OsString]) -> Option<PathBuf> {
    let mut it = words.iter().skip(1).map(|w| w.to_string_lossy());
    while let Some(word) = it.next() {
        if word == "--" {
            return None;
        }
        if word == "--config" {
            return it.next().map(|p| PathBuf::from(p.as_ref()));
        }
        if let Some(path) = word.strip_prefix("--config=") {
            return Some(PathBuf::from(path));
        }
    }
    None
}

/// The words with a run file's flags inserted after the (sub)command's name, and the
/// command's name. Flags of the file that the command line gives, or that conflict with one it
/// gives (`--input` against the file's `example`), are dropped: the command line wins.
fn with_run_file(words: Vec<OsString>, path: &Path) -> anyhow::Result<Vec<OsString>> {
    let mut root = command();
    root.build();
    // Find the subcommand chain: the first word that is not a flag (or the value of
    // --config) names the command; a nested one (`sweep merge`) may follow.
    let (mut at, mut insert_at) = (1, 1);
    let mut current = &root;
    let mut name = String::new();
    while at < words.len() {
        let word = words[at].to_string_lossy();
        if word == "--config" {
            at += 2;
            continue;
        }
        if word.starts_with('-') {
            at += 1;
            continue;
        }
        match current.find_subcommand(word.as_ref()) {
            Some(sub) => {
                name = if name.is_empty() {
                    word.into_owned()
                } else {
                    format!("{name} {word}")
                };
                current = sub;
                at += 1;
                insert_at = at;
                if current.get_subcommands().next().is_none() {
                    break;
                }
            }
            None => break,
        }
    }
    let at = insert_at;
    if name.is_empty() {
        // No command: let clap say what is missing.
        return Ok(words);
    }
    let flags: Vec<shapemorph::write::runfile::Flag> = current
        .get_arguments()
        .filter(|a| !a.is_positional())
        .filter_map(|a| {
            let long = a.get_long()?;
            // A run file may hold any flag but the run file itself (and help and version).
            (!["config", "help", "version"].contains(&long)).then(|| {
                shapemorph::write::runfile::Flag {
                    long: long.to_owned(),
                    takes_value: a.get_action().takes_values(),
                    delimiter: a.get_value_delimiter(),
                }
            })
        })
        .collect();
    let settings = shapemorph::write::runfile::read(path, &name, &flags)?;
    let given: Vec<String> = words[at..]
        .iter()
        .filter_map(|w| {
            let w = w.to_string_lossy();
            let flag = w.strip_prefix("--")?;
            Some(flag.split('=').next().unwrap_or(flag).to_owned())
        })
        .collect();
    let by_long = |long: &str| current.get_arguments().find(|a| a.get_long() == Some(long));
    // Conflicts are declared on one side of a pair only, so look both ways.
    let conflict = |a: &clap::Arg, b: &clap::Arg| {
        current
            .get_arg_conflicts_with(a)
            .iter()
            .any(|c| c.get_id() == b.get_id())
            || current
                .get_arg_conflicts_with(b)
                .iter()
                .any(|c| c.get_id() == a.get_id())
    };
    let overridden = |long: &str| {
        given.iter().any(|g| g == long)
            || by_long(long).is_some_and(|arg| {
                given
                    .iter()
                    .filter_map(|g| by_long(g))
                    .any(|g| conflict(arg, g))
            })
    };
    let inserted: Vec<OsString> = settings
        .into_iter()
        .filter(|s| !overridden(&s.long))
        .flat_map(|s| s.words)
        .map(OsString::from)
        .collect();
    let mut out = words[..at].to_vec();
    out.extend(inserted);
    out.extend_from_slice(&words[at..]);
    Ok(out)
}

/// Every recorded flag of the innermost subcommand, as its command-line text (defaults too, so
/// the record still holds if a default changes).
fn recorded_flags(root: &clap::Command, matches: &ArgMatches) -> Flags {
    let (mut command, mut matches) = (root, matches);
    while let Some((name, sub)) = matches.subcommand() {
        match command.find_subcommand(name) {
            Some(c) => (command, matches) = (c, sub),
            None => break,
        }
    }
    let mut flags = Flags::new();
    for arg in command.get_arguments() {
        let Some(long) = arg.get_long() else { continue };
        if arg.is_positional() || UNRECORDED.contains(&long) || long == "version" {
            continue;
        }
        let Ok(Some(raw)) = matches.try_get_raw(arg.get_id().as_str()) else {
            continue;
        };
        let texts: Vec<serde_json::Value> = raw
            .map(|v| serde_json::Value::String(v.to_string_lossy().into_owned()))
            .collect();
        let value = match (texts.len(), arg.get_value_delimiter()) {
            (1, _) => texts.into_iter().next().unwrap_or_default(),
            (_, Some(_)) => serde_json::Value::Array(texts),
            _ => serde_json::Value::Array(texts),
        };
        flags.insert(long.to_owned(), value);
    }
    flags
}

/// Parses the command line, with the run file of `--config` if one is given.
fn parse() -> anyhow::Result<(Cli, Flags)> {
    let mut words: Vec<OsString> = std::env::args_os().collect();
    if let Some(path) = config_path(&words) {
        words = with_run_file(words, &path)?;
    }
    let mut root = command();
    let matches = root
        .try_get_matches_from_mut(words)
        .unwrap_or_else(|e| e.exit());
    root.build();
    let flags = recorded_flags(&root, &matches);
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    Ok((cli, flags))
}

/// The error's message with each cause in its chain appended once: a cause whose text the
/// message already holds (an I/O error's "path: cause") is not repeated.
fn message(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}

/// Prints an error and chooses the exit status: 2 for bad input, 1 otherwise.
fn fail(e: &anyhow::Error) -> ExitCode {
    complain(format_args!("morph: {}", message(e)));
    let bad_input = e.downcast_ref::<Error>().is_some_and(Error::is_bad_input);
    ExitCode::from(if bad_input { 2 } else { 1 })
}

/// The exit status once the command is done: a stdout that failed turns success into exit 1,
/// except a closed pipe, which ends quietly as other Unix tools do.
fn after_stdout(status: ExitCode) -> ExitCode {
    match STDOUT_FAILURE.get() {
        Some(e) if e.kind() == std::io::ErrorKind::BrokenPipe => status,
        Some(e) if status == ExitCode::SUCCESS => {
            complain(format_args!("morph: cannot write to standard output: {e}"));
            ExitCode::FAILURE
        }
        _ => status,
    }
}

fn main() -> ExitCode {
    let (cli, flags) = match parse() {
        Ok(parsed) => parsed,
        Err(e) => return fail(&e),
    };
    let status = match process(cli, &flags) {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::Failed(message)) => {
            complain(format_args!("morph: {message}"));
            ExitCode::from(3)
        }
        Err(e) => fail(&e),
    };
    after_stdout(status)
}
