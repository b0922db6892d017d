//! Simulated corn field.
