//! The README and the pages under `docs/` show example files verbatim and
//! link to each other's sections; these tests keep both true.
//!
//! A copy of a file is marked by a comment line `<!-- file: PATH -->`
//! (PATH relative to the crate's root), or `<!-- file: PATH lines A-B -->`
//! for its lines A to B (counted from 1), directly before its fenced code
//! block, and the block must be the file's contents exactly, so a
//! documented program or scene cannot go stale (CI runs the files). Every
//! relative link `[text](page.md#anchor)` must name an existing file and,
//! in a markdown page, a heading with that anchor (GitHub's rule: lower
//! case, punctuation dropped, spaces as hyphens).

use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// README.md and every page under docs/, as (path relative to the root, text).
fn pages() -> Vec<(PathBuf, String)> {
    let mut paths = vec![PathBuf::from("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("docs"))
        .expect("docs/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .map(|p| p.strip_prefix(ROOT).unwrap().to_path_buf())
        .collect();
    docs.sort();
    paths.extend(docs);
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(Path::new(ROOT).join(&p)).unwrap();
            (p, text)
        })
        .collect()
}

/// The `(file, block)` pairs of a page's `<!-- file: PATH -->` markers.
fn marked_copies(text: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut copies = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(path) = line
            .strip_prefix("<!-- file: ")
            .and_then(|r| r.strip_suffix(" -->"))
        else {
            continue;
        };
        let fence = lines.get(i + 1).copied().unwrap_or("");
        assert!(
            fence.starts_with("```"),
            "the marker for {path} is not followed by a code fence"
        );
        let end = lines[i + 2..]
            .iter()
            .position(|l| *l == "```")
            .unwrap_or_else(|| panic!("the copy of {path} has no closing fence"));
        let block: String = lines[i + 2..i + 2 + end]
            .iter()
            .map(|l| format!("{l}\n"))
            .collect();
        copies.push((path.to_string(), block));
    }
    copies
}

#[test]
fn marked_copies_equal_their_files() {
    let mut seen = 0;
    for (page, text) in pages() {
        for (path, block) in marked_copies(&text) {
            let (file_path, lines) = match path.split_once(" lines ") {
                Some((f, range)) => {
                    let (a, b) = range.split_once('-').expect("lines A-B");
                    (
                        f,
                        Some((a.parse::<usize>().unwrap(), b.parse::<usize>().unwrap())),
                    )
                }
                None => (path.as_str(), None),
            };
            let whole = std::fs::read_to_string(Path::new(ROOT).join(file_path))
                .unwrap_or_else(|e| panic!("{}: {path}: {e}", page.display()));
            let file = match lines {
                Some((a, b)) => whole
                    .lines()
                    .skip(a - 1)
                    .take(b + 1 - a)
                    .map(|l| format!("{l}\n"))
                    .collect(),
                None => whole,
            };
            assert!(
                block == file,
                "{}'s copy of {path} differs from the file: paste the file again",
                page.display()
            );
            seen += 1;
        }
    }
    // The README's Rust program and scene, the scene reference's three
    // scenes and the Rust page's four-bar.
    assert!(seen >= 6, "only {seen} marked copies found");
}

/// GitHub's anchor of a heading.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a markdown page's headings (outside code blocks).
fn anchors(text: &str) -> Vec<String> {
    let mut fenced = false;
    let mut out = Vec::new();
    for line in text.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
        } else if !fenced && line.starts_with('#') {
            out.push(anchor(line.trim_start_matches('#')));
        }
    }
    out
}

/// The targets of the page's relative markdown links `](target)`.
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        let Some(end) = rest.find(')') else { break };
        let target = &rest[..end];
        if !target.contains("://") && !target.starts_with("mailto:") && !target.contains(' ') {
            out.push(target.to_string());
        }
    }
    out
}

#[test]
fn relative_links_name_existing_files_and_headings() {
    let mut checked = 0;
    for (page, text) in pages() {
        let dir = page.parent().unwrap_or(Path::new(""));
        for target in links(&text) {
            let (file, fragment) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let path = if file.is_empty() {
                page.clone()
            } else {
                dir.join(file)
            };
            let full = Path::new(ROOT).join(&path);
            assert!(
                full.exists(),
                "{}: link to {target}: {} does not exist",
                page.display(),
                path.display()
            );
            if let Some(fragment) = fragment {
                let linked = std::fs::read_to_string(&full).unwrap();
                assert!(
                    anchors(&linked).iter().any(|a| a == fragment),
                    "{}: link to {target}: no heading with anchor #{fragment} in {}",
                    page.display(),
                    path.display()
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 20, "only {checked} links checked");
}

#[test]
fn anchors_follow_githubs_rule() {
    assert_eq!(
        anchor(" Both formulations against Exudyn's cable"),
        "both-formulations-against-exudyns-cable"
    );
    assert_eq!(anchor(" `solver` keys"), "solver-keys");
    assert_eq!(
        anchor(" Forces, loads and time functions"),
        "forces-loads-and-time-functions"
    );
}
