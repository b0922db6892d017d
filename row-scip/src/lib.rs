//! # row-scip
//!
//! The Hokuyo SCIP 2.0 protocol (as a UST-10LX speaks it over TCP) as a pure
//! codec: `#![no_std]`, no heap (unless the feature `alloc` is on), no I/O, no
//! panics on any input. Firmware
//! uses it directly; the Linux TCP client and the virtual sensor build on it.
//!
//! In the style of smoltcp's `wire` module:
//!
//! - [`encoding`]: the 6-bit character encoding of values;
//! - [`checksum`]: the one-character line checksum;
//! - [`status`]: the two-character reply status;
//! - [`command`]: parsing command lines and writing them;
//! - [`codec`]: checked zero-copy views of replies ([`Reply`],
//!   [`ScanReply`]) and [`reply_len`], which frames a byte stream;
//! - [`params`]: the `KEY:VALUE;c` lines of `PP`/`VV`/`II` and the `%ST`
//!   state code, borrowed from the reply;
//! - [`timestamp`]: unwrapping the sensor's 24-bit millisecond clock;
//! - [`writer`]: [`Writer`], the all-or-nothing cursor over a caller's
//!   `&mut [u8]` that commands and replies are written through;
//! - [`emit`]: writing replies into a [`Writer`].
//!
//! The modules form a tree, each using only those below it: [`status`],
//! [`checksum`] and [`timestamp`]; [`error`]; [`encoding`]; [`writer`];
//! [`command`]; [`codec`] (which parses the echo as a command); [`emit`];
//! [`params`].
//!
//! **No function here panics, whatever the bytes.** Every fault is a typed
//! error ([`DecodeError`], [`CommandError`], [`EmitError`]); once a view is
//! checked its accessors cannot fail; an emitter that does not fit writes
//! nothing.
//!
//! ## Feature `alloc`
//!
//! Off by default. With it (as smoltcp does with its own `alloc` feature)
//! the crate adds an owning API for hosts with a heap: `emit::vec`
//! appends replies to a `Vec<u8>`, `Command::emit` appends command lines,
//! `encoding::encode` appends one value, and `SensorParams`,
//! `VersionInfo` and `SensorInfo` hold the `PP`/`VV`/`II` replies with
//! `String` fields. The bytes written are those of the slice emitters.
//!
//! Units: ranges in mm on the wire (metres once decoded into `f32`), sensor
//! time stamps in ms, step angles in radians.
#![no_std]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::panic
    )
)]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(test)]
extern crate std;

pub mod checksum;
pub mod codec;
pub mod command;
pub mod emit;
pub mod encoding;
pub mod error;
pub mod params;
pub mod status;
pub mod timestamp;
pub mod writer;

pub use codec::{parse_time_reply, reply_len, LineRule, Reply, ScanReply};
pub use command::{
    Command, CommandError, ParameterOutOfRange, ParsedCommand, StepRange, TimeControl,
};
pub use encoding::{EncodeOverflow, Width};
pub use error::DecodeError;
pub use params::{KeyValue, Params, ParamsView, UstState};
#[cfg(feature = "alloc")]
pub use params::{SensorInfo, SensorParams, VersionInfo};
pub use status::{CommandFault, Status, StatusError};
pub use timestamp::StampUnwrapper;
pub use writer::{EmitError, Writer};
