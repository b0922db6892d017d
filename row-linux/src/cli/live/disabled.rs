//! Built without the `live` feature: no server, and `--live` says why.

use std::net::SocketAddr;

use row_core::RowFinderConfig;

use super::{LiveError, LiveFrame, LiveOptions, PublishCost};

/// The live view of a build without it: [`start`](Self::start) always fails.
pub struct LiveView {
    never: std::convert::Infallible,
}

impl LiveView {
    /// Refuses: this build has no live view.
    pub fn start(addr: SocketAddr, _finder: RowFinderConfig) -> Result<Self, LiveError> {
        Err(LiveError {
            addr,
            message: "this row-follow was built without the live view (cargo feature `live`)"
                .into(),
        })
    }

    /// Refuses: this build has no live view.
    pub fn start_with(
        addr: SocketAddr,
        finder: RowFinderConfig,
        _options: LiveOptions,
    ) -> Result<Self, LiveError> {
        Self::start(addr, finder)
    }

    /// Never called: no value of this type exists.
    pub fn local_addr(&self) -> SocketAddr {
        match self.never {}
    }

    /// Never called: no value of this type exists.
    pub fn clients(&self) -> usize {
        match self.never {}
    }

    /// Never called: no value of this type exists.
    pub fn cost(&self) -> PublishCost {
        match self.never {}
    }

    /// Never called: no value of this type exists.
    pub fn publish(&mut self, _frame: &LiveFrame<'_>) {
        match self.never {}
    }
}
