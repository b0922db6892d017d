//! Arbitrary text into the `row-follow drive` config parser. No panic; a
//! refusal is one sentence; an accepted config builds a follower.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    match row_linux::config::parse(text) {
        Ok(config) => {
            assert!(config.build_follower().is_ok(), "accepted config must build its follower");
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.is_empty() && !msg.contains('\n'), "not one sentence: {msg:?}");
        }
    }
});
