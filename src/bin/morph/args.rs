//! The command line's grammar: the clap structs whose `///` comments are the `--help` text,
//! their conversion into the library's option structs, and the parse of the words (with a run
//! file spliced in) together with the record of the flags a run used.
//!
//! The library's option enums (`StepperKind`, `Interp`, …) derive `clap::ValueEnum` behind the
//! `cli` feature, so they are the flags' value types here: no mirror enums.

use std::ffi::OsString;
use std::path::PathBuf;

use clap::{ArgMatches, Args, CommandFactory, FromArgMatches, Parser, Subcommand};

use shapemorph::Error;
use shapemorph::input::correspond::MatchMode;
use shapemorph::input::fit::Fit;
use shapemorph::input::prepare::PrepareOptions;
use shapemorph::mesh::tetrise::TetMode;
use shapemorph::method::energy::Weights;
use shapemorph::method::interpolate::{
    Constraint, Ease, ErrorKind, Interp, InterpolateOptions, TimeRange,
};
use shapemorph::method::simulate::{Chase, End, SimulateOptions};
use shapemorph::method::stepper::StepperKind;
use shapemorph::record::frames::FrameSpacing;
use shapemorph::render::distortion::Measure;
use shapemorph::render::plane::Style;
use shapemorph::render::scene::RenderOptions;
use shapemorph::render::space::Camera;
use shapemorph::write::formats::Formats;

use crate::runfile;

#[derive(Parser)]
#[command(
    name = "morph",
    version,
    about = "Morph one 2D shape into another and show the result"
)]
#[command(
    after_help = "Examples:\n  morph demo\n  morph simulate --example bar-bend-180\n  morph simulate --input my-pair.json --stepper gd --step 0.02 --w-area 5\n  morph examples --write pairs/"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Print nothing but errors (and no progress bar).
    #[arg(long, global = true)]
    pub quiet: bool,
    /// Print a machine-readable summary as JSON on stdout instead of the human one.
    #[arg(long, global = true)]
    pub json: bool,
    /// Read the command's flags from a TOML run file (keys are the flags' long names, e.g.
    /// `step = 0.1`); flags given on the command line override it.
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// The commands.
#[derive(Subcommand)]
pub enum Command {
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
    /// A weighted blend of N shapes with one connectivity: per triangle, rotations and
    /// log-stretches blended with the weights, then solved globally (conventions §7); or a
    /// blend grid of 3 or 4 shapes.
    #[command(
        after_help = "Examples:\n  morph blend --shapes bar-keys --weights 0.6,0.3,0.1\n  morph blend --shapes bar-four --grid --steps 3\n  morph blend --shapes a.obj b.obj c.obj --weights 1.2,-0.4,0.2"
    )]
    Blend(BlendArgs),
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
        #[command(flatten)]
        formats: FormatArgs,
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
pub struct InputArgs {
    /// A pair file (JSON: source, target, triangles) or an outline pair (JSON:
    /// source_outline, target_outline).
    #[arg(long, value_name = "FILE", required_unless_present_any = ["example", "source", "keys"], conflicts_with_all = ["example", "source", "keys"])]
    pub input: Option<PathBuf>,
    /// `interpolate` and `simulate`: a keyframe sequence through several shapes with one
    /// connectivity — a shapes file, a built-in key set (`bar-keys`, `bar-four`, `tube-keys`)
    /// or two or more OBJ poses with the same faces (alias --shapes).
    #[arg(long, alias = "shapes", value_name = "FILE|NAME", num_args = 1.., conflicts_with_all = ["example", "source"])]
    pub keys: Vec<String>,
    /// A built-in pair (see `morph examples`).
    #[arg(long, value_name = "NAME", conflicts_with = "source")]
    pub example: Option<String>,
    /// The source shape: an .svg (every filled element, holes by the fill rule) or an .obj
    /// mesh; with --target.
    #[arg(long, value_name = "FILE", requires = "target")]
    pub source: Option<PathBuf>,
    /// The target shape, of the same kind as --source.
    #[arg(long, value_name = "FILE", requires = "source")]
    pub target: Option<PathBuf>,
    /// Exactly N samples on every SVG ring (outer rings and holes alike); default: as many as
    /// --tolerance needs, corners always included.
    #[arg(long, value_name = "N")]
    pub points: Option<usize>,
    /// Largest distance of a sampled SVG outline from the true curve, as a fraction of the
    /// shape's bounding-box diagonal.
    #[arg(long, value_name = "F", default_value_t = shapemorph::input::sample::DEFAULT_TOLERANCE)]
    pub tolerance: f64,
    /// How SVG outlines are put in correspondence: `placed` compares them as drawn (no
    /// rotation, so upright shapes stay upright); `rotation` allows any rotation (least
    /// Procrustes distance).
    #[arg(long = "match", value_name = "MODE", value_enum, default_value_t = MatchMode::Placed)]
    pub match_mode: MatchMode,
    /// Source path node I corresponds to target path node J (0-based, in drawing order of the
    /// first outline of each SVG; a node is a segment end point, node 0 the subpath start).
    #[arg(long, value_name = "I,J", value_parser = parse_start)]
    pub start: Option<(usize, usize)>,
    /// Vertices of the compatible mesh built for outline and SVG inputs (boundary included; a
    /// dense outline can force more). Interior Steiner vertices give it good triangles in
    /// both shapes.
    #[arg(long, value_name = "N", default_value_t = PrepareOptions::DEFAULT_VERTICES)]
    pub vertices: usize,
    /// Split every triangle of the compatible mesh into four, K times, after meshing.
    #[arg(long, value_name = "K", default_value_t = PrepareOptions::DEFAULT_REFINE)]
    pub refine: u32,
    /// Read only the SVG element with this id, with all of its subpaths (default: every filled
    /// element).
    #[arg(long, value_name = "ID")]
    pub path_id: Option<String>,
    /// How two SVG files are brought to one size: `viewbox` maps each file's viewBox onto the
    /// other's (as two icons show at one size), `bbox` the shapes' bounding boxes, `none` keeps
    /// the coordinates as drawn.
    #[arg(long, value_name = "FIT", value_enum, default_value_t = Fit::ViewBox)]
    pub fit: Fit,
}

impl InputArgs {
    pub fn prepare_options(&self) -> PrepareOptions {
        PrepareOptions {
            points: self.points,
            tolerance: self.tolerance,
            match_mode: self.match_mode,
            start: self.start,
            vertices: self.vertices,
            refine: self.refine,
            path_id: self.path_id.clone(),
            fit: self.fit,
        }
    }
}

/// Parses `--start I,J`.
pub fn parse_start(text: &str) -> std::result::Result<(usize, usize), String> {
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

/// `morph simulate`: the input, the simulator's options, the output and the pictures.
#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Step size δ of `gd` and `momentum`, the initial step of `adaptive` (`lbfgs` finds its
    /// own by line search).
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_STEP)]
    pub step: f64,
    /// How X moves downhill.
    #[arg(long, value_enum, default_value = "lbfgs")]
    pub stepper: StepperKind,
    /// Momentum μ in [0, 1) of the momentum stepper.
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_MOMENTUM)]
    pub momentum: f64,
    /// Weight of the shape-matching term ‖AᵀA − I‖².
    #[arg(long, default_value_t = Weights::DEFAULT_SHAPE)]
    pub w_shape: f64,
    /// Weight of the relative edge-length term.
    #[arg(long, default_value_t = Weights::DEFAULT_EDGE)]
    pub w_edge: f64,
    /// Weight of the relative signed-area term.
    #[arg(long, default_value_t = Weights::DEFAULT_AREA)]
    pub w_area: f64,
    /// Weight of the distance-from-centroid term.
    #[arg(long, default_value_t = Weights::DEFAULT_CENTROID)]
    pub w_centroid: f64,
    /// 3D: weight of the relative signed-volume term of the tetrahedra (keeps the surface from
    /// turning inside out).
    #[arg(long, default_value_t = Weights::DEFAULT_VOLUME)]
    pub w_volume: f64,
    /// 3D: the tetrisation's ghost vertices, one per face or one per interior edge (edge
    /// ghosts couple neighbouring faces, which the descent needs to bend a mesh far).
    #[arg(long, value_enum, default_value = "edge")]
    pub tets: TetMode,
    /// Iteration limit.
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_MAX_ITERS)]
    pub max_iters: usize,
    /// Stop when the Procrustes distance to the target falls below this (normalised units).
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_TOL)]
    pub tol: f64,
    /// Remove the best rigid motion between source and target first (shape-matching pre-pass).
    #[arg(long)]
    pub align: bool,
    /// Number of frames to keep.
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_FRAMES)]
    pub frames: usize,
    /// What the frames are spaced evenly along.
    #[arg(long, value_enum, default_value = "displacement")]
    pub spacing: FrameSpacing,
    /// Write every N-th iteration to energy.csv (the last one always).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub log_every: usize,
    /// Where the morph ends: on the target as placed (the rigid motion from the relaxed shape
    /// to the target spread over the frames), or where the descent left it.
    #[arg(long, value_enum, default_value = "target")]
    pub end: End,
    /// With `--end target`: extra full turns added to the spread rotation (0 turns the short
    /// way; negative turns the other way round).
    #[arg(long, default_value_t = 0, value_name = "K")]
    pub turns: i32,
    /// For turns too large for one descent: chase a target that moves from the source to the
    /// target along the interpolation, in K stages (0: one descent).
    #[arg(long, default_value_t = 0, value_name = "K")]
    pub chase: usize,
    /// The interpolation the chased target follows.
    #[arg(long, value_enum, default_value = "polar")]
    pub chase_interp: Interp,
    /// With --keys: the keys' times, one per key, strictly increasing (e.g. 0,0.3,1); key j
    /// is frame round(u_j (F − 1)) with u_j its time scaled to 0..1 [default: evenly spread].
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_negative_numbers = true,
        requires = "keys"
    )]
    pub key_times: Option<Vec<f64>>,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub render: RenderArgs,
}

/// The options every interpolation shares (with `compare`).
#[derive(Args)]
pub struct InterpolationArgs {
    /// The local error function.
    #[arg(long, value_enum, default_value = "frobenius")]
    pub error: ErrorKind,
    /// Pin vertex I to its straight path instead of moving the centroid along its path.
    #[arg(long, value_name = "I")]
    pub pin: Option<usize>,
    /// Weight each triangle by its source area (relative to the mean).
    #[arg(long)]
    pub area_weights: bool,
    /// Add K full turns to every triangle's rotation.
    #[arg(
        long,
        value_name = "K",
        default_value_t = 0,
        allow_negative_numbers = true
    )]
    pub turns: i32,
    /// Skip the walk that makes rotation angles agree across neighbouring triangles (to see
    /// what it is for: shapes bent past 180° then turn the short way).
    #[arg(long)]
    pub no_consistency: bool,
    /// Remove the best rigid motion between source and target first (shape-matching pre-pass).
    #[arg(long)]
    pub align: bool,
    /// Number of frames, at t = f / (F − 1) (before --ease and --t-range).
    #[arg(long, default_value_t = InterpolateOptions::DEFAULT_FRAMES)]
    pub frames: usize,
    /// 3D: the tetrisation's ghost vertices, one per face or one per interior edge [default:
    /// face for the interpolations, edge for the simulator].
    #[arg(long, value_enum)]
    pub tets: Option<TetMode>,
    /// How the frames' even progress u = f / (F − 1) maps to time, within --t-range [default:
    /// linear].
    #[arg(long, value_enum, value_name = "NAME")]
    pub ease: Option<Ease>,
    /// The times the frames span, A:B with A < B and |A|, |B| ≤ 10 (e.g. 0:1.3 exaggerates,
    /// -0.2:1.2 overshoots both ends); frames outside [0, 1] are extrapolated and marked
    /// [default: 0:1].
    #[arg(long, value_name = "A:B", allow_hyphen_values = true, value_parser = parse_t_range)]
    pub t_range: Option<TimeRange>,
}

/// Parses `--t-range A:B` (the range itself is checked with the other options).
pub fn parse_t_range(s: &str) -> Result<TimeRange, String> {
    s.parse()
}

impl InterpolationArgs {
    /// The interpolation's options, in the plane and in space (the plane ignores `tets`).
    pub fn options(&self, interp: Interp) -> InterpolateOptions {
        InterpolateOptions {
            interp,
            error: self.error,
            constraint: self.pin.map_or(Constraint::Centroid, Constraint::Pin),
            area_weights: self.area_weights,
            turns: self.turns,
            consistent_rotations: !self.no_consistency,
            align: self.align,
            frames: self.frames,
            tets: self.tets.unwrap_or(InterpolateOptions::default().tets),
            ease: self.ease.unwrap_or_default(),
            t_range: self.t_range.unwrap_or_default(),
        }
    }
}

/// `morph interpolate`: the input, the interpolation function and options, the output.
#[derive(Args)]
pub struct InterpolateArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// The local interpolation function.
    #[arg(long, value_enum, default_value = "polar")]
    pub interp: Interp,
    #[command(flatten)]
    pub interpolation: InterpolationArgs,
    /// With --keys: the keys' times, one per key, strictly increasing (e.g. 0,0.3,1) [default:
    /// evenly spread over 0..1].
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_negative_numbers = true,
        requires = "keys"
    )]
    pub key_times: Option<Vec<f64>>,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub render: RenderArgs,
}

/// `morph blend`: the shapes, the weights or a grid, the output.
#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct BlendArgs {
    /// The shapes: a shapes file, a built-in key set (`bar-keys`, `bar-four`, `tube-keys`) or
    /// two or more OBJ poses with the same faces.
    #[arg(long, value_name = "FILE|NAME", num_args = 1.., required = true)]
    pub shapes: Vec<String>,
    /// One weight per shape, summing to 1 (weights outside 0..1 extrapolate), e.g. 0.6,0.3,0.1.
    #[arg(
        long = "weights",
        id = "shape_weights",
        value_name = "LIST",
        value_delimiter = ',',
        required_unless_present = "grid"
    )]
    pub shape_weights: Option<Vec<f64>>,
    /// Also (or, without --weights, only) draw blend-grid.png: for 3 shapes a triangle of
    /// barycentric weights, for 4 a square of bilinear weights.
    #[arg(long)]
    pub grid: bool,
    /// Intervals along a side of the grid (1..=12).
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub steps: usize,
    /// Weight each triangle by its area in the metric shape (relative to the mean).
    #[arg(long)]
    pub area_weights: bool,
    /// Skip the walk that makes rotation angles agree across neighbouring triangles.
    #[arg(long)]
    pub no_consistency: bool,
    /// 3D: the tetrisation's ghost vertices [default: face].
    #[arg(long, value_enum)]
    pub tets: Option<TetMode>,
    /// Output folder [default: out/<name>-blend].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub render: RenderArgs,
}

/// `morph compare`: the input, the methods, their shared options and the pictures.
#[derive(Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// The methods, one row each, in this order: linear, polar, exp, simulate.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "linear,polar,exp,simulate"
    )]
    pub methods: Vec<String>,
    #[command(flatten)]
    pub interpolation: InterpolationArgs,
    /// Output folder [default: out/<name>-compare].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub render: RenderArgs,
    #[command(flatten)]
    pub formats: FormatArgs,
}

/// Where and whether a run is written.
#[derive(Args)]
pub struct OutputArgs {
    /// Output folder [default: out/<name>-<command>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write trajectory.json and energy.csv only (the same as --format none).
    #[arg(long, conflicts_with = "format")]
    pub no_images: bool,
    #[command(flatten)]
    pub formats: FormatArgs,
    /// Compute the whole run and print its summary as JSON; write no file.
    #[arg(long)]
    pub no_write: bool,
    /// Also write every frame as frames/frame_NNNNN.obj: for OBJ input, the source file with
    /// only its v lines' coordinates replaced (vt, vn, f, groups, materials kept, so the morph
    /// goes back into a 3D tool); for other inputs a minimal OBJ (v and f lines).
    #[arg(long)]
    pub obj: bool,
}

/// How frames, strips and animations are drawn.
#[derive(Args)]
pub struct RenderArgs {
    /// Frame size in pixels.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// GIF frames per second.
    #[arg(long, default_value_t = RenderOptions::DEFAULT_FPS)]
    pub fps: f64,
    /// Fill the triangles without stroking their edges.
    #[arg(long)]
    pub no_wireframe: bool,
    /// Do not draw the faint outline of the target.
    #[arg(long)]
    pub no_target_outline: bool,
    /// Frames shown in strip.png.
    #[arg(long, default_value_t = RenderOptions::DEFAULT_STRIP_FRAMES, value_name = "N")]
    pub strip_frames: usize,
    /// Height of one strip cell in pixels.
    #[arg(long, default_value_t = RenderOptions::DEFAULT_STRIP_HEIGHT, value_name = "PX")]
    pub strip_height: u32,
    /// Fill each triangle by its distortion against the target: `stretch` (‖S − I‖ of its map
    /// to the target) or `area` (|ln area ratio|), with a colour bar; flipped triangles magenta.
    #[arg(long, value_name = "MEASURE")]
    pub colour_by: Option<Measure>,
    /// 3D: the camera's azimuth and elevation in degrees (0,0 looks down −z, x right, y up).
    #[arg(long, value_name = "AZ,EL", default_value = "30,20", value_parser = shapemorph::render::space::parse_view, allow_hyphen_values = true)]
    pub view: (f64, f64),
    /// 3D: a perspective camera instead of the orthographic one.
    #[arg(long)]
    pub perspective: bool,
    /// 3D: the perspective camera's field of view in degrees.
    #[arg(long, value_name = "DEGREES", default_value_t = shapemorph::render::space::DEFAULT_FOV)]
    pub fov: f64,
}

/// Which pictures a run writes.
#[derive(Args)]
pub struct FormatArgs {
    /// Which pictures to write: a comma-separated list of png (frames, strip.png, energy.png),
    /// gif (morph.gif, strip.gif), svg (SVG frames, morph.svg, paths.json) and html
    /// (morph.html), or all, or none.
    #[arg(long, value_name = "LIST", default_value = "png,gif", value_parser = parse_formats)]
    pub format: Formats,
}

/// Parses `--format`'s list ([`Formats::parse`]).
pub fn parse_formats(s: &str) -> Result<Formats, String> {
    Formats::parse(s).map_err(|e| match e {
        Error::Option { reason, .. } => reason,
        e => e.to_string(),
    })
}

/// Parses `WxH`, e.g. `512x384`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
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

impl OutputArgs {
    /// The pictures to write: none with --no-images, else --format's.
    pub fn formats(&self) -> Formats {
        if self.no_images {
            Formats::NONE
        } else {
            self.formats.format
        }
    }
}

impl RenderArgs {
    /// The 3D camera, checked (bad values exit 2 before any work).
    pub fn camera(&self) -> Result<Camera, Error> {
        let camera = Camera::new(self.view.0, self.view.1);
        let camera = if self.perspective {
            camera.perspective(self.fov)
        } else {
            camera
        };
        camera.validate()?;
        Ok(camera)
    }

    pub fn options(&self) -> RenderOptions {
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

impl SimulateArgs {
    /// The simulator's options, in the plane and in space (the plane ignores the volume
    /// weight and the tetrisation).
    pub fn options(&self) -> SimulateOptions {
        SimulateOptions {
            weights: Weights {
                shape: self.w_shape,
                edge: self.w_edge,
                area: self.w_area,
                volume: self.w_volume,
                centroid: self.w_centroid,
            },
            tets: self.tets,
            stepper: self.stepper,
            step: self.step,
            momentum: self.momentum,
            max_iters: self.max_iters,
            tol: self.tol,
            align: self.align,
            frames: self.frames,
            spacing: self.spacing,
            log_every: self.log_every,
            end: self.end,
            turns: self.turns,
            chase: (self.chase > 0).then_some(Chase {
                stages: self.chase,
                interp: self.chase_interp,
            }),
        }
    }
}

/// `morph sweep`: the grid's flags, or the `merge` subcommand.
#[derive(Args)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    allow_negative_numbers = true
)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub merge: Option<SweepCommand>,
    #[command(flatten)]
    pub run: SweepRunArgs,
}

/// The subcommands of `morph sweep`.
#[derive(Subcommand)]
pub enum SweepCommand {
    /// Join the shards' sweep.json files into the four files of the whole sweep (the same as
    /// an unsharded sweep apart from wall times).
    #[command(
        after_help = "Example:\n  morph sweep merge run/shard-1 run/shard-2 run/shard-3 --out run/all"
    )]
    Merge(SweepMergeArgs),
}

/// `morph sweep merge`: the shards to join and where.
#[derive(Args)]
pub struct SweepMergeArgs {
    /// The shards' output folders (or their sweep.json files).
    #[arg(required = true, value_name = "SHARD_DIR")]
    pub shards: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Size of one sweep.png cell [default: the shards'].
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
}

/// `morph sweep`: the grid's value lists and what every run shares.
#[derive(Args)]
pub struct SweepRunArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Steppers, e.g. gd,momentum,adaptive.
    #[arg(long, value_name = "LIST", default_value = "lbfgs")]
    pub stepper: String,
    /// Step sizes δ: a list, a:b:N or a:b:logN.
    #[arg(long, value_name = "LIST", default_value_t = SimulateOptions::DEFAULT_STEP.to_string())]
    pub step: String,
    /// Momenta μ in [0, 1) (used by the momentum stepper only).
    #[arg(long, value_name = "LIST", default_value_t = SimulateOptions::DEFAULT_MOMENTUM.to_string())]
    pub momentum: String,
    /// Weights of the shape-matching term.
    #[arg(long, value_name = "LIST", default_value_t = Weights::DEFAULT_SHAPE.to_string())]
    pub w_shape: String,
    /// Weights of the relative edge-length term.
    #[arg(long, value_name = "LIST", default_value_t = Weights::DEFAULT_EDGE.to_string())]
    pub w_edge: String,
    /// Weights of the relative signed-area term.
    #[arg(long, value_name = "LIST", default_value_t = Weights::DEFAULT_AREA.to_string())]
    pub w_area: String,
    /// Weights of the distance-from-centroid term.
    #[arg(long, value_name = "LIST", default_value_t = Weights::DEFAULT_CENTROID.to_string())]
    pub w_centroid: String,
    /// Iteration limit of every run.
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_MAX_ITERS)]
    pub max_iters: usize,
    /// Procrustes tolerance of every run (normalised units).
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_TOL)]
    pub tol: f64,
    /// Remove the best rigid motion between source and target first.
    #[arg(long)]
    pub align: bool,
    /// Frames kept per run (the smallest area ratio is taken over them, as in simulate).
    #[arg(long, default_value_t = SimulateOptions::DEFAULT_FRAMES)]
    pub frames: usize,
    /// What the frames are spaced evenly along.
    #[arg(long, value_enum, default_value = "displacement")]
    pub spacing: FrameSpacing,
    /// Run only shard I of N: the runs whose number mod N is I - 1 (I counts from 1).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Output folder [default: out/<name>-sweep].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Size of one sweep.png cell.
    #[arg(long, value_name = "WxH", default_value = "160x160", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Runs at a time [default: the number of cores; never more than the runs or the cores].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
}

/// The flags a run used, by long name, as their command-line text (`params.flags`).
pub type Flags = serde_json::Map<String, serde_json::Value>;

/// Flags that say where or whether to write, not what to compute: left out of a run's record.
pub const UNRECORDED: [&str; 8] = [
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
pub fn command() -> clap::Command {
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

/// Every recorded flag of the innermost subcommand, as its command-line text (defaults too, so
/// the record still holds if a default changes).
pub fn recorded_flags(root: &clap::Command, matches: &ArgMatches) -> Flags {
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
pub fn parse() -> anyhow::Result<(Cli, Flags)> {
    let mut words: Vec<OsString> = std::env::args_os().collect();
    if let Some(path) = runfile::config_path(&words) {
        words = runfile::with_run_file(words, &path)?;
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
