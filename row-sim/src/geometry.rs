//! Plane geometry of the field: circles (stalks, weed stems) and segments
//! (leaves, grass blades, fallen stalks), in the world frame, metres.

use serde::Serialize;

/// A circle: a stalk or stem cut by the scan plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Circle {
    /// Centre, world x, metres.
    pub x: f32,
    /// Centre, world y, metres.
    pub y: f32,
    /// Radius, metres.
    pub r: f32,
}

/// A line segment from `a` to `b`: a leaf, a grass blade or a fallen stalk.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Segment {
    /// Start, world x, metres.
    pub ax: f32,
    /// Start, world y, metres.
    pub ay: f32,
    /// End, world x, metres.
    pub bx: f32,
    /// End, world y, metres.
    pub by: f32,
}

impl Circle {
    /// Axis-aligned bounds `(min_x, min_y, max_x, max_y)`.
    pub fn bounds(&self) -> (f32, f32, f32, f32) {
        (
            self.x - self.r,
            self.y - self.r,
            self.x + self.r,
            self.y + self.r,
        )
    }

    /// Distance along the ray `o + t·d` (`d` a unit vector) to the first
    /// crossing of the circle's edge at `t >= 0`, if any.
    #[inline]
    pub fn ray_hit(&self, ox: f32, oy: f32, dx: f32, dy: f32) -> Option<f32> {
        let (px, py) = (ox - self.x, oy - self.y);
        let b = px * dx + py * dy;
        let c = px * px + py * py - self.r * self.r;
        if c > 0.0 && b > 0.0 {
            return None; // outside and pointing away
        }
        let disc = b * b - c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        let t = -b - s;
        if t >= 0.0 {
            Some(t)
        } else {
            // The origin is inside the circle: the edge is ahead.
            let t = -b + s;
            (t >= 0.0).then_some(t)
        }
    }
}

impl Segment {
    /// Axis-aligned bounds `(min_x, min_y, max_x, max_y)`.
    pub fn bounds(&self) -> (f32, f32, f32, f32) {
        (
            self.ax.min(self.bx),
            self.ay.min(self.by),
            self.ax.max(self.bx),
            self.ay.max(self.by),
        )
    }

    /// Length, metres.
    pub fn length(&self) -> f32 {
        (self.bx - self.ax).hypot(self.by - self.ay)
    }

    /// Distance along the ray `o + t·d` (`d` a unit vector) to the segment, if
    /// the ray crosses it at `t >= 0`.
    #[inline]
    pub fn ray_hit(&self, ox: f32, oy: f32, dx: f32, dy: f32) -> Option<f32> {
        let (ex, ey) = (self.bx - self.ax, self.by - self.ay);
        let denom = dx * ey - dy * ex;
        if denom.abs() < 1e-12 {
            return None; // parallel
        }
        let (wx, wy) = (self.ax - ox, self.ay - oy);
        let t = (wx * ey - wy * ex) / denom;
        let u = (wx * dy - wy * dx) / denom;
        (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
    }

    /// Squared distance from point `p` to the segment, m².
    pub fn distance_sq(&self, px: f32, py: f32) -> f32 {
        let (ex, ey) = (self.bx - self.ax, self.by - self.ay);
        let len2 = ex * ex + ey * ey;
        let u = if len2 > 0.0 {
            (((px - self.ax) * ex + (py - self.ay) * ey) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (qx, qy) = (self.ax + u * ex - px, self.ay + u * ey - py);
        qx * qx + qy * qy
    }
}

/// An oriented rectangle: the robot's footprint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedBox {
    /// Centre x, metres.
    pub cx: f32,
    /// Centre y, metres.
    pub cy: f32,
    /// Unit vector along the length, `(cos yaw, sin yaw)`.
    pub ux: f32,
    /// See `ux`.
    pub uy: f32,
    /// Half the length, metres.
    pub half_length: f32,
    /// Half the width, metres.
    pub half_width: f32,
}

impl OrientedBox {
    /// Point into the box's frame (along, across), metres.
    #[inline]
    fn local(&self, x: f32, y: f32) -> (f32, f32) {
        let (dx, dy) = (x - self.cx, y - self.cy);
        (dx * self.ux + dy * self.uy, -dx * self.uy + dy * self.ux)
    }

    /// Axis-aligned bounds.
    pub fn bounds(&self) -> (f32, f32, f32, f32) {
        let ex = (self.half_length * self.ux).abs() + (self.half_width * self.uy).abs();
        let ey = (self.half_length * self.uy).abs() + (self.half_width * self.ux).abs();
        (self.cx - ex, self.cy - ey, self.cx + ex, self.cy + ey)
    }

    /// True if the circle overlaps the box.
    pub fn touches_circle(&self, c: &Circle) -> bool {
        let (lx, ly) = self.local(c.x, c.y);
        let qx = lx.abs() - self.half_length;
        let qy = ly.abs() - self.half_width;
        let (ox, oy) = (qx.max(0.0), qy.max(0.0));
        ox * ox + oy * oy <= c.r * c.r
    }

    /// True if the segment overlaps the box.
    pub fn touches_segment(&self, s: &Segment) -> bool {
        let (ax, ay) = self.local(s.ax, s.ay);
        let (bx, by) = self.local(s.bx, s.by);
        let (hl, hw) = (self.half_length, self.half_width);
        // Liang–Barsky clip of the segment against the box.
        let (mut t0, mut t1) = (0.0f32, 1.0f32);
        let (dx, dy) = (bx - ax, by - ay);
        for (p, q) in [(-dx, ax + hl), (dx, hl - ax), (-dy, ay + hw), (dy, hw - ay)] {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(x: f32, y: f32, r: f32) -> Circle {
        Circle { x, y, r }
    }

    #[test]
    fn box_contacts() {
        let b = OrientedBox {
            cx: 0.0,
            cy: 0.0,
            ux: 1.0,
            uy: 0.0,
            half_length: 0.27,
            half_width: 0.16,
        };
        assert!(b.touches_circle(&circle(0.0, 0.17, 0.015)));
        assert!(!b.touches_circle(&circle(0.0, 0.18, 0.015)));
        assert!(!b.touches_circle(&circle(0.29, 0.18, 0.015)));
        let s = Segment {
            ax: -1.0,
            ay: 0.1,
            bx: 1.0,
            by: 0.1,
        };
        assert!(b.touches_segment(&s));
        let s = Segment {
            ax: -1.0,
            ay: 0.2,
            bx: 1.0,
            by: 0.3,
        };
        assert!(!b.touches_segment(&s));
        let r = OrientedBox {
            ux: 0.0,
            uy: 1.0,
            ..b
        };
        assert!(r.touches_circle(&circle(0.0, 0.27, 0.01)));
        assert!(!r.touches_circle(&circle(0.17, 0.0, 0.005)));
    }
}
