//! Telling the end of the rows from a gap in them, and from the weeds and
//! stray plants of the headland.
//!
//! The scan is looked at in a box ahead of the robot, rotated into the row
//! direction by the current heading estimate: two wide bands along the
//! lane's left and right rows (each on its own side of the robot), from
//! `near` to `far` metres ahead. Each band is cut into bins along the row; a
//! bin holding at least one return counts as planted.
//!
//! A row fills bin after bin (plants stand a few per bin) along one line; a
//! weed or a stray plant fills one bin here and there, anywhere across the
//! band. So a band *holds a row* when at least `min_run` consecutive bins
//! are planted and in line (the mean returns of neighbouring bins within
//! `row_step` sideways), however many scattered planted bins it has besides,
//! and it must hold it in `confirm_scans` scans running (weeds drop in and
//! out of line from scan to scan, a row does not). The ground ahead is *open* when
//! neither band holds a row. A scan whose box is hidden (most beams toward
//! it stopped short of `near` by a weed or a leaf right in front of the
//! LiDAR) tells nothing either way, and the travel until the next scan does
//! not count as open; only a long run in one of its bands (`2 min_run` bins
//! in line) is seen beside what hides the sector ahead, and keeps the ground
//! from being open. The box is hidden, too, when more than
//! `max_band_hidden` of a band's bins could not be seen (most beams toward
//! the row's line there stopped short, in the lane: leaves across it), and
//! a scan with long runs in both bands keeps the ground from being open. A
//! gap a couple of metres long leaves the rows continuing further ahead
//! inside the box, so it is not open; the end of the field is. Bins whose
//! beams mostly went on through the row to the next one out (between
//! stalks standing apart, seen at a shallow angle) say nothing of that row:
//! counted with the hidden ones, more than `max_band_hidden` of a band
//! makes the scan *unclear*. An unclear scan still shows the rows it holds,
//! but open ground does not start in it, and the travel until the next scan
//! does not add to open ground already counted.
//!
//! Where each row ends is kept in odometry coordinates (metres travelled in
//! the lane): while a band holds a row, the far edge of its farthest run (and
//! of planted bins following it closely, in line) is where that row is known
//! to go on to; the scans after carry it on over planted bins that follow
//! its known end closely and in line (the last plants of a row, too few for
//! a run of their own). Once the ground ahead is open, the rows end at the
//! farther of the two (unless, with no expected end, only short runs and
//! single plants carried it more than a metre past the other and past its
//! own long runs: headland clutter), and the detector counts them as ended when the ground has
//! stayed open for `open_travel` metres and the LiDAR has come within
//! `lead` metres of that end, and (short of that end) no scan of the last
//! [`ROW_IN_VIEW_TRAVEL`] metres has shown a long row, not even one too new
//! to count yet. Late or early by
//! a few scans, the end stays where the rows were seen to stop, and the turn
//! is planned from there.

use crate::beam_table::BeamTable;
use crate::config_error::{check, ConfigError};
use crate::estimator::RowState;
use crate::scan::Scan;

/// Most bins a band is cut into.
pub const MAX_BINS: usize = 64;

/// Where to look and how much must be missing.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RowEndConfig {
    /// Start of the box ahead of the LiDAR, metres.
    pub near: f32,
    /// End of the box ahead of the LiDAR, metres (beyond the longest gap a
    /// row may have, and within the LiDAR's range).
    pub far: f32,
    /// Half width of each band around its row line, metres (wide: the far
    /// end of a row moves sideways with any heading error).
    pub band: f32,
    /// Length of a bin along the row, metres.
    pub bin: f32,
    /// Consecutive planted bins in line that make a row (fewer are weeds
    /// or stray plants), at least 1.
    pub min_run: u32,
    /// Largest sideways step between the mean returns of neighbouring bins
    /// of one row, metres (weeds scatter across the band, a row is a line).
    pub row_step: f32,
    /// Scans running (that saw the box) a band must hold its row in for it
    /// to count, at least 1.
    pub confirm_scans: u32,
    /// Odometry travel with the ground ahead open (and seen) before the rows
    /// count as ended, metres.
    pub open_travel: f32,
    /// The rows count as ended once the LiDAR is this close to where they
    /// were seen to stop, metres (negative: past it).
    pub lead: f32,
    /// Half angle of the sector ahead whose beams must see past `near` for
    /// the box to count as seen at all, radians.
    pub sector: f32,
    /// Largest fraction of the sector's beams stopped short of `near` (a
    /// weed or a leaf right in front of the LiDAR) with which the box still
    /// counts as seen.
    pub max_blocked: f32,
    /// Largest fraction of a band's bins hidden (most beams toward its row
    /// line there stopped short, in the lane) with which the box still
    /// counts as seen: rows further out may stand behind leaves across the
    /// lane (1: a band is never hidden). Also the largest fraction hidden
    /// and seen through together (most beams went on to the next row out)
    /// with which a seen scan counts as clear (1: never unclear).
    pub max_band_hidden: f32,
}

impl Default for RowEndConfig {
    fn default() -> Self {
        RowEndConfig {
            near: 1.0,
            far: 4.5,
            band: 0.35,
            bin: 0.25,
            min_run: 3,
            row_step: 0.12,
            confirm_scans: 3,
            open_travel: 1.0,
            lead: 0.5,
            sector: 0.25,
            max_blocked: 0.25,
            max_band_hidden: 0.5,
        }
    }
}

impl RowEndConfig {
    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use super::bounds::row_end as b;
        check(b::NEAR.accepts(self.near), "near")?;
        check(b::FAR.accepts(self.far) && self.far > self.near, "far")?;
        check(b::BAND.accepts(self.band), "band")?;
        check(
            b::BIN.accepts(self.bin) && (self.far - self.near) / self.bin <= MAX_BINS as f32,
            "bin",
        )?;
        check(
            b::MIN_RUN.accepts_count(self.min_run) && self.min_run as usize <= self.bins(),
            "min_run",
        )?;
        check(b::ROW_STEP.accepts(self.row_step), "row_step")?;
        check(
            b::CONFIRM_SCANS.accepts_count(self.confirm_scans),
            "confirm_scans",
        )?;
        check(
            b::OPEN_TRAVEL.accepts(self.open_travel) && self.open_travel <= self.far - self.near,
            "open_travel",
        )?;
        check(
            b::LEAD.accepts(self.lead) && self.lead.abs() <= self.far,
            "lead",
        )?;
        check(b::SECTOR.accepts(self.sector), "sector")?;
        check(b::MAX_BLOCKED.accepts(self.max_blocked), "max_blocked")?;
        check(
            b::MAX_BAND_HIDDEN.accepts(self.max_band_hidden),
            "max_band_hidden",
        )
    }

    fn bins(&self) -> usize {
        let n = (self.far - self.near) / self.bin;
        if n.is_finite() && n >= 1.0 {
            (libm::ceilf(n) as usize).min(MAX_BINS)
        } else {
            1
        }
    }
}

/// What one band holds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BandCount {
    /// Planted bins.
    pub planted: u32,
    /// Longest run of consecutive planted bins in line (each within
    /// `row_step` sideways of the one before).
    pub longest_run: u32,
    /// Distance ahead of the LiDAR to the far edge of the farthest run of at
    /// least `min_run` planted bins, carried on over planted bins at most one
    /// empty bin apart, metres (`None`: the band holds no row).
    pub row_to: Option<f32>,
    /// Distance ahead of the LiDAR to the near edge of that run, metres.
    pub row_from: Option<f32>,
    /// Sideways position of the bin at `row_to`, metres from the band's row
    /// line (positive: to the left).
    pub row_offset: Option<f32>,
    /// Distance ahead of the LiDAR to which the row known to end at
    /// `known` (see [`count_ahead_from`]) is carried on by planted bins at
    /// most one empty bin apart, in line, metres (`None`: not carried on).
    pub carried_to: Option<f32>,
    /// Sideways position of the bin at `carried_to`, metres from the band's
    /// row line.
    pub carried_offset: Option<f32>,
}

impl BandCount {
    /// The band of `bins`: per bin, the mean sideways position of its
    /// returns, metres (`None`: empty).
    pub(crate) fn of(bins: &[Option<f32>], config: &RowEndConfig) -> BandCount {
        let min_run = config.min_run.max(1) as usize;
        let (mut run, mut longest, mut planted) = (0usize, 0usize, 0u32);
        let mut prev: Option<f32> = None;
        // Index one past the last bin of the row being carried on, and that
        // bin's sideways position; the index of its first bin.
        let mut row_end: Option<(usize, f32)> = None;
        let mut row_start = 0usize;
        for (k, &bin) in bins.iter().enumerate() {
            let Some(y) = bin else {
                run = 0;
                prev = None;
                continue;
            };
            planted += 1;
            // A row is a line: its bins sit side by side, weeds anywhere.
            let in_line = |p: f32| libm::fabsf(y - p) <= config.row_step;
            run = if prev.is_some_and(in_line) {
                run + 1
            } else {
                1
            };
            longest = longest.max(run);
            // Right after the row's last bin, or one empty bin after it.
            let follows = row_end.is_some_and(|(e, p)| k <= e + 1 && in_line(p));
            if run >= min_run || follows {
                // The same run as the row's (it began before the row's
                // last bin), or in line just after it.
                let joined = follows || row_end.is_some_and(|(e, _)| e + run > k + 1);
                if !joined {
                    row_start = k + 1 - run;
                }
                row_end = Some((k + 1, y));
            }
            prev = Some(y);
        }
        BandCount {
            planted,
            longest_run: longest as u32,
            row_to: row_end.map(|(k, _)| config.near + config.bin * k as f32),
            row_from: row_end.map(|_| config.near + config.bin * row_start as f32),
            row_offset: row_end.map(|(_, y)| y),
            carried_to: None,
            carried_offset: None,
        }
    }

    /// Carries a row known to end `known` metres ahead of the LiDAR, its
    /// last plant `offset` metres sideways of the band's line (`None`: not
    /// known), on over the planted `bins` that follow it closely and in line
    /// (the first of them in line with that last plant: a weed off the row's
    /// line does not carry it on).
    pub(crate) fn carry(
        &mut self,
        bins: &[Option<f32>],
        known: f32,
        offset: Option<f32>,
        config: &RowEndConfig,
    ) {
        if !known.is_finite() {
            return;
        }
        let mut end = known;
        let mut last: Option<f32> = offset.filter(|o| o.is_finite());
        for (k, &bin) in bins.iter().enumerate() {
            let start = config.near + config.bin * k as f32;
            if start > end + config.bin {
                break;
            }
            let Some(y) = bin else { continue };
            let in_line = last.map_or(true, |p| libm::fabsf(y - p) <= config.row_step);
            let stop = start + config.bin;
            if in_line && stop > end {
                end = stop;
                last = Some(y);
            }
        }
        if end > known {
            self.carried_to = Some(end);
            self.carried_offset = last;
        }
    }

    /// True if the band holds a row (a run of at least `min_run` bins).
    pub fn holds_row(&self) -> bool {
        self.row_to.is_some()
    }
}

/// The bands ahead, from one scan.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AheadCount {
    /// Along the left row.
    pub left: BandCount,
    /// Along the right row.
    pub right: BandCount,
    /// Beams in the sector ahead.
    pub sector_beams: u32,
    /// Of those, beams stopped short of the box.
    pub blocked: u32,
    /// Per band (left, right): bins of the box with a beam toward the
    /// band's row line reaching that line there.
    pub band_bins: [u32; 2],
    /// Of those, bins at which most such beams stopped short, in the lane (on
    /// a leaf across it, or on anything before the box): that row there is
    /// hidden.
    pub band_hidden: [u32; 2],
    /// Of those, bins not hidden at which most such beams went on through
    /// the row's line to the next row out: that row there is not seen.
    pub band_through: [u32; 2],
}

impl AheadCount {
    /// True if the box ahead was seen: not hidden behind something right in
    /// front of the LiDAR, nor either band's row line behind leaves across
    /// the lane.
    pub fn is_seen(&self, config: &RowEndConfig) -> bool {
        let bands_seen = self
            .band_hidden
            .iter()
            .zip(&self.band_bins)
            .all(|(&h, &n)| (h as f32) <= config.max_band_hidden * n as f32);
        (self.blocked as f32) <= config.max_blocked * self.sector_beams as f32 && bands_seen
    }

    /// True if the box ahead was seen and each band saw its row line in
    /// enough of its bins: hidden and seen-through bins together are at most
    /// `max_band_hidden` of the band's.
    pub fn is_clear(&self, config: &RowEndConfig) -> bool {
        let lines_seen = self
            .band_hidden
            .iter()
            .zip(&self.band_through)
            .zip(&self.band_bins)
            .all(|((&h, &t), &n)| {
                (h.saturating_add(t) as f32) <= config.max_band_hidden * n as f32
            });
        self.is_seen(config) && lines_seen
    }

    /// True if the box ahead was seen clearly and neither band holds a row.
    pub fn is_open(&self, config: &RowEndConfig) -> bool {
        self.is_clear(config) && !self.left.holds_row() && !self.right.holds_row()
    }
}

/// Counts the planted bins ahead in `scan`, with the rows where `state`
/// puts them. Beam directions come from `table`.
pub fn count_ahead<const N: usize>(
    scan: &Scan<N>,
    table: &BeamTable<N>,
    state: &RowState,
    config: &RowEndConfig,
) -> AheadCount {
    count_ahead_from(scan, table, state, config, [None; 2])
}

/// [`count_ahead`], and each band's row (left, right) known to end that far
/// ahead of the LiDAR, metres, carried on over the planted bins that follow
/// it closely (see [`RowEndDetector::known_ahead`]).
pub fn count_ahead_from<const N: usize>(
    scan: &Scan<N>,
    table: &BeamTable<N>,
    state: &RowState,
    config: &RowEndConfig,
    known: [Option<f32>; 2],
) -> AheadCount {
    count_ahead_known(scan, table, state, config, known, [None; 2])
}

/// [`count_ahead_from`], with the sideways position of each known row's
/// last plant, metres from its band's row line (see
/// [`RowEndDetector::known_offsets`]): only planted bins in line with it
/// carry that row on.
pub fn count_ahead_known<const N: usize>(
    scan: &Scan<N>,
    table: &BeamTable<N>,
    state: &RowState,
    config: &RowEndConfig,
    known: [Option<f32>; 2],
    offsets: [Option<f32>; 2],
) -> AheadCount {
    let bins = config.bins();
    // Per bin: sum of the returns' sideways positions, and their count.
    let mut left = [(0.0f32, 0u16); MAX_BINS];
    let mut right = [(0.0f32, 0u16); MAX_BINS];
    let (sh, ch) = (libm::sinf(state.heading), libm::cosf(state.heading));
    let (sh, ch) = if sh.is_finite() && ch.is_finite() {
        (sh, ch)
    } else {
        (0.0, 1.0)
    };
    let d_left = if state.d_left.is_finite() {
        state.d_left
    } else {
        0.0
    };
    let d_right = if state.d_right.is_finite() {
        state.d_right
    } else {
        0.0
    };
    let cos_sector = libm::cosf(config.sector);
    let (mut sector_beams, mut blocked) = (0u32, 0u32);
    // Per band and bin: beams toward the row line reaching it there, those
    // of them stopped short, and those gone on through to the next row out.
    let mut toward = [[(0u16, 0u16, 0u16); MAX_BINS]; 2];
    for ((r, c), s) in scan.raw().iter().zip(table.cos()).zip(table.sin()) {
        // Beam direction against the row direction.
        let (dir_along, dir_across) = (c * ch - s * sh, c * sh + s * ch);
        if dir_along >= cos_sector {
            sector_beams += 1;
            if scan.is_believable(*r) && *r < config.near {
                blocked += 1;
            }
        }
        // A beam toward a band's row line, reaching it inside the box,
        // tells whether that row goes on there only if nothing nearer
        // stopped it.
        let line = if dir_across > 0.0 {
            Some((0, d_left))
        } else if dir_across < 0.0 {
            Some((1, d_right))
        } else {
            None
        };
        if let Some((i, d)) = line {
            let at = d * dir_along / libm::fabsf(dir_across);
            let k = ((at - config.near) / config.bin) as usize;
            let inside = at >= config.near && k < bins;
            let slot = toward.get_mut(i).and_then(|t| t.get_mut(k));
            if let Some((n, short, through)) = slot.filter(|_| inside) {
                *n = n.saturating_add(1);
                // Stopped short of the box, or inside it well short of the
                // row's line, in the lane: a leaf across it.
                let reach = *r * libm::fabsf(dir_across);
                let in_lane = reach < d - LANE_SIDE_OF_ROW;
                if scan.is_believable(*r) && (*r * dir_along < config.near || in_lane) {
                    *short = short.saturating_add(1);
                }
                // Gone on past the band to the next row out: through a row
                // whose stalks stand apart, which says nothing of whether
                // the row goes on there (where the rows end, the rows beside
                // end too, and such a beam finds nothing).
                let beyond = reach > d + config.band && reach < d + NEXT_ROW_OUT;
                if scan.is_believable(*r) && beyond {
                    *through = through.saturating_add(1);
                }
            }
        }
        if !scan.is_believable(*r) {
            continue;
        }
        let (x, y) = (r * c, r * s);
        // Into the row frame: x along the rows, y to the left of the lane's
        // own position.
        let along = x * ch - y * sh;
        let across = x * sh + y * ch;
        if !(along >= config.near && along < config.far) {
            continue;
        }
        let k = ((along - config.near) / config.bin) as usize;
        if k >= bins {
            continue;
        }
        // Wide bands: a heading error of a few degrees moves the far end of
        // a row by a quarter metre.
        let side = if across >= 0.0 && libm::fabsf(across - d_left) <= config.band {
            left.get_mut(k)
        } else if across < 0.0 && libm::fabsf(across + d_right) <= config.band {
            right.get_mut(k)
        } else {
            None
        };
        if let Some((sum, n)) = side {
            // Kept as the offset from the band's row line, so that a row's
            // sideways position compares from scan to scan.
            *sum += if across >= 0.0 {
                across - d_left
            } else {
                across + d_right
            };
            *n = n.saturating_add(1);
        }
    }
    let band = |side: &[(f32, u16); MAX_BINS], known: Option<f32>, offset: Option<f32>| {
        let mut means = [None; MAX_BINS];
        for (m, (sum, n)) in means.iter_mut().zip(side.iter()) {
            if *n > 0 {
                *m = Some(*sum / f32::from(*n));
            }
        }
        let bins = means.get(..bins).unwrap_or(&means);
        let mut b = BandCount::of(bins, config);
        if let Some(k) = known {
            b.carry(bins, k, offset, config);
        }
        b
    };
    let (mut band_bins, mut band_hidden, mut band_through) = ([0u32; 2], [0u32; 2], [0u32; 2]);
    let totals = band_bins
        .iter_mut()
        .zip(&mut band_hidden)
        .zip(&mut band_through);
    for (t, ((n, h), th)) in toward.iter().zip(totals) {
        for &(beams, short, through) in t.iter().take(bins) {
            if beams > 0 {
                *n += 1;
                if 2 * u32::from(short) > u32::from(beams) {
                    *h += 1;
                } else if 2 * u32::from(through) > u32::from(beams) {
                    *th += 1;
                }
            }
        }
    }
    let [known_left, known_right] = known;
    let [offset_left, offset_right] = offsets;
    AheadCount {
        left: band(&left, known_left, offset_left),
        right: band(&right, known_right, offset_right),
        sector_beams,
        blocked,
        band_bins,
        band_hidden,
        band_through,
    }
}

/// A return this far or further from a row's line, on the lane's side,
/// metres, is in the lane (a leaf across it), not on that row: plants stand
/// within a few centimetres of their line, their leaves reach into the lane.
pub const LANE_SIDE_OF_ROW: f32 = 0.15;

/// A beam toward a row's line that returns from past the band, less than
/// this far beyond the line, metres, went through the row to the next one
/// out (rows stand 0.5-1 m apart): it tells nothing of the row it crossed.
pub const NEXT_ROW_OUT: f32 = 1.2;

/// Short runs standing apart beyond a row's known end count as clutter when
/// they begin later than this before where the rows are expected to end,
/// metres (rows going on after a gap begin well before it).
pub const CLUTTER_FROM: f32 = 1.0;

/// True if the row `band` holds is long (`2 min_run` bins) or runs on out
/// of the box: the row itself, not a line of weeds.
fn is_long(c: &RowEndConfig, band: &BandCount) -> bool {
    let Some(to) = band.row_to else {
        return false;
    };
    is_long_run(c, band) || to >= c.near + c.bin * c.bins() as f32 * 0.999
}

/// True if the row `band` holds is at least `2 min_run` bins long.
fn is_long_run(c: &RowEndConfig, band: &BandCount) -> bool {
    let (Some(to), Some(from)) = (band.row_to, band.row_from) else {
        return false;
    };
    to - from >= c.bin * c.min_run.saturating_mul(2).max(1) as f32 * 0.99
}

/// The far edge of the row `band` holds, ahead of the LiDAR, metres, with
/// the LiDAR at `travel`, the row known to end at `known` and the rows
/// expected to end at `expected` (all in travel coordinates): near the
/// expected end, a run standing apart beyond the known end (more than one
/// empty bin after it) is the row going on after a gap only if it is long
/// (`2 min_run` bins) or runs on out of the box, and well past the expected
/// end so must any run; a short one is clutter in the headland.
fn row_of(
    c: &RowEndConfig,
    travel: f32,
    band: &BandCount,
    known: Option<f32>,
    expected: Option<f32>,
) -> Option<f32> {
    let to = band.row_to?;
    let (Some(from), Some(expected)) = (band.row_from, expected) else {
        return Some(to);
    };
    if is_long(c, band) {
        return Some(to);
    }
    // Well past the expected end, only a long row is one.
    if travel + to > expected + CLUTTER_FROM {
        return None;
    }
    let Some(known) = known else {
        return Some(to);
    };
    if travel + from < expected - CLUTTER_FROM {
        return Some(to);
    }
    let apart = travel + from > known + c.bin * 1.01;
    (!apart).then_some(to)
}

/// A long row in view in the box (`2 min_run` bins, or running on out of
/// it), held long enough or not, keeps the rows from ending for this much
/// odometry travel after it, metres: rows coming back into view past
/// something hiding them show in one scan and not in the next (a line of
/// headland weeds is short).
pub const ROW_IN_VIEW_TRAVEL: f32 = 0.25;

/// Follows the rows ahead over odometry travel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowEndDetector {
    config: RowEndConfig,
    /// Odometry travel since the reset, metres.
    travel: f32,
    /// Travel since the ground ahead opened, metres (`None`: not open).
    open_for: Option<f32>,
    /// Where each row (left, right) was last seen to go on to, in travel
    /// coordinates at the LiDAR, metres.
    row_to: [Option<f32>; 2],
    /// Sideways position of each row's last plant there, metres from its
    /// band's row line (`None`: not known).
    row_offset: [Option<f32>; 2],
    /// How far each row (left, right) was seen to go on by long runs of it
    /// (`2 min_run` bins in line), in travel
    /// coordinates, metres: beyond, only short runs and single plants
    /// carried it.
    long_to: [Option<f32>; 2],
    /// Per band: scans running (that saw the box) holding a row, and the
    /// nearest far edge of the row among them, in travel coordinates, metres,
    /// with the sideways offset of the row there.
    streak: [(u32, f32, Option<f32>); 2],
    /// The latest scan's box was hidden.
    hidden: bool,
    /// The latest scan was seen but not clearly (see
    /// [`AheadCount::is_clear`]): open ground neither starts in it nor grows
    /// until the next scan.
    unclear: bool,
    /// Travel at the latest scan that had a long row in a band, held long
    /// enough or not, metres (`None`: none since the reset).
    row_in_view: Option<f32>,
    /// Where the rows are expected to end, in travel coordinates, metres
    /// (`None`: not known).
    expected: Option<f32>,
    last: AheadCount,
}

impl RowEndDetector {
    /// A detector with `config` (checked by the caller).
    pub fn new(config: RowEndConfig) -> Self {
        RowEndDetector {
            config,
            travel: 0.0,
            open_for: None,
            row_to: [None; 2],
            row_offset: [None; 2],
            long_to: [None; 2],
            streak: [(0, 0.0, None); 2],
            hidden: false,
            unclear: false,
            row_in_view: None,
            expected: None,
            last: AheadCount::default(),
        }
    }

    /// Forgets everything.
    pub fn reset(&mut self) {
        *self = RowEndDetector::new(self.config);
    }

    /// The settings.
    pub fn config(&self) -> &RowEndConfig {
        &self.config
    }

    /// The rows are expected to end `ahead` metres ahead of the LiDAR (from
    /// the lanes driven before; `None`: not known): near there, short runs
    /// standing apart beyond a row's known end are taken for clutter.
    pub fn expect_end(&mut self, ahead: Option<f32>) {
        self.expected = ahead.filter(|a| a.is_finite()).map(|a| self.travel + a);
    }

    /// Odometry travel, metres, since the last sample.
    pub fn travelled(&mut self, metres: f32) {
        if !(metres.is_finite() && metres > 0.0) {
            return;
        }
        self.travel += metres;
        if self.hidden || self.unclear {
            return;
        }
        if let Some(d) = self.open_for.as_mut() {
            *d += metres;
        }
    }

    /// One scan's count. Returns true once the rows have ended.
    pub fn on_count(&mut self, count: AheadCount) -> bool {
        self.last = count;
        self.hidden = !count.is_seen(&self.config);
        self.unclear = !self.hidden && !count.is_clear(&self.config);
        if self.hidden {
            // Hidden behind something right in front: the sector straight
            // ahead tells nothing, and the travel until the next scan does
            // not count as open. A long run in a band is seen past it, off
            // to the side: the rows go on there.
            self.rows_seen_past_what_hides(&count);
            return self.ended();
        }
        let mut row_seen = false;
        let bands = [count.left, count.right];
        let need = self.config.confirm_scans.max(1);
        let slots = self.row_to.iter_mut().zip(&mut self.row_offset);
        let slots = slots.zip(&mut self.long_to);
        for ((((slot, offset), long_to), streak), band) in slots.zip(&mut self.streak).zip(bands) {
            if let (Some(known), Some(to)) = (slot.as_mut(), band.carried_to) {
                // The known row goes on, plant by plant: its last plants
                // are too few for a run but follow it closely (not well
                // past where the rows are expected to end).
                let to = self.travel + to;
                let plausible = self.expected.map_or(true, |e| to <= e + CLUTTER_FROM);
                if to > *known && plausible {
                    *known = to;
                    *offset = band.carried_offset;
                }
            }
            let expected = self.expected;
            let Some(to) = row_of(&self.config, self.travel, &band, *slot, expected)
                .map(|to| self.travel + to)
            else {
                *streak = (0, 0.0, None);
                continue;
            };
            if is_long(&self.config, &band) {
                self.row_in_view = Some(self.travel);
            }
            // A long run is the row itself, not weeds (a short one at the
            // box's far edge may be either).
            let long = is_long_run(&self.config, &band).then_some(to);
            // The nearest far edge of the streak: the row goes on at least
            // that far in every scan of it.
            let (n, nearest, nearest_offset) = *streak;
            *streak = if n == 0 || to < nearest {
                (n.saturating_add(1), to, band.row_offset)
            } else {
                (n.saturating_add(1), nearest, nearest_offset)
            };
            if streak.0 >= need {
                // Held in scans running: a row, not weeds flickering in and
                // out of line. A row seen to go on to here does; a later
                // scan seeing less of it does not shorten it.
                let to = streak.1;
                if slot.map_or(true, |s| to >= s) {
                    *slot = Some(to);
                    *offset = streak.2;
                }
                if let Some(l) = long.filter(|&l| long_to.map_or(true, |k| l > k)) {
                    *long_to = Some(l);
                }
                row_seen = true;
            }
        }
        // Long runs in both bands in one scan are the rows themselves (a
        // line of headland weeds is short, and not on both sides): seen
        // again past a leaf or a stretch seen at a grazing angle, the rows
        // go on, even before they have been held for `confirm_scans` scans.
        let both_long =
            is_long_run(&self.config, &count.left) && is_long_run(&self.config, &count.right);
        if both_long && !row_seen {
            // And they are known to go on to the runs' far edges, as beside
            // a hidden box: hidden again before they are held, the lane
            // does not end at a known end left behind.
            self.rows_seen_past_what_hides(&count);
        }
        if row_seen || both_long {
            self.open_for = None;
        } else if self.open_for.is_none() && !self.unclear {
            self.open_for = Some(0.0);
        }
        self.ended()
    }

    /// In a scan whose box is hidden, a band holding a long run (`2
    /// min_run` bins in line, seen in this one scan) shows the rows going
    /// on beside what hides the sector ahead: the ground ahead is not open,
    /// and that row is known to go on to the run's far edge.
    fn rows_seen_past_what_hides(&mut self, count: &AheadCount) {
        let bands = [count.left, count.right];
        let slots = self.row_to.iter_mut().zip(&mut self.row_offset);
        let mut seen = false;
        for (((slot, offset), long_to), band) in slots.zip(&mut self.long_to).zip(bands) {
            let Some(to) = band.row_to.filter(|_| is_long_run(&self.config, &band)) else {
                continue;
            };
            let to = self.travel + to;
            if slot.map_or(true, |s| to > s) {
                *slot = Some(to);
                *offset = band.row_offset;
            }
            if long_to.map_or(true, |l| to > l) {
                *long_to = Some(to);
            }
            seen = true;
        }
        if seen {
            self.open_for = None;
            self.row_in_view = Some(self.travel);
        }
    }

    /// True once the ground ahead has been open for `open_travel` and the
    /// LiDAR is within `lead` of the end of the rows, the latest box seen (a
    /// hidden box may hide the rows going on, just behind what hides it),
    /// or hidden or unclear with the LiDAR already `open_travel` closer than
    /// that; and,
    /// short of that end, no scan of the last [`ROW_IN_VIEW_TRAVEL`] metres
    /// has shown a long row, not even one seen in fewer than
    /// `confirm_scans` scans yet (rows coming back into view past something
    /// hiding them).
    pub fn ended(&self) -> bool {
        let open = self.open_for.is_some_and(|d| d >= self.config.open_travel);
        let lead = if self.hidden || self.unclear {
            self.config.lead - self.config.open_travel
        } else {
            self.config.lead
        };
        let in_view = self
            .row_in_view
            .is_some_and(|t| self.travel - t < ROW_IN_VIEW_TRAVEL);
        // Only short of the rows' known end: past it the box is in the
        // headland, whose weeds may line up in any scan.
        self.end_ahead()
            .is_some_and(|e| e <= lead && !(in_view && e > 0.0))
            && open
    }

    /// Where each row (left, right) is known to end, ahead of the LiDAR,
    /// metres (negative: behind it; `None`: no row seen since the reset):
    /// pass it to [`count_ahead_from`] to carry the rows on.
    pub fn known_ahead(&self) -> [Option<f32>; 2] {
        let [l, r] = self.row_to;
        [l.map(|e| e - self.travel), r.map(|e| e - self.travel)]
    }

    /// Sideways position of each row's (left, right) last plant where it is
    /// known to end, metres from its band's row line (`None`: not known):
    /// pass it to [`count_ahead_known`] with [`known_ahead`](Self::known_ahead).
    pub fn known_offsets(&self) -> [Option<f32>; 2] {
        self.row_offset
    }

    /// Travel since the ground ahead opened, metres.
    pub fn open_for(&self) -> Option<f32> {
        self.open_for
    }

    /// Distance from the LiDAR to the end of the rows, metres (negative:
    /// behind it), while the ground ahead is open: where the farther of the
    /// two rows was last seen to go on to. `None` as well when no row was
    /// seen since the reset: rows never seen cannot end (after a reset in a
    /// gap, or behind a leaf, the lane goes on).
    pub fn end_ahead(&self) -> Option<f32> {
        self.open_for?;
        let end = match self.row_to {
            // Rows end raggedly, but not a metre apart: one going on well
            // past the other and past where the rows were expected to end
            // has been carried on by headland clutter.
            [Some(a), Some(b)]
                if libm::fabsf(a - b) > CLUTTER_FROM
                    && self.expected.is_some_and(|e| a.max(b) > e + CLUTTER_FROM) =>
            {
                a.min(b)
            }
            // Nor, with no expected end (a field's first lane), does one go
            // on over a metre past the other where only short runs and
            // single plants carried it (weed blades and stray plants beside
            // a row's end in the headland): the rows end where the other
            // did, or where long runs of it were seen.
            [Some(a), Some(b)] if libm::fabsf(a - b) > CLUTTER_FROM && self.expected.is_none() => {
                let (far, near) = if a > b { (0, b) } else { (1, a) };
                let long = self.long_to.get(far).copied().flatten();
                match long {
                    Some(l) if l + CLUTTER_FROM < a.max(b) => near.max(l),
                    _ => a.max(b),
                }
            }
            [Some(a), Some(b)] => a.max(b),
            [Some(a), None] | [None, Some(a)] => a,
            [None, None] => return None,
        };
        Some(end - self.travel)
    }

    /// The latest count.
    pub fn last(&self) -> AheadCount {
        self.last
    }
}
