//! How much room ES 1's plots leave: per plot, the free width between the
//! innermost stalk bases of the lane's two rows, and per alley, the overlap
//! of the free stretches of the plots before and after it (the body, 0.54 m
//! long, always spans an alley of 0.5 m), less the robot's width: below 0
//! no straight pass misses every stalk base. Lists the alleys with less than
//! 4 cm to spare and a histogram. `es1_room FIRST SEEDS`.
use row_sim::field::Field;

fn main() {
    let a: Vec<u64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let spec = row_sim::scenario("es1").unwrap();
    let period = 5.5f32;
    let mut hist = [0usize; 8];
    let mut tight = 0;
    let mut total = 0;
    for seed in a[0]..a[0] + a[1] {
        let f = Field::generate(&spec, seed);
        let n = (spec.length / period).ceil() as usize + 1;
        // free[k] = (right bound, left bound) of plot k's free stretch.
        let mut free = vec![(f32::NEG_INFINITY, f32::INFINITY); n];
        let mut hint = 0.0;
        for st in &f.stalks {
            if st.row.abs() != 1 {
                continue;
            }
            let (s, l) = f.layout.project(st.base.x, st.base.y, hint);
            hint = s;
            let k = (s.max(0.0) / period) as usize;
            if let Some(fr) = free.get_mut(k) {
                if st.row == 1 {
                    fr.1 = fr.1.min(l - st.base.r);
                } else {
                    fr.0 = fr.0.max(l + st.base.r);
                }
            }
        }
        for k in 0..n - 1 {
            let (a, b) = (free[k], free[k + 1]);
            if !a.0.is_finite() || !b.0.is_finite() || !a.1.is_finite() || !b.1.is_finite() {
                continue;
            }
            let overlap = a.1.min(b.1) - a.0.max(b.0);
            let w = a.1 - a.0;
            total += 1;
            let room = overlap.min(w) - 0.32;
            let bin = ((room / 0.02).floor() as i64).clamp(0, 7) as usize;
            hist[bin] += 1;
            if room < 0.04 {
                tight += 1;
                println!(
                    "seed {seed} alley {:.1} m: plot {:.3} wide, overlap {:.3} -> room {:.3}",
                    (k + 1) as f32 * period - 0.5,
                    w,
                    overlap,
                    room
                );
            }
        }
    }
    println!("alleys {total}, room<4cm {tight}");
    for (i, h) in hist.iter().enumerate() {
        println!(
            "room {:>2}-{:>2} cm{}: {h}",
            2 * i,
            2 * i + 2,
            if i == 7 { "+" } else { "" }
        );
    }
}
