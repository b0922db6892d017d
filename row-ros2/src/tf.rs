//! Static transforms as a tree, looked up through chains: the LiDAR's
//! mounting is the transform from the base frame to the scan's frame,
//! whether the scan's frame hangs off the base frame directly or through
//! others (`base_link` → `mast` → `laser`).

use std::collections::BTreeMap;

/// A rigid transform: translation (m) and unit rotation quaternion
/// (x, y, z, w), the child frame's pose in its parent's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rigid {
    /// Translation, m.
    pub t: [f64; 3],
    /// Rotation, unit quaternion x, y, z, w.
    pub q: [f64; 4],
}

/// Longest chain followed from a frame up to the base frame.
pub const MAX_DEPTH: usize = 32;

fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let p = quat_mul(
        quat_mul(q, [v[0], v[1], v[2], 0.0]),
        [-q[0], -q[1], -q[2], q[3]],
    );
    [p[0], p[1], p[2]]
}

impl Rigid {
    /// `self` followed by `child` (the child's pose given in `self`'s frame):
    /// the child's pose in `self`'s parent.
    pub fn then(&self, child: &Rigid) -> Rigid {
        let r = rotate(self.q, child.t);
        Rigid {
            t: [self.t[0] + r[0], self.t[1] + r[1], self.t[2] + r[2]],
            q: quat_mul(self.q, child.q),
        }
    }

    /// Normalised, or `None` for a non-finite value or a zero quaternion.
    pub fn checked(t: [f64; 3], q: [f64; 4]) -> Option<Rigid> {
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(n.is_finite() && n > 1e-9 && t.iter().all(|v| v.is_finite())) {
            return None;
        }
        Some(Rigid {
            t,
            q: [q[0] / n, q[1] / n, q[2] / n, q[3] / n],
        })
    }
}

/// Each frame's parent and its pose there, from `/tf_static`.
#[derive(Clone, Debug, Default)]
pub struct Tree {
    parent: BTreeMap<String, (String, Rigid)>,
}

impl Tree {
    /// Records `child`'s pose in `parent` (frame names without a leading `/`).
    pub fn insert(&mut self, parent: &str, child: &str, pose: Rigid) {
        self.parent.insert(
            child.trim_start_matches('/').to_owned(),
            (parent.trim_start_matches('/').to_owned(), pose),
        );
    }

    /// The pose of `frame` in `base`, through as many frames between them
    /// as the tree has (up to [`MAX_DEPTH`]); `None` if `frame` does not
    /// lead up to `base`.
    pub fn lookup(&self, base: &str, frame: &str) -> Option<Rigid> {
        let base = base.trim_start_matches('/');
        let mut at = frame.trim_start_matches('/');
        let mut pose = Rigid {
            t: [0.0; 3],
            q: [0.0, 0.0, 0.0, 1.0],
        };
        for _ in 0..MAX_DEPTH {
            if at == base {
                return Some(pose);
            }
            let (parent, p) = self.parent.get(at)?;
            pose = p.then(&pose);
            at = parent;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaw(t: [f64; 3], a: f64) -> Rigid {
        Rigid {
            t,
            q: [0.0, 0.0, (a / 2.0).sin(), (a / 2.0).cos()],
        }
    }

    #[test]
    fn a_chain_composes_translations_and_rotations() {
        let mut tree = Tree::default();
        // The mast 0.5 m ahead, turned left 90°; the laser 0.2 m along the
        // mast's x axis (so 0.2 m to the robot's left), turned 90° more.
        tree.insert(
            "base_link",
            "mast",
            yaw([0.5, 0.0, 0.3], std::f64::consts::FRAC_PI_2),
        );
        tree.insert(
            "/mast",
            "laser",
            yaw([0.2, 0.0, 0.0], std::f64::consts::FRAC_PI_2),
        );
        let p = tree.lookup("base_link", "laser").unwrap();
        assert!((p.t[0] - 0.5).abs() < 1e-12, "{p:?}");
        assert!((p.t[1] - 0.2).abs() < 1e-12, "{p:?}");
        assert!((p.t[2] - 0.3).abs() < 1e-12, "{p:?}");
        // 180° about z: (0, 0, 1, 0) up to sign.
        assert!(
            (p.q[2].abs() - 1.0).abs() < 1e-12 && p.q[3].abs() < 1e-12,
            "{p:?}"
        );
        assert_eq!(
            tree.lookup("base_link", "base_link").map(|p| p.t),
            Some([0.0; 3])
        );
    }

    #[test]
    fn frames_not_under_the_base_and_cycles_give_nothing() {
        let mut tree = Tree::default();
        tree.insert("odom", "laser", yaw([1.0, 0.0, 0.0], 0.0));
        assert_eq!(tree.lookup("base_link", "laser"), None);
        assert_eq!(tree.lookup("base_link", "camera"), None);
        tree.insert("b", "a", yaw([0.0; 3], 0.0));
        tree.insert("a", "b", yaw([0.0; 3], 0.0));
        assert_eq!(tree.lookup("base_link", "a"), None);
    }

    #[test]
    fn bad_transforms_are_refused() {
        assert!(Rigid::checked([0.0, f64::NAN, 0.0], [0.0, 0.0, 0.0, 1.0]).is_none());
        assert!(Rigid::checked([0.0; 3], [0.0; 4]).is_none());
        let r = Rigid::checked([0.0; 3], [0.0, 0.0, 0.0, 2.0]).unwrap();
        assert_eq!(r.q, [0.0, 0.0, 0.0, 1.0]);
    }
}
