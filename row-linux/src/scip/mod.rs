//! Hokuyo SCIP 2.0: codec, TCP client and virtual sensor.
//!
//! - The codec is the `row-scip` crate (pure, I/O-free, `no_std`, no heap),
//!   re-exported here under the same module names: [`encoding`] (6-bit
//!   characters), [`checksum`], [`status`], [`command`] (building and parsing
//!   command lines), [`codec`] (checked zero-copy views of replies:
//!   [`Reply`], [`ScanReply`]), [`params`] (`PP`/`VV`/`II`/`%ST`),
//!   [`timestamp`] (unwrapping the 24-bit sensor clock) and [`emit`] (writing
//!   replies, for the emulator). **No function of the codec panics, whatever
//!   the bytes**: every fault is a typed [`DecodeError`], and once a view is
//!   checked its accessors cannot fail.
//! - What needs the heap stays here: the parameter replies as owned structs
//!   with text fields ([`SensorParams`], [`VersionInfo`], [`SensorInfo`]),
//!   and emitters that append to a `Vec<u8>` ([`emit`], [`CommandVecExt`],
//!   [`UstStateVecExt`]).
//! - [`client`]: [`Ust10lx`], the UST-10LX over TCP, with start-up,
//!   resynchronisation after bad bytes and reconnection with back-off.
//! - [`emulator`]: a virtual UST-10LX server fed by a [`ScanSource`], with
//!   fault injection for tests.
//!
//! Units: ranges in mm on the wire and metres in [`row_core::Scan`]; sensor
//! time stamps in ms; angles in radians.

pub use row_scip::{checksum, codec, error, status, timestamp};

pub mod command;
pub mod emit;
pub mod encoding;
pub mod params;

pub use codec::{reply_len, LineRule, Reply, ScanReply};
pub use command::{Command, CommandError, CommandVecExt, ParsedCommand, StepRange, TimeControl};
pub use error::DecodeError;
pub use params::{SensorInfo, SensorParams, UstState, UstStateVecExt, VersionInfo};
pub use status::{CommandFault, Status, StatusError};
pub use timestamp::StampUnwrapper;

pub mod client;
pub mod emulator;

pub use client::{ClientConfig, ClientError, ScanMeta, Ust10lx};
pub use emulator::{EmulatorConfig, EmulatorHandle, Faults, ScanSource, TestPattern};
