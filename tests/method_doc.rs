#![cfg(not(target_arch = "wasm32"))] // native: reads the sources
//! The code cites the project's method document by section ("method.md §7b"): every section it
//! cites must exist in docs/method.md, so a renumbered or removed section fails here rather than
//! leaving citations that point nowhere.

use std::collections::BTreeSet;
use std::path::Path;

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs" || x == "js" || x == "md") {
            out.push(p);
        }
    }
}

#[test]
fn every_cited_section_of_the_method_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let method = std::fs::read_to_string(root.join("docs/method.md")).unwrap();
    // Headings "## 7. ..." and "### 7b. ...".
    let sections: BTreeSet<String> = method
        .lines()
        .filter_map(|l| l.strip_prefix("### ").or_else(|| l.strip_prefix("## ")))
        .filter_map(|h| h.split_once(". ").map(|(n, _)| n.to_string()))
        .collect();
    assert!(sections.len() >= 16, "docs/method.md has only the sections {sections:?}");
    let mut files = Vec::new();
    for dir in ["crate", "www", "tests"] {
        sources(&root.join(dir), &mut files);
    }
    files.push(root.join("README.md"));
    let (mut cited, mut missing) = (0, Vec::new());
    let cite = concat!("method.md ", "§");
    for f in files.iter().filter(|f| !f.ends_with("tests/method_doc.rs")) {
        let Ok(text) = std::fs::read_to_string(f) else { continue };
        for (line, l) in text.lines().enumerate() {
            for (at, _) in l.match_indices(cite) {
                let n: String = l[at + cite.len()..].chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
                cited += 1;
                if !sections.contains(&n) {
                    missing.push(format!("{}:{}: {cite}{n}", f.strip_prefix(root).unwrap().display(), line + 1));
                }
            }
        }
    }
    assert!(cited > 100, "only {cited} citations found");
    assert!(missing.is_empty(), "sections cited but not in docs/method.md:\n{}", missing.join("\n"));
}
