//! Device errors, as in embedded-hal: a concrete error type per driver and a
//! common [`ErrorKind`] the [`Navigator`](crate::Navigator) can act on.

/// What kind of failure a device error is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The device is unreachable (cable, network, bus).
    Disconnected,
    /// The device did not answer in time.
    Timeout,
    /// Data arrived corrupted (checksum, framing).
    Corrupt,
    /// The device reports a fault of its own.
    DeviceFault,
    /// Anything else.
    Other,
}

impl core::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ErrorKind::Disconnected => "device disconnected",
            ErrorKind::Timeout => "device timed out",
            ErrorKind::Corrupt => "corrupted data from device",
            ErrorKind::DeviceFault => "device fault",
            ErrorKind::Other => "device error",
        })
    }
}

/// A device error.
pub trait Error: core::fmt::Debug {
    /// The kind of failure.
    fn kind(&self) -> ErrorKind;
}

impl Error for core::convert::Infallible {
    fn kind(&self) -> ErrorKind {
        match *self {}
    }
}

impl Error for ErrorKind {
    fn kind(&self) -> ErrorKind {
        *self
    }
}

/// Declares a device's error type.
pub trait ErrorType {
    /// The error of this device.
    type Error: Error;
}

impl<T: ErrorType + ?Sized> ErrorType for &mut T {
    type Error = T::Error;
}
