#![cfg(not(target_arch = "wasm32"))] // native: reads the sources
//! One direction of data: a module of the library may use only the modules declared before it in
//! `crate/src/lib.rs` (the order is written there once, lowest layer first). This test reads
//! lib.rs for the order, scans every source file under crate/src (the binary in crate/src/bin is
//! the top and is not scanned) for the top-level modules it names through `crate::` (also
//! grouped, `use crate::{a, b::C}`) or through `super::` paths that reach the crate root, and
//! fails on every use of a later module, naming the file, the line and both layers. Comments,
//! doc comments (intra-doc links are not dependencies) and string literals are skipped.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A top-level module named by a path in a file: (line, module).
type Uses = Vec<(usize, String)>;

/// The source with comments and string and char literals blanked (newlines kept, so lines stay).
fn code_only(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    let keep_lines = |s: &[u8], out: &mut String| {
        for &c in s {
            out.push(if c == b'\n' { '\n' } else { ' ' });
        }
    };
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            let end = src[i..].find('\n').map_or(b.len(), |e| i + e);
            keep_lines(&b[i..end], &mut out);
            i = end;
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            // Block comments nest in Rust.
            let (mut depth, mut j) = (1, i + 2);
            while j < b.len() && depth > 0 {
                if b[j] == b'/' && b.get(j + 1) == Some(&b'*') {
                    depth += 1;
                    j += 2;
                } else if b[j] == b'*' && b.get(j + 1) == Some(&b'/') {
                    depth -= 1;
                    j += 2;
                } else {
                    j += 1;
                }
            }
            keep_lines(&b[i..j], &mut out);
            i = j;
        } else if c == b'r' && (b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#')) && !ident_byte(i.checked_sub(1).map(|p| b[p])) {
            // Raw string r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&b'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                out.push(c as char);
                i += 1;
                continue;
            }
            let close: String = std::iter::once('"').chain(std::iter::repeat_n('#', hashes)).collect();
            let end = src[j + 1..].find(&close).map_or(b.len(), |e| j + 1 + e + close.len());
            keep_lines(&b[i..end], &mut out);
            i = end;
        } else if c == b'"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            let end = (j + 1).min(b.len());
            keep_lines(&b[i..end], &mut out);
            i = end;
        } else if c == b'\'' && (b.get(i + 1) == Some(&b'\\') || b.get(i + 2) == Some(&b'\'')) {
            // A char literal ('a', '\n', '\''); a lifetime ('a) has no closing quote.
            let mut j = i + 1;
            if b[j] == b'\\' {
                j += 2;
            }
            while j < b.len() && b[j] != b'\'' {
                j += 1;
            }
            let end = (j + 1).min(b.len());
            keep_lines(&b[i..end], &mut out);
            i = end;
        } else {
            // Copy one whole character (multi-byte ones too).
            let ch = src[i..].chars().next().unwrap();
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

fn ident_byte(c: Option<u8>) -> bool {
    c.is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_')
}

fn ident_at(s: &str) -> &str {
    let end = s.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(s.len());
    &s[..end]
}

fn skip_ws(s: &str) -> &str {
    s.trim_start()
}

/// The top-level modules a file names, by line. `module_path` is the file's module below the
/// crate root (`["settings"]` for settings/mod.rs, `["dynamics", "plates"]` for
/// dynamics/plates.rs), for resolving `super::`.
fn uses(code: &str, module_path: &[String]) -> Uses {
    let line_of = |pos: usize| code[..pos].matches('\n').count() + 1;
    let mut out = Uses::new();
    let bytes = code.as_bytes();
    let push_items = |pos: usize, rest: &str, out: &mut Uses| {
        let rest = skip_ws(rest);
        if let Some(group) = rest.strip_prefix('{') {
            // The group's top-level items: `a`, `b::C`, `c::{..}`.
            let (mut depth, mut item_start) = (0usize, true);
            for (k, ch) in group.char_indices() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && depth == 0 && !c.is_whitespace() => {
                        item_start = false;
                        let name = ident_at(&group[k..]);
                        if !name.is_empty() {
                            out.push((line_of(pos + k), name.to_string()));
                        }
                    }
                    _ => {}
                }
            }
        } else {
            let name = ident_at(rest);
            if !name.is_empty() {
                out.push((line_of(pos), name.to_string()));
            }
        }
    };
    let mut i = 0;
    while i < code.len() {
        let rest = &code[i..];
        // A path root, not the tail of another path (`a::crate::`) or of an identifier.
        let after_ident = ident_byte(i.checked_sub(1).map(|p| bytes[p]));
        let after_path = i >= 2 && &bytes[i - 2..i] == b"::";
        let before_ok = !(after_ident || after_path);
        if before_ok && rest.starts_with("crate::") {
            push_items(i, &rest["crate::".len()..], &mut out);
            i += "crate::".len();
        } else if before_ok && rest.starts_with("super::") {
            // Count the `super::`s; at the crate root the next segment is a top-level module.
            let mut r = rest;
            let mut ups = 0;
            while let Some(next) = r.strip_prefix("super::") {
                ups += 1;
                r = skip_ws(next);
            }
            if ups == module_path.len() {
                push_items(i, r, &mut out);
            }
            i += rest.len() - r.len();
        } else {
            i += rest.chars().next().unwrap().len_utf8();
        }
    }
    out
}

/// The top-level modules in the order lib.rs declares them (`pub mod x;` and `mod x;`).
fn layer_order(lib_rs: &str) -> Vec<String> {
    code_only(lib_rs)
        .lines()
        .filter_map(|l| {
            let l = l.trim();
            let l = l.strip_prefix("pub ").unwrap_or(l);
            l.strip_prefix("mod ").and_then(|m| m.strip_suffix(';')).map(|m| m.trim().to_string())
        })
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file below crate/src: `settings/mod.rs` -> `[settings]`.
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    let last = parts.pop().unwrap();
    match last.as_str() {
        "mod.rs" | "lib.rs" => {}
        f => parts.push(f.trim_end_matches(".rs").to_string()),
    }
    parts
}

#[test]
fn no_module_uses_a_module_declared_after_it_in_lib_rs() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("crate/src");
    let order = layer_order(&std::fs::read_to_string(src.join("lib.rs")).unwrap());
    assert!(order.len() >= 15, "lib.rs declares only {order:?}");
    let rank: BTreeMap<&str, usize> = order.iter().enumerate().map(|(i, m)| (m.as_str(), i)).collect();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let (mut checked, mut violations) = (0usize, Vec::new());
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        if rel.starts_with("bin") || rel == Path::new("lib.rs") {
            continue;
        }
        let path = module_path(rel);
        let own = path[0].as_str();
        let own_rank = *rank.get(own).unwrap_or_else(|| panic!("{}: module {own} is not declared in lib.rs", rel.display()));
        let code = code_only(&std::fs::read_to_string(file).unwrap());
        for (line, used) in uses(&code, &path) {
            let Some(&r) = rank.get(used.as_str()) else { continue };
            checked += 1;
            if r > own_rank {
                violations.push(format!(
                    "crate/src/{}:{line}: {own} (layer {}) uses {used} (layer {}), declared after it in lib.rs",
                    rel.display(),
                    own_rank + 1,
                    r + 1
                ));
            }
        }
    }
    // The scan found the crate's many uses of its own modules, so it is not looking at nothing.
    assert!(checked > 300, "only {checked} uses of the crate's modules found: is the scanner broken?");
    assert!(violations.is_empty(), "{} upward uses (the order is lib.rs's, lowest first):\n{}", violations.len(), violations.join("\n"));
}

#[test]
fn the_scanner_finds_grouped_super_and_plain_uses_and_skips_comments_and_strings() {
    let src = r##"
use crate::{geom::Vec3, report::{self, Summary}, io};
// use crate::figures;
/// [`crate::plots`] is only a link
let s = "crate::batch";
let r = r#"crate::bench"#;
let c = '"'; let l: &'static str = x;
fn f() { crate::loads::contact_force(); super::super::analysis::peaks(); super::local(); }
/* crate::demo /* nested */ crate::files */
"##;
    let code = code_only(src);
    let found: Vec<(usize, String)> = uses(&code, &["model".into(), "paths".into()]);
    let names: Vec<&str> = found.iter().map(|(_, m)| m.as_str()).collect();
    assert_eq!(names, ["geom", "report", "io", "loads", "analysis"]);
    assert_eq!(found[3].0, 8, "line numbers survive the blanking");
    // From a top-level module's own file, one `super::` reaches the root.
    assert_eq!(uses("super::report::x", &["analysis".into()]), vec![(1, "report".to_string())]);
    assert_eq!(
        layer_order("pub mod error;\n#[cfg(x)]\npub mod batch;\nmod private;\n// pub mod gone;\npub use x::Y;"),
        ["error", "batch", "private"]
    );
}
