//! A sweep's results on disk: [`SweepFile`] (`sweep.json`, from which every other file can be
//! redone), its tables `sweep.csv` ([`csv`]) and `sweep.md` ([`markdown`]), reading a file
//! back ([`SweepFile::load`]) and joining shards ([`merge`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::mesh::pair::{Pair, Triangle};

use super::grid::{Grid, Shard};
use super::run::RunRow;
use super::values::{Param, canonical, canonical_list};

/// The `format` field of every `sweep.json`.
pub const FORMAT: &str = "shapemorph-sweep";
/// The `version` field this code writes and reads.
pub const VERSION: u32 = 2;

/// The columns of `sweep.csv`, in order.
pub const CSV_COLUMNS: [&str; 22] = [
    "run",
    "stepper",
    "step",
    "momentum",
    "w_shape",
    "w_edge",
    "w_area",
    "w_centroid",
    "stop",
    "converged",
    "iterations",
    "procrustes",
    "min_area_ratio",
    "flipped_iterates",
    "most_flipped",
    "crossing_frames",
    "energy_total",
    "energy_shape",
    "energy_edge",
    "energy_area",
    "energy_centroid",
    "wall_seconds",
];

/// Everything a sweep (or one shard of it) produced: `sweep.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Always `FORMAT`.
    pub format: String,
    /// Always `VERSION`.
    pub version: u32,
    /// The pair's name (for titles).
    pub name: String,
    /// Where the pair came from (e.g. `{"example": "bar-bend-90"}`), as the CLI records it.
    pub input: serde_json::Value,
    /// The whole grid, even in a shard's file.
    pub grid: Grid,
    /// R, the number of runs of the whole grid.
    pub runs: usize,
    /// The shard this file holds; `None` for the whole grid (unsharded or merged).
    pub shard: Option<Shard>,
    /// The size of one `sweep.png` cell in pixels, width and height.
    pub cell: [u32; 2],
    /// The source shape P (input units).
    pub source: Vec<DVec2>,
    /// The target shape Q (input units), drawn as an outline in every cell.
    pub target: Vec<DVec2>,
    /// The triangles.
    pub triangles: Vec<Triangle>,
    /// One row per run of the shard, in run order.
    pub rows: Vec<RunRow>,
}

impl SweepFile {
    /// A file for `rows` (the runs of `shard`) of `grid` on `pair`.
    pub fn new(
        name: impl Into<String>,
        input: serde_json::Value,
        pair: &Pair,
        grid: Grid,
        shard: Shard,
        cell: (u32, u32),
        rows: Vec<RunRow>,
    ) -> SweepFile {
        SweepFile {
            format: FORMAT.to_owned(),
            version: VERSION,
            name: name.into(),
            input,
            runs: grid.len(),
            grid,
            shard: (!shard.is_whole()).then_some(shard),
            cell: [cell.0, cell.1],
            source: pair.source().to_vec(),
            target: pair.target().to_vec(),
            triangles: pair.triangles().to_vec(),
            rows,
        }
    }

    /// The shard held (the whole grid as 1/1).
    pub fn shard_or_whole(&self) -> Shard {
        self.shard.unwrap_or(Shard::WHOLE)
    }

    /// The rows sorted best first (see [`RunRow::rank_cmp`]).
    pub fn ranked(&self) -> Vec<&RunRow> {
        let mut rows: Vec<&RunRow> = self.rows.iter().collect();
        rows.sort_by(|a, b| a.rank_cmp(b));
        rows
    }

    /// The file as JSON text.
    pub fn to_json(&self) -> String {
        // Plain numbers (non-finite ones as text), strings and maps always serialise.
        serde_json::to_string(self).unwrap_or_default() + "\n"
    }

    /// Reads `path` (a `sweep.json`, or a folder holding one) and checks that it is
    /// consistent: its grid valid, its pair valid, its rows exactly the runs of its shard with
    /// the grid's parameters, every final frame a vertex per target vertex.
    pub fn load(path: &Path) -> Result<SweepFile> {
        let path = if path.is_dir() {
            path.join("sweep.json")
        } else {
            path.to_owned()
        };
        let bad = |message: String| Error::BadFile {
            path: path.clone(),
            message,
        };
        let text = crate::input::read::read_input(&path, crate::input::read::MAX_INPUT_BYTES)?;
        let file: SweepFile =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a sweep.json: {e}")))?;
        file.check().map_err(bad)?;
        Ok(file)
    }

    /// The consistency checks of [`SweepFile::load`].
    fn check(&self) -> std::result::Result<(), String> {
        if self.format != FORMAT || self.version != VERSION {
            return Err(format!(
                "format {} version {}, expected {FORMAT} version {VERSION}",
                self.format, self.version
            ));
        }
        self.grid
            .validate()
            .map_err(|e| format!("its grid is invalid: {e}"))?;
        if self.runs != self.grid.len() {
            return Err(format!(
                "runs = {} but the grid has {} runs",
                self.runs,
                self.grid.len()
            ));
        }
        if self
            .shard
            .is_some_and(|s| s.index == 0 || s.index > s.count)
        {
            return Err("its shard is not I/N with 1 ≤ I ≤ N".into());
        }
        Pair::new(
            None,
            self.source.clone(),
            self.target.clone(),
            self.triangles.clone(),
        )
        .map_err(|e| format!("its pair is invalid: {e}"))?;
        let shard = self.shard_or_whole();
        let want: Vec<usize> = shard.runs(self.runs).collect();
        let have: Vec<usize> = self.rows.iter().map(|r| r.run).collect();
        if want != have {
            return Err(format!(
                "its rows are runs {} but shard {shard} of {} runs is runs {}",
                list_runs(&have),
                self.runs,
                list_runs(&want)
            ));
        }
        for row in &self.rows {
            if row.params != self.grid.params(row.run) {
                return Err(format!(
                    "run {} has parameters ({}) that are not the grid's ({})",
                    row.run,
                    row.params,
                    self.grid.params(row.run)
                ));
            }
            if row
                .vertices
                .as_ref()
                .is_some_and(|v| v.len() != self.target.len())
            {
                return Err(format!(
                    "run {}'s final frame does not have {} vertices",
                    row.run,
                    self.target.len()
                ));
            }
        }
        Ok(())
    }
}

/// Run numbers as text, the first few and a count of the rest.
fn list_runs(runs: &[usize]) -> String {
    const SHOWN: usize = 8;
    if runs.is_empty() {
        return "(none)".into();
    }
    let shown: Vec<String> = runs.iter().take(SHOWN).map(usize::to_string).collect();
    let more = runs.len().saturating_sub(SHOWN);
    if more > 0 {
        format!("{} and {more} more", shown.join(", "))
    } else {
        shown.join(", ")
    }
}

/// Joins the files of a sharded sweep into the file of the whole sweep (as if run unsharded,
/// apart from wall times). The files must share the grid and the pair and be shards I/N of
/// one N, each exactly once and none missing; errors say which file differs, which shard is
/// given twice, or which shards (and runs) are missing. Input records and cell sizes are
/// taken from the first file.
pub fn merge(files: &[(PathBuf, SweepFile)]) -> Result<SweepFile> {
    let Some((first_path, first)) = files.first() else {
        return Err(Error::option(
            "SHARD_DIR",
            "no shard given to merge".to_owned(),
        ));
    };
    let count = first.shard_or_whole().count;
    let mut by_index: BTreeMap<usize, &Path> = BTreeMap::new();
    for (path, file) in files {
        let bad = |message: String| Error::BadFile {
            path: path.clone(),
            message,
        };
        if file.grid != first.grid {
            return Err(bad(format!(
                "a different grid than {} (a shard of another sweep)",
                first_path.display()
            )));
        }
        if (&file.source, &file.target, &file.triangles)
            != (&first.source, &first.target, &first.triangles)
        {
            return Err(bad(format!(
                "a different input pair than {}",
                first_path.display()
            )));
        }
        let shard = file.shard_or_whole();
        if shard.count != count {
            return Err(bad(format!(
                "shard {shard}, but {} is a shard of {count}",
                first_path.display()
            )));
        }
        if let Some(other) = by_index.insert(shard.index, path) {
            return Err(bad(format!(
                "shard {shard} is given twice (also {})",
                other.display()
            )));
        }
    }
    let missing: Vec<String> = (1..=count)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| {
            let runs: Vec<usize> = Shard { index: i, count }.runs(first.runs).collect();
            format!("{i}/{count} (runs {})", list_runs(&runs))
        })
        .collect();
    if !missing.is_empty() {
        return Err(Error::option(
            "SHARD_DIR",
            format!(
                "the shards are incomplete: missing shard {}",
                missing.join("; ")
            ),
        ));
    }
    let mut rows: Vec<RunRow> = files.iter().flat_map(|(_, f)| f.rows.clone()).collect();
    rows.sort_by_key(|r| r.run);
    Ok(SweepFile {
        shard: None,
        rows,
        ..first.clone()
    })
}

/// `sweep.csv`: the header [`CSV_COLUMNS`], then one row per run in run order; numbers in
/// canonical form (they read back to the same f64; non-finite ones as `NaN`, `inf`, `-inf`).
pub fn csv(file: &SweepFile) -> String {
    let mut out = CSV_COLUMNS.join(",") + "\n";
    for r in &file.rows {
        let p = r.params;
        let e = r.energy;
        let mut fields = vec![r.run.to_string(), p.stepper.to_string()];
        fields.extend(Param::ALL.iter().map(|&q| canonical(p.value(q))));
        fields.extend([
            r.stop.clone(),
            r.converged.to_string(),
            r.iterations.to_string(),
        ]);
        fields.extend([r.procrustes, r.min_area_ratio].map(canonical));
        fields
            .extend([r.flipped_iterates, r.most_flipped, r.crossing_frames].map(|n| n.to_string()));
        fields
            .extend([e.total, e.shape, e.edge, e.area, e.centroid, r.wall_seconds].map(canonical));
        out += &fields.join(",");
        out.push('\n');
    }
    out
}

/// `sweep.md`: a title, the fixed parameters and shared options, then a table of the runs
/// best first ([`RunRow::rank_cmp`]) with a column for each varied parameter, the stop
/// reason, converged, iterations, final Procrustes distance, smallest area ratio and wall
/// time.
pub fn markdown(file: &SweepFile) -> String {
    let grid = &file.grid;
    let varied = grid.varied();
    let stepper_varies = grid.stepper_varies();
    let mut out = format!(
        "# Sweep of {}: {} runs{}\n\n",
        file.name,
        file.runs,
        match file.shard {
            Some(s) => format!(
                " (shard {s}: the {} runs r with r mod {} = {})",
                file.rows.len(),
                s.count,
                s.index - 1
            ),
            None => String::new(),
        }
    );
    let mut fixed = Vec::new();
    if !stepper_varies {
        fixed.push(format!("stepper {}", grid.axes.stepper[0]));
    }
    for p in Param::ALL.into_iter().filter(|p| !varied.contains(p)) {
        fixed.push(format!("{p} {}", canonical_list(grid.axes.values(p))));
    }
    let s = grid.shared;
    out += &format!(
        "Fixed: {}. Every run: max-iters {}, tol {}, frames {}, spacing {}, align {}.\n\n",
        if fixed.is_empty() {
            "nothing".to_owned()
        } else {
            fixed.join(", ")
        },
        s.max_iters,
        canonical(s.tol),
        s.frames,
        serde_json::to_value(s.spacing)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default(),
        if s.align { "on" } else { "off" }
    );
    out += "Best first: converged without a flipped triangle in any iterate or a \
            self-crossing outline in any frame, then by Procrustes distance, then by \
            iterations, then by run number. *flips*: iterates with a flipped triangle (the most \
            in one iterate); *crossing*: frames whose outline crosses itself.\n\n";
    let mut head = vec!["rank".to_owned(), "run".to_owned()];
    if stepper_varies {
        head.push("stepper".into());
    }
    head.extend(varied.iter().map(|p| p.to_string()));
    head.extend(
        [
            "stop",
            "converged",
            "iterations",
            "Procrustes",
            "min area ratio",
            "flips",
            "crossing",
            "wall time (s)",
        ]
        .map(str::to_owned),
    );
    out += &format!("| {} |\n", head.join(" | "));
    let align: Vec<&str> = head
        .iter()
        .map(|h| {
            if matches!(h.as_str(), "stepper" | "stop" | "converged") {
                ":--"
            } else {
                "--:"
            }
        })
        .collect();
    out += &format!("|{}|\n", align.join("|"));
    for (rank, r) in file.ranked().into_iter().enumerate() {
        let mut cells = vec![(rank + 1).to_string(), r.run.to_string()];
        if stepper_varies {
            cells.push(r.params.stepper.to_string());
        }
        cells.extend(varied.iter().map(|&p| canonical(r.params.value(p))));
        cells.extend([
            r.stop.clone(),
            if r.converged { "yes" } else { "no" }.to_owned(),
            r.iterations.to_string(),
            format!("{:.3e}", r.procrustes),
            format!("{:.3}", r.min_area_ratio),
            if r.flipped_iterates == 0 {
                "0".to_owned()
            } else {
                format!("{} ({})", r.flipped_iterates, r.most_flipped)
            },
            r.crossing_frames.to_string(),
            format!("{:.3}", r.wall_seconds),
        ]);
        out += &format!("| {} |\n", cells.join(" | "));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin;
    use crate::workflow::sweep::grid::{Axes, Shared};
    use crate::workflow::sweep::run::run_grid;

    fn sweep(shard: Shard) -> SweepFile {
        let pair = builtin::example("square-rotate-150").unwrap();
        let axes = Axes {
            w_area: Param::WArea.parse("0,1,10").unwrap(),
            stepper: crate::workflow::sweep::values::parse_steppers("gd,adaptive").unwrap(),
            ..Axes::default()
        };
        let grid = Grid::new(
            axes,
            Shared {
                max_iters: 40,
                ..Shared::default()
            },
        )
        .unwrap();
        let rows = run_grid(&pair, &grid, shard, 1, &|_, _| {}).unwrap();
        SweepFile::new(
            "square",
            serde_json::json!({"example": "square-rotate-150"}),
            &pair,
            grid,
            shard,
            (64, 64),
            rows,
        )
    }

    fn timeless(mut f: SweepFile) -> SweepFile {
        f.rows.iter_mut().for_each(|r| r.wall_seconds = 0.0);
        f
    }

    #[test]
    fn csv_has_a_row_per_run_that_reads_back() {
        let f = sweep(Shard::WHOLE);
        let text = csv(&f);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 1 + 6);
        assert_eq!(lines[0], CSV_COLUMNS.join(","));
        for (line, row) in lines[1..].iter().zip(&f.rows) {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), CSV_COLUMNS.len());
            assert_eq!(cells[0].parse::<usize>().unwrap(), row.run);
            assert_eq!(cells[1], row.params.stepper.name());
            assert_eq!(cells[6].parse::<f64>().unwrap(), row.params.weights.area);
            assert_eq!(cells[11].parse::<f64>().unwrap(), row.procrustes);
            assert_eq!(cells[12].parse::<f64>().unwrap(), row.min_area_ratio);
            assert_eq!(cells[13].parse::<usize>().unwrap(), row.flipped_iterates);
            assert_eq!(cells[14].parse::<usize>().unwrap(), row.most_flipped);
            assert_eq!(cells[15].parse::<usize>().unwrap(), row.crossing_frames);
            assert_eq!(cells[16].parse::<f64>().unwrap(), row.energy.total);
        }
    }

    #[test]
    fn markdown_lists_every_run_once_best_first() {
        let f = sweep(Shard::WHOLE);
        let md = markdown(&f);
        let rows: Vec<&str> = md
            .lines()
            .filter(|l| l.starts_with("| ") && !l.starts_with("| rank"))
            .collect();
        assert_eq!(rows.len(), 6);
        let runs: Vec<usize> = rows
            .iter()
            .map(|l| l.split('|').nth(2).unwrap().trim().parse().unwrap())
            .collect();
        let mut sorted = runs.clone();
        sorted.sort();
        assert_eq!(sorted, (0..6).collect::<Vec<_>>());
        let ranked: Vec<usize> = f.ranked().iter().map(|r| r.run).collect();
        assert_eq!(runs, ranked);
        assert!(md.contains("| stepper | w-area |"), "{md}");
    }

    #[test]
    fn shards_merge_into_the_whole_and_bad_sets_are_refused() {
        let whole = sweep(Shard::WHOLE);
        let shards: Vec<(PathBuf, SweepFile)> = (1..=3)
            .map(|i| {
                (
                    PathBuf::from(format!("s{i}")),
                    sweep(Shard::new(i, 3).unwrap()),
                )
            })
            .collect();
        for (_, s) in &shards {
            assert!(s.check().is_ok());
        }
        let mut reversed = shards.clone();
        reversed.reverse();
        assert_eq!(timeless(merge(&reversed).unwrap()), timeless(whole.clone()));
        let m = merge(&shards[..2]).unwrap_err().to_string();
        assert!(m.contains("missing shard 3/3 (runs 2, 5)"), "{m}");
        let twice = [shards[0].clone(), shards[1].clone(), shards[0].clone()];
        let m = merge(&twice).unwrap_err().to_string();
        assert!(m.contains("shard 1/3 is given twice"), "{m}");
        let mut other = shards.clone();
        other[1].1.grid.shared.max_iters = 41;
        assert!(merge(&other).unwrap_err().to_string().contains("s2"));
        let mut moved = shards.clone();
        moved[2].1.target[0].x += 1.0;
        assert!(merge(&moved).unwrap_err().is_bad_input());
        let mixed = [shards[0].clone(), (PathBuf::from("w"), whole)];
        assert!(merge(&mixed).unwrap_err().to_string().contains("shard 1/1"));
    }

    #[test]
    fn a_file_whose_rows_do_not_match_its_shard_is_refused() {
        let mut f = sweep(Shard::new(2, 3).unwrap());
        assert!(f.check().is_ok());
        f.rows[0].params.step = 0.5;
        assert!(f.check().unwrap_err().contains("not the grid's"));
        let mut f = sweep(Shard::new(2, 3).unwrap());
        f.rows.pop();
        assert!(f.check().unwrap_err().contains("runs 1, 4"));
        let back: SweepFile = serde_json::from_str(&sweep(Shard::WHOLE).to_json()).unwrap();
        assert!(back.check().is_ok() && back.shard.is_none());
    }
}
