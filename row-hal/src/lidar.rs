//! The scanning LiDAR.

use crate::error::ErrorType;
use row_core::Scan;

/// A 2D LiDAR producing scans of `N` beams.
///
/// For driver authors: write ranges in metres (no return as NaN or 0), the beam
/// geometry and the time stamp of the scan into `scan`; return `Ok(true)` when a
/// complete new scan was written, `Ok(false)` when none is ready yet. Do not
/// block. A scan skipped for corruption is `Ok(false)` or an error of kind
/// [`Corrupt`](crate::ErrorKind::Corrupt); a lost device is an error.
pub trait Lidar<const N: usize>: ErrorType {
    /// Fills `scan` with the next scan if one is ready.
    fn poll_scan(&mut self, scan: &mut Scan<N>) -> Result<bool, Self::Error>;
}

impl<const N: usize, T: Lidar<N> + ?Sized> Lidar<N> for &mut T {
    fn poll_scan(&mut self, scan: &mut Scan<N>) -> Result<bool, Self::Error> {
        T::poll_scan(self, scan)
    }
}
