//! Proptest fuzzing of every reader (pair files in 2D and 3D, outline pairs, OBJ, SVG,
//! trajectories, sweep files): random bytes, and mutations of valid files
//! (byte flips, truncation, duplicated slices, numbers swapped for NaN, 1e309, -0 or huge
//! integers). Each case must give `Ok` or an ordinary error — never a panic — and the readers
//! that take a path must blame bad input (exit status 2) for every failure.
//!
//! 8,400 cases in all, called through the library (not the binary) so they run in seconds. TOML
//! run files are the binary's: their reader is fuzzed beside it (`src/bin/morph/runfile.rs`).

use std::path::{Path, PathBuf};

use glam::{DVec2, DVec3};
use proptest::prelude::*;
use shapemorph::input::obj::{ObjTemplate, parse_pair, read_obj, read_obj3};
use shapemorph::input::outline::OutlinePair;
use shapemorph::input::pair_file::dimension_of;
use shapemorph::input::svg::{DEFAULT_CORNER_ANGLE, read_shape};
use shapemorph::input::trajectory_file as trajectory;
use shapemorph::mesh::pair::{Pair, Pair3};
use shapemorph::workflow::sweep::SweepFile;

use crate::common::{fresh_dir, morph};

/// Numbers a hostile file may hold where a coordinate or index is expected.
const NUMBERS: [&str; 9] = [
    "NaN",
    "1e309",
    "-1e309",
    "-0",
    "18446744073709551616",
    "-9223372036854775809",
    "99999999999999999999999999",
    "1e-320",
    "inf",
];

/// One edit of a file's bytes.
#[derive(Clone, Debug)]
enum Edit {
    /// Replace the byte at (wrapped) position with another.
    Flip(usize, u8),
    /// Keep only the first (wrapped) bytes.
    Truncate(usize),
    /// Repeat a slice (start, length, both wrapped) in place.
    Duplicate(usize, usize),
    /// Replace the (wrapped) k-th number of the text with one of [`NUMBERS`].
    Number(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(a, b)| Edit::Flip(a, b)),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), 0usize..64).prop_map(|(a, n)| Edit::Duplicate(a, n)),
        (any::<usize>(), 0..NUMBERS.len()).prop_map(|(k, n)| Edit::Number(k, n)),
        (any::<usize>(), 0..NUMBERS.len()).prop_map(|(k, n)| Edit::Number(k, n)),
    ]
}

/// The byte ranges of the numbers (runs of digits, signs, dots and exponents) in `bytes`.
fn numbers(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        if bytes[at].is_ascii_digit() {
            let start = at;
            while at < bytes.len() && (bytes[at].is_ascii_digit() || b".eE+-".contains(&bytes[at]))
            {
                at += 1;
            }
            out.push((start, at));
        } else {
            at += 1;
        }
    }
    out
}

/// `seed` with `edits` applied in turn.
fn mutate(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for e in edits {
        let n = bytes.len().max(1);
        match *e {
            Edit::Flip(at, b) => {
                if !bytes.is_empty() {
                    bytes[at % n] = b;
                }
            }
            Edit::Truncate(at) => bytes.truncate(at % (bytes.len() + 1)),
            Edit::Duplicate(at, len) => {
                let start = at % n;
                let end = (start + len).min(bytes.len());
                if start < end {
                    let piece = bytes[start..end].to_vec();
                    bytes.splice(end..end, piece);
                }
            }
            Edit::Number(k, which) => {
                let spans = numbers(&bytes);
                if !spans.is_empty() {
                    let (a, b) = spans[k % spans.len()];
                    bytes.splice(a..b, NUMBERS[which].bytes());
                }
            }
        }
    }
    bytes
}

/// Random bytes, random printable text, or a mutation of one of `seeds`.
fn input(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    let count = seeds.len();
    prop_oneof![
        1 => proptest::collection::vec(any::<u8>(), 0..512),
        1 => "[ -~\n]{0,300}".prop_map(String::into_bytes),
        6 => (0..count, proptest::collection::vec(edit(), 1..6))
            .prop_map(move |(k, edits)| mutate(&seeds[k], &edits)),
    ]
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

const PAIR2: &str = r#"{"name": "sq",
    "source": [[0,0],[1,0],[1,1],[0,1],[0.5,0.5]],
    "target": [[0,0],[2,0],[2,1],[0,1],[1,0.5]],
    "triangles": [[0,1,4],[1,2,4],[2,3,4],[3,0,4]]}"#;

/// [`PAIR2`] with per-triangle colours.
const PAIR2_COLOURS: &str = r##"{"name": "sq",
    "source": [[0,0],[1,0],[1,1],[0,1],[0.5,0.5]],
    "target": [[0,0],[2,0],[2,1],[0,1],[1,0.5]],
    "triangles": [[0,1,4],[1,2,4],[2,3,4],[3,0,4]],
    "colours": [["#ff0000","#0000ff"],["#00ff0080","#00ff00"],["#123456","#abcdef"],["#000000","#ffffffff"]]}"##;

const PAIR3: &str = r#"{"source": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]],
    "target": [[0,0,0],[2,0,0],[0,2,0],[0,0,2]],
    "triangles": [[0,2,1],[0,1,3],[0,3,2],[1,2,3]]}"#;

const OBJ2: &str = "# a square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 4/1\n";
const OBJ3: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

fn repo(path: &str) -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect("a shipped file")
}

/// A trajectory and a sweep file written by the binary (small runs), once per test.
fn written(name: &str) -> (PathBuf, Vec<u8>, Vec<u8>) {
    let dir = fresh_dir(name);
    let run = |args: &[&str]| {
        let out = morph(&dir, args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&[
        "interpolate",
        "--example",
        "square-rotate-150",
        "--frames",
        "3",
        "--out",
        "t",
        "--quiet",
    ]);
    run(&[
        "sweep",
        "--example",
        "square-rotate-150",
        "--step",
        "0.05,0.1",
        "--w-area",
        "1",
        "--max-iters",
        "30",
        "--out",
        "s",
        "--quiet",
    ]);
    let t = std::fs::read(dir.join("t/trajectory.json")).expect("trajectory");
    let s = std::fs::read(dir.join("s/sweep.json")).expect("sweep");
    (dir, t, s)
}

/// An error of a path reader must blame the input.
fn blames_input<T>(result: shapemorph::Result<T>) -> Result<(), TestCaseError> {
    if let Err(e) = result {
        prop_assert!(e.is_bad_input(), "not a bad-input error: {e}");
        prop_assert!(!e.to_string().is_empty());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn pair_files_never_panic(bytes in input(vec![PAIR2.into(), PAIR3.into(), PAIR2_COLOURS.into()])) {
        let t = text(&bytes);
        let _ = dimension_of(&t);
        match Pair::<DVec2>::from_json(&t) {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            // A valid pair, colours and all, round-trips.
            Ok(p) => prop_assert_eq!(Pair::<DVec2>::from_json(&p.to_json()).ok(), Some(p)),
        }
        if let Ok(p) = Pair3::from_json(&t) {
            // A valid pair round-trips.
            prop_assert_eq!(Pair3::from_json(&p.to_json()).ok(), Some(p));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1200))]

    #[test]
    fn outline_files_never_panic(bytes in input(vec![repo("examples/outlines/blob-to-star.json")])) {
        let t = text(&bytes);
        let _ = shapemorph::input::outline::is_outline_json(&t);
        if let Ok(o) = OutlinePair::from_json(&t) {
            prop_assert!(OutlinePair::from_json(&o.to_json()).is_ok());
        }
    }

    #[test]
    fn svg_files_never_panic(bytes in input(vec![
        repo("tests/fixtures/svg/heart-fill.svg"),
        repo("tests/fixtures/svg/glyph-B.svg"),
        repo("examples/svg/donut.svg"),
        br#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 10 10"><rect x="1" y="1" width="5" height="5"/><image href="/dev/zero" width="3" height="3"/></svg>"#.to_vec(),
    ])) {
        let _ = read_shape(&text(&bytes), None, DEFAULT_CORNER_ANGLE);
        let _ = read_shape(&text(&bytes), Some("p"), 1.0);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn obj_files_never_panic(
        a in input(vec![OBJ2.into(), OBJ3.into()]),
        b in input(vec![OBJ2.into(), OBJ3.into()]),
    ) {
        let (a, b) = (text(&a), text(&b));
        let _ = ObjTemplate::parse(&a);
        let _ = read_obj(&a);
        let _ = read_obj3(&a);
        let _ = parse_pair(&a, &b);
        let _ = shapemorph::input::obj::obj_pair(&a, &b, None);
        let _ = shapemorph::input::obj::obj_pair3(&a, &b, None);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn trajectory_files_never_panic(edits in proptest::collection::vec(edit(), 1..6),
                                    random in proptest::collection::vec(any::<u8>(), 0..256),
                                    use_random in proptest::bool::weighted(0.1)) {
        thread_local! {
            static SEED: (PathBuf, Vec<u8>, Vec<u8>) = written("fuzz-trajectory");
        }
        SEED.with(|(dir, seed, _)| {
            let bytes = if use_random { random.clone() } else { mutate(seed, &edits) };
            let path = dir.join("case.json");
            std::fs::write(&path, &bytes).expect("write a case");
            blames_input(trajectory::dimension(&path))?;
            blames_input(trajectory::load::<DVec2>(&path))?;
            blames_input(trajectory::load::<DVec3>(&path))
        })?;
    }

    #[test]
    fn sweep_files_never_panic(edits in proptest::collection::vec(edit(), 1..6),
                               random in proptest::collection::vec(any::<u8>(), 0..256),
                               use_random in proptest::bool::weighted(0.1)) {
        thread_local! {
            static SEED: (PathBuf, Vec<u8>, Vec<u8>) = written("fuzz-sweep");
        }
        SEED.with(|(dir, _, seed)| {
            let bytes = if use_random { random.clone() } else { mutate(seed, &edits) };
            let path = dir.join("case.json");
            std::fs::write(&path, &bytes).expect("write a case");
            blames_input(SweepFile::load(&path))
        })?;
    }
}

#[test]
fn mutations_do_what_they_say() {
    assert_eq!(mutate(b"abc", &[Edit::Flip(4, b'x')]), b"axc");
    assert_eq!(mutate(b"abc", &[Edit::Truncate(2)]), b"ab");
    assert_eq!(mutate(b"abcd", &[Edit::Duplicate(1, 2)]), b"abcbcd");
    assert_eq!(mutate(b"[1, 2.5e3]", &[Edit::Number(1, 0)]), b"[1, NaN]");
    // The seeds are valid, so mutations start from real files.
    assert!(Pair::<DVec2>::from_json(PAIR2).is_ok());
    assert!(Pair3::from_json(PAIR3).is_ok());
    assert!(read_obj(OBJ2).is_ok() && read_obj3(OBJ3).is_ok());
}
