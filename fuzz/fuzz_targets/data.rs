//! The data reader: any bytes give a state (or a report) that passes the reader's own checks, or
//! a one-line error; never a panic, a hang or a crash. See `lanes::fuzzing::data`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = lanes::fuzzing::data(data);
});
