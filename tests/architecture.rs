//! The code's shape, as ARCHITECTURE.md states it: imports run downward between the library's
//! folders, no two files import each other (directly or round a loop), `anyhow` only at the
//! command line, and no file or function longer than the page a reader can hold.
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's top-level modules from the bottom up, as ARCHITECTURE.md lists them.
const LAYERS: &[&str] = &[
    "error",
    "table",
    "shapes",
    "engine",
    "device",
    "specimen",
    "measure",
    "output",
    "scenario",
    "effects",
    "protocol",
    "lab",
    "report",
    "validation",
    "bench",
];

/// Files longer than this are split (the architecture's "no file above ~600 lines").
const MAX_LINES: usize = 600;

/// Every `.rs` file under `dir`, into `out` (nothing where `dir` does not exist).
fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            walk(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn sources() -> Vec<PathBuf> {
    let mut out = Vec::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut out);
    out.sort();
    assert!(out.len() > 50, "only {} files under src/", out.len());
    out
}

/// A file's module path (`protocol::shear`, `lab` for lab/mod.rs) from src/.
fn module_of(path: &Path) -> Vec<String> {
    let rel = path
        .strip_prefix(Path::new(env!("CARGO_MANIFEST_DIR")).join("src"))
        .unwrap();
    let mut parts: Vec<String> = rel
        .with_extension("")
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

/// The code of a file outside its unit tests and comments.
fn code_of(text: &str) -> String {
    let body = match text.find("#[cfg(test)]") {
        Some(k) => &text[..k],
        None => text,
    };
    body.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every `prefix::a::b` path in `code`, as its segments after the prefix.
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(k) = rest.find(prefix) {
        let before = rest[..k].chars().last();
        rest = &rest[k + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let mut segs = Vec::new();
        let mut s = rest;
        loop {
            let name: String = s
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if name.is_empty() {
                break;
            }
            s = &s[name.len()..];
            segs.push(name);
            match s.strip_prefix("::") {
                Some(t) => s = t,
                None => break,
            }
        }
        out.push(segs);
    }
    out
}

/// Which files each file imports (`crate::` and `super::` paths resolved to files).
fn file_graph() -> BTreeMap<String, BTreeSet<String>> {
    let files: Vec<(Vec<String>, String)> = sources()
        .iter()
        .map(|p| (module_of(p), code_of(&std::fs::read_to_string(p).unwrap())))
        .collect();
    let known: BTreeSet<Vec<String>> = files.iter().map(|f| f.0.clone()).collect();
    // the longest prefix of `segs` that is a file's module
    let resolve = |mut segs: Vec<String>| -> Option<Vec<String>> {
        while !segs.is_empty() {
            if known.contains(&segs) {
                return Some(segs);
            }
            segs.pop();
        }
        None
    };
    let mut graph = BTreeMap::new();
    for (module, code) in &files {
        let mut deps = BTreeSet::new();
        for segs in paths_after(code, "crate::") {
            deps.extend(resolve(segs));
        }
        for segs in paths_after(code, "super::") {
            let mut full = module[..module.len().saturating_sub(1)].to_vec();
            full.extend(segs);
            deps.extend(resolve(full));
        }
        deps.remove(module);
        graph.insert(
            module.join("::"),
            deps.into_iter().map(|d| d.join("::")).collect(),
        );
    }
    graph
}

/// The imports in `graph` from a layer to one above it.
fn upward_imports(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    let mut upward = Vec::new();
    for (file, deps) in graph {
        let Some(me) = rank(file.split("::").next().unwrap()) else {
            continue;
        };
        for d in deps {
            if rank(d.split("::").next().unwrap()).is_some_and(|r| r > me) {
                upward.push(format!("{file} imports {d}"));
            }
        }
    }
    upward
}

#[test]
fn imports_run_down_the_layers() {
    let graph = file_graph();
    let upward = upward_imports(&graph);
    println!("{} files in {} layers", graph.len(), LAYERS.len());
    assert!(upward.is_empty(), "imports running upward: {upward:#?}");
}

/// A loop of imports in `graph`, as the files round it (the first repeated at the end).
fn find_loop(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for d in graph.get(n).into_iter().flatten() {
            match state.get(d.as_str()) {
                Some(1) => {
                    let k = stack.iter().position(|s| s == d).unwrap();
                    let mut cycle = stack[k..].to_vec();
                    cycle.push(d.clone());
                    return Some(cycle);
                }
                Some(_) => {}
                None => {
                    if let Some(c) = visit(d, graph, state, stack) {
                        return Some(c);
                    }
                }
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if !state.contains_key(n.as_str()) {
            if let Some(c) = visit(n, graph, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn no_files_import_each_other() {
    let graph = file_graph();
    if let Some(c) = find_loop(&graph) {
        panic!("files importing each other: {}", c.join(" -> "));
    }
    println!("{} files, no import loop", graph.len());
}

#[test]
fn anyhow_only_at_the_command_line() {
    let mut found = Vec::new();
    for p in sources() {
        let m = module_of(&p);
        if m == ["main"] || m.first().is_some_and(|s| s == "commands") {
            continue;
        }
        if code_of(&std::fs::read_to_string(&p).unwrap()).contains("anyhow") {
            found.push(m.join("::"));
        }
    }
    assert!(found.is_empty(), "library files using anyhow: {found:?}");
}

#[test]
fn no_file_is_longer_than_a_reader_can_hold() {
    let files = workspace_sources();
    assert!(files.len() > 80, "only {} files", files.len());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut long = Vec::new();
    for p in files {
        let n = std::fs::read_to_string(&p).unwrap().lines().count();
        if n > MAX_LINES {
            long.push(format!(
                "{} has {n} lines",
                p.strip_prefix(root).unwrap().display()
            ));
        }
    }
    assert!(long.is_empty(), "files above {MAX_LINES} lines: {long:?}");
}

#[test]
fn the_checker_finds_a_loop_an_upward_import_and_skips_comments_and_tests() {
    let code = code_of(
        "use super::shear::ShearLoop;\n// use crate::lab::x;\nfn f() { crate::engine::step(); }\n#[cfg(test)]\nuse crate::report;",
    );
    assert_eq!(
        paths_after(&code, "super::"),
        vec![vec!["shear".to_string(), "ShearLoop".to_string()]]
    );
    assert_eq!(
        paths_after(&code, "crate::"),
        vec![vec!["engine".to_string(), "step".to_string()]]
    );
    assert!(paths_after("my_crate::x", "crate::").is_empty());
    let graph = |edges: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            g.entry(a.to_string()).or_default().insert(b.to_string());
            g.entry(b.to_string()).or_default();
        }
        g
    };
    let looped = graph(&[
        ("lab::a", "lab::b"),
        ("lab::b", "lab::c"),
        ("lab::c", "lab::a"),
    ]);
    assert_eq!(
        find_loop(&looped).unwrap(),
        ["lab::a", "lab::b", "lab::c", "lab::a"]
    );
    assert_eq!(
        find_loop(&graph(&[("lab::a", "lab::b"), ("lab::a", "engine")])),
        None
    );
    assert_eq!(
        upward_imports(&graph(&[
            ("engine::force", "device::body"),
            ("device", "engine")
        ])),
        ["engine::force imports device::body"]
    );
}

/// Functions longer than this are split (the architecture's "no function above ~120 lines").
const MAX_FN_LINES: usize = 120;

/// Every Rust file of the workspace a reader opens: the library and command line, the contact
/// laws, the tests, the benchmarks and the examples.
fn workspace_sources() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for d in ["src", "contact/src", "tests", "benches", "examples"] {
        walk(&root.join(d), &mut out);
    }
    out.sort();
    out
}

/// `text` with its comments and the insides of its string and character literals blanked
/// (newlines kept), so that a brace in them does not count.
fn blank_literals(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        // a raw string: r"..." or r#"..."#
        let hashes = c[i + 1..].iter().take_while(|&&h| h == '#').count();
        let raw = c[i] == 'r'
            && (i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
            && c.get(i + 1 + hashes) == Some(&'"');
        let end = if raw {
            let close: Vec<char> = std::iter::once('"')
                .chain(std::iter::repeat_n('#', hashes))
                .collect();
            let from = i + 2 + hashes;
            (from..c.len())
                .find(|&k| c[k..].starts_with(&close))
                .map_or(c.len(), |k| k + close.len())
        } else if c[i] == '"' {
            let mut k = i + 1;
            while k < c.len() && c[k] != '"' {
                k += if c[k] == '\\' { 2 } else { 1 };
            }
            k + 1
        } else if c[i] == '/' && next == Some('/') {
            (i..c.len()).find(|&k| c[k] == '\n').unwrap_or(c.len())
        } else if c[i] == '\'' && c.get(i + 2) == Some(&'\'') {
            i + 3
        } else if c[i] == '\'' && next == Some('\\') {
            (i + 3..c.len())
                .find(|&k| c[k] == '\'')
                .map_or(c.len(), |k| k + 1)
        } else {
            out.push(c[i]);
            i += 1;
            continue;
        };
        let end = end.min(c.len());
        out.extend(
            c[i..end]
                .iter()
                .map(|&x| if x == '\n' { '\n' } else { ' ' }),
        );
        i = end;
    }
    out
}

/// The functions of `text` with bodies longer than `max` lines, as `name (N lines)`.
fn long_functions(text: &str, max: usize) -> Vec<String> {
    let code = blank_literals(text);
    let lines: Vec<&str> = code.lines().collect();
    let mut long = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        let Some(k) = t.find("fn ") else { continue };
        let qualifiers = [
            "pub",
            "pub(crate)",
            "pub(super)",
            "const",
            "async",
            "unsafe",
        ];
        if !t[..k].split_whitespace().all(|w| qualifiers.contains(&w)) {
            continue;
        }
        let name: String = t[k + 3..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened) = (0i64, false);
        for (j, l) in lines[i..].iter().enumerate() {
            if !opened && l.trim_end().ends_with(';') && !l.contains('{') {
                break; // a declaration without a body
            }
            for ch in l.chars() {
                match ch {
                    '{' => (depth, opened) = (depth + 1, true),
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if opened && depth <= 0 {
                if j + 1 > max {
                    long.push(format!("{name} ({} lines)", j + 1));
                }
                break;
            }
        }
    }
    long
}

#[test]
fn no_function_is_longer_than_a_reader_can_hold() {
    let files = workspace_sources();
    assert!(files.len() > 80, "only {} files", files.len());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut long = Vec::new();
    for p in files {
        for f in long_functions(&std::fs::read_to_string(&p).unwrap(), MAX_FN_LINES) {
            long.push(format!("{}: {f}", p.strip_prefix(root).unwrap().display()));
        }
    }
    assert!(
        long.is_empty(),
        "functions above {MAX_FN_LINES} lines: {long:?}"
    );
}

#[test]
fn the_function_checker_counts_bodies_and_skips_braces_in_literals() {
    let body = |n: usize| "    let x = 1;\n".repeat(n);
    let text = format!(
        "/// a {{ in a comment\npub(crate) fn long() {{\n{}}}\nfn short() {{\n    let s = \"}}\";\n    let r = r#\"{{\"#;\n    let c = '{{';\n}}\nfn decl();\n",
        body(4)
    );
    assert_eq!(long_functions(&text, 5), ["long (6 lines)"]);
    assert!(long_functions(&text, 6).is_empty());
    // the braces in the literals of `short` would make it run to the end if they counted
    assert_eq!(
        long_functions(&text, 3),
        ["long (6 lines)", "short (5 lines)"]
    );
}
