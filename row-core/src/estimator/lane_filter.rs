//! A lane filter: an extended Kalman filter whose state is the lane's
//! geometry, `[e, φ, w, κ]` — the cross-track error `e = 0.5 (d_right -
//! d_left)` (m), the heading relative to the rows `φ` (rad), the lane width
//! `w` (m) and the rows' curvature `κ` (1/m, positive when they bend left).
//!
//! Prediction (wheel speed `v`, gyro yaw rate `ω`): `e += v sin φ dt`,
//! `φ += (ω - v κ) dt`; `w` and `κ` are random walks. Each side is an update
//! of its own — `d_left = w/2 - e`, `d_right = w/2 + e` — and the heading a
//! third, each made only when the finder measured it in this scan (held values
//! are never fed back as if fresh), each behind a χ² gate on its innovation.
//! One row alone keeps the lane: it gives `e` through the lane width the other
//! row left in the state. A component gated out `reacquire_after` times in a
//! row is taken anyway, so a wrong state cannot lock the measurements out.
//!
//! The filter also gives the follower the curvature to feed forward
//! (`ω = v κ`) and a speed factor below 1 when its lateral uncertainty grows
//! (crossing a long gap on odometry and gyro alone).

use nalgebra::{Matrix4, Vector4};

use super::{checked_step, has_time_to_predict, Estimator, EstimatorError, RowEstimate, RowState};
use crate::angle::wrap;
use crate::config_error::{check, non_negative, positive, ConfigError};
use crate::rows::{RowMeasurement, SideFit, SideVerdict};

/// Parameters of [`LaneFilter`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneFilterConfig {
    /// Nominal lane width, metres (start and reset value, and the centre of
    /// the allowed range `[0.5, 1.5] ×` this).
    /// Default: the lane width it is made for.
    pub nominal_lane_width: f32,
    /// Process noise per `q_period`: diagonal for `[e, φ, w, κ]`
    /// (m², rad², m², 1/m²). Default [2e-6, 1e-5, 1e-7, 2e-6].
    pub q: [f32; 4],
    /// Step length `q` refers to, seconds. Default 0.025.
    pub q_period: f32,
    /// Variance of a side's distance, m². Default 1e-3.
    pub r_distance: f32,
    /// Variance of the heading from a line spanning `full_length` or more, rad².
    /// Default 0.01.
    pub r_heading: f32,
    /// Extent along the rows at which a fitted heading is trusted fully,
    /// metres; shorter lines get `r_heading · (full_length / length)²`.
    /// Default 1.2.
    pub full_length: f32,
    /// Initial covariance diagonal `[e, φ, w, κ]` (m², rad², m², 1/m²).
    /// Default [0.01, 0.01, 0.0025, 0.0025].
    pub initial_variance: [f32; 4],
    /// χ² gate of one scalar innovation (dimensionless; 9 = 3σ, 30 ≈ 5.5σ:
    /// the finder already kept each row's points within a gate, so the gate
    /// only has to stop what is plainly not the row). Default 30.0.
    pub gate: f32,
    /// Consecutive gated-out measurements of a component after which the next
    /// one is taken anyway. Default 6.
    pub reacquire_after: u16,
    /// Largest curvature magnitude, 1/m. Default 0.4.
    pub max_curvature: f32,
    /// Lateral standard deviation below which the full speed is kept, metres.
    /// Default 0.05.
    pub slow_from: f32,
    /// Lateral standard deviation at which the speed reaches `min_speed_factor`, metres.
    /// Default 0.15.
    pub slow_at: f32,
    /// Lowest speed factor (0–1). Default 0.5.
    pub min_speed_factor: f32,
    /// Largest disagreement of the two sides' innovations (their sum, which a
    /// pure sideways shift leaves at 0), metres, for a shift seen by both rows
    /// to be taken past the gate. Default 0.05.
    pub shift_agreement: f32,
    /// Slow down as the lateral uncertainty grows (default off: the speed
    /// factor is always 1). On, the follower's speed drops linearly from
    /// full at a lateral standard deviation of `slow_from` to
    /// `min_speed_factor` at `slow_at`, as when a long gap is crossed on the
    /// gyro and odometry alone: for a robot whose body leaves little room
    /// in the lane, or an operator who prefers a slower pass to an
    /// intervention.
    pub slow_down: bool,
    /// Scans after a new section starts ahead during which a row measured
    /// outside the gate is believed at once (0: sections are not told
    /// apart): the new section's rows owe nothing to the last one's.
    /// Default 40.
    pub section_scans: u16,
}

impl LaneFilterConfig {
    /// Defaults for rows planted `lane_width` metres apart.
    pub fn for_lane_width(lane_width: f32) -> Self {
        LaneFilterConfig {
            nominal_lane_width: lane_width,
            q: [2e-6, 1e-5, 1e-7, 2e-6],
            q_period: 0.025,
            r_distance: 1e-3,
            r_heading: 0.01,
            full_length: 1.2,
            initial_variance: [0.01, 0.01, 0.0025, 0.0025],
            gate: 30.0,
            reacquire_after: 6,
            max_curvature: 0.4,
            slow_from: 0.05,
            slow_at: 0.15,
            min_speed_factor: 0.5,
            shift_agreement: 0.05,
            section_scans: 40,
            slow_down: false,
        }
    }

    /// Checks every value; names the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(positive(self.nominal_lane_width), "nominal_lane_width")?;
        check(self.q.iter().all(|v| non_negative(*v)), "q")?;
        check(positive(self.q_period), "q_period")?;
        check(positive(self.r_distance), "r_distance")?;
        check(positive(self.r_heading), "r_heading")?;
        check(positive(self.full_length), "full_length")?;
        check(
            self.initial_variance.iter().all(|v| positive(*v)),
            "initial_variance",
        )?;
        check(positive(self.gate), "gate")?;
        check(positive(self.shift_agreement), "shift_agreement")?;
        check(non_negative(self.max_curvature), "max_curvature")?;
        check(positive(self.slow_from), "slow_from")?;
        check(
            self.slow_at.is_finite() && self.slow_at > self.slow_from,
            "slow_at",
        )?;
        check(
            self.min_speed_factor.is_finite()
                && self.min_speed_factor > 0.0
                && self.min_speed_factor <= 1.0,
            "min_speed_factor",
        )?;
        Ok(())
    }
}

impl Default for LaneFilterConfig {
    fn default() -> Self {
        Self::for_lane_width(0.75)
    }
}

/// The lane filter (see the module docs).
#[derive(Clone, Debug)]
pub struct LaneFilter {
    config: LaneFilterConfig,
    x: Vector4<f32>,
    p: Matrix4<f32>,
    /// Consecutive gated-out measurements: left, right, heading.
    rejected: [u16; 3],
    /// Updates left in which a row outside the gate is taken at once.
    section_left: u16,
}

impl LaneFilter {
    /// A filter at `initial` with the configured initial uncertainty.
    pub fn new(config: LaneFilterConfig, initial: RowState) -> Result<Self, ConfigError> {
        config.validate()?;
        let mut f = LaneFilter {
            config,
            x: Vector4::zeros(),
            p: Matrix4::identity(),
            rejected: [0; 3],
            section_left: 0,
        };
        f.reset(initial);
        Ok(f)
    }

    /// The configuration in use.
    pub fn config(&self) -> &LaneFilterConfig {
        &self.config
    }

    /// The full state `[e (m), φ (rad), w (m), κ (1/m)]`.
    pub fn lane_state(&self) -> [f32; 4] {
        [self.x.x, self.x.y, self.x.z, self.x.w]
    }

    /// The 4×4 covariance of [`lane_state`](Self::lane_state), row-major.
    pub fn lane_covariance(&self) -> [[f32; 4]; 4] {
        let mut out = [[0.0; 4]; 4];
        // nalgebra stores column-major: element k is at row k % 4, column k / 4.
        for (k, v) in self.p.iter().enumerate() {
            if let Some(cell) = out.get_mut(k % 4).and_then(|row| row.get_mut(k / 4)) {
                *cell = *v;
            }
        }
        out
    }

    fn clamp_state(&self, x: &mut Vector4<f32>) {
        let c = &self.config;
        x.y = wrap(x.y);
        let w = c.nominal_lane_width;
        x.z = x.z.clamp(0.5 * w, 1.5 * w);
        x.w = x.w.clamp(-c.max_curvature, c.max_curvature);
    }

    /// The χ² gate: an innovation of variance `s` that it lets through.
    fn inside_gate(&self, innovation: f32, s: f32) -> bool {
        innovation * innovation <= self.config.gate * s
    }

    /// One scalar update `z = h·x + offset` with variance `r`; `slot` indexes
    /// the rejection counters. Returns whether it was applied.
    fn scalar_update(
        &mut self,
        h: Vector4<f32>,
        innovation: f32,
        r: f32,
        slot: usize,
        other_row_fits: bool,
    ) -> Result<bool, EstimatorError> {
        let mut ph = self.p * h;
        let mut s = h.dot(&ph) + r;
        if !(s.is_finite() && s > 0.0) {
            return Err(EstimatorError::SingularInnovation);
        }
        let count = self.rejected.get(slot).copied().unwrap_or(0);
        let outside = !self.inside_gate(innovation, s);
        // Just past an alley a row is not gated against the last section.
        let patience = if self.section_left > 0 && slot != 2 {
            0
        } else {
            self.config.reacquire_after
        };
        if outside {
            if count < patience {
                if let Some(c) = self.rejected.get_mut(slot) {
                    *c = c.saturating_add(1);
                }
                return Ok(false);
            }
            // Gated out for too long: the state, not the measurement, is
            // wrong. Open the measured direction's variance by the innovation
            // so that the measurement is taken nearly in full.
            let nu2 = innovation * innovation;
            if slot == 2 {
                self.p.m22 += nu2;
            } else if other_row_fits {
                // The other row, measured in this scan, is where it was
                // predicted: only this row moved (a plot planted on its own,
                // a row found again past a gap). The variance is opened along
                // the state direction that moves this row alone.
                let side = if slot == 0 { -0.5 } else { 0.5 };
                let u = Vector4::new(side, 0.0, 1.0, 0.0);
                self.p += u * u.transpose() * nu2;
            } else {
                // A row found again away from the lane: the offset or the
                // width (or both) is wrong, so both are opened.
                self.p.m11 += nu2;
                self.p.m33 += nu2;
            }
            ph = self.p * h;
            s = h.dot(&ph) + r;
        }
        let k = ph / s;
        let mut x = self.x + k * innovation;
        self.clamp_state(&mut x);
        let i_kh = Matrix4::identity() - k * h.transpose();
        let p = i_kh * self.p * i_kh.transpose() + k * k.transpose() * r;
        (self.x, self.p) = checked_step(x, p)?;
        if let Some(c) = self.rejected.get_mut(slot) {
            *c = 0;
        }
        Ok(true)
    }

    /// Variance of a heading measured from lines `length` metres long, rad².
    fn heading_variance(&self, length: f32) -> f32 {
        let c = &self.config;
        let l = if length.is_finite() {
            length.clamp(0.1 * c.full_length, c.full_length)
        } else {
            0.1 * c.full_length
        };
        let ratio = c.full_length / l;
        c.r_heading * ratio * ratio
    }
}

impl Estimator for LaneFilter {
    fn predict(&mut self, speed: f32, yaw_rate: f32, dt: f32) -> Result<(), EstimatorError> {
        if !has_time_to_predict(speed, yaw_rate, dt)? {
            return Ok(());
        }
        let c = &self.config;
        let phi = self.x.y;
        let (s, co) = (libm::sinf(phi), libm::cosf(phi));
        let mut x = self.x;
        x.x += speed * s * dt;
        x.y = phi + (yaw_rate - speed * self.x.w) * dt;
        self.clamp_state(&mut x);
        let mut f = Matrix4::identity();
        f.m12 = speed * co * dt;
        f.m24 = -speed * dt;
        let scale = dt / c.q_period;
        let q = Matrix4::from_diagonal(&Vector4::from(c.q)) * scale;
        let p = f * self.p * f.transpose() + q;
        (self.x, self.p) = checked_step(x, p)?;
        Ok(())
    }

    fn update(&mut self, m: &RowMeasurement) -> Result<(), EstimatorError> {
        if !(m.d_left.is_finite() && m.d_right.is_finite() && m.heading.is_finite()) {
            return Err(EstimatorError::NonFiniteInput);
        }
        // Only what this scan measured: the held values of invalid sides are
        // never taken as if fresh.
        let (use_l, use_r, use_h) = (m.valid_left, m.valid_right, m.valid_heading);
        let before = (self.x, self.p, self.rejected);
        let width_gain = 0.5;
        let mut run = || -> Result<(), EstimatorError> {
            if use_h {
                // A row placed from its neighbour did not fit the heading.
                let fitted =
                    |valid: bool, fit: &SideFit| valid && fit.verdict != SideVerdict::FromNeighbour;
                let length = match (
                    fitted(m.valid_left, &m.left),
                    fitted(m.valid_right, &m.right),
                ) {
                    (true, true) => m.left.length.max(m.right.length),
                    (true, false) => m.left.length,
                    (false, true) => m.right.length,
                    (false, false) => 0.0,
                };
                let r = self.heading_variance(length);
                let nu = wrap(m.heading - self.x.y);
                self.scalar_update(Vector4::new(0.0, 1.0, 0.0, 0.0), nu, r, 2, false)?;
            }
            // Whether each row, if measured, lies inside its gate as predicted.
            let fits = |filter: &Self, h: Vector4<f32>, nu: f32| {
                let s = h.dot(&(filter.p * h)) + filter.config.r_distance;
                filter.inside_gate(nu, s)
            };
            let (h_left, h_right) = (
                Vector4::new(-1.0, 0.0, width_gain, 0.0),
                Vector4::new(1.0, 0.0, width_gain, 0.0),
            );
            // Only a row measured in this scan vouches for the lane.
            let right_fits = use_r
                && m.valid_right
                && fits(self, h_right, m.d_right - (0.5 * self.x.z + self.x.x));
            // Both rows moved together (a plot planted to one side, or the
            // robot pushed sideways): the lane kept its width, so the shift is
            // believed whatever the gate says.
            let agree = use_l && use_r && {
                let nl = m.d_left - (0.5 * self.x.z - self.x.x);
                let nr = m.d_right - (0.5 * self.x.z + self.x.x);
                libm::fabsf(nl + nr) < self.config.shift_agreement
            };
            if agree {
                let nl = m.d_left - (0.5 * self.x.z - self.x.x);
                let nr = m.d_right - (0.5 * self.x.z + self.x.x);
                let shift = 0.5 * (nr - nl);
                let s = self.p.m11 + 0.5 * self.config.r_distance;
                if shift * shift > self.config.gate * s {
                    self.p.m11 += shift * shift;
                }
            }
            let mut left_fits = false;
            if use_l {
                let nu = m.d_left - (0.5 * self.x.z - self.x.x);
                left_fits = m.valid_left && fits(self, h_left, nu);
                self.scalar_update(h_left, nu, self.config.r_distance, 0, right_fits)?;
            }
            if use_r {
                let nu = m.d_right - (0.5 * self.x.z + self.x.x);
                self.scalar_update(h_right, nu, self.config.r_distance, 1, left_fits)?;
            }
            Ok(())
        };
        let result = run();
        if result.is_err() {
            (self.x, self.p, self.rejected) = before;
        }
        self.section_left = self.section_left.saturating_sub(1);
        result
    }

    fn estimate(&self) -> RowEstimate {
        let half = 0.5 * self.x.z;
        let e = self.x.x;
        // d_left = w/2 - e, d_right = w/2 + e, heading = φ: J P Jᵀ.
        let j = nalgebra::Matrix3x4::new(
            -1.0, 0.0, 0.5, 0.0, //
            1.0, 0.0, 0.5, 0.0, //
            0.0, 1.0, 0.0, 0.0,
        );
        let c = j * self.p * j.transpose();
        RowEstimate {
            state: RowState {
                d_left: half - e,
                d_right: half + e,
                heading: self.x.y,
            },
            // Row-major: the arrays of a matrix are its columns.
            covariance: c.transpose().into(),
        }
    }

    fn reset(&mut self, initial: RowState) {
        let c = &self.config;
        let ok = initial.is_finite();
        let (e, phi, w) = if ok {
            (initial.cte(), initial.heading, initial.lane_width())
        } else {
            (0.0, 0.0, c.nominal_lane_width)
        };
        let mut x = Vector4::new(e, phi, w, 0.0);
        self.clamp_state(&mut x);
        self.x = x;
        self.p = Matrix4::from_diagonal(&Vector4::from(c.initial_variance));
        self.rejected = [0; 3];
        self.section_left = 0;
    }

    fn curvature(&self) -> f32 {
        self.x.w
    }

    fn begin_section(&mut self) {
        self.section_left = self.config.section_scans;
    }

    fn speed_factor(&self) -> f32 {
        let c = &self.config;
        if !c.slow_down {
            return 1.0;
        }
        let sd = libm::sqrtf(self.p.m11.max(0.0));
        if !(sd > c.slow_from) {
            return 1.0;
        }
        let t = ((sd - c.slow_from) / (c.slow_at - c.slow_from)).clamp(0.0, 1.0);
        1.0 - t * (1.0 - c.min_speed_factor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rows::SideFit;

    fn measured(d_left: f32, d_right: f32, heading: f32, vl: bool, vr: bool) -> RowMeasurement {
        let side = SideFit {
            length: 1.5,
            ..SideFit::NONE
        };
        RowMeasurement {
            d_left,
            d_right,
            heading,
            valid_left: vl,
            valid_right: vr,
            valid_heading: vl || vr,
            left: side,
            right: side,
        }
    }

    #[test]
    fn a_row_placed_from_its_neighbour_does_not_lengthen_the_heading() {
        // The left row is short; the right one was placed from the row
        // beyond it, whose extent says nothing about the fitted heading.
        let mut m = measured(0.36, 0.38, 0.05, true, true);
        m.left.length = 0.3;
        m.right.verdict = SideVerdict::FromNeighbour;
        let mut short = m;
        short.right.length = 0.3;
        let (mut a, mut b) = (filter(), filter());
        a.update(&m).unwrap();
        b.update(&short).unwrap();
        assert_eq!(a.lane_state()[1], b.lane_state()[1]);
        // A row fitted with that extent does count.
        let mut c = filter();
        m.right.verdict = SideVerdict::Valid;
        c.update(&m).unwrap();
        assert!(c.lane_state()[1] > a.lane_state()[1] + 1e-4);
    }

    fn filter() -> LaneFilter {
        LaneFilter::new(LaneFilterConfig::default(), RowState::centred(0.75)).unwrap()
    }

    /// `scans` steps of 25 ms straight on at 0.7 m/s, each measuring `m`.
    fn drive_straight(f: &mut LaneFilter, scans: usize, m: &RowMeasurement) {
        for _ in 0..scans {
            f.predict(0.7, 0.0, 0.025).unwrap();
            f.update(m).unwrap();
        }
    }

    #[test]
    fn prediction_moves_the_lane_by_hand() {
        let mut f = filter();
        f.reset(RowState {
            d_left: 0.375,
            d_right: 0.375,
            heading: 0.1,
        });
        f.predict(0.7, 0.2, 0.025).unwrap();
        let [e, phi, w, k] = f.lane_state();
        // e = 0.7 · sin 0.1 · 0.025 = 0.0017471; φ = 0.1 + 0.2 · 0.025 = 0.105.
        assert!((e - 0.001_747_1).abs() < 1e-6, "{e}");
        assert!((phi - 0.105).abs() < 1e-6);
        assert!((w - 0.75).abs() < 1e-6 && k == 0.0);
        // P_eφ = v cos φ dt · P_φφ = 0.0174126 · 0.01.
        let p = f.lane_covariance();
        assert!((p[0][1] - 0.017_412_6 * 0.01).abs() < 1e-6, "{p:?}");
    }

    #[test]
    fn the_speed_drops_with_the_lateral_uncertainty_only_when_asked() {
        // Just after a reset the lateral standard deviation is 0.1 m, half
        // way from `slow_from` (0.05 m) to `slow_at` (0.15 m).
        assert_eq!(filter().speed_factor(), 1.0);
        let slow = LaneFilter::new(
            LaneFilterConfig {
                slow_down: true,
                ..LaneFilterConfig::for_lane_width(0.75)
            },
            RowState::centred(0.75),
        )
        .unwrap();
        assert!((slow.speed_factor() - 0.75).abs() < 1e-6);
    }

    #[test]
    fn one_row_keeps_the_lane_through_the_width() {
        let mut f = filter();
        drive_straight(&mut f, 200, &measured(0.30, 0.40, 0.0, true, true));
        assert!((f.lane_state()[2] - 0.70).abs() < 0.01);
        // The right row disappears; the robot is at 0.25 from the left row.
        drive_straight(&mut f, 200, &measured(0.25, 0.40, 0.0, true, false));
        let est = f.estimate().state;
        assert!((est.d_left - 0.25).abs() < 0.01, "{est:?}");
        assert!((est.d_right - 0.45).abs() < 0.02, "{est:?}");
    }

    #[test]
    fn held_values_of_invalid_sides_are_ignored() {
        let mut f = filter();
        let before = f.estimate();
        f.update(&measured(0.1, 0.9, 0.3, false, false)).unwrap();
        assert_eq!(f.estimate(), before);
    }

    #[test]
    fn an_outlier_is_gated_then_reacquired() {
        let mut f = filter();
        drive_straight(&mut f, 100, &measured(0.375, 0.375, 0.0, true, true));
        let before = f.estimate().state;
        f.update(&measured(0.10, 0.375, 0.0, true, false)).unwrap();
        assert!((f.estimate().state.d_left - before.d_left).abs() < 1e-6);
        for _ in 0..30 {
            f.update(&measured(0.10, 0.375, 0.0, true, false)).unwrap();
        }
        assert!(f.estimate().state.d_left < 0.3);
    }

    #[test]
    fn a_row_found_away_beside_a_row_in_place_moves_alone() {
        let mut f = filter();
        drive_straight(&mut f, 100, &measured(0.30, 0.30, 0.0, true, true));
        // The right row of a new plot sits 0.3 m farther; the left row is
        // where it was. Once the gate gives up, the right row jumps and the
        // left one stays.
        let mut jumped = 0;
        for k in 0..10 {
            f.predict(0.7, 0.0, 0.025).unwrap();
            f.update(&measured(0.30, 0.60, 0.0, true, true)).unwrap();
            let est = f.estimate().state;
            // Every scan, including the one in which the right row jumps.
            assert!((est.d_left - 0.30).abs() < 0.01, "scan {k}: {est:?}");
            if est.d_right > 0.5 {
                jumped += 1;
            }
        }
        assert!(jumped >= 3, "{:?}", f.estimate());
        assert!((f.estimate().state.d_right - 0.60).abs() < 0.02);
    }

    #[test]
    fn curvature_is_learned_from_the_heading_drift() {
        let mut f = filter();
        // Rows bending left at κ = 0.1 /m, robot turning with them: the gyro
        // says ω = v κ while the heading to the rows stays 0.
        for _ in 0..800 {
            f.predict(0.7, 0.07, 0.025).unwrap();
            f.update(&measured(0.375, 0.375, 0.0, true, true)).unwrap();
        }
        assert!((f.curvature() - 0.1).abs() < 0.01, "{}", f.curvature());
    }

    #[test]
    fn non_finite_inputs_are_refused() {
        let mut f = filter();
        let before = f.estimate();
        assert_eq!(
            f.predict(f32::NAN, 0.0, 0.025),
            Err(EstimatorError::NonFiniteInput)
        );
        assert_eq!(
            f.update(&measured(f32::INFINITY, 0.3, 0.0, true, true)),
            Err(EstimatorError::NonFiniteInput)
        );
        assert_eq!(f.estimate(), before);
    }
}
