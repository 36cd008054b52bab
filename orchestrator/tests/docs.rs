//! The repository stands alone: no citation of the specification documents it grew from
//! remains, and every `docs/<file>.md#<anchor>` cited anywhere names a heading that exists.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Text files of the repository (not build output, not the virtual environment).
fn text_files() -> Vec<PathBuf> {
    const SKIP: [&str; 6] = ["target", ".git", ".venv", "out", "node_modules", "__pycache__"];
    const EXT: [&str; 11] = [
        "rs", "toml", "md", "py", "sh", "html", "xml", "c", "h", "txt", "yml",
    ];
    let mut out = Vec::new();
    let mut stack = vec![repo()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                if !SKIP.contains(&name.as_str()) {
                    stack.push(p);
                }
            } else if p
                .extension()
                .is_some_and(|x| EXT.contains(&x.to_string_lossy().as_ref()))
            {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

fn anchors(doc: &Path) -> BTreeSet<String> {
    std::fs::read_to_string(doc)
        .unwrap_or_default()
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| slug(l.trim_start_matches('#')))
        .collect()
}

#[test]
fn no_citation_of_the_external_specification_remains() {
    // spelt in pieces so that this file does not match itself
    let spec = ["SP", "EC"].concat();
    let notes = ["FMI-", "NOTES"].concat();
    let mut found = Vec::new();
    for f in text_files() {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        for (n, line) in text.lines().enumerate() {
            let cites_spec = line.match_indices(&spec).any(|(i, _)| {
                let rest = &line[i + spec.len()..];
                let before_ok = !line[..i].ends_with(|c: char| c.is_ascii_alphanumeric() || c == '_');
                before_ok
                    && (rest.starts_with(" §")
                        || rest.starts_with(".md")
                        || rest.starts_with('§')
                        || rest.starts_with("'s ")
                        || rest
                            .strip_prefix(' ')
                            .is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit())))
            });
            if cites_spec || line.contains(&notes) {
                found.push(format!("{}:{}: {}", f.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "{} citations left:\n{}",
        found.len(),
        found.join("\n")
    );
}

#[test]
fn every_cited_docs_anchor_exists() {
    let docs = repo().join("docs");
    let mut missing = Vec::new();
    for f in text_files() {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        for (n, line) in text.lines().enumerate() {
            for (i, _) in line.match_indices(".md#") {
                // the file name before ".md#"
                let start = line[..i]
                    .rfind(|c: char| !(c.is_alphanumeric() || c == '-' || c == '_'))
                    .map_or(0, |k| k + 1);
                let name = &line[start..i];
                let doc = docs.join(format!("{name}.md"));
                if !doc.is_file() {
                    continue;
                }
                let anchor: String = line[i + 4..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '-' || *c == '_')
                    .collect();
                if !anchors(&doc).contains(&anchor) {
                    missing.push(format!("{}:{}: {name}.md#{anchor}", f.display(), n + 1));
                }
            }
        }
    }
    assert!(
        missing.is_empty(),
        "anchors that do not exist:\n{}",
        missing.join("\n")
    );
}

#[path = "docs_cite/resolve.rs"]
mod resolve;

/// The documents whose citations must resolve: every Markdown file of the repository.
fn markdown_files() -> Vec<PathBuf> {
    text_files()
        .into_iter()
        .filter(|f| f.extension().is_some_and(|x| x == "md"))
        .collect()
}

/// The lines of a Markdown text outside fenced code blocks, numbered from 1: what is cited
/// in prose (a block's shell commands and layout trees are not citations).
fn prose_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut fenced = false;
    text.lines().enumerate().filter_map(move |(n, line)| {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            return None;
        }
        (!fenced).then_some((n + 1, line))
    })
}

/// The code spans of a Markdown text outside fenced blocks, with their line numbers.
fn code_spans(text: &str) -> Vec<(usize, String)> {
    prose_lines(text)
        .flat_map(|(n, line)| {
            line.split('`')
                .skip(1)
                .step_by(2)
                .map(move |s| (n, s.to_string()))
        })
        .collect()
}

/// `a::b::C` (optionally with `()`), split at `::`, when the span is nothing else.
fn rust_path(span: &str) -> Option<Vec<&str>> {
    let s = span.strip_suffix("()").unwrap_or(span);
    let segs: Vec<&str> = s.split("::").collect();
    let ident = |x: &str| {
        x.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_')
            && x.chars().all(|c| c.is_alphanumeric() || c == '_')
    };
    (segs.len() >= 2 && segs.iter().all(|x| ident(x))).then_some(segs)
}

#[test]
fn every_cited_rust_item_exists() {
    let ws = resolve::Workspace::load(&repo());
    let mut missing = Vec::new();
    for f in markdown_files() {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        for (n, span) in code_spans(&text) {
            let Some(path) = rust_path(&span) else { continue };
            let ok = if ws.has_crate(path[0]) {
                ws.resolves(&path)
            } else if path.len() == 2 && path[0].starts_with(|c: char| c.is_ascii_uppercase()) {
                // `Type::member` without its crate: checked when the workspace has that type
                ws.type_member(path[0], path[1]).unwrap_or(true)
            } else {
                true
            };
            if !ok {
                missing.push(format!("{}:{n}: `{span}`", f.display()));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "Rust items cited that do not exist (renamed or moved? cite the item as it is now):\n{}",
        missing.join("\n")
    );
}

#[test]
fn the_resolver_finds_items_through_modules_reexports_and_impls_and_rejects_others() {
    let ws = resolve::Workspace::load(&repo());
    // a module's function, a re-export at the crate root, a method, a field, a variant
    assert!(ws.resolves(&["fmi2_model", "hint", "did_you_mean"]));
    assert!(ws.resolves(&["cosim", "Scenario"]));
    assert!(ws.resolves(&["cosim", "scenario", "Scenario", "from_file"]));
    assert!(ws.resolves(&["cosim", "RunOptions", "out_dir"]));
    assert!(ws.resolves(&["cosim", "Algorithm", "Jacobi"]));
    // what does not exist, and a private item's path through a module that does not export it
    assert!(!ws.resolves(&["cosim", "no_such_item"]));
    assert!(!ws.resolves(&["cosim", "scenario", "Scenario", "no_such_method"]));
    assert!(!ws.resolves(&["fmu_uav", "rhs"]));
    assert_eq!(ws.type_member("Scenario", "from_file"), Some(true));
    assert_eq!(ws.type_member("Scenario", "no_such_method"), Some(false));
    assert_eq!(ws.type_member("NoSuchType", "x"), None);
    // through a type alias (`type Uav = AgentModel<..>`)
    assert_eq!(ws.type_member("Uav", "write_outputs"), Some(true));
    assert_eq!(ws.type_member("Uav", "no_such_method"), Some(false));
}

/// Paths in a code span or a link target that name a repository file (a top-level folder
/// of the repository first, a file extension last).
fn cited_files(text: &str) -> Vec<(usize, String)> {
    const EXT: [&str; 11] = [
        ".rs", ".md", ".toml", ".py", ".sh", ".c", ".h", ".json", ".xml", ".html", ".txt",
    ];
    let mut out = Vec::new();
    for (n, line) in prose_lines(text) {
        let spans = line
            .split('`')
            .skip(1)
            .step_by(2)
            .flat_map(|s| s.split_whitespace());
        let links = line.match_indices("](").filter_map(|(i, _)| {
            let rest = &line[i + 2..];
            rest.find(')').map(|j| &rest[..j])
        });
        for cand in spans.chain(links) {
            let cand = cand
                .split('#')
                .next()
                .unwrap_or("")
                .trim_end_matches([',', '.', ':', ';']);
            let file_like = cand.contains('/')
                && EXT.iter().any(|e| cand.ends_with(e))
                && !cand.contains(['*', '<', '>', '{', '$', '?'])
                && !cand.starts_with("http");
            if file_like {
                out.push((n, cand.to_string()));
            }
        }
    }
    out
}

#[test]
fn every_cited_repository_file_exists() {
    let root = repo();
    // folders a fresh clone has (not build output or what a run writes)
    let tops: BTreeSet<String> = std::fs::read_dir(&root)
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.') && !["target", "out", "node_modules"].contains(&n.as_str()))
        .collect();
    let mut missing = Vec::new();
    for f in markdown_files() {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        let dir = f.parent().unwrap();
        for (n, p) in cited_files(&text) {
            let rel = p.trim_start_matches("./");
            let in_repo = tops.contains(rel.split('/').next().unwrap_or(""));
            let relative_to_doc = rel.starts_with("../") || dir.join(rel).exists();
            if !in_repo && !relative_to_doc {
                continue;
            }
            if !root.join(rel).exists() && !dir.join(rel).exists() {
                missing.push(format!("{}:{n}: {p}", f.display()));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "files cited that do not exist (moved? cite the file where it is now):\n{}",
        missing.join("\n")
    );
}
