//! Lists the fallen stalks near a distance along the lane: `what_hit SCENARIO SEED S`.
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let spec = row_sim::scenario(&a[1]).unwrap();
    let seed: u64 = a[2].parse().unwrap();
    let s0: f32 = a[3].parse().unwrap();
    let field = row_sim::Field::generate(&spec, seed);
    for f in &field.fallen {
        let (sa, oa) = field.layout.project(f.ax, f.ay, s0);
        let (sb, ob) = field.layout.project(f.bx, f.by, s0);
        if (sa - s0).abs() < 3.0 || (sb - s0).abs() < 3.0 {
            println!("fallen: s {sa:.2}..{sb:.2} offset {oa:+.3}..{ob:+.3}");
        }
    }
}
