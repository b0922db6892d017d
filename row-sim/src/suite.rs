//! The built-in paper suite (names fixed: results and tables use them): the
//! reference paper's controlled tests in the research farm (lanes A–F) and the
//! production field, and the two uncontrolled third-party fields (ES 1, ES 2).
//!
//! Each scenario's features are physically plausible for corn at growth stage
//! R4–R5 under the canopy, and each is there for the failure it produces;
//! every constructor documents which.

use crate::field_file::{Border, Curve, FieldSpec, Gap, GapsEvery, Ground, Placement, Side};

/// Scenario names of the paper suite, in table order.
pub const SCENARIOS: [&str; 9] = [
    "lane-a",
    "lane-b",
    "sparse-c",
    "sparse-d",
    "cluttered-e",
    "cluttered-f",
    "production",
    "es1",
    "es2",
];

/// How the paper's operators set the robot down, at each start and after each
/// intervention: by eye, a 0.32 m robot in a 0.76 m lane. The spreads are
/// the project's estimate, not measurements (the reference paper gives
/// none): 5 cm and 5°, clamped at two of them, which keeps the body's
/// corners about 10 cm from the rows.
pub const PAPER_PLACEMENT: Placement = Placement {
    offset_sd: 0.05,
    heading_sd_deg: 5.0,
};

/// A well-kept research-farm lane (the common base of lanes A and B): the
/// default field's 220 m of four rows 0.76 m apart, with a few missing
/// plants, few leaves and weeds and some ground hits.
fn research_lane(name: &str) -> FieldSpec {
    FieldSpec {
        name: name.into(),
        missing_prob: 0.03,
        leaves_per_plant: 0.04,
        weeds_per_m2: 0.2,
        ground_hits_prob: 0.01,
        placement: PAPER_PLACEMENT,
        ..FieldSpec::default()
    }
}

/// `lane-a`: 220 m, straight, both rows continuous. Leaves hanging across
/// the scan plane are the only trouble: where several point the same way near
/// one row, the row finder's best line follows them and the heading
/// measurement jumps; without the filter the jump goes straight into the
/// heading prior of the next scan and into the controller.
pub fn lane_a() -> FieldSpec {
    research_lane("lane-a")
}

/// `lane-b`: lane A with 12 planned gaps of 0.5–1 m and one of 2 m in both
/// rows. Approaching a gap the rows thin out, inside it the few stalks left in
/// the box (and leaves at the gap's edges) give short, badly tilted lines;
/// the unfiltered heading wanders, the robot leaves the gap misaligned and
/// hits a row or crosses into the neighbouring lane. The EKF carries the
/// heading through the gap on the gyro.
pub fn lane_b() -> FieldSpec {
    let mut spec = research_lane("lane-b");
    let lengths = [0.5, 0.7, 1.0, 0.6, 0.8, 0.9, 0.5, 1.0, 0.7, 0.6, 0.8, 1.0];
    let mut at = 14.0;
    for (k, &length) in lengths.iter().enumerate() {
        spec.gaps.push(Gap {
            at,
            length,
            side: Side::Both,
        });
        at += 15.5;
        if k == 6 {
            spec.gaps.push(Gap {
                at,
                length: 2.0,
                side: Side::Both,
            });
            at += 15.5;
        }
    }
    spec
}

/// `sparse-c`: 125 m with many missing plants, hanging leaves and fallen
/// stalks. With a third of the stalks missing, a cluster of leaves outnumbers
/// the stalks of a row in the histogram, so the fitted line is the leaves'
/// (heading and distance errors); fallen stalks lying along a row into the
/// lane look like a converging row and are obstacles.
pub fn sparse_c() -> FieldSpec {
    FieldSpec {
        name: "sparse-c".into(),
        length: 125.0,
        lane_width_sd: 0.04,
        missing_prob: 0.3,
        leaves_per_plant: 0.07,
        leaf_length: [0.10, 0.45],
        fallen_stalks_per_100m: 1.0,
        weeds_per_m2: 0.3,
        ground_hits_prob: 0.01,
        ..research_lane("sparse-c")
    }
}

/// `sparse-d`: like `sparse-c` but an internal border lane (no neighbour rows
/// on the left, open ground there), with even sparser rows: nothing behind
/// the thin left row backs it up, and when it fails the heading must come from
/// the right row alone.
pub fn sparse_d() -> FieldSpec {
    FieldSpec {
        name: "sparse-d".into(),
        border: Border::Left,
        missing_prob: 0.35,
        ..sparse_c()
    }
}

/// `cluttered-e`: 125 m of a less cared-for lane with high grass and weeds in
/// the lane and rough ground. Grass blades and weed stems add points between
/// the rows that pull the histogram peak and the fitted lines off the rows;
/// pitching on the rough ground puts a band of ground returns ahead of the
/// robot, hiding the far part of the rows.
pub fn cluttered_e() -> FieldSpec {
    FieldSpec {
        name: "cluttered-e".into(),
        length: 125.0,
        weeds_per_m2: 2.0,
        ground_hits_prob: 0.04,
        leaves_per_plant: 0.05,
        ..research_lane("cluttered-e")
    }
}

/// `cluttered-f`: like `cluttered-e`, with denser grass and rougher ground.
pub fn cluttered_f() -> FieldSpec {
    FieldSpec {
        name: "cluttered-f".into(),
        weeds_per_m2: 3.0,
        ground_hits_prob: 0.05,
        ..cluttered_e()
    }
}

/// `production`: ≈300 m of a production field left untouched for the season,
/// with every challenge at once: a curve tightening to an 8 m radius (rows
/// not parallel over the box: the line fits disagree), lodged stalks leaning
/// into the lane (an inner "row" closer than the real one), many long dry
/// leaves (occlusion and converging patterns), fallen plants (obstacles and
/// false rows), ground clutter and rough ground (ground returns and a heading
/// knocked about).
pub fn production() -> FieldSpec {
    FieldSpec {
        name: "production".into(),
        length: 300.0,
        lane_width: 0.76,
        lane_width_sd: 0.04,
        plant_jitter: 0.02,
        missing_prob: 0.05,
        lodging_prob: 0.05,
        lodging_shift: [0.05, 0.18],
        leaves_per_plant: 0.12,
        leaf_length: [0.10, 0.45],
        weeds_per_m2: 0.6,
        fallen_stalks_per_100m: 1.5,
        ground_hits_prob: 0.04,
        curves: vec![
            Curve {
                at: 140.0,
                length: 6.0,
                radius: 20.0,
            },
            Curve {
                at: 146.0,
                length: 5.0,
                radius: 8.0,
            },
            Curve {
                at: 151.0,
                length: 6.0,
                radius: 20.0,
            },
        ],
        ..research_lane("production")
    }
}

/// `es1`: third-party research field (ES 1), 140 m lanes of 5 m plots with
/// 0.5 m alleys across every row. Every 5.5 m the rows end and begin again,
/// and each plot was planted on its own, so its rows sit a few centimetres
/// (sd 9 cm, at most 18 cm) to the side of the last plot's: after each alley
/// the lane jumps sideways and may narrow (the shifts alone never below
/// 0.55 m), while the row finder's lines mix stalks of both plots. The
/// plants at a plot's ends grow a little bushier into the alley's light and
/// the uncultivated alleys grow some weeds, so a gap's far end is partly
/// hidden (the reference paper names gap ends blocked by leaves and weeds);
/// it was driven late in the season (August to September), with more leaves
/// hanging into the lane than the research farm's lanes. Soft spots make one
/// side's wheels lose grip, at half the paper's rate of control
/// interventions there (7 in 6.55 km): the simulated robot has control
/// failures of its own besides. The gaps dominate its interventions.
pub fn es1() -> FieldSpec {
    FieldSpec {
        name: "es1".into(),
        length: 140.0,
        leaves_per_plant: 0.06,
        gaps_every: Some(GapsEvery {
            section: 5.0,
            gap: 0.5,
            offset_sd: 0.09,
            end_leaves: 0.1,
            alley_weeds_per_m2: 0.3,
        }),
        ground: Ground {
            soft_spots_per_100m: 0.05,
            ..Ground::default()
        },
        ..research_lane("es1")
    }
}

/// `es2`: third-party research field (ES 2), 397 m lanes of seventy-five 4.8 m
/// sections with 0.5 m gaps and 0.8 m rows. The sections were planted one by
/// one with a plot planter, so each sits a little (sd 3 cm) to the side of
/// the last; its plot ends and alleys are as clean as its plots. It was
/// driven from late July to late August, with late-season leaves hanging
/// into the lane, and its soft spots come at the paper's rate of control
/// interventions there (13 in 28.2 km: 0.05 per 100 m) and a little more,
/// since not every spot stops the robot.
pub fn es2() -> FieldSpec {
    FieldSpec {
        name: "es2".into(),
        length: 397.0,
        lane_width: 0.8,
        leaves_per_plant: 0.08,
        gaps_every: Some(GapsEvery {
            section: 4.8,
            gap: 0.5,
            offset_sd: 0.03,
            ..GapsEvery::default()
        }),
        ground: Ground {
            soft_spots_per_100m: 0.08,
            ..Ground::default()
        },
        ..research_lane("es2")
    }
}

/// `field-serpentine`: ten 100 m lanes of 0.76 m rows with 3 m headlands,
/// driven as a serpentine (every lane in turn).
pub fn field_serpentine() -> FieldSpec {
    FieldSpec {
        name: "field-serpentine".into(),
        length: 100.0,
        lanes: 10,
        headland: 3.0,
        weeds_per_m2: 0.3,
        ..research_lane("field-serpentine")
    }
}

/// `field-skips`: eight 40 m lanes in a Field Robot Event pattern that
/// skips two and three lanes, turning both ways (lanes 0, 2, 3, 6, 4, 5, 7).
pub fn field_skips() -> FieldSpec {
    FieldSpec {
        name: "field-skips".into(),
        length: 40.0,
        lanes: 8,
        pattern: ["2L", "1R", "3L", "2L", "1L", "2R"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        ..field_serpentine()
    }
}

/// `field-narrow`: 0.6 m rows, six 60 m lanes.
pub fn field_narrow() -> FieldSpec {
    FieldSpec {
        name: "field-narrow".into(),
        length: 60.0,
        lanes: 6,
        lane_width: 0.6,
        lane_width_sd: 0.02,
        ..field_serpentine()
    }
}

/// `field-gaps`: 1–2 m gaps across the field a few metres from both row
/// ends, which must not be taken for the end.
pub fn field_gaps() -> FieldSpec {
    let mut spec = FieldSpec {
        name: "field-gaps".into(),
        length: 60.0,
        lanes: 6,
        ..field_serpentine()
    };
    for (at, length) in [(3.0, 1.5), (15.0, 1.0), (40.0, 2.0), (55.5, 1.8)] {
        spec.gaps.push(Gap {
            at,
            length,
            side: Side::Both,
        });
    }
    spec
}

/// `field-curved`: six 60 m lanes through a gentle curve (30 m radius).
pub fn field_curved() -> FieldSpec {
    FieldSpec {
        name: "field-curved".into(),
        length: 60.0,
        lanes: 6,
        curves: vec![Curve {
            at: 20.0,
            length: 15.0,
            radius: 30.0,
        }],
        ..field_serpentine()
    }
}

/// Single-lane scenarios as two-lane fields, so that the field layer is on
/// along their gaps and alleys: none of them may end a row early.
pub fn with_field_layer(mut spec: FieldSpec) -> FieldSpec {
    spec.name = format!("{}-field", spec.name);
    spec.lanes = 2;
    spec
}

/// The field suite: whole fields with headland turns, and lane B, ES 1 and
/// ES 2 with the field layer on.
pub fn field_suite() -> Vec<FieldSpec> {
    vec![
        field_serpentine(),
        field_skips(),
        field_narrow(),
        field_gaps(),
        field_curved(),
        with_field_layer(lane_b()),
        with_field_layer(es1()),
        with_field_layer(es2()),
    ]
}

/// The scenario of that name at its own rate.
pub fn scenario(name: &str) -> Option<FieldSpec> {
    Some(match name {
        "lane-a" => lane_a(),
        "lane-b" => lane_b(),
        "sparse-c" => sparse_c(),
        "sparse-d" => sparse_d(),
        "cluttered-e" => cluttered_e(),
        "cluttered-f" => cluttered_f(),
        "production" => production(),
        "es1" => es1(),
        "es2" => es2(),
        _ => return None,
    })
}

/// The paper suite: every scenario at 40 Hz, then lane A and lane B again at
/// 10 Hz and at 5 Hz (same names, told apart by the LiDAR rate).
pub fn paper_suite() -> Vec<FieldSpec> {
    let mut out: Vec<FieldSpec> = SCENARIOS.iter().filter_map(|n| scenario(n)).collect();
    for rate in [10.0, 5.0] {
        for mut spec in [lane_a(), lane_b()] {
            spec.lidar.rate = rate;
            out.push(spec);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scenario_is_valid_and_named() {
        let suite = paper_suite();
        assert_eq!(suite.len(), 13);
        for spec in &suite {
            assert_eq!(spec.validate(), Ok(()), "{}", spec.name);
            assert!(SCENARIOS.contains(&spec.name.as_str()));
        }
        assert_eq!(lane_b().gaps.len(), 13);
        assert_eq!(lane_b().gaps.iter().filter(|g| g.length == 2.0).count(), 1);
        let rates: Vec<f32> = suite
            .iter()
            .filter(|s| s.name == "lane-a")
            .map(|s| s.lidar.rate)
            .collect();
        assert_eq!(rates, [40.0, 10.0, 5.0]);
        assert!(scenario("nope").is_none());
    }

    #[test]
    fn specs_round_trip_through_toml() {
        for spec in paper_suite() {
            let text = toml::to_string(&spec).unwrap();
            assert_eq!(FieldSpec::from_toml_str(&text).unwrap(), spec, "{text}");
        }
    }
}
