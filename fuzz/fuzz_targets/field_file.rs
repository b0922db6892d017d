//! Arbitrary text into the field-file parser and validator; small valid fields
//! are generated too. No panic; a refusal always names a key or says why.
#![no_main]

use libfuzzer_sys::fuzz_target;
use row_sim::{Field, FieldSpec};

fuzz_target!(|text: &str| {
    match FieldSpec::from_toml_str(text) {
        Ok(spec) => match spec.validate() {
            Ok(()) => {
                // Keep generation cheap: only short fields.
                if spec.length <= 30.0 && spec.rows <= 6 {
                    let field = Field::generate(&spec, 1);
                    let _ = field;
                }
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        },
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
