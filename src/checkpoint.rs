//! Checkpoints: everything the next step of a run needs, in one file that is written whole or
//! not at all, so that a killed run continues exactly (`lanes run --resume`).
//!
//! `checkpoint.json` is one JSON object, `{"format": "lanes checkpoint", "version": 2,
//! "crc32": C, "body": {...}}`, where C is the CRC-32 of the body's bytes as they stand in the
//! file. The body holds the run's config, the state with its disks in memory order (the order
//! the forces are summed in) and the forces of the last evaluation, the integrator's own state
//! (Gear's derivatives, Verlet's pending kick), the dynamics (the neighbour list with the
//! reference state of its rebuild rule, the contacts' history, the tilt schedule, a solved
//! fluid's fields), every observer's sums and the length and CRC-32 of the files it appends to
//! ([`crate::io::FileMark`]), and the run's own record. Numbers are written by serde_json's
//! shortest round-trip form and read back exactly (`float_roundtrip`).
//!
//! A LAMMPS data file of the same state, `checkpoint.data`, is written just before the JSON
//! file (for LAMMPS's `read_data`; the resume reads only the JSON file). Version 1 was the
//! state alone (a [`System`] in id order): such a file is still read as an initial state
//! ([`crate::initial::read_checkpoint`]) but cannot be resumed.

use crate::boundary::Vec2;
use crate::error::{Error, Result};
use crate::system::System;
use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use std::path::Path;

/// The format name in every checkpoint.
pub const FORMAT: &str = "lanes checkpoint";
/// The version this build writes and resumes.
pub const VERSION: u32 = 2;

/// One component's state: its name and its JSON (none for a component that keeps nothing).
#[derive(Debug, Serialize, Deserialize)]
pub struct Part {
    pub name: String,
    pub state: Option<Box<RawValue>>,
}

impl Part {
    /// A part from a component's name and JSON text.
    pub fn new(name: &str, state: Option<String>) -> Result<Part> {
        let state = match state {
            None => None,
            Some(s) => Some(raw(s)?),
        };
        Ok(Part {
            name: name.to_string(),
            state,
        })
    }

    /// The JSON text, if any.
    pub fn json(&self) -> Option<&str> {
        self.state.as_deref().map(RawValue::get)
    }
}

/// What a checkpoint holds (see the module doc).
#[derive(Debug, Serialize, Deserialize)]
pub struct Body {
    /// The run's config as `config.toml` holds it.
    pub config: String,
    /// The record of the program that runs the simulation (`lanes run`'s: see
    /// [`crate::run`]).
    pub record: Box<RawValue>,
    /// Steps of the run done, and in all.
    pub step: u64,
    pub steps: u64,
    /// The state, disks in memory order.
    pub state: Box<RawValue>,
    /// The forces of the last evaluation, in the same order.
    pub force: Box<RawValue>,
    pub integrator: Part,
    pub dynamics: Box<RawValue>,
    /// The observers in the order they were added.
    pub observers: Vec<Part>,
}

impl Body {
    /// The state, with its forces.
    pub fn system(&self, path: &Path) -> Result<System> {
        let mut sys: System = from_json(self.state.get()).map_err(|e| bad(path, e))?;
        sys.force = from_json::<Vec<Vec2>>(self.force.get()).map_err(|e| bad(path, e))?;
        sys.check().map_err(|e| bad(path, e))?;
        if sys.force.len() != sys.len() {
            return Err(bad(path, "the forces and the disks differ in number"));
        }
        Ok(sys)
    }
}

/// An error in checkpoint `path`.
pub fn bad(path: &Path, message: impl std::fmt::Display) -> Error {
    Error::parse(path, 1, format!("checkpoint: {message}"))
}

#[derive(Serialize, Deserialize)]
struct Envelope {
    format: String,
    version: u32,
    crc32: u32,
    body: Box<RawValue>,
}

/// JSON text of a component.
pub fn to_json<T: Serialize + ?Sized>(t: &T) -> Result<String> {
    serde_json::to_string(t).map_err(|e| Error::io("checkpoint", e))
}

/// A component from its JSON text (the error as text, for the caller to place).
pub fn from_json<T: serde::de::DeserializeOwned>(json: &str) -> std::result::Result<T, String> {
    serde_json::from_str(json).map_err(|e| e.to_string())
}

/// JSON text as a raw value (parsed to check it: text of any origin).
pub fn raw(json: String) -> Result<Box<RawValue>> {
    RawValue::from_string(json).map_err(|e| Error::io("checkpoint", e))
}

/// A component's JSON as a raw value, serialised here and so not parsed again: [`raw`] of
/// [`to_json`] without the check (for a checkpoint of the standard case the checks parsed
/// its text three times over, 35 M of its 54 M instructions).
pub fn raw_json<T: Serialize + ?Sized>(t: &T) -> Result<Box<RawValue>> {
    let text = to_json(t)?;
    // SAFETY: serde_json's serializer writes one well-formed JSON value without surrounding
    // whitespace, what a RawValue holds (the example of from_string_unchecked's documentation).
    Ok(unsafe { RawValue::from_string_unchecked(text) })
}

/// Write `body` to `path` (and the LAMMPS data file of `sys` beside it, first), each under a
/// temporary name, flushed to the disk, then renamed.
pub fn write(path: &Path, body: &Body, sys: &System) -> Result<()> {
    let data = crate::io::data::to_data_string(&sys.by_id());
    crate::io::write_durable(&path.with_extension("data"), data.as_bytes())?;
    crate::io::write_durable(path, enveloped(raw_json(body)?)?.as_bytes())
}

/// Remove the checkpoint `path` and its data file, when there.
pub fn remove(path: &Path) -> Result<()> {
    crate::io::folder::remove_if_there(path)?;
    crate::io::folder::remove_if_there(&path.with_extension("data"))
}

/// The checkpoint file's text for a body's JSON text: the envelope with its format, version
/// and the body's CRC-32.
pub fn seal(body: String) -> Result<String> {
    enveloped(raw(body)?)
}

/// The checkpoint file's text for a body: the envelope with its format, version and the CRC-32
/// of the body's text.
fn enveloped(body: Box<RawValue>) -> Result<String> {
    let envelope = Envelope {
        format: FORMAT.into(),
        version: VERSION,
        crc32: crc32fast::hash(body.get().as_bytes()),
        body,
    };
    to_json(&envelope)
}

/// Why a file is not what lanes reads: truncated (its text ends inside the JSON), not JSON at
/// all, or JSON of another shape.
pub fn not_json(e: &serde_json::Error) -> String {
    match e.classify() {
        serde_json::error::Category::Eof => format!(
            "is truncated: its JSON ends early (line {}, column {}), so it was cut off or damaged",
            e.line(),
            e.column()
        ),
        serde_json::error::Category::Syntax => format!("is not JSON: {e}"),
        _ => format!("is not a lanes state: {e}"),
    }
}

/// Whether the JSON text is a checkpoint of this format (any version), not a bare state.
pub fn is_checkpoint(text: &str) -> bool {
    #[derive(Deserialize)]
    struct Head {
        format: Option<String>,
    }
    serde_json::from_str::<Head>(text).is_ok_and(|h| h.format.as_deref() == Some(FORMAT))
}

/// Read and check the checkpoint `path`: its format, version and checksum.
pub fn read(path: &Path) -> Result<Body> {
    let text = crate::io::text::read_file(path, crate::io::text::MAX_JSON)?;
    parse(path, &text)
}

/// [`read`] from the file's text.
pub fn parse(path: &Path, text: &str) -> Result<Body> {
    if let Err(e) = serde_json::from_str::<serde::de::IgnoredAny>(text) {
        return Err(bad(path, not_json(&e)));
    }
    if !is_checkpoint(text) {
        return Err(bad(
            path,
            "holds a state only (an older lanes' checkpoint, or a final or last good state): \
             it can start a run with --initial but not be resumed",
        ));
    }
    let env: Envelope =
        serde_json::from_str(text).map_err(|e| Error::parse(path, e.line(), e.to_string()))?;
    if env.version != VERSION {
        return Err(bad(
            path,
            format!(
                "format version {} (this lanes resumes version {VERSION})",
                env.version
            ),
        ));
    }
    let crc = crc32fast::hash(env.body.get().as_bytes());
    if crc != env.crc32 {
        return Err(bad(
            path,
            format!(
                "the body's CRC-32 is {crc:#010x}, not the recorded {:#010x}: the file was changed or damaged",
                env.crc32
            ),
        ));
    }
    serde_json::from_str(env.body.get()).map_err(|e| bad(path, e))
}
