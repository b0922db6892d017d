//! The resource budget: how many objects a spec describes, and the refusal
//! of one too big to simulate, naming the keys behind the bulk.

use super::wording::{bytes, millions, num};
use super::{FieldFileError, FieldSpec, MAX_FIELD_BYTES};

/// Cell of the ray-casting indexes' grids, metres (the field's `CELL`).
const GRID_CELL_M: f64 = 0.2;
/// Most cells one index grid has (it grows its cells beyond that).
const MAX_GRID_CELLS: f64 = 16.0e6;

/// Peak memory per stalk while a field is generated and indexed, bytes: the
/// stalk and its two circles (ground and scan height), each copied into an
/// index and binned.
pub const STALK_BYTES: f64 = 175.0;
/// Peak memory per leaf, bytes, before the cells it crosses
/// ([`LEAF_BYTES_PER_M`]).
pub const LEAF_BYTES: f64 = 140.0;
/// Peak memory per metre of leaf, bytes: a segment is listed, and copied,
/// in every index cell it crosses.
pub const LEAF_BYTES_PER_M: f64 = 340.0;
/// Peak memory per weed stem or grass blade, bytes.
pub const WEED_BYTES: f64 = 135.0;
/// Peak memory per fallen stalk (up to 2 m long, in both indexes), bytes.
pub const FALLEN_BYTES: f64 = 750.0;
/// Memory per grid cell of the two indexes, bytes (offsets and the counts
/// that build them).
pub const GRID_CELL_BYTES: f64 = 32.0;

impl FieldSpec {
    /// About how many objects [`Field::generate`](crate::Field::generate)
    /// would make of this spec, by kind, and what indexing them costs: the
    /// expected counts from the keys, before gaps and ragged row ends (an
    /// upper estimate). Cheap: nothing is generated.
    pub fn object_estimate(&self) -> ObjectEstimate {
        // Plants are placed from 1 m before the lane to 3 m beyond it.
        let row_length = f64::from(self.length) + 4.0;
        let kept = (1.0 - f64::from(self.missing_prob)).clamp(0.0, 1.0);
        // A field of several lanes has one more row per extra lane, and
        // weeds in every lane and both headlands.
        let extra_lanes = f64::from(self.lanes.max(1) - 1);
        let rows = f64::from(self.rows) + extra_lanes;
        let plants = rows * (row_length / self.mean_plant_step()).ceil() * kept;
        let leaves = plants * f64::from(self.leaves_per_plant).max(0.0);
        let headlands = if self.lanes > 1 {
            2.0 * f64::from(self.headland).max(0.0)
        } else {
            0.0
        };
        let weeds = f64::from(self.weeds_per_m2).max(0.0)
            * (f64::from(self.length) + headlands)
            * f64::from(self.lane_width)
            * (1.0 + extra_lanes);
        let fallen =
            f64::from(self.fallen_stalks_per_100m).max(0.0) * f64::from(self.length) / 100.0;
        let mean_leaf_length =
            0.5 * (f64::from(self.leaf_length[0]) + f64::from(self.leaf_length[1])).clamp(0.0, 4.0);
        // The indexes' grids cover the field's bounding box (a curved lane's
        // may be as deep as it is long), each at most 16 M cells.
        let long = f64::from(self.length) + 4.0 + headlands;
        let wide = (rows + 1.0) * f64::from(self.lane_width) + 2.0;
        let area = if self.curves.is_empty() {
            long * wide
        } else {
            (long + wide) * (long + wide)
        };
        let grid_cells = (area / (GRID_CELL_M * GRID_CELL_M)).min(MAX_GRID_CELLS);
        ObjectEstimate {
            plants,
            leaves,
            weeds,
            fallen,
            mean_leaf_length,
            grid_cells,
        }
    }

    /// Mean step from one plant of a row to the next, metres: the spacing
    /// plus its noise, each step at least a quarter of the spacing and 1 cm
    /// (as [`Field::generate`](crate::Field::generate) draws them), so a
    /// spacing sd larger than the spacing lengthens the mean step.
    fn mean_plant_step(&self) -> f64 {
        let mu = f64::from(self.plant_spacing).max(0.01);
        let floor = (0.25 * mu).max(0.01);
        let sd = f64::from(self.plant_spacing_sd).max(0.0);
        if !(sd.is_finite() && sd > 0.0) {
            return mu.max(floor);
        }
        // E[max(X, floor)] for X ~ N(mu, sd).
        let a = (floor - mu) / sd;
        let cdf = 0.5 * libm::erfc(-a / std::f64::consts::SQRT_2);
        let pdf = (-0.5 * a * a).exp() / (2.0 * std::f64::consts::PI).sqrt();
        (mu + (floor - mu) * cdf + sd * pdf).max(floor)
    }

    /// Refuses a spec over the object budget, naming the keys behind the bulk.
    pub(super) fn check_budget(&self) -> Result<(), FieldFileError> {
        let e = self.object_estimate();
        let total = e.total();
        if !total.is_finite() {
            return Err(FieldFileError::new(
                "",
                "describes an unbounded number of objects",
            ));
        }
        if e.bytes() <= MAX_FIELD_BYTES {
            return Ok(());
        }
        let plant_keys = if self.lanes > 1 {
            format!(
                "length = {}, rows = {}, lanes = {} and plant_spacing = {}",
                num(self.length),
                self.rows,
                self.lanes,
                num(self.plant_spacing)
            )
        } else {
            format!(
                "length = {}, rows = {} and plant_spacing = {}",
                num(self.length),
                self.rows,
                num(self.plant_spacing)
            )
        };
        let mut parts = vec![
            (
                e.plants,
                format!("{} plants from {plant_keys}", millions(e.plants)),
            ),
            (
                e.leaves,
                format!(
                    "{} leaves from leaves_per_plant = {} on those plants",
                    millions(e.leaves),
                    num(self.leaves_per_plant)
                ),
            ),
            (
                e.weeds,
                format!(
                    "{} weeds from weeds_per_m2 = {} over length × lane_width",
                    millions(e.weeds),
                    num(self.weeds_per_m2)
                ),
            ),
            (
                e.fallen,
                format!(
                    "{} fallen stalks from fallen_stalks_per_100m = {} over length",
                    millions(e.fallen),
                    num(self.fallen_stalks_per_100m)
                ),
            ),
        ];
        // Name what matters: the kinds that make up at least a tenth of it,
        // and the plants whenever their leaves are named.
        let leaves_named = e.leaves >= 0.1 * total;
        if let Some(plants) = parts.first_mut() {
            if leaves_named {
                plants.0 = plants.0.max(e.leaves);
            }
        }
        parts.sort_by(|a, b| b.0.total_cmp(&a.0));
        let named: Vec<String> = parts
            .into_iter()
            .filter(|(n, _)| *n >= 0.1 * total)
            .map(|(_, text)| text)
            .collect();
        // What the budget holds of objects like these.
        let per_object = (e.bytes() / total.max(1.0)).max(1.0);
        Err(FieldFileError::new(
            "",
            format!(
                "is too big to simulate: about {} objects ({}) would need about {} to build, more than the {} a field may use (about {} objects like these); shorten length or lower the keys named",
                millions(total),
                named.join("; "),
                bytes(e.bytes()),
                bytes(MAX_FIELD_BYTES),
                millions(MAX_FIELD_BYTES / per_object),
            ),
        ))
    }
}

/// The expected number of objects of a field, by kind (see
/// [`FieldSpec::object_estimate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectEstimate {
    /// Stalks of every row.
    pub plants: f64,
    /// Leaves crossing the scan plane.
    pub leaves: f64,
    /// Weed stems and grass blades in the lane.
    pub weeds: f64,
    /// Fallen stalks.
    pub fallen: f64,
    /// Mean length of a leaf's cut through the scan plane, metres.
    pub mean_leaf_length: f64,
    /// Cells of one index grid over the field.
    pub grid_cells: f64,
}

impl ObjectEstimate {
    /// All objects.
    pub fn total(&self) -> f64 {
        self.plants + self.leaves + self.weeds + self.fallen
    }

    /// Peak memory to generate and index them, bytes (about; an upper
    /// estimate as the counts are).
    pub fn bytes(&self) -> f64 {
        self.plants * STALK_BYTES
            + self.leaves * (LEAF_BYTES + LEAF_BYTES_PER_M * self.mean_leaf_length)
            + self.weeds * WEED_BYTES
            + self.fallen * FALLEN_BYTES
            + self.grid_cells * GRID_CELL_BYTES
    }
}
