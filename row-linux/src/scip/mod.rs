//! Hokuyo SCIP 2.0: codec, TCP client and virtual sensor.
//!
//! - The codec is the `row-scip` crate (pure, I/O-free, `no_std`) with its
//!   feature `alloc`, re-exported here under the same module names:
//!   [`encoding`] (6-bit characters), [`checksum`], [`status`], [`command`]
//!   (building and parsing command lines), [`codec`] (checked zero-copy
//!   views of replies: [`Reply`], [`ScanReply`]), [`params`]
//!   (`PP`/`VV`/`II`/`%ST`, borrowed, and owned as [`SensorParams`],
//!   [`VersionInfo`], [`SensorInfo`]), [`timestamp`] (unwrapping the 24-bit
//!   sensor clock) and [`emit`] (writing replies, into a slice or, with
//!   [`emit::vec`], appended to a `Vec<u8>` for the emulator). **No function
//!   of the codec panics, whatever the bytes**: every fault is a typed
//!   [`DecodeError`], and once a view is checked its accessors cannot fail.
//! - [`client`]: [`Ust10lx`], the UST-10LX over TCP, with start-up,
//!   resynchronisation after bad bytes and reconnection with back-off.
//! - [`emulator`]: a virtual UST-10LX server fed by a [`ScanSource`], with
//!   fault injection for tests.
//!
//! Units: ranges in mm on the wire and metres in [`row_core::Scan`]; sensor
//! time stamps in ms; angles in radians.

pub use row_scip::{checksum, codec, command, emit, encoding, error, params, status, timestamp};

pub use codec::{reply_len, LineRule, Reply, ScanReply};
pub use command::{Command, CommandError, ParsedCommand, StepRange, TimeControl};
pub use error::DecodeError;
pub use params::{SensorInfo, SensorParams, UstState, VersionInfo};
pub use status::{CommandFault, Status, StatusError};
pub use timestamp::StampUnwrapper;

pub mod client;
pub mod emulator;

pub use client::{beam_geometry, ClientConfig, ClientError, ScanMeta, Ust10lx};
pub use emulator::{EmulatorConfig, EmulatorHandle, Faults, ScanSource, TestPattern};
