//! One run per output folder: a folder that holds a program's outputs is not written into
//! again unless the user says to replace them (`--force`, which removes that program's own
//! files and nothing else) or to continue them (`--resume`).

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The files a program writes into its output folder: exact names, and name patterns as
/// (prefix, suffix) pairs; each also under its temporary name ([`super::temp_name`]).
#[derive(Debug, Clone, Copy)]
pub struct Outputs {
    /// The program, for messages (`lanes run`).
    pub program: &'static str,
    pub names: &'static [&'static str],
    pub patterns: &'static [(&'static str, &'static str)],
    /// Sub-folders (name patterns as (prefix, suffix)) and the outputs each holds: the runs of
    /// `lanes reproduce`, the LAMMPS and engine folders of `lanes lammps verify`.
    pub folders: &'static [(&'static str, &'static str, &'static Outputs)],
}

/// Whether `name` matches the (prefix, suffix) pattern.
fn matches(name: &str, (p, s): (&str, &str)) -> bool {
    name.len() >= p.len() + s.len() && name.starts_with(p) && name.ends_with(s)
}

impl Outputs {
    /// Whether `name` is one of the program's files (or one's temporary name).
    pub fn owns(&self, name: &str) -> bool {
        let bare = name
            .strip_prefix('.')
            .and_then(|n| n.strip_suffix(".partial"))
            .unwrap_or(name);
        self.names.contains(&bare) || (self.patterns.iter()).any(|&(p, s)| matches(bare, (p, s)))
    }

    /// The program's files in `dir` and in its sub-folders, sorted (none when `dir` does not
    /// exist).
    pub fn found(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        let entries = match std::fs::read_dir(dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
            Err(e) => return Err(Error::io(dir, e)),
        };
        let mut found = vec![];
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(dir, e))?;
            let kind = entry.file_type().map_err(|e| Error::io(dir, e))?;
            let name = entry.file_name().to_string_lossy().to_string();
            if kind.is_file() && self.owns(&name) {
                found.push(entry.path());
            } else if kind.is_dir() {
                for &(p, s, inner) in self.folders {
                    if matches(&name, (p, s)) {
                        found.extend(inner.found(&entry.path())?);
                        break;
                    }
                }
            }
        }
        found.sort();
        Ok(found)
    }

    /// Make `dir` ready for a new run: created when missing; refused when it holds the
    /// program's files, unless `replace`, which removes those files (and no other).
    pub fn claim(&self, dir: &Path, replace: bool) -> Result<()> {
        if dir.exists() && !dir.is_dir() {
            return Err(Error::io(dir, "exists and is not a folder"));
        }
        let found = self.found(dir)?;
        if !found.is_empty() && !replace {
            let names: Vec<String> = (found.iter().take(3))
                .map(|p| {
                    p.file_name()
                        .unwrap_or_default()
                        .to_string_lossy()
                        .to_string()
                })
                .collect();
            let more = match found.len() > 3 {
                true => format!(" and {} more", found.len() - 3),
                false => String::new(),
            };
            return Err(Error::io(
                dir,
                format!(
                    "holds the outputs of an earlier {} ({}{more}); give another output folder{}",
                    self.program,
                    names.join(", "),
                    match self.program {
                        "lanes run" =>
                            ", --force to replace them, or --resume to continue that run",
                        _ => " or --force to replace them",
                    }
                ),
            ));
        }
        for f in &found {
            std::fs::remove_file(f).map_err(|e| Error::io(f, e))?;
        }
        // Sub-folders left empty by the removal go too (a folder holding a file lanes did not
        // write stays, with that file).
        let mut parents: Vec<&Path> = found.iter().filter_map(|f| f.parent()).collect();
        parents.sort_by_key(|p| std::cmp::Reverse(p.components().count()));
        parents.dedup();
        for p in parents {
            if p != dir && p.starts_with(dir) {
                let _ = std::fs::remove_dir(p);
            }
        }
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))
    }
}

#[cfg(test)]
mod tests {
    use super::Outputs;

    const OUT: Outputs = Outputs {
        program: "test",
        names: &["summary.json", "a.csv"],
        patterns: &[("snap_", ".png")],
        folders: &[("run_", "", &INNER)],
    };
    const INNER: Outputs = Outputs {
        program: "test",
        names: &["x.csv"],
        patterns: &[],
        folders: &[],
    };

    #[test]
    fn owns_its_names_patterns_and_temporaries_only() {
        for n in [
            "summary.json",
            ".a.csv.partial",
            "snap_020.png",
            ".snap_1.png.partial",
        ] {
            assert!(OUT.owns(n), "{n}");
        }
        for n in ["notes.txt", "a.csv~", "snap_.pn", "b.csv", ".summary.json"] {
            assert!(!OUT.owns(n), "{n}");
        }
    }

    #[test]
    fn claim_refuses_a_used_folder_and_force_removes_only_its_files() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("out");
        OUT.claim(&d, false).unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        OUT.claim(&d, false).unwrap();
        std::fs::write(d.join("a.csv"), "1").unwrap();
        std::fs::write(d.join("snap_020.png"), "1").unwrap();
        let e = OUT.claim(&d, false).unwrap_err().to_string();
        assert!(
            e.contains("a.csv, snap_020.png") && e.contains("--force"),
            "{e}"
        );
        OUT.claim(&d, true).unwrap();
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec!["notes.txt"]);
        // Sub-folders: their files count; --force empties them and removes them when empty.
        for r in ["run_1", "run_2"] {
            std::fs::create_dir_all(d.join(r)).unwrap();
            std::fs::write(d.join(r).join("x.csv"), "1").unwrap();
        }
        std::fs::write(d.join("run_2").join("keep.txt"), "mine").unwrap();
        let e = OUT.claim(&d, false).unwrap_err().to_string();
        assert!(e.contains("x.csv"), "{e}");
        OUT.claim(&d, true).unwrap();
        assert!(!d.join("run_1").exists());
        let left: Vec<_> = std::fs::read_dir(d.join("run_2"))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec!["keep.txt"]);
    }
}
