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
}

impl Outputs {
    /// Whether `name` is one of the program's files (or one's temporary name).
    pub fn owns(&self, name: &str) -> bool {
        let bare = name
            .strip_prefix('.')
            .and_then(|n| n.strip_suffix(".partial"))
            .unwrap_or(name);
        self.names.contains(&bare)
            || (self.patterns.iter()).any(|(p, s)| {
                bare.len() >= p.len() + s.len() && bare.starts_with(p) && bare.ends_with(s)
            })
    }

    /// The program's files in `dir`, sorted (none when `dir` does not exist).
    pub fn found(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        let entries = match std::fs::read_dir(dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
            Err(e) => return Err(Error::io(dir, e)),
        };
        let mut found = vec![];
        for entry in entries {
            let entry = entry.map_err(|e| Error::io(dir, e))?;
            let is_file = entry.file_type().map_err(|e| Error::io(dir, e))?.is_file();
            if is_file && self.owns(&entry.file_name().to_string_lossy()) {
                found.push(entry.path());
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
                    "holds the outputs of an earlier {} ({}{more}); give another output folder, \
                     --force to replace them, or --resume to continue that run",
                    self.program,
                    names.join(", ")
                ),
            ));
        }
        for f in &found {
            std::fs::remove_file(f).map_err(|e| Error::io(f, e))?;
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
    }
}
