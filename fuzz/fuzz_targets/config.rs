//! The TOML config: any text either gives a config that passes its own validation and reads
//! back equal from the TOML lanes writes of it, or an error; never a panic or a hang.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = lanes::fuzzing::config(text);
});
