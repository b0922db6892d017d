//! Arbitrary bytes into the plant-map (CSV) parser: a map or a typed error
//! naming a line, never a panic. Maps that parse are made into fields'
//! layouts too (rows found, lanes, offsets), which must not panic either.
#![no_main]

use libfuzzer_sys::fuzz_target;
use row_sim::map_field::MapField;
use row_sim::{FieldSpec, PlantMap};

fuzz_target!(|bytes: &[u8]| {
    match PlantMap::from_csv(bytes) {
        Ok(map) => {
            // Keep it cheap: small maps only.
            if map.plants.len() <= 2_000 {
                let _ = MapField::build(&map, &FieldSpec::default());
            }
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
