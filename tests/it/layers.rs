//! The layering test: no module imports from a layer above its own.
//!
//! The layer order is written once, in docs/ARCHITECTURE.md between the markers
//! `<!-- layers -->` and `<!-- /layers -->` (one numbered line per layer, lowest first, the
//! layer's folder or file name in backticks). This test reads that list, then every
//! `src/**/*.rs` file, and fails on any `crate::X` path (in a `use` line or inline, grouped
//! `crate::{a, b}` forms included) from a file of a lower layer to a higher layer `X`, naming
//! the file, the line and both layers. Comments, string literals and `#[cfg(test)]` items are
//! skipped (tests may reach up to build their fixtures); `src/lib.rs` (the facade) and the
//! binary (`src/main.rs`, `src/bin/`) sit above every layer. Root names such as `crate::Error`
//! are resolved through the facade's `pub use` lines.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// Violations that lie in files other helpers of issue 12 are reworking at the same time, as
/// (file, higher layer imported): allowed until their branches are merged. The integrator
/// empties this list after the merge; then it must stay empty.
const KNOWN_UNTIL_MERGE: &[(&str, &str)] = &[];

/// The layer order, lowest first, as docs/ARCHITECTURE.md lists it.
fn layers(architecture: &str) -> Vec<String> {
    let start = architecture
        .find("<!-- layers -->")
        .expect("docs/ARCHITECTURE.md marks its layer list with <!-- layers -->");
    let end = architecture[start..]
        .find("<!-- /layers -->")
        .expect("docs/ARCHITECTURE.md closes its layer list with <!-- /layers -->")
        + start;
    architecture[start..end]
        .lines()
        .filter(|line| line.trim_start().starts_with(|c: char| c.is_ascii_digit()))
        .filter_map(|line| line.split('`').nth(1).map(str::to_owned))
        .collect()
}

/// `text` with comments, string and char literals replaced by spaces (newlines kept, so line
/// numbers stay), so that braces and `crate::` are only seen in code.
fn code_only(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out: Vec<char> = chars.clone();
    let blank = |out: &mut Vec<char>, from: usize, to: usize| {
        for c in &mut out[from..to.min(chars.len())] {
            if *c != '\n' {
                *c = ' ';
            }
        }
    };
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            let end = (i..chars.len())
                .find(|&j| chars[j] == '\n')
                .unwrap_or(chars.len());
            blank(&mut out, i, end);
            i = end;
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            let mut j = i;
            while j < chars.len() {
                if chars[j] == '/' && chars.get(j + 1) == Some(&'*') {
                    depth += 1;
                    j += 2;
                } else if chars[j] == '*' && chars.get(j + 1) == Some(&'/') {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut out, i, j);
            i = j;
        } else if c == 'r' && (next == Some('"') || next == Some('#')) && !ident_before(&chars, i) {
            // A raw string r"..." or r#"..."#.
            let hashes = chars[i + 1..].iter().take_while(|&&h| h == '#').count();
            if chars.get(i + 1 + hashes) != Some(&'"') {
                i += 1;
                continue;
            }
            let mut j = i + 2 + hashes;
            while j < chars.len() {
                if chars[j] == '"' && chars[j + 1..].iter().take(hashes).all(|&h| h == '#') {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            blank(&mut out, i, j);
            i = j;
        } else if c == '"' {
            let mut j = i + 1;
            while j < chars.len() && chars[j] != '"' {
                j += if chars[j] == '\\' { 2 } else { 1 };
            }
            blank(&mut out, i, j + 1);
            i = j + 1;
        } else if c == '\'' {
            // A char literal ('x', '\n', '\u{..}', '"'); otherwise a lifetime.
            let end = if next == Some('\\') {
                (i + 2..chars.len()).find(|&j| chars[j] == '\'')
            } else if chars.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match end {
                Some(end) => {
                    blank(&mut out, i, end + 1);
                    i = end + 1;
                }
                None => i += 1,
            }
        } else {
            i += 1;
        }
    }
    out.into_iter().collect()
}

/// True when the character before `i` continues an identifier (so `r` is not a raw prefix).
fn ident_before(chars: &[char], i: usize) -> bool {
    i > 0 && (chars[i - 1].is_alphanumeric() || chars[i - 1] == '_')
}

/// `code` (already [`code_only`]) with every item marked `#[cfg(test)]` blanked out: the
/// attribute and the item after it, up to its `;` or its balanced braces.
fn without_test_items(code: &str) -> String {
    let mut out: Vec<char> = code.chars().collect();
    let text: Vec<char> = out.clone();
    let marker: Vec<char> = "#[cfg(test)]".chars().collect();
    let mut i = 0;
    while i + marker.len() <= text.len() {
        if text[i..i + marker.len()] != marker[..] {
            i += 1;
            continue;
        }
        let mut j = i + marker.len();
        // The item ends at the first `;` before any `{`, or at the brace matching its first `{`.
        while j < text.len() && text[j] != ';' && text[j] != '{' {
            j += 1;
        }
        if j < text.len() && text[j] == '{' {
            let mut depth = 0;
            while j < text.len() {
                match text[j] {
                    '{' => depth += 1,
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
        }
        for c in &mut out[i..(j + 1).min(text.len())] {
            if *c != '\n' {
                *c = ' ';
            }
        }
        i = j + 1;
    }
    out.into_iter().collect()
}

/// One import from a lower layer to a higher one.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Violation {
    /// The file, relative to the repository (`src/...`).
    file: String,
    /// 1-based line.
    line: usize,
    /// The file's layer.
    from: String,
    /// The layer it reaches.
    to: String,
    /// The path as written, from `crate::` to the layer's name.
    path: String,
}

/// The layer of a file given by its path relative to `src/` (`None`: above every layer — the
/// facade and the binary).
fn layer_of(relative: &str) -> Option<String> {
    if relative == "lib.rs" || relative == "main.rs" || relative.starts_with("bin/") {
        return None;
    }
    let first = relative.split('/').next().unwrap_or(relative);
    Some(first.trim_end_matches(".rs").to_owned())
}

/// The first path segment of each item of a `crate::{...}` group starting at `open` (the
/// index of `{`), with its offset in `code`.
fn group_heads(code: &[char], open: usize) -> Vec<(usize, String)> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut expect_head = true;
    let mut j = open;
    while j < code.len() {
        let c = code[j];
        match c {
            '{' => {
                depth += 1;
                expect_head = depth == 1;
            }
            '}' => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            ',' if depth == 1 => expect_head = true,
            c if expect_head && depth == 1 && (c.is_alphabetic() || c == '_') => {
                let word: String = code[j..]
                    .iter()
                    .take_while(|c| c.is_alphanumeric() || **c == '_')
                    .collect();
                heads.push((j, word.clone()));
                expect_head = false;
                j += word.chars().count();
                continue;
            }
            _ => {}
        }
        j += 1;
    }
    heads
}

/// Every `crate::X` reached from the file at `relative` (path under `src/`) with text `text`
/// that goes from a lower layer to a higher one. `roots` maps the facade's re-exported names
/// (`Error`, `Pair`, ...) to the module they come from.
fn violations_in(
    relative: &str,
    text: &str,
    order: &[String],
    roots: &BTreeMap<String, String>,
) -> Vec<Violation> {
    let Some(from) = layer_of(relative) else {
        return Vec::new();
    };
    let code: Vec<char> = without_test_items(&code_only(text)).chars().collect();
    let line_at = |offset: usize| code[..offset].iter().filter(|&&c| c == '\n').count() + 1;
    let rank = |layer: &str| order.iter().position(|l| l == layer);
    let needle: Vec<char> = "crate::".chars().collect();
    let mut found = Vec::new();
    let mut i = 0;
    while i + needle.len() <= code.len() {
        if code[i..i + needle.len()] != needle[..] || ident_before(&code, i) {
            i += 1;
            continue;
        }
        let after = i + needle.len();
        let heads = if code.get(after) == Some(&'{') {
            group_heads(&code, after)
        } else {
            let word: String = code[after..]
                .iter()
                .take_while(|c| c.is_alphanumeric() || **c == '_')
                .collect();
            vec![(after, word)]
        };
        for (at, head) in heads {
            let to = roots.get(&head).cloned().unwrap_or(head.clone());
            let (Some(a), Some(b)) = (rank(&from), rank(&to)) else {
                continue;
            };
            let line = line_at(at);
            if a < b {
                found.push(Violation {
                    file: format!("src/{relative}"),
                    line,
                    from: from.clone(),
                    to,
                    path: format!("crate::{head}"),
                });
            }
        }
        i = after;
    }
    found
}

/// The facade's re-exports: each name a `pub use` statement of src/lib.rs brings to the root,
/// mapped to the module the statement starts from.
fn root_names(lib: &str) -> BTreeMap<String, String> {
    let code = code_only(lib);
    let mut names = BTreeMap::new();
    for statement in code.split(';') {
        let Some(rest) = statement.trim().strip_prefix("pub use ") else {
            continue;
        };
        let rest = rest.trim().trim_start_matches("crate::");
        let mut words = rest
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .filter(|w| !w.is_empty());
        let Some(module) = words.next() else { continue };
        for word in words {
            names.insert(word.to_owned(), module.to_owned());
        }
    }
    names
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .expect("read a source folder")
        .map(|e| e.expect("a folder entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The layer order of docs/ARCHITECTURE.md and the facade's root names.
fn crate_layout() -> (PathBuf, Vec<String>, BTreeMap<String, String>) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let architecture =
        fs::read_to_string(root.join("docs/ARCHITECTURE.md")).expect("docs/ARCHITECTURE.md");
    let order = layers(&architecture);
    let lib = fs::read_to_string(root.join("src/lib.rs")).expect("src/lib.rs");
    (root, order, root_names(&lib))
}

#[test]
fn no_module_imports_from_a_higher_layer() {
    let (root, order, roots) = crate_layout();
    assert!(
        order.len() >= 8,
        "the layer list of docs/ARCHITECTURE.md: {order:?}"
    );
    let src = root.join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut unplaced = Vec::new();
    let mut violations = Vec::new();
    for path in &files {
        let relative = path
            .strip_prefix(&src)
            .expect("under src/")
            .to_string_lossy()
            .replace('\\', "/");
        if let Some(layer) = layer_of(&relative)
            && !order.contains(&layer)
        {
            unplaced.push(format!("src/{relative} (layer `{layer}`)"));
        }
        let text = fs::read_to_string(path).expect("a source file");
        violations.extend(violations_in(&relative, &text, &order, &roots));
    }
    let (allowed, rest): (Vec<Violation>, Vec<Violation>) = violations.into_iter().partition(|v| {
        KNOWN_UNTIL_MERGE
            .iter()
            .any(|&(file, to)| v.file == file && v.to == to)
    });
    for v in &allowed {
        eprintln!(
            "known until the merge: {}:{}: {} imports {} ({})",
            v.file, v.line, v.from, v.to, v.path
        );
    }
    let report: Vec<String> = rest
        .iter()
        .map(|v| {
            format!(
                "{}:{}: layer `{}` imports from the higher layer `{}` ({})",
                v.file, v.line, v.from, v.to, v.path
            )
        })
        .collect();
    assert!(
        unplaced.is_empty(),
        "files in no layer of docs/ARCHITECTURE.md: {unplaced:?}"
    );
    assert!(
        report.is_empty(),
        "{} import(s) against the layer order {}:\n{}",
        report.len(),
        order.join(" < "),
        report.join("\n")
    );
}

/// The checker catches a planted back-edge in code, in a grouped `use` and inline, and not in
/// comments, strings or test modules.
#[test]
fn the_checker_catches_a_planted_violation() {
    let order: Vec<String> = ["math", "mesh", "error", "record", "input", "render"]
        .map(str::to_owned)
        .to_vec();
    let roots = BTreeMap::from([("Error".to_owned(), "error".to_owned())]);
    let text = r#"//! A doc comment naming crate::render is fine.
use crate::math::point::Point;
use crate::{
    math::geometry::centroid,
    render::plane::Style,
};

/// Calls crate::input::read in a doc comment: fine.
fn f() -> crate::Result<()> {
    let s = "crate::render::x";
    let c = '"';
    let e: crate::Error = todo!();
    crate::record::frames::select(&[]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::render::plane::render_frame;
    fn g() { let _ = crate::input::builtin::example("x"); }
}
"#;
    let found = violations_in("mesh/pair.rs", text, &order, &roots);
    let summary: Vec<(usize, &str)> = found.iter().map(|v| (v.line, v.to.as_str())).collect();
    assert_eq!(
        summary,
        [(5, "render"), (12, "error"), (13, "record")],
        "{found:?}"
    );
    assert_eq!(found[0].file, "src/mesh/pair.rs");
    assert_eq!(found[0].from, "mesh");
    // The same text from a top layer or the facade breaks nothing.
    assert!(violations_in("render/plane.rs", text, &order, &roots).is_empty());
    assert!(violations_in("lib.rs", text, &order, &roots).is_empty());
    // The list is read from the marked lines of the document.
    let doc = "intro `x`\n<!-- layers -->\n1. `math` — maths\n2. `mesh` — the model\n<!-- /layers -->\n3. `no`";
    assert_eq!(layers(doc), ["math", "mesh"]);
}

/// The real layer list starts at `math` and ends at `workflow`, with the model below the
/// records and the input layer below the methods.
#[test]
fn the_documented_order_is_the_intended_one() {
    let (_, order, _) = crate_layout();
    let rank = |l: &str| {
        order
            .iter()
            .position(|x| x == l)
            .unwrap_or_else(|| panic!("layer {l} listed"))
    };
    assert_eq!(order.first().map(String::as_str), Some("math"));
    assert_eq!(order.last().map(String::as_str), Some("workflow"));
    for pair in [
        "math", "mesh", "record", "input", "method", "render", "write", "workflow",
    ]
    .windows(2)
    {
        assert!(rank(pair[0]) < rank(pair[1]), "{} < {}", pair[0], pair[1]);
    }
}
