//! No module cycle inside any crate of the workspace, and the planner's layers (file format → problem → motion → closed loop → study) import only downwards (ARCHITECTURE.md); read from the sources' `crate::module` paths, comments excluded.

use std::collections::{BTreeMap, BTreeSet};

/// The source folders of the workspace's crates (their top-level modules).
fn crate_sources() -> Vec<std::path::PathBuf> {
    let root = ffsm_tests::workspace_root();
    let mut dirs: Vec<_> = std::fs::read_dir(root.join("crates"))
        .expect("crates/ is readable")
        .map(|e| e.expect("directory entry").path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    dirs.push(root.join("xtask/src"));
    dirs.sort();
    dirs
}

/// Module name → the crate modules its code names (`crate::x`), comments excluded, for the
/// top-level modules of the crate whose sources are in `dir`.
fn graph(dir: &std::path::Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(dir).expect("src is readable") {
        let path = entry.expect("directory entry").path();
        if path.extension().is_some_and(|e| e == "rs") {
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            if name != "lib" && name != "main" {
                files.insert(name, std::fs::read_to_string(&path).expect("readable"));
            }
        }
    }
    let modules: BTreeSet<String> = files.keys().cloned().collect();
    let mut g = BTreeMap::new();
    for (name, text) in &files {
        let mut deps = BTreeSet::new();
        for line in text.lines() {
            let code = line.split("//").next().unwrap_or("");
            let mut rest = code;
            while let Some(i) = rest.find("crate::") {
                rest = &rest[i + "crate::".len()..];
                let ident: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if modules.contains(&ident) && ident != *name {
                    deps.insert(ident.clone());
                }
                // `use crate::{a, b::c}` groups.
                if let Some(inner) = rest.strip_prefix('{') {
                    let group = inner.split('}').next().unwrap_or("");
                    for part in group.split(',') {
                        let head: String = part
                            .trim()
                            .chars()
                            .take_while(|c| c.is_alphanumeric() || *c == '_')
                            .collect();
                        if modules.contains(&head) && head != *name {
                            deps.insert(head);
                        }
                    }
                }
            }
        }
        g.insert(name.clone(), deps);
    }
    g
}

/// A cycle of `g`, if there is one (depth-first search with colours).
fn find_cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for d in g.get(n).into_iter().flatten() {
            match state.get(d.as_str()).copied().unwrap_or(0) {
                1 => {
                    let i = stack.iter().position(|s| s == d).unwrap_or(0);
                    let mut c = stack[i..].to_vec();
                    c.push(d.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(d, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in g.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, g, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn no_crate_has_a_module_cycle() {
    let dirs = crate_sources();
    assert!(dirs.len() >= 8, "read {dirs:?}");
    for dir in dirs {
        let g = graph(&dir);
        println!("{}:", dir.display());
        for (m, deps) in &g {
            println!(
                "  {m} -> {}",
                deps.iter().cloned().collect::<Vec<_>>().join(", ")
            );
        }
        assert!(!g.is_empty(), "no modules read in {}", dir.display());
        assert_eq!(find_cycle(&g), None, "module cycle in {}", dir.display());
    }
}

#[test]
fn the_planner_layers_import_only_downwards() {
    let g = graph(&ffsm_tests::workspace_root().join("crates/ffsm-planner/src"));
    assert!(g.len() >= 10, "expected the planner's modules, read {g:?}");
    // file (format) and the leaves know no planner module but the error type.
    for leaf in ["file", "error", "weights", "metrics"] {
        assert!(
            g[leaf].iter().all(|d| d == "error"),
            "{leaf} imports {:?}",
            g[leaf]
        );
    }
    // Nothing below the study imports it; nothing below the problem imports the loop.
    for (m, deps) in &g {
        if m != "study" {
            assert!(!deps.contains("study"), "{m} imports study");
        }
        if [
            "file",
            "problem",
            "trajectory",
            "ik",
            "desired",
            "replan",
            "scp",
        ]
        .contains(&m.as_str())
        {
            for upper in ["plan", "closed_loop", "controller", "adapt", "constraints"] {
                assert!(!deps.contains(upper), "{m} imports {upper}");
            }
        }
    }
    assert!(!g["problem"].contains("plan") && g["study"].contains("plan"));
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let mut g = BTreeMap::new();
    g.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    g.insert("b".to_string(), BTreeSet::from(["c".to_string()]));
    g.insert("c".to_string(), BTreeSet::from(["a".to_string()]));
    let c = find_cycle(&g).expect("a → b → c → a");
    assert_eq!(c.first(), c.last());
    assert_eq!(c.len(), 4);
    g.insert("c".to_string(), BTreeSet::new());
    assert_eq!(find_cycle(&g), None);
}
