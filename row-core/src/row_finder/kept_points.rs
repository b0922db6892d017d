//! The points one scan keeps for the parallel-rows fit, stored by row: the
//! left row's from the front of fixed arrays, the right row's from the back,
//! so that each row is one contiguous slice and the fit's passes never test
//! which row a point belongs to.

/// One row of kept points: along-row coordinate `x` (metres), lateral
/// coordinate `y` less the bend the rows were searched along (metres), and
/// the weight of the point's object (0–1).
#[derive(Clone, Copy)]
pub(super) struct Row<'a> {
    pub xs: &'a [f32],
    pub ys: &'a [f32],
    pub ws: &'a [f32],
}

/// Where each row's points began when an object started (see
/// [`KeptPoints::weigh_since`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Mark {
    left: usize,
    right: usize,
}

/// Fixed storage for the kept points of one scan (`12 · N` bytes).
#[derive(Clone, Debug)]
pub(super) struct KeptPoints<const N: usize> {
    xs: [f32; N],
    ys: [f32; N],
    ws: [f32; N],
    /// Points of the left row: indices `0..left`.
    left: usize,
    /// Points of the right row: indices `N - right..N`.
    right: usize,
}

impl<const N: usize> KeptPoints<N> {
    /// No points.
    pub fn new() -> Self {
        KeptPoints {
            xs: [0.0; N],
            ys: [0.0; N],
            ws: [1.0; N],
            left: 0,
            right: 0,
        }
    }

    /// Forgets every point.
    pub fn clear(&mut self) {
        self.left = 0;
        self.right = 0;
    }

    /// Points kept, both rows.
    pub fn len(&self) -> usize {
        self.left + self.right
    }

    /// Adds a point of weight 1 to the left row (`left`) or the right one;
    /// ignored when the storage is full.
    #[inline]
    pub fn push(&mut self, left: bool, x: f32, y: f32) {
        if self.left + self.right >= N {
            return;
        }
        let i = if left { self.left } else { N - 1 - self.right };
        if let (Some(px), Some(py), Some(pw)) =
            (self.xs.get_mut(i), self.ys.get_mut(i), self.ws.get_mut(i))
        {
            *px = x;
            *py = y;
            *pw = 1.0;
            if left {
                self.left += 1;
            } else {
                self.right += 1;
            }
        }
    }

    /// The current end of each row.
    #[inline]
    pub fn mark(&self) -> Mark {
        Mark {
            left: self.left,
            right: self.right,
        }
    }

    /// Sets the weight of every point added since `since` to `w`.
    pub fn weigh_since(&mut self, since: Mark, w: f32) {
        let left = self.ws.get_mut(since.left..self.left).unwrap_or(&mut []);
        for pw in left {
            *pw = w;
        }
        let right = (N - self.right)..(N - since.right.min(self.right));
        for pw in self.ws.get_mut(right).unwrap_or(&mut []) {
            *pw = w;
        }
    }

    /// The left row's points (`false`: the right row's), in no given order.
    pub fn row(&self, left: bool) -> Row<'_> {
        let range = if left {
            0..self.left
        } else {
            (N - self.right)..N
        };
        Row {
            xs: self.xs.get(range.clone()).unwrap_or(&[]),
            ys: self.ys.get(range.clone()).unwrap_or(&[]),
            ws: self.ws.get(range).unwrap_or(&[]),
        }
    }

    /// Keeps only the points at or beyond `cut` metres ahead.
    pub fn drop_before(&mut self, cut: f32) {
        let mut kept = 0;
        for i in 0..self.left {
            if let Some(p) = self.point(i).filter(|p| p.0 >= cut) {
                self.set(kept, p);
                kept += 1;
            }
        }
        self.left = kept;
        let mut kept = 0;
        for i in (N - self.right..N).rev() {
            if let Some(p) = self.point(i).filter(|p| p.0 >= cut) {
                self.set(N - 1 - kept, p);
                kept += 1;
            }
        }
        self.right = kept;
    }

    fn point(&self, i: usize) -> Option<(f32, f32, f32)> {
        Some((*self.xs.get(i)?, *self.ys.get(i)?, *self.ws.get(i)?))
    }

    fn set(&mut self, i: usize, (x, y, w): (f32, f32, f32)) {
        if let (Some(px), Some(py), Some(pw)) =
            (self.xs.get_mut(i), self.ys.get_mut(i), self.ws.get_mut(i))
        {
            *px = x;
            *py = y;
            *pw = w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_kept_apart_and_weighed_from_a_mark() {
        let mut k: KeptPoints<6> = KeptPoints::new();
        k.push(true, 0.5, 0.3);
        let m = k.mark();
        k.push(false, 0.6, -0.4);
        k.push(true, 0.7, 0.31);
        k.weigh_since(m, 0.25);
        k.push(false, 0.9, -0.41);
        let l = k.row(true);
        assert_eq!(l.xs, &[0.5, 0.7]);
        assert_eq!(l.ws, &[1.0, 0.25]);
        let r = k.row(false);
        // The right row fills from the back: newest first.
        assert_eq!(r.xs, &[0.9, 0.6]);
        assert_eq!(r.ys, &[-0.41, -0.4]);
        assert_eq!(r.ws, &[1.0, 0.25]);
        assert_eq!(k.len(), 4);
    }

    #[test]
    fn full_storage_ignores_more_points() {
        let mut k: KeptPoints<3> = KeptPoints::new();
        for i in 0..5 {
            k.push(i % 2 == 0, i as f32, 0.0);
        }
        assert_eq!(k.len(), 3);
        assert_eq!(k.row(true).xs, &[0.0, 2.0]);
        assert_eq!(k.row(false).xs, &[1.0]);
    }

    #[test]
    fn dropping_before_a_cut_keeps_each_row_packed() {
        let mut k: KeptPoints<8> = KeptPoints::new();
        for (i, x) in [0.2f32, 1.5, 0.4, 1.8, 1.2, 0.3].iter().enumerate() {
            k.push(i < 3, *x, i as f32);
        }
        k.drop_before(1.0);
        assert_eq!(k.row(true).xs, &[1.5]);
        assert_eq!(k.row(true).ys, &[1.0]);
        assert_eq!(k.row(false).xs, &[1.2, 1.8]);
        assert_eq!(k.row(false).ys, &[4.0, 3.0]);
        k.clear();
        assert_eq!(k.len(), 0);
        assert!(k.row(false).xs.is_empty());
    }
}
