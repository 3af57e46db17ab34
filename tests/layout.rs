//! The repository's layout: no run's outputs are tracked outside `reference/` (a folder a run
//! wrote, committed by mistake at the top level, fails here).

use std::path::Path;

/// Files only a run writes.
const RUN_FILES: [&str; 5] = [
    "run.json",
    "checkpoint.json",
    "summary.json",
    "timeseries.csv",
    "trajectory.lammpstrj",
];

#[test]
fn no_run_output_is_tracked_outside_reference() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new("git")
        .args(["ls-files"])
        .current_dir(root)
        .output();
    let listed = match out {
        Ok(o) if o.status.success() => String::from_utf8(o.stdout).unwrap(),
        // Not a git checkout (a source archive): the folders on disk instead.
        _ => {
            let mut v = vec![];
            for e in std::fs::read_dir(root).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    for f in std::fs::read_dir(&p).unwrap() {
                        let f = f.unwrap().path();
                        v.push(f.strip_prefix(root).unwrap().display().to_string());
                    }
                }
            }
            v.join("\n")
        }
    };
    let stray: Vec<&str> = listed
        .lines()
        .filter(|f| {
            RUN_FILES
                .iter()
                .any(|r| f.ends_with(&format!("/{r}")) || f == r)
        })
        .filter(|f| !(f.starts_with("reference/") || f.starts_with("tests/")))
        .collect();
    assert!(
        stray.is_empty(),
        "run outputs tracked outside reference/: {stray:?}"
    );
}

/// `text` without its `#[cfg(test)]` items (a test module to its closing brace).
fn without_tests(text: &str) -> String {
    let (mut out, mut i) = (String::new(), 0);
    while let Some(k) = text[i..].find("#[cfg(test)]").map(|k| k + i) {
        out.push_str(&text[i..k]);
        // The item's body, or its end when it has none (`mod tests;`, a `use`): the first `{`
        // or `;` outside brackets (an array type `[T; 2]` in a signature holds a `;`).
        let mut nesting = 0i64;
        let start = k + "#[cfg(test)]".len();
        let first = text[start..].char_indices().find(|&(_, c)| {
            nesting += match c {
                '(' | '[' => 1,
                ')' | ']' => -1,
                _ => 0,
            };
            nesting == 0 && (c == '{' || c == ';')
        });
        let (brace, semi) = match first {
            Some((n, '{')) => (Some(n + start - k), None),
            Some((n, _)) => (None, Some(n + start - k)),
            None => (None, None),
        };
        let Some(j) = brace.filter(|&b| semi.is_none_or(|s| b < s)).map(|b| b + k) else {
            i = semi.map_or(text.len(), |s| s + k + 1);
            continue;
        };
        let mut depth = 0i64;
        let mut end = text.len();
        for (n, c) in text[j..].char_indices() {
            depth += match c {
                '{' => 1,
                '}' => -1,
                _ => 0,
            };
            if depth == 0 {
                end = j + n + 1;
                break;
            }
        }
        i = end;
    }
    out.push_str(&text[i..]);
    out
}

/// The crate's top-level modules and what each names of the others (`crate::m`), test modules
/// (from `#[cfg(test)]` on) left out.
fn module_uses() -> std::collections::BTreeMap<String, std::collections::BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = vec![];
    let mut stack = vec![src.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            match p.is_dir() {
                true => stack.push(p),
                false if p.extension().is_some_and(|x| x == "rs") => files.push(p),
                false => {}
            }
        }
    }
    let mut uses = std::collections::BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        let module = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = module.trim_end_matches(".rs").to_string();
        if ["main", "lib"].contains(&module.as_str()) {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        let code = without_tests(&text);
        let code = code.as_str();
        let entry: &mut std::collections::BTreeSet<String> =
            uses.entry(module.clone()).or_default();
        for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
            for part in line.split("crate::").skip(1) {
                let name: String = part
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty()
                    && name != module
                    && !["Error", "Result"].contains(&name.as_str())
                {
                    entry.insert(name);
                }
            }
        }
    }
    uses
}

/// The modules depend on each other without a cycle (the layers of docs/architecture.md): a
/// module that names one above it fails here with the cycle.
#[test]
fn modules_form_layers_without_a_cycle() {
    let uses = module_uses();
    assert!(
        uses.len() > 20 && uses["recipe"].contains("config"),
        "{uses:?}"
    );
    // Depth-first search for a back edge.
    fn visit(
        m: &str,
        uses: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut std::collections::BTreeSet<String>,
    ) {
        if done.contains(m) {
            return;
        }
        if let Some(k) = path.iter().position(|p| p == m) {
            panic!("a cycle of modules: {} -> {m}", path[k..].join(" -> "));
        }
        path.push(m.to_string());
        for n in uses.get(m).into_iter().flatten() {
            if uses.contains_key(n) {
                visit(n, uses, path, done);
            }
        }
        path.pop();
        done.insert(m.to_string());
    }
    let mut done = Default::default();
    for m in uses.keys() {
        visit(m, &uses, &mut vec![], &mut done);
    }
}
