//! One writer per folder, and a manifest of what it wrote.
//!
//! Every lanes command that writes a folder (`run`, `run --resume`, `sweep`, `reproduce`,
//! `analyze -o`, `lammps verify -o`, `lammps export -o`) holds it as a [`Folder`] for its whole
//! life:
//! - an exclusive advisory lock (`flock`) on [`LOCK`] in it, which the kernel releases when the
//!   process ends, however it ends (a SIGKILL leaves no stale lock); a second writer is refused
//!   in one line naming the folder and the holder's pid (read from `/proc/locks`);
//! - a manifest (`run.json`, `sweep.json`, ...: the command's own record plus `status`,
//!   `written` and `folders`) that lists every file the command writes *before* the file is
//!   created ([`Folder::file`]), and every sub-folder another writer fills with its own manifest
//!   ([`Folder::child`]: the runs of a sweep, the sweeps of a reproduction);
//! - `--force` removes exactly what the old manifest lists (and, through the sub-folders'
//!   manifests, what they list), never a file by its name or a prefix: anything else in the
//!   folder stays, whatever its name. Without `--force` the refusal lists what would be removed
//!   and what is not lanes' and would be kept;
//! - a file that exists but is not in the manifest is never replaced ([`Folder::file`] refuses
//!   it), so a command never overwrites a file it did not write.
//!
//! Temporary names (`.NAME.partial`) of listed files, the manifest's own temporary and the lock
//! file are the folder's too.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::BTreeSet;
use std::os::unix::fs::OpenOptionsExt;
use std::os::unix::io::AsRawFd;
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The lock file every lanes folder holds.
pub const LOCK: &str = ".lanes.lock";

/// What writes a folder: the program (for messages), its manifest's name and the manifest's
/// format version.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Kind {
    /// `lanes run`.
    pub program: &'static str,
    /// `run.json`.
    pub manifest: &'static str,
    /// The manifest's version this build writes (older ones carry no file list).
    pub version: u32,
    /// What else the refusal of a used folder offers (`, or --resume DIR to continue it`).
    pub hint: &'static str,
}

/// Where a folder's writer is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Being written (or killed while being written: nothing else is told then).
    Running,
    /// Stopped by a signal after a checkpoint; the command that continues is in its message.
    Stopped,
    /// Ended with an error.
    Failed,
    /// Every output written.
    Complete,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::Stopped => "stopped",
            Status::Failed => "failed",
            Status::Complete => "complete",
        }
    }
}

/// A sub-folder written by another writer, with the name of its manifest.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Child {
    pub path: String,
    pub manifest: String,
}

/// The part of every manifest this module keeps.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Ledger {
    #[serde(default)]
    written: BTreeSet<String>,
    #[serde(default)]
    folders: BTreeSet<Child>,
}

/// A manifest as read from a folder.
#[derive(Debug, Clone)]
pub enum Existing {
    /// No manifest.
    None,
    /// A manifest of this build's version: the command's record (without the keys this module
    /// keeps) and the status.
    Current(Map<String, Value>, Status),
    /// A manifest that cannot be used: why.
    Unusable(String),
}

/// A locked folder whose manifest has been read but not yet taken up ([`Locked::fresh`],
/// [`Locked::resume`]).
pub struct Locked {
    dir: PathBuf,
    kind: &'static Kind,
    lock: std::fs::File,
    existing: Existing,
    ledger: Ledger,
}

/// A folder held by this process: locked, with its manifest (see the module doc). Cheap to
/// clone (shared); the manifest is rewritten (atomically) whenever it changes.
#[derive(Clone)]
pub struct Folder(Arc<Inner>);

struct Inner {
    dir: PathBuf,
    kind: &'static Kind,
    _lock: std::fs::File,
    state: Mutex<State>,
}

struct State {
    record: Map<String, Value>,
    status: Status,
    ledger: Ledger,
}

impl Locked {
    /// The manifest found in the folder.
    pub fn existing(&self) -> &Existing {
        &self.existing
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The files (and links) in the folder that its manifest does not list, nor any of its
    /// sub-folders' manifests: what lanes did not write here.
    pub fn foreign(&self) -> Vec<PathBuf> {
        let mut held = vec![];
        let mut owned = Owned::default();
        if let Existing::Current(..) = self.existing {
            // A sub-folder that cannot be read counts as foreign (its files are listed).
            let _ = owned.add_folder(&self.dir, self.kind.manifest, &self.ledger, &mut held);
        }
        foreign_files(&self.dir, &owned)
    }

    /// Start the folder afresh with `record` as the command's own fields: refused when it
    /// holds an earlier manifest of this kind unless `replace`, which removes what that
    /// manifest lists (and nothing else) first.
    pub fn fresh(self, replace: bool, record: Map<String, Value>) -> Result<Folder> {
        let manifest = self.dir.join(self.kind.manifest);
        match &self.existing {
            Existing::None => {
                // A writer killed while it wrote its first manifest left only the temporary.
                remove_if_there(&super::temp_name(&manifest))?;
            }
            Existing::Unusable(why) => {
                return Err(Error::io(
                    &manifest,
                    format!(
                        "{why}: lanes cannot tell which files of {} are its own, so it removes none; remove them by hand or give another output folder",
                        self.dir.display()
                    ),
                ));
            }
            Existing::Current(..) => {
                let mut held = vec![];
                let mut owned = Owned::default();
                owned.add_folder(&self.dir, self.kind.manifest, &self.ledger, &mut held)?;
                if !replace {
                    return Err(self.refusal(&owned));
                }
                owned.remove(&self.dir)?;
            }
        }
        let folder = Folder(Arc::new(Inner {
            dir: self.dir,
            kind: self.kind,
            _lock: self.lock,
            state: Mutex::new(State {
                record,
                status: Status::Running,
                ledger: Ledger::default(),
            }),
        }));
        folder.persist()?;
        Ok(folder)
    }

    /// Take up the folder's manifest as it is (a killed run continued, a sweep of the same
    /// arguments); its status becomes running.
    pub fn resume(self) -> Result<Folder> {
        let manifest = self.dir.join(self.kind.manifest);
        let record = match self.existing {
            Existing::Current(record, _) => record,
            Existing::None => {
                return Err(Error::io(
                    &manifest,
                    format!(
                        "not found: {} holds nothing to continue",
                        self.dir.display()
                    ),
                ));
            }
            Existing::Unusable(why) => return Err(Error::io(&manifest, why)),
        };
        let folder = Folder(Arc::new(Inner {
            dir: self.dir,
            kind: self.kind,
            _lock: self.lock,
            state: Mutex::new(State {
                record,
                status: Status::Running,
                ledger: self.ledger,
            }),
        }));
        folder.persist()?;
        Ok(folder)
    }

    /// What `--force` would remove here and what it would keep, for a refusal: `N file(s): a,
    /// b, c and K more; it keeps the M file(s) lanes did not write (x, y)`.
    pub fn removal(&self) -> Result<String> {
        let mut held = vec![];
        let mut owned = Owned::default();
        if let Existing::Current(..) = self.existing {
            owned.add_folder(&self.dir, self.kind.manifest, &self.ledger, &mut held)?;
        }
        let (files, kept) = self.listing(&owned);
        Ok(format!("{files}{kept}"))
    }

    /// The listed files (`N file(s): a, b, c and K more`) and the others (`; it keeps the M
    /// file(s) lanes did not write (x, y)`, empty when none).
    fn listing(&self, owned: &Owned) -> (String, String) {
        let dir = &self.dir;
        let shown = |paths: &[PathBuf]| {
            let names: Vec<String> = (paths.iter().take(3))
                .map(|p| p.strip_prefix(dir).unwrap_or(p).display().to_string())
                .collect();
            let more = match paths.len() > 3 {
                true => format!(" and {} more", paths.len() - 3),
                false => String::new(),
            };
            format!("{}{more}", names.join(", "))
        };
        // Shallow files first: the folder's own before its sub-folders'.
        let by_depth = |mut v: Vec<PathBuf>| {
            v.sort_by_key(|p| (p.components().count(), p.clone()));
            v
        };
        let files = by_depth(owned.listed_files());
        let foreign = by_depth(foreign_files(dir, owned));
        let kept = match foreign.is_empty() {
            true => String::new(),
            false => format!(
                "; it keeps the {} file(s) lanes did not write ({})",
                foreign.len(),
                shown(&foreign)
            ),
        };
        (format!("{} file(s): {}", files.len(), shown(&files)), kept)
    }

    /// The one-line refusal of a folder holding an earlier writer's outputs: what `--force`
    /// would remove and what it would keep.
    fn refusal(&self, owned: &Owned) -> Error {
        let (files, kept) = self.listing(owned);
        Error::io(
            &self.dir,
            format!(
                "holds the outputs of an earlier {} ({files}); give another output folder{}, or --force to remove exactly those{kept}",
                self.kind.program, self.kind.hint,
            ),
        )
    }
}

impl Folder {
    /// Lock `dir` (created when missing) for `kind` and read its manifest.
    pub fn lock(dir: &Path, kind: &'static Kind) -> Result<Locked> {
        prepare_dir(dir)?;
        let lock = take_lock(dir)?;
        let (existing, ledger) = read_manifest(dir, kind)?;
        Ok(Locked {
            dir: dir.to_path_buf(),
            kind,
            lock,
            existing,
            ledger,
        })
    }

    /// [`lock`](Self::lock) then [`Locked::fresh`].
    pub fn claim(
        dir: &Path,
        kind: &'static Kind,
        replace: bool,
        record: Map<String, Value>,
    ) -> Result<Folder> {
        Folder::lock(dir, kind)?.fresh(replace, record)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.0.dir
    }

    /// The path of the file `name` (relative, may name sub-folders: `configs/a.toml`), listed
    /// in the manifest before it is returned, its folder created. A file of that name that the
    /// manifest does not list (one lanes did not write here) is refused: lanes never replaces
    /// it.
    pub fn file(&self, name: &str) -> Result<PathBuf> {
        let path = self.0.dir.join(checked_relative(&self.0.dir, name)?);
        let mut st = self.state();
        if st.ledger.written.contains(name) {
            return Ok(path);
        }
        if std::fs::symlink_metadata(&path).is_ok() {
            return Err(Error::io(
                &path,
                format!(
                    "exists and was not written by this {} (its {} does not list it); lanes never replaces a file it did not write: move it away or give another output folder",
                    self.0.kind.program, self.0.kind.manifest
                ),
            ));
        }
        st.ledger.written.insert(name.to_string());
        self.write_manifest(&st)?;
        drop(st);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| Error::io(parent, format!("cannot create the folder: {e}")))?;
        }
        Ok(path)
    }

    /// The files the manifest lists.
    pub fn written(&self) -> Vec<String> {
        self.state().ledger.written.iter().cloned().collect()
    }

    /// Whether the manifest lists the file `name`.
    pub fn lists(&self, name: &str) -> bool {
        self.state().ledger.written.contains(name)
    }

    /// The path of the sub-folder `name` that another writer fills (with its manifest
    /// `manifest`), listed in this manifest first so that `--force` removes it through that
    /// manifest.
    pub fn child(&self, name: &str, manifest: &str) -> Result<PathBuf> {
        let path = self.0.dir.join(checked_relative(&self.0.dir, name)?);
        let child = Child {
            path: name.to_string(),
            manifest: manifest.to_string(),
        };
        let mut st = self.state();
        if st.ledger.folders.insert(child) {
            self.write_manifest(&st)?;
        }
        Ok(path)
    }

    /// Record the status (written atomically into the manifest).
    pub fn set_status(&self, status: Status) -> Result<()> {
        let mut st = self.state();
        st.status = status;
        self.write_manifest(&st)
    }

    /// The command's own fields of the manifest.
    pub fn record(&self) -> Map<String, Value> {
        self.state().record.clone()
    }

    /// The status of [`result`]: complete, stopped (by a signal) or failed, recorded; the
    /// result passed on (a failure to record the status is reported only when the result was
    /// good).
    pub fn finish<T>(&self, result: Result<T>) -> Result<T> {
        let status = match &result {
            Ok(_) => Status::Complete,
            Err(Error::Stopped { .. }) => Status::Stopped,
            Err(_) => Status::Failed,
        };
        let recorded = self.set_status(status);
        match (result, recorded) {
            (Ok(_), Err(e)) => Err(e),
            (r, _) => r,
        }
    }

    fn state(&self) -> std::sync::MutexGuard<'_, State> {
        // A panic while the guard was held leaves consistent data (each change is one insert).
        self.0.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn persist(&self) -> Result<()> {
        let st = self.state();
        self.write_manifest(&st)
    }

    fn write_manifest(&self, st: &State) -> Result<()> {
        let mut m = st.record.clone();
        m.insert("format".into(), self.0.kind.program.into());
        m.insert("version".into(), self.0.kind.version.into());
        m.insert("status".into(), st.status.name().into());
        let ledger = serde_json::to_value(&st.ledger).map_err(|e| Error::io(&self.0.dir, e))?;
        if let Value::Object(l) = ledger {
            m.extend(l);
        }
        let mut text = serde_json::to_string_pretty(&Value::Object(m))
            .map_err(|e| Error::io(&self.0.dir, e))?;
        text.push('\n');
        super::write_atomic(&self.0.dir.join(self.0.kind.manifest), text.as_bytes())
    }
}

/// A record (the command's own manifest fields) from a serialisable struct.
pub fn record_of<T: Serialize>(value: &T) -> Result<Map<String, Value>> {
    match serde_json::to_value(value).map_err(|e| Error::io("manifest", e))? {
        Value::Object(m) => Ok(m),
        _ => Ok(Map::new()),
    }
}

/// The command's own fields of a manifest as a struct.
pub fn from_record<T: serde::de::DeserializeOwned>(
    record: &Map<String, Value>,
) -> std::result::Result<T, String> {
    serde_json::from_value(Value::Object(record.clone())).map_err(|e| e.to_string())
}

/// `name` as a path inside `dir`: relative, without `..`, non-empty.
fn checked_relative(dir: &Path, name: &str) -> Result<PathBuf> {
    let p = Path::new(name);
    let ok = !name.is_empty()
        && p.components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    match ok {
        true => Ok(p.to_path_buf()),
        false => Err(Error::io(
            dir.join(name),
            "not a file name inside the output folder",
        )),
    }
}

/// Make `dir` a folder to write: an existing folder (or a link to one), or created.
fn prepare_dir(dir: &Path) -> Result<()> {
    match std::fs::symlink_metadata(dir) {
        Ok(m) if m.file_type().is_symlink() => match std::fs::metadata(dir) {
            Ok(t) if t.is_dir() => Ok(()),
            Ok(_) => Err(Error::io(
                dir,
                "is a symbolic link to something that is not a folder; give an output folder",
            )),
            Err(_) => Err(Error::io(
                dir,
                format!(
                    "is a symbolic link to {}, which does not exist; create that folder or give another output folder",
                    std::fs::read_link(dir)
                        .map(|t| t.display().to_string())
                        .unwrap_or_else(|_| "a missing target".into())
                ),
            )),
        },
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(Error::io(dir, "exists and is not a folder")),
        Err(_) => std::fs::create_dir_all(dir)
            .map_err(|e| Error::io(dir, format!("cannot create the output folder: {e}"))),
    }
}

/// The folder's lock, taken (or the refusal naming its holder).
fn take_lock(dir: &Path) -> Result<std::fs::File> {
    let path = dir.join(LOCK);
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .custom_flags(libc::O_NOFOLLOW)
        .mode(0o644)
        .open(&path)
        .map_err(|e| match e.raw_os_error() {
            Some(libc::ELOOP) => Error::io(&path, "is a symbolic link; lanes does not follow it"),
            _ => Error::io(&path, format!("cannot open the folder's lock file: {e}")),
        })?;
    // SAFETY: flock on a file descriptor this function owns; no memory is involved.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc != 0 {
        let e = std::io::Error::last_os_error();
        if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
            let holder = match lock_holder(&file) {
                Some(pid) => format!("pid {pid}"),
                None => "a process whose pid /proc/locks does not show".into(),
            };
            return Err(Error::io(
                dir,
                format!(
                    "is being written by another lanes process ({holder}); wait for it to end or give another output folder"
                ),
            ));
        }
        return Err(Error::io(&path, format!("cannot lock the folder: {e}")));
    }
    Ok(file)
}

/// The pid holding a flock on `file`, from /proc/locks (lines `N: FLOCK ADVISORY WRITE PID
/// MAJ:MIN:INODE START END`).
fn lock_holder(file: &std::fs::File) -> Option<u32> {
    use std::os::unix::fs::MetadataExt;
    let inode = file.metadata().ok()?.ino();
    let locks = std::fs::read_to_string("/proc/locks").ok()?;
    locks.lines().find_map(|l| {
        let f: Vec<&str> = l.split_whitespace().collect();
        let at = f.iter().position(|w| *w == "FLOCK")?;
        let pid = f.get(at + 3)?.parse().ok()?;
        let ino: u64 = f.get(at + 4)?.rsplit(':').next()?.parse().ok()?;
        (ino == inode).then_some(pid)
    })
}

/// The manifest `kind.manifest` in `dir`, read.
fn read_manifest(dir: &Path, kind: &Kind) -> Result<(Existing, Ledger)> {
    let path = dir.join(kind.manifest);
    if std::fs::symlink_metadata(&path).is_err() {
        return Ok((Existing::None, Ledger::default()));
    }
    let (mut m, status) = match manifest_fields(&path, kind) {
        Ok(found) => found,
        Err(why) => return Ok((Existing::Unusable(why), Ledger::default())),
    };
    let ledger = Ledger {
        written: take_set(&mut m, "written"),
        folders: take_set(&mut m, "folders"),
    };
    for k in ["format", "version", "status"] {
        m.remove(k);
    }
    for n in &ledger.written {
        checked_relative(dir, n)?;
    }
    for c in &ledger.folders {
        checked_relative(dir, &c.path)?;
        checked_relative(dir, &c.manifest)?;
    }
    Ok((Existing::Current(m, status), ledger))
}

/// The fields and status of the manifest at `path` (which is there), or why it is not one of
/// `kind`'s that this lanes reads.
fn manifest_fields(
    path: &Path,
    kind: &Kind,
) -> std::result::Result<(serde_json::Map<String, Value>, Status), String> {
    let meta = std::fs::symlink_metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err(format!(
            "is not a regular file (a {})",
            match meta.file_type().is_symlink() {
                true => "symbolic link",
                false => "folder or device",
            }
        ));
    }
    let text = super::text::read_file(path, super::text::MAX_JSON).map_err(|e| e.to_string())?;
    let value: Value = serde_json::from_str(&text).map_err(|e| match e.classify() {
        serde_json::error::Category::Eof => "is truncated (it ends inside its JSON)".to_string(),
        _ => format!("is not JSON ({e})"),
    })?;
    let Value::Object(m) = value else {
        return Err("is not a JSON object".into());
    };
    let format = m.get("format").and_then(Value::as_str).unwrap_or("");
    if format != kind.program {
        return Err(format!(
            "is not a {} manifest (its format is {format:?})",
            kind.program
        ));
    }
    let version = m.get("version").and_then(Value::as_u64).unwrap_or(1);
    if version != kind.version as u64 {
        return Err(format!(
            "is a manifest of version {version}, written by another lanes (this one reads version {}, which lists the files it wrote)",
            kind.version
        ));
    }
    match m.get("status").and_then(|s| Status::deserialize(s).ok()) {
        Some(status) => Ok((m, status)),
        None => Err("has no valid `status`".into()),
    }
}

/// The set under `key` of a manifest, removed from it (empty when absent or malformed).
fn take_set<T: serde::de::DeserializeOwned + Ord>(
    m: &mut Map<String, Value>,
    key: &str,
) -> BTreeSet<T> {
    m.remove(key)
        .and_then(|v| serde_json::from_value(v).ok())
        .unwrap_or_default()
}

/// What a manifest (and its sub-folders' manifests) says is lanes': files to remove and the
/// folders they leave.
#[derive(Default)]
struct Owned {
    /// Listed files that exist (and their temporaries, the manifests, sub-folders' locks).
    files: Vec<PathBuf>,
    /// Folders that may be left empty: sub-folders and the folders of listed files.
    folders: Vec<PathBuf>,
    /// How many of `files` are listed by a manifest (not temporaries, locks or manifests).
    listed: Vec<PathBuf>,
}

impl Owned {
    /// The files of the folder `dir` with manifest `manifest` and `ledger` (its own lock file
    /// excluded when `dir` is the top); sub-folders locked (their locks pushed to `held`) while
    /// this process removes them.
    fn add_folder(
        &mut self,
        dir: &Path,
        manifest: &str,
        ledger: &Ledger,
        held: &mut Vec<std::fs::File>,
    ) -> Result<()> {
        let add = |owned: &mut Owned, p: PathBuf, listed: bool| {
            if std::fs::symlink_metadata(&p).is_ok() {
                if listed {
                    owned.listed.push(p.clone());
                }
                owned.files.push(p);
            }
        };
        let manifest_path = dir.join(manifest);
        add(self, manifest_path.clone(), true);
        add(self, super::temp_name(&manifest_path), false);
        for name in &ledger.written {
            let p = dir.join(name);
            add(self, super::temp_name(&p), false);
            if let Some(parent) = p.parent()
                && parent != dir
            {
                self.folders.push(parent.to_path_buf());
            }
            add(self, p, true);
        }
        for child in &ledger.folders {
            let cdir = dir.join(&child.path);
            match std::fs::symlink_metadata(&cdir) {
                Ok(m) if m.is_dir() => {}
                _ => continue,
            }
            held.push(take_lock(&cdir)?);
            add(self, cdir.join(LOCK), false);
            let child_ledger = read_child_manifest(&cdir, &child.manifest)?;
            self.add_folder(&cdir, &child.manifest, &child_ledger, held)?;
            let mut p = cdir.as_path();
            while p != dir {
                self.folders.push(p.to_path_buf());
                match p.parent() {
                    Some(q) => p = q,
                    None => break,
                }
            }
        }
        Ok(())
    }

    /// The files a manifest lists (not temporaries or locks).
    fn listed_files(&self) -> Vec<PathBuf> {
        let mut v = self.listed.clone();
        v.sort();
        v.dedup();
        v
    }

    /// Remove the files, then the folders left empty (deepest first).
    fn remove(&self, top: &Path) -> Result<()> {
        for f in &self.files {
            if f == &top.join(LOCK) {
                continue;
            }
            remove_if_there(f)?;
        }
        let mut folders = self.folders.clone();
        folders.sort_by_key(|p| std::cmp::Reverse(p.components().count()));
        folders.dedup();
        for p in folders {
            if p != top && p.starts_with(top) {
                // A folder holding a file lanes did not write stays, with that file.
                let _ = std::fs::remove_dir(&p);
            }
        }
        Ok(())
    }
}

/// A sub-folder's manifest: read whatever its writer's kind (its ledger only); a sub-folder
/// without a manifest (its writer killed before it wrote one) owns nothing but its lock.
fn read_child_manifest(dir: &Path, manifest: &str) -> Result<Ledger> {
    let path = dir.join(manifest);
    if std::fs::symlink_metadata(&path).is_err() {
        return Ok(Ledger::default());
    }
    let text = super::text::read_file(&path, super::text::MAX_JSON)?;
    let value: Value = serde_json::from_str(&text).map_err(|e| {
        Error::io(
            &path,
            format!("is not a lanes manifest ({e}): lanes cannot tell which files of its folder are its own; remove them by hand"),
        )
    })?;
    let Value::Object(mut m) = value else {
        return Err(Error::io(
            &path,
            "is not a lanes manifest (not a JSON object)",
        ));
    };
    if !m.contains_key("written") {
        return Err(Error::io(
            &path,
            "lists no files (a manifest of an older lanes): lanes cannot tell which files of its folder are its own; remove them by hand",
        ));
    }
    let ledger = Ledger {
        written: take_set(&mut m, "written"),
        folders: take_set(&mut m, "folders"),
    };
    for n in &ledger.written {
        checked_relative(dir, n)?;
    }
    for c in &ledger.folders {
        checked_relative(dir, &c.path)?;
        checked_relative(dir, &c.manifest)?;
    }
    Ok(ledger)
}

/// The files (and links) under `dir` that `owned` does not hold and that are not lock files:
/// what `--force` keeps (the first 10 000 found, folders 16 deep at most).
fn foreign_files(dir: &Path, owned: &Owned) -> Vec<PathBuf> {
    let mine: BTreeSet<&Path> = owned.files.iter().map(PathBuf::as_path).collect();
    let mut found = vec![];
    let mut stack = vec![(dir.to_path_buf(), 0)];
    while let Some((d, depth)) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let Ok(t) = e.file_type() else { continue };
            if t.is_dir() {
                if depth < 16 {
                    stack.push((p, depth + 1));
                }
            } else if !mine.contains(p.as_path()) && e.file_name() != LOCK {
                found.push(p);
            }
            if found.len() >= 10_000 {
                found.sort();
                return found;
            }
        }
    }
    found.sort();
    found
}

/// Remove a file (or a link, never its target) when it is there.
pub fn remove_if_there(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(Error::io(path, format!("cannot remove it: {e}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KIND: Kind = Kind {
        program: "lanes test",
        manifest: "test.json",
        version: 1,
        hint: "",
    };
    const CHILD: Kind = Kind {
        program: "lanes child",
        manifest: "child.json",
        version: 1,
        hint: "",
    };

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn force_removes_what_the_manifest_lists_and_nothing_else() {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path().join("out");
        let f = Folder::claim(&d, &KIND, false, Map::new()).unwrap();
        std::fs::write(f.file("a.csv").unwrap(), "1").unwrap();
        std::fs::write(f.file("configs/b.toml").unwrap(), "1").unwrap();
        let run = f.child("runs/x", "child.json").unwrap();
        drop(f);
        let c = Folder::claim(&run, &CHILD, false, Map::new()).unwrap();
        std::fs::write(c.file("x.csv").unwrap(), "1").unwrap();
        drop(c);
        // Files lanes did not write, named like its own.
        std::fs::write(d.join("configs/base.toml"), "mine").unwrap();
        std::fs::write(d.join("runs/x/notes.txt"), "mine").unwrap();
        std::fs::create_dir_all(d.join("runs_2023")).unwrap();
        std::fs::write(d.join("runs_2023/x.csv"), "mine").unwrap();
        let e = Folder::claim(&d, &KIND, false, Map::new())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("5 file(s)") && e.contains("--force"), "{e}");
        assert!(
            e.contains("keeps the 3 file(s)") && e.contains("configs/base.toml"),
            "{e}"
        );
        let f = Folder::claim(&d, &KIND, true, Map::new()).unwrap();
        assert_eq!(
            names(&d),
            vec![".lanes.lock", "configs", "runs", "runs_2023", "test.json"]
        );
        assert_eq!(names(&d.join("configs")), vec!["base.toml"]);
        assert_eq!(names(&d.join("runs/x")), vec!["notes.txt"]);
        assert_eq!(names(&d.join("runs_2023")), vec!["x.csv"]);
        // A file lanes did not write is never replaced.
        let e = f.file("configs/base.toml").unwrap_err().to_string();
        assert!(e.contains("never replaces"), "{e}");
    }

    #[test]
    fn a_second_writer_is_refused_naming_the_holder() {
        let tmp = tempfile::tempdir().unwrap();
        let _f = Folder::claim(tmp.path(), &KIND, false, Map::new()).unwrap();
        let e = Folder::lock(tmp.path(), &KIND).err().unwrap().to_string();
        assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
    }

    #[test]
    fn unusable_manifests_are_named() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join("test.json"), "{\"format\": \"lanes te").unwrap();
        let e = Folder::claim(tmp.path(), &KIND, true, Map::new())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("truncated"), "{e}");
        std::fs::write(
            tmp.path().join("test.json"),
            "{\"format\":\"lanes test\",\"version\":0}",
        )
        .unwrap();
        let e = Folder::claim(tmp.path(), &KIND, true, Map::new())
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("version 0"), "{e}");
    }
}
