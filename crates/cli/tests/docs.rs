//! The configuration example of README.md is valid (the docs are tested as code, as
//! lumol's `tests/docs.rs` does; the example sweep plan is tested in `tests/sweep.rs`).

use polytube_io::config::RunConfig;

#[test]
fn the_readme_config_example_parses_and_validates() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let start = readme.find("```toml\n").expect("a toml block in README.md") + 8;
    let end = start + readme[start..].find("```").unwrap();
    let cfg = RunConfig::from_str(&readme[start..end], "README.md").unwrap();
    cfg.validate().unwrap();
    assert_eq!(cfg.model.n, 20);
    assert_eq!(cfg.dynamics.clamp_rings, 2);
    assert_eq!(cfg.dynamics.initial, polytube_core::InitialShape::Arc);
}

/// The name of the design specification the project was built from, which users do not
/// get: nothing in the repository may point at it (the user guide in docs/ says it all).
/// Built at run time so that this file does not name it either.
fn needle() -> String {
    ["SP", "EC"].concat()
}

/// The lines where `text` names [`needle`] as a word.
fn mentions_spec(text: &str) -> Vec<usize> {
    let b = text.as_bytes();
    let needle = needle();
    text.match_indices(needle.as_str())
        .filter(|&(i, _)| {
            let word = |c: Option<&u8>| c.is_some_and(|c| c.is_ascii_alphanumeric() || *c == b'_');
            !word(i.checked_sub(1).and_then(|j| b.get(j))) && !word(b.get(i + 4))
        })
        .map(|(i, _)| text[..i].matches('\n').count() + 1)
        .collect()
}

fn text_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out_dir_or_skip(&p, out);
        } else if p
            .extension()
            .is_some_and(|x| ["rs", "toml", "md", "py"].contains(&x.to_str().unwrap_or("")))
        {
            out.push(p);
        }
    }
}

fn out_dir_or_skip(p: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    let name = p.file_name().unwrap().to_string_lossy();
    // Build output and hidden folders.
    if !(name == "target" || name.starts_with('.')) {
        text_files(p, out);
    }
}

#[test]
fn the_sources_and_docs_refer_to_no_specification_outside_the_repository() {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let mut files = Vec::new();
    for d in ["crates", "docs", "examples", "python"] {
        text_files(&root.join(d), &mut files);
    }
    for f in [
        "README.md",
        "ARCHITECTURE.md",
        "REPRODUCTION.md",
        "pyproject.toml",
    ] {
        files.push(root.join(f));
    }
    let mut found = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(root).unwrap().to_string_lossy().into_owned();
        let lines = mentions_spec(&std::fs::read_to_string(f).unwrap_or_default());
        found.extend(lines.into_iter().map(|l| format!("{rel}:{l}")));
    }
    assert!(files.len() > 50, "only {} files scanned", files.len());
    assert!(
        found.is_empty(),
        "mentions of {}, which is not in the repository: {found:?}",
        needle()
    );
}
