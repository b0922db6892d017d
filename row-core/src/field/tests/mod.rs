//! Tests of the field layer: the row-end count and detector (`row_end`),
//! and the field follower driving lanes and turns on a simple model
//! (`driving`). The helpers here make scans of plant lists and drive the
//! follower.

use super::*;
use crate::estimator::RowState;
use crate::follower::FollowerConfig;
use crate::pipeline::PipelineName;
use crate::scan::{BeamGeometry, UST10LX_BEAMS};
use proptest::prelude::*;
use std::vec::Vec;

const N: usize = UST10LX_BEAMS;
const STALK: f32 = 0.02;

/// A scan of stalks (world circles of radius `STALK`) from a LiDAR at
/// `(x, y)` with yaw `yaw`.
fn scan_of(plants: &[(f32, f32)], x: f32, y: f32, yaw: f32, stamp: Instant) -> Scan<N> {
    let g = BeamGeometry::UST10LX;
    let mut ranges = [f32::NAN; N];
    let near: Vec<(f32, f32)> = plants
        .iter()
        .map(|&(px, py)| {
            let (dx, dy) = (px - x, py - y);
            (
                dx * yaw.cos() + dy * yaw.sin(),
                -dx * yaw.sin() + dy * yaw.cos(),
            )
        })
        .filter(|&(lx, ly)| lx * lx + ly * ly < 100.0)
        .collect();
    for (i, r) in ranges.iter_mut().enumerate() {
        let a = g.angle(i);
        let (c, s) = (a.cos(), a.sin());
        let mut best = f32::INFINITY;
        for &(px, py) in &near {
            let t = px * c + py * s;
            if t <= 0.0 {
                continue;
            }
            let d2 = px * px + py * py - t * t;
            if d2 < STALK * STALK {
                let hit = t - (STALK * STALK - d2).sqrt();
                if hit > g.range_min && hit < best {
                    best = hit;
                }
            }
        }
        if best.is_finite() {
            *r = best;
        }
    }
    Scan::new(ranges, stamp, g)
}

/// Rows at `ys`, plants every `spacing` from `x0` to `x1` except inside
/// `gap` (start, end).
fn rows(ys: &[f32], x0: f32, x1: f32, spacing: f32, gap: Option<(f32, f32)>) -> Vec<(f32, f32)> {
    let mut out = Vec::new();
    for &y in ys {
        let mut x = x0;
        while x <= x1 {
            if !gap.is_some_and(|(a, b)| x >= a && x < b) {
                out.push((x, y));
            }
            x += spacing;
        }
    }
    out
}

fn counts(plants: &[(f32, f32)]) -> AheadCount {
    let scan = scan_of(plants, 0.0, 0.0, 0.0, Instant::ZERO);
    let table = BeamTable::new(scan.geometry);
    count_ahead(
        &scan,
        &table,
        &RowState::centred(0.76),
        &RowEndConfig::default(),
    )
}

fn field_follower(config: FieldConfig) -> FieldFollower<N> {
    let follower =
        Follower::<N>::for_pipeline(PipelineName::PlEkf, &FollowerConfig::for_lane_width(0.76))
            .unwrap();
    FieldFollower::new(follower, config).unwrap()
}

/// Unicycle ground truth driven by the commands, ideal sensors: a two-lane
/// field (rows at y = −0.38, 0.38, 1.14, 1.90), 8 m long, headlands beyond.
struct Outcome {
    events: Vec<(f32, FieldEvent)>,
    max_x: f32,
    min_clearance: f32,
    final_pose: (f32, f32, f32),
    state: FieldState,
    lane: i32,
    turns: u16,
    /// Body-centre x where the first arc began (`None`: never).
    first_turn_x: Option<f32>,
    /// Slowest speed commanded, m/s (negative: backwards).
    slowest: f32,
    ff: FieldFollower<N>,
}

fn drive(config: FieldConfig, plants: &[(f32, f32)], seconds: f32) -> Outcome {
    drive_steering(config, plants, seconds, 1.0)
}

/// As [`drive`], the robot turning at `steering` times the commanded yaw
/// rate (0: its steering is broken, it only goes straight); the gyro
/// reports the true rate.
fn drive_steering(
    config: FieldConfig,
    plants: &[(f32, f32)],
    seconds: f32,
    steering: f32,
) -> Outcome {
    drive_model(config, plants, seconds, steering, 1.0)
}

/// As [`drive_steering`], the robot moving backwards at `reverse` times the
/// commanded speed (0: it has backed into something and stalls); the
/// encoders report the true speed.
fn drive_model(
    config: FieldConfig,
    plants: &[(f32, f32)],
    seconds: f32,
    steering: f32,
    reverse: f32,
) -> Outcome {
    let mut ff = field_follower(config);
    let (mut x, mut y, mut yaw) = (1.0f32 - 0.27, 0.0f32, 0.0f32);
    let mut cmd = DriveCommand::STOP;
    let mut events = Vec::new();
    let mut max_x = f32::MIN;
    let mut min_clearance = f32::MAX;
    let mut first_turn_x = None;
    let mut slowest = f32::MAX;
    let steps = (seconds / 0.005) as u64;
    for k in 1..=steps {
        let t = Instant::from_micros(k * 5_000);
        // Actuation is immediate.
        let dt = 0.005;
        let speed = if cmd.speed < 0.0 {
            reverse * cmd.speed
        } else {
            cmd.speed
        };
        x += speed * dt * yaw.cos();
        y += speed * dt * yaw.sin();
        yaw = crate::angle::wrap(yaw + steering * cmd.yaw_rate * dt);
        if k % 2 == 0 {
            ff.on_yaw_rate(t, steering * cmd.yaw_rate).unwrap();
            cmd = ff.on_speed(t, speed).unwrap();
        }
        if k % 5 == 0 {
            let (lx, ly) = (x + 0.27 * yaw.cos(), y + 0.27 * yaw.sin());
            let step = ff.on_scan(&scan_of(plants, lx, ly, yaw, t)).unwrap();
            cmd = step.command;
            if let Some(e) = step.event {
                events.push((x, e));
            }
        }
        max_x = max_x.max(x);
        // Distance from the body box to the nearest plant.
        for &(px, py) in plants {
            let (dx, dy) = (px - x, py - y);
            let (u, v) = (
                dx * yaw.cos() + dy * yaw.sin(),
                -dx * yaw.sin() + dy * yaw.cos(),
            );
            let ou = (u.abs() - 0.27).max(0.0);
            let ov = (v.abs() - 0.16).max(0.0);
            min_clearance = min_clearance.min(ou.hypot(ov) - STALK);
        }
        assert!(cmd.speed.is_finite() && cmd.yaw_rate.is_finite());
        slowest = slowest.min(cmd.speed);
        if first_turn_x.is_none() && ff.state() == FieldState::FirstTurn {
            first_turn_x = Some(x);
        }
        if k % 5 == 0 && matches!(ff.state(), FieldState::Done | FieldState::Failed) {
            break;
        }
    }
    Outcome {
        events,
        max_x,
        min_clearance,
        final_pose: (x, y, yaw),
        state: ff.state(),
        lane: ff.lane(),
        turns: ff.turns_done(),
        first_turn_x,
        slowest,
        ff,
    }
}

mod driving;
mod row_end;
