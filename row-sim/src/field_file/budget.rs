//! The resource budget: how many objects a spec describes, and the refusal
//! of one too big to simulate, naming the keys behind the bulk.

use super::wording::{millions, num};
use super::{FieldFileError, FieldSpec, BYTES_PER_OBJECT, MAX_FIELD_OBJECTS};

impl FieldSpec {
    /// About how many objects [`Field::generate`](crate::Field::generate)
    /// would make of this spec, by kind: the expected counts from the keys,
    /// before gaps (an upper estimate). Cheap: nothing is generated.
    pub fn object_estimate(&self) -> ObjectEstimate {
        // Plants are placed from 1 m before the lane to 3 m beyond it; the
        // mean step is at least the spacing (short steps are clamped).
        let row_length = f64::from(self.length) + 4.0;
        let spacing = f64::from(self.plant_spacing).max(0.01);
        let kept = (1.0 - f64::from(self.missing_prob)).clamp(0.0, 1.0);
        // A field of several lanes has one more row per extra lane, and
        // weeds in every lane and both headlands.
        let extra_lanes = f64::from(self.lanes.max(1) - 1);
        let rows = f64::from(self.rows) + extra_lanes;
        let plants = rows * (row_length / spacing).ceil() * kept;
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
        ObjectEstimate {
            plants,
            leaves,
            weeds,
            fallen,
        }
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
        if total <= MAX_FIELD_OBJECTS {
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
        Err(FieldFileError::new(
            "",
            format!(
                "is too big to simulate: about {} objects ({}), more than the budget of {} objects (about {:.0} GB); shorten length or lower the keys named",
                millions(total),
                named.join("; "),
                millions(MAX_FIELD_OBJECTS),
                MAX_FIELD_OBJECTS * BYTES_PER_OBJECT / 1e9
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
}

impl ObjectEstimate {
    /// All objects.
    pub fn total(&self) -> f64 {
        self.plants + self.leaves + self.weeds + self.fallen
    }

    /// Peak memory to generate and index them, bytes (about).
    pub fn bytes(&self) -> f64 {
        self.total() * BYTES_PER_OBJECT
    }
}
